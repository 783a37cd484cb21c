"""Exact continuous-time simulation of sampled lab runs (used by :mod:`hid.datasets.synth`).

Linear systems ``x' = A x + B u`` are simulated exactly for an input that is linear
between samples (first-order hold): the discrete transition matrices come from the
matrix exponential of an augmented matrix, and the recursion runs per mode of the
transition matrix as a first-order complex IIR filter (``scipy.signal.lfilter``), so
it is exact to rounding and fast. Outputs are evaluated at ``t_k - d`` for a channel
delay ``d`` that need not be a whole number of samples: the state is propagated
exactly from the last sample before ``t_k - d``.

Nonlinear runs (rubber-band stiffening, Coulomb friction) integrate the same state
space with an added interface force by an exponential integrator on fine substeps: the
linear dynamics and the stimulus are exact, the force is interpolated linearly over a
substep with a predictor-corrector.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy import linalg, signal

from hid.errors import SimulationError

#: largest condition number of the eigenvector matrix for the modal recursion; above it
#: the (slower) plain state recursion is used instead
MODAL_COND_MAX = 1e8
#: largest substep of the nonlinear integrator (s): 10 per sample at 1 kHz; keeps the
#: friction's tanh (v_s 0.1 mm/s) and the predictor-corrector well resolved
NL_STEP = 1e-4


def foh_matrices(A: np.ndarray, B: np.ndarray, tau: float,
                 dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Phi, G0, G1) with x(t+tau) = Phi x(t) + G0 u_k + G1 u_{k+1} for FOH input.

    The input is ``u_k + (u_{k+1} - u_k) s / dt`` for ``0 <= s <= tau``.
    """
    n, m = B.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A
    M[:n, n:n + m] = B
    M[n:n + m, n + m:] = np.eye(m) / dt
    E = linalg.expm(M * tau)
    phi, ga, gb = E[:n, :n], E[:n, n:n + m], E[:n, n + m:]
    return phi, ga - gb, gb


def _states_modal(phi, g0, g1, u, x0):
    lam, V = np.linalg.eig(phi)
    if np.linalg.cond(V) > MODAL_COND_MAX:
        return None
    Vi = np.linalg.inv(V)
    drive = (Vi @ g0) @ u[:-1][None, :] + (Vi @ g1) @ u[1:][None, :]
    z0 = Vi @ x0
    z = np.empty((len(lam), len(u)), dtype=complex)
    z[:, 0] = z0
    if len(u) > 1:
        for i, li in enumerate(lam):
            z[i, 1:] = signal.lfilter([1.0], [1.0, -li], drive[i], zi=[li * z0[i]])[0]
    return (V @ z).real


def _states_loop(phi, g0, g1, u, x0):
    x = np.empty((len(x0), len(u)))
    x[:, 0] = x0
    for k in range(len(u) - 1):
        x[:, k + 1] = phi @ x[:, k] + g0[:, 0] * u[k] + g1[:, 0] * u[k + 1]
    return x


def simulate_foh(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                 u: np.ndarray, dt: float, x0: np.ndarray | None = None,
                 delays: Sequence[float] | None = None) -> np.ndarray:
    """Outputs ``y_j(t_k - delays[j])`` of a SISO-input system driven by FOH samples ``u``.

    ``C`` and ``D`` have one row per output (D a column of one input). Before t = 0 the
    input is zero and the state rests at ``x0``. Returns an array (n_outputs, len(u)).
    """
    A, B = np.atleast_2d(A), np.asarray(B, float).reshape(len(A), 1)
    C, D = np.atleast_2d(C), np.asarray(D, float).reshape(len(C), 1)
    u = np.asarray(u, float)
    x0 = np.zeros(len(A)) if x0 is None else np.asarray(x0, float)
    phi, g0, g1 = foh_matrices(A, B, dt, dt)
    x = _states_modal(phi, g0, g1, u, x0)
    if x is None:
        x = _states_loop(phi, g0, g1, u, x0)
    delays = [0.0] * len(C) if delays is None else list(delays)
    return np.array([sample_outputs(A, B, C[j], D[j], x, u[None, :], x0, dt, 1, len(u), d)
                     for j, d in enumerate(delays)])


