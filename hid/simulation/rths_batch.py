"""The hybrid loop of :mod:`hid.simulation.rths_loop` for many plants at once.

Every plant, numerical substructure and controller block is in modal form; the modes of
all runs are stacked into arrays of shape (runs, modes), so one numpy operation advances
every run by a sample. The runs must share the sample time, the force delay and the
converter settings; blocks with fewer modes are padded with inert modes (lam = 0,
weight 0). Robustness studies (20 perturbed plants in four cases) run as one batch.
"""

from __future__ import annotations

import numpy as np

from hid.errors import SimulationError
from hid.simulation.rths_loop import DIVERGED, DiscreteSS, LoopResult, LoopSetup, modal


def _stack(blocks: list[DiscreteSS], rows: int
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Real slots of the modes: ``lr, li`` (P, K), weights ``cr, ci`` (rows, P, K), D.

    A slot holds a real mode (li = 0, weight c) or one mode of a conjugate pair (the one
    with positive imaginary part, weight 2c), as ``w = R + iI`` with
    ``R <- lr R - li I + u`` and ``I <- li R + lr I``; the output is ``cr R - ci I``.
    Runs with fewer slots are padded with inert ones (lam = 0, weight 0).
    """
    slots = []
    for b in blocks:
        lam, c = modal(b)
        keep = lam.imag >= -1e-13 * np.abs(lam)
        pair = np.abs(lam.imag) > 1e-13 * np.abs(lam)
        w = np.where(pair, 2.0, 1.0)
        slots.append((lam[keep], (c * w[None, :])[:, keep]))
    K = max(1, max(len(lam) for lam, _ in slots))
    P = len(blocks)
    lr, li = np.zeros((P, K)), np.zeros((P, K))
    cr, ci = np.zeros((rows, P, K)), np.zeros((rows, P, K))
    D = np.zeros((rows, P))
    for i, ((lam, c), b) in enumerate(zip(slots, blocks, strict=True)):
        k = len(lam)
        lr[i, :k], li[i, :k] = lam.real, lam.imag
        cr[:, i, :k], ci[:, i, :k] = c[:rows].real, c[:rows].imag
        D[:, i] = b.D[:rows, 0]
    return lr, li, cr, ci, D


def _check(setups: list[LoopSetup]) -> None:
    s0 = setups[0]
    for s in setups[1:]:
        if (s.h, s.delay_samples, s.converters, s.disp_v, s.force_v) != (
                s0.h, s0.delay_samples, s0.converters, s0.disp_v, s0.force_v):
            raise SimulationError("batched runs must share the rate, delay and converters")
    if any((s.feedforward is None) != (s0.feedforward is None) for s in setups):
        raise SimulationError("batched runs must all have, or all lack, a feedforward")


def _modes(setups: list[LoopSetup]) -> dict:
    """The stacked mode slots of every run (module doc) in the [R | I] form of the step."""
    P, ff = len(setups), setups[0].feedforward is not None
    num1 = [DiscreteSS(s.numerical.A, s.numerical.B, s.numerical.C[:1], s.numerical.D[:1])
            for s in setups]
    groups = [_stack([s.plant for s in setups], 2), _stack(num1, 1),
              _stack([s.pre for s in setups], 1), _stack([s.feedback for s in setups], 1)]
    if ff:
        groups.append(_stack([s.feedforward for s in setups], 1))
    sizes = [g[0].shape[1] for g in groups]
    M, offs = sum(sizes), np.r_[0, np.cumsum(sizes)]
    Lr = np.concatenate([g[0] for g in groups], axis=1)             # (P, M)
    Li = np.concatenate([g[1] for g in groups], axis=1)
    CR = np.zeros((len(groups) + 1, P, M))                           # xm, fe, x1, pre, fb(, ff)
    CI = np.zeros_like(CR)
    CR[0:2, :, offs[0]:offs[1]], CI[0:2, :, offs[0]:offs[1]] = groups[0][2], groups[0][3]
    for j, g in enumerate(groups[1:], start=1):
        CR[j + 1, :, offs[j]:offs[j + 1]] = g[2][0]
        CI[j + 1, :, offs[j]:offs[j + 1]] = g[3][0]
    G = np.zeros((len(groups), M))                                   # input of each mode
    for j in range(len(groups)):
        G[j, offs[j]:offs[j + 1]] = 1.0
    # X = [R | I]: one product for the outputs, one swap-multiply-add for the update
    return {"C2": np.concatenate([CR, -CI], axis=2),
            "L1": np.concatenate([Lr, Lr], axis=1), "L2": np.concatenate([-Li, Li], axis=1),
            "G2": np.concatenate([G, np.zeros_like(G)], axis=1),
            "swap": np.r_[np.arange(M, 2 * M), np.arange(M)], "M": M, "n_in": len(groups),
            "dP": groups[2][4][0], "dB": groups[3][4][0],
            "dF": groups[4][4][0] if ff else None}


def _converter(s0: LoopSetup):
    """``convert(x, into, back)`` of the A/D and D/A in LSB units, and the factors."""
    conv = s0.converters
    if conv is None:
        return None, None

    q = conv.lsb if conv.quantise else 1.0          # work in LSB units
    hi = conv.range_v / q if conv.saturate else np.inf
    scale = np.array([[s0.disp_v], [s0.force_v]])

    def convert(x: np.ndarray, into, back) -> np.ndarray:
        v = x * into
        np.minimum(np.maximum(v, -hi, out=v), hi, out=v)
        if conv.quantise:
            np.rint(v, out=v)
        v *= back
        return v

    return convert, (1.0 / (scale * q), scale * q, 1.0 / (s0.disp_v * q), s0.disp_v * q)


def run_loop_batch(setups: list[LoopSetup], xag1: np.ndarray, noise_x: np.ndarray | None,
                   noise_f: np.ndarray | None) -> list[LoopResult]:
    """Run ``len(setups)`` loops together; ``xag1``, noises have shape (runs, n).

    All mode slots of a run sit in one row of ``R`` and ``I`` (plant, numerical, pre,
    feedback, feedforward). One product gives every state-dependent output of the
    sample; one update advances every slot with its input (S = [u~, fe_in, d, e, r]).
    """
    _check(setups)
    s0 = setups[0]
    xag1 = np.asarray(xag1, float)
    P, n = xag1.shape
    noise = np.zeros((2, P, n))   # one run's record per row: no transposes of big arrays
    if noise_x is not None:
        noise[0] = noise_x
    if noise_f is not None:
        noise[1] = noise_f
    m = int(np.floor(s0.delay_samples + 1e-12))
    alpha = s0.delay_samples - m
    FH = np.zeros((P, n + m + 1))
    XMM, DT, UC = (np.empty((P, n)) for _ in range(3))
    stop = _step_all(_modes(setups), _converter(s0), xag1, noise, m, alpha, FH, XMM, DT, UC)
    fin_all = (1 - alpha) * FH[:, 1:n + 1] + alpha * FH[:, :n]
    rows = (XMM, FH[:, m + 1:], fin_all, DT, UC)
    out = []
    for i in range(P):
        cols = [a[i].copy() for a in rows]
        if stop[i] < n:
            for c in cols:
                c[stop[i]:] = np.nan
        out.append(LoopResult(*cols, int(stop[i])))
    return out


def _step_all(mo: dict, converter, xag1, noise, m: int, alpha: float, FH, XMM, DT, UC
              ) -> np.ndarray:
    """Advance every run sample by sample; fills FH, XMM, DT, UC; the stop index per run."""
    P, n = xag1.shape
    C2, L1, L2, G2, swap = mo["C2"], mo["L1"], mo["L2"], mo["G2"], mo["swap"]
    dP, dB, dF = mo["dP"], mo["dB"], mo["dF"]
    ff = dF is not None
    convert, factors = converter
    if convert is not None:
        meas_in, meas_out, cmd_in, cmd_out = factors
    stop = np.full(P, n)
    alive = np.ones(P, bool)
    S = np.zeros((P, mo["n_in"]))
    X = np.zeros((P, 2 * mo["M"]))
    with np.errstate(all="ignore"):
        for k in range(n):
            Y = np.einsum("opm,pm->op", C2, X)
            meas = Y[:2] + noise[:, :, k]
            if convert is not None:
                meas = convert(meas, meas_in, meas_out)
            xmm, fem = meas[0], meas[1]
            d = xag1[:, k] + Y[2]
            r = dP * d + Y[3]
            e = r - xmm
            u = dB * e + Y[4]
            if ff:
                u = u + dF * r + Y[5]
                S[:, 4] = r
            uc = convert(u, cmd_in, cmd_out) if convert is not None else u
            FH[:, k + m + 1] = fem
            S[:, 0] = uc
            S[:, 1] = FH[:, k + 1] if alpha <= 1e-12 else (
                (1 - alpha) * FH[:, k + 1] + alpha * FH[:, k])
            S[:, 2] = d
            S[:, 3] = e
            X = L1 * X + L2 * X[:, swap] + S @ G2
            XMM[:, k], DT[:, k], UC[:, k] = xmm, d, uc
            if k % 1024 == 0:
                bad = alive & ~(np.abs(Y[0]) < DIVERGED)
                if bad.any():
                    stop[bad] = k
                    alive &= ~bad
                    X[bad] = 0.0
    return stop