def sample_outputs(A: np.ndarray, B: np.ndarray, c: np.ndarray, d: np.ndarray,
                   x: np.ndarray, U: np.ndarray, x0: np.ndarray, h: float, stride: int,
                   n_out: int, delay: float) -> np.ndarray:
    """``c x(t) + d u(t)`` at ``t = k stride h - delay`` (k < n_out), exactly.

    ``x`` (n, M) are states on a grid of step ``h`` with FOH inputs ``U`` (p, M); before
    t = 0 the system rests at ``x0`` with zero input.
    """
    if delay < 0:
        raise SimulationError(f"channel delay {delay} s is negative")
    m = int(np.floor(delay / h + 1e-9))
    frac = delay / h - m
    out = np.full(n_out, float(c @ x0))
    if frac < 1e-9:  # on the grid
        i = np.arange(n_out) * stride - m
        ok = i >= 0
        out[ok] = c @ x[:, i[ok]] + d @ U[:, i[ok]]
        return out
    tau = (1.0 - frac) * h
    phi, g0, g1 = foh_matrices(A, B, tau, h)
    j = np.arange(n_out) * stride - m - 1  # grid point before t; j + 1 <= M - 1
    ok = j >= 0
    jj = j[ok]
    xs = phi @ x[:, jj] + g0 @ U[:, jj] + g1 @ U[:, jj + 1]
    ui = U[:, jj] + (U[:, jj + 1] - U[:, jj]) * (tau / h)
    out[ok] = c @ xs + d @ ui
    return out


def freq_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                  freq_hz: np.ndarray) -> np.ndarray:
    """C (jw I - A)^-1 B + D for each output row of C and each frequency: (n_out, n_f)."""
    A, B = np.atleast_2d(A), np.asarray(B, float).reshape(len(A), 1)
    C, D = np.atleast_2d(C), np.asarray(D, float).reshape(len(C))
    eye = np.eye(len(A))
    out = np.empty((len(C), len(freq_hz)), dtype=complex)
    for k, f in enumerate(np.asarray(freq_hz, float)):
        out[:, k] = (C @ np.linalg.solve(2j * np.pi * f * eye - A, B))[:, 0] + D
    return out


def simulate_nonlinear(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                       u: np.ndarray, dt: float, force: Callable[[float, float], float],
                       x0: np.ndarray | None = None, delays: Sequence[float] | None = None,
                       h_max: float = NL_STEP) -> np.ndarray:
    """Like :func:`simulate_foh` with an extra interface force ``force(x, x')``.

    ``B`` and ``D`` have two columns [stimulus, F] as in ``EMActuator.state_space``.
    Exponential integrator on ``ceil(dt / h_max)`` substeps per sample: the linear part
    and the (linear-in-time) stimulus are exact; the force is linear in time over a
    substep, its end value from a predictor-corrector (second order).
    """
    A, B = np.atleast_2d(A), np.atleast_2d(B)
    C, D = np.atleast_2d(C), np.atleast_2d(D)
    u = np.asarray(u, float)
    x0 = np.zeros(len(A)) if x0 is None else np.asarray(x0, float)
    stride = max(1, int(np.ceil(dt / h_max - 1e-9)))
    h = dt / stride
    fine = np.interp(np.arange((len(u) - 1) * stride + 1) * h, np.arange(len(u)) * dt, u)
    x, f = _etd_states(A, B, fine, h, force, x0)
    U = np.vstack([fine, f])
    delays = [0.0] * len(C) if delays is None else list(delays)
    return np.array([sample_outputs(A, B, C[j], D[j], x, U, x0, h, stride, len(u), d)
                     for j, d in enumerate(delays)])


def _etd_states(A, B, s, h, force, x0) -> tuple[np.ndarray, np.ndarray]:
    """States and forces on the substep grid (pure-Python inner loop: 2 or 3 states)."""
    phi, g0, g1 = foh_matrices(A, B, h, h)
    n = len(A)
    P = phi.tolist()
    a0s, a1s = g0[:, 0].tolist(), g1[:, 0].tolist()
    a0f, a1f = g0[:, 1].tolist(), g1[:, 1].tolist()
    rng = range(n)
    x = [float(v) for v in x0]
    fx = force(x[0], x[1])
    xs, fs = [x], [fx]
    sl = s.tolist()
    for i in range(len(sl) - 1):
        s0, s1 = sl[i], sl[i + 1]
        base = [sum(P[r][q] * x[q] for q in rng) + a0s[r] * s0 + a1s[r] * s1 + a0f[r] * fx
                for r in rng]
        xp = [base[r] + a1f[r] * fx for r in rng]
        fp = force(xp[0], xp[1])
        x = [base[r] + a1f[r] * fp for r in rng]
        fx = force(x[0], x[1])
        xs.append(x)
        fs.append(fx)
    return np.array(xs).T, np.array(fs)
