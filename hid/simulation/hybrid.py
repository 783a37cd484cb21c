"""The hybrid loop at the controller step h: integrator, actuator, specimen, feedback.

One step from t_n to t_n+1 (thesis Fig 7.9)::

    u~   = predictor of the integrator;        r = b . u~   (the target)
    r_s  = Lagrange extrapolation of r, r_n, ... to t_n+1 + lead   (section 2.1)
    s_n  = controller(r_s, x_meas_n, F_meas_n) / G_v              (held over the step)
    x, F = actuator + specimen over [t_n, t_n+1) with the delayed stimulus
    F_fb = F_meas + K_I (r - x_meas)                              (I-modification, eq 7.15)
    state_n+1 = corrector of the integrator with F_fb and the ground load at t_n+1

Everything lives in one flat state vector ``z`` so that, for a linear specimen without
saturation, the step is a linear map ``z' = A z + B w`` (w = ground acceleration and
sensor noise at t_n+1). :meth:`HybridLoop.lti` extracts (A, B) by applying the very same
step to unit vectors, and :func:`run_lti` runs that recurrence with a compiled
block/FFT kernel; :meth:`HybridLoop.run_loop` is the general per-step path (nonlinear
specimens, saturation) and the reference the fast path is tested against.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hid.models.hysteresis import n_state
from hid.simulation.actuator import DiscreteActuator
from hid.simulation.controller import ControllerSpec
from hid.simulation.integrators import State, Stepper
from hid.simulation.loop_linear import linear_map, spectral_radius

#: recorded channels (besides u, v, a of every DOF)
REGISTERS = ("r", "r_sent", "x", "v_act", "x_meas", "F", "F_meas", "F_fb", "i", "u_coil")


def lagrange_weights(order: int, lead: float, h: float) -> np.ndarray:
    """Weights of r_{n+1}, r_n, ..., r_{n+1-order} for the value at t_{n+1} + lead."""
    tj = -h * np.arange(order + 1)
    w = np.ones(order + 1)
    for j in range(order + 1):
        for k in range(order + 1):
            if k != j:
                w[j] *= (lead - tj[k]) / (tj[j] - tj[k])
    return w


@dataclass
class Layout:
    """Slices of the flat state vector."""

    n: int
    p: int
    d: int
    ideal: bool
    sl: dict[str, slice] = field(default_factory=dict)
    size: int = 0
    g: int = 0          # states of a gain schedule (hid.simulation.schedule), last
    nq: int = 3         # actuator states: 3, more with a lossy coil's branch states
    s: int = 0          # the specimen's memory (hid.models.hysteresis), after them
    f: int = 0          # the dynamic feedforward's filter (hid.simulation.dynamic_ff_sim)

    def __post_init__(self) -> None:
        parts = [("u", self.n), ("v", self.n), ("a", self.n), ("rint", 1), ("ag", 1),
                 ("rh", max(self.p, 1)), ("q", 1 if self.ideal else self.nq),
                 ("xh", 2), ("sh", self.d + 1), ("eint", 1), ("eprev", 1)]
        parts += [(name, 1) for name in REGISTERS] + [("gs", self.g), ("ss", self.s),
                                                   ("fs", self.f)]
        i = 0
        for name, k in parts:
            self.sl[name] = slice(i, i + k)
            i += k
        self.size = i

    def idx(self, name: str) -> int:
        return self.sl[name].start

    def keep(self) -> np.ndarray:
        """Indices of the recorded states: u, v, a of every DOF, then REGISTERS."""
        return np.r_[np.arange(self.sl["u"].start, self.sl["a"].stop),
                     [self.idx(r) for r in REGISTERS]].astype(int)


class HybridLoop:
    """The assembled loop; ``specimen.force(x, v, a)`` gives the interface force."""

    def __init__(self, stepper: Stepper, M, r_g, dact: DiscreteActuator | None, specimen,
                 ctrl: ControllerSpec, R: float, Bl: float, extrap_order: int = 0,
                 extrap_lead: float = 0.0, linear_specimen: bool = True,
                 schedule=None) -> None:
        self.st, self.dact, self.spec, self.ctrl = stepper, dact, specimen, ctrl
        self.h = stepper.h
        self.Mr = -(np.asarray(M, float) @ np.asarray(r_g, float))  # P = Mr * ag
        self.R, self.Bl = R, Bl
        self.wts = lagrange_weights(extrap_order, extrap_lead, self.h)
        self.p = extrap_order
        self.sched = schedule   # a LoopSchedule (eq 7.13): Kp, k_ff per step; None: fixed
        #: a linear specimen is inside the discrete actuator (its exact ZOH step): the step
        #: stays exact with a clipped voltage or a scheduled gain; a nonlinear one is an
        #: input force to the actuator's RK4 (adding a linear one there counted it twice)
        self.exact_plant = linear_specimen
        #: the whole loop is LTI (hid's fast path): no clipping, no schedule
        self.linear = linear_specimen and (ctrl.u_max is None) and schedule is None
        self.lay = Layout(stepper.n, self.p, 0 if dact is None else dact.d, dact is None,
                          g=0 if schedule is None else schedule.n_state,
                          nq=3 if dact is None else dact.n, s=n_state(specimen))
        self.ideal = dact is None
        #: the current clamp and end stops (hid.simulation.saturation.attach); None: none
        self.sat = None
        self.dff = None   # the dynamic force feedforward (hid.simulation.dynamic_ff_sim)

    # -- one step -----------------------------------------------------------------
    def initial(self, ag0: float) -> np.ndarray:
        z = np.zeros(self.lay.size)
        s0 = self.st.initial(np.zeros(self.st.n), np.zeros(self.st.n), self.Mr * ag0)
        z[self.lay.sl["a"]] = s0.a
        z[self.lay.idx("ag")] = ag0
        if self.sched is not None:
            z[self.lay.sl["gs"]] = self.sched.initial_state()
        if self.lay.s:
            z[self.lay.sl["ss"]] = self.spec.initial_state()
        return z

    def step(self, z: np.ndarray, w: np.ndarray) -> np.ndarray:
        L, sl, h = self.lay, self.lay.sl, self.h
        ag1, nx, nF = w[0], w[1], w[2]
        s = State(z[sl["u"]], z[sl["v"]], z[sl["a"]], z[L.idx("rint")], self.Mr * z[L.idx("ag")])
        u_t = self.st.predict(s)
        r1 = self.st.b @ u_t
        rh = z[sl["rh"]]
        r_s = self.wts[0] * r1 + (self.wts[1:] @ rh[:self.p] if self.p else 0.0)
        z1 = np.zeros_like(z)
        xm, Fm = z[L.idx("x_meas")], z[L.idx("F_meas")]
        spec = self.spec.at(z[sl["ss"]]) if L.s else self.spec   # memory: frozen over h
        if self.ideal:
            x1, v1, i1, u_c, e_int, e = r_s, 0.0, 0.0, 0.0, 0.0, 0.0
            xh = z[sl["xh"]]
            v1 = (x1 - xh[0]) / h
            a1 = (x1 - 2 * xh[0] + xh[1]) / (h * h)
            F1 = spec.force(x1, v1, a1)
            z1[sl["q"]] = x1
            z1[sl["xh"]] = (x1, xh[0])
        else:
            ctrl = self.ctrl
            if self.sched is not None:   # gain schedule: this step's Kp and k_ff
                ctrl, z1[sl["gs"]] = self.sched.controller(ctrl, z[sl["gs"]], xm, Fm)
            u_c, e_int, e = ctrl.coil(r_s, xm, Fm, z[L.idx("eint")], z[L.idx("eprev")],
                                      h, self.R, self.Bl)
            if L.f:   # the dynamic force feedforward's filter (on the measured force)
                u_c, z1[sl["fs"]] = self.dff.apply(u_c, z[sl["fs"]], Fm, ctrl.u_max)
            s_n = u_c / self.dact.G_v
            full = np.concatenate(([s_n], z[sl["sh"]]))
            d = self.dact.d
            q = z[sl["q"]]
            if self.sat is not None:   # current clamp, end stops: Python path only
                q1 = self.sat.step(self.dact, q, full[d + 1], full[d], self.exact_plant,
                                   spec.force)
                x1, v1, i1 = q1[0], q1[1], q1[2]
                F1 = spec.force(x1, v1, self.dact.accel(q1, self.sat.stop_force(x1, v1))
                                     if self.exact_plant else 0.0)
            elif self.exact_plant:
                q1 = self.dact.step_linear(q, full[d + 1], full[d])
                x1, v1, i1 = q1[0], q1[1], q1[2]
                F1 = spec.force(x1, v1, self.dact.accel(q1))
            else:
                q1 = self.dact.step_nonlinear(q, full[d + 1], full[d], spec.force)
                x1, v1, i1 = q1[0], q1[1], q1[2]
                F1 = spec.force(x1, v1, 0.0)
            z1[sl["q"]] = q1
            z1[sl["sh"]] = full[:d + 1]
        if L.s:   # the specimen's memory advanced along the step, its force at the new state
            z1[sl["ss"]] = self.spec.advance(z[sl["ss"]], z[L.idx("x")], x1, h)
            F1 = self.spec.at(z1[sl["ss"]]).force(x1, v1, 0.0)
        xm1, Fm1 = x1 + nx, F1 + nF
        Ffb = Fm1 + self.ctrl.k_i * (r1 - xm1)
        s1 = self.st.correct(s, u_t, Ffb, self.Mr * ag1)
        z1[sl["u"]], z1[sl["v"]], z1[sl["a"]] = s1.u, s1.v, s1.a
        z1[L.idx("rint")], z1[L.idx("ag")] = s1.r, ag1
        if self.p:
            z1[sl["rh"]] = np.concatenate(([r1], rh[:self.p - 1]))
        z1[L.idx("eint")], z1[L.idx("eprev")] = e_int, e
        for name, val in zip(REGISTERS, (r1, r_s, x1, v1, xm1, F1, Fm1, Ffb, i1, u_c),
                             strict=True):
            z1[L.idx(name)] = val
        return z1

    # -- runs ---------------------------------------------------------------------
    def inputs(self, ag: np.ndarray, noise_x=None, noise_F=None) -> np.ndarray:
        """w_n for n = 1..N-1 (inputs of the steps into t_n)."""
        W = np.zeros((len(ag) - 1, 3))
        W[:, 0] = ag[1:]
        if noise_x is not None:
            W[:, 1] = noise_x[1:]
        if noise_F is not None:
            W[:, 2] = noise_F[1:]
        return W

    def run_loop(self, ag, W, limit: float, check: np.ndarray, progress=None):
        """Per-step run; returns (Z (steps+1, size), index of divergence or None).

        ``progress(fraction)`` is called every 1024 steps when given.
        """
        N = len(ag)
        Z = np.empty((N, self.lay.size))
        Z[0] = z = self.initial(ag[0])
        for n in range(1, N):
            z = self.step(z, W[n - 1])
            Z[n] = z
            if n % 64 == 0 or n == N - 1:
                k = _first_exceed(Z[max(0, n - 64):n + 1, check], limit)
                if k is not None:
                    return Z[:max(0, n - 64) + k + 1], max(0, n - 64) + k
            if progress is not None and (n % 1024 == 0 or n == N - 1):
                progress((n + 1) / N)
        return Z, None

    def lti(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, z0 per unit ag0) of the linear loop, from the step itself."""
        A, B = linear_map(self.step, self.lay.size, 3)
        return A, B, self.initial(1.0)


def _first_exceed(Y: np.ndarray, limit: float) -> int | None:
    bad = ~np.isfinite(Y) | (np.abs(Y) > limit)
    rows = np.nonzero(bad.any(axis=1))[0]
    return None if rows.size == 0 else int(rows[0])


def run_lti(A: np.ndarray, B: np.ndarray, z0: np.ndarray, W: np.ndarray, limit: float,
            check: np.ndarray, keep: np.ndarray | None = None, block: int = 32,
            group: int = 256, progress=None):
    """Run z' = A z + B w from z0 over the rows of W with a blocked matrix kernel.

    States whose column of A is zero (pure output registers) depend only on the other
    ("core") states of the previous step and the input, so the recorded states are
    ``y(s+j) = C A^(j-1) z_s + sum_{i<j-1} C A^(j-2-i) B w_i + D w_(j-1)`` within a
    block of L steps from the core state z_s. For a group of blocks at once: the
    core state at every block end is one product with the reversed Markov parameters
    plus a short recurrence over the blocks, and the recorded states are one product
    with the stacked free maps and one with the block-Toeplitz matrix of Markov
    parameters (BLAS level 3; no Python work per step). Returns (Z[:, keep], index of
    divergence or None) like ``run_loop``; ``check`` indexes the full state.
    ``progress(fraction)`` is called after each group when given.
    """
    n = A.shape[0]
    keep = np.arange(n) if keep is None else np.asarray(keep)
    cols = np.r_[keep, check]
    used = np.nonzero(np.any(W != 0, axis=0))[0]
    if used.size == 0:
        used = np.array([0])
    W, B = W[:, used], B[:, used]
    core = np.nonzero(np.any(A != 0, axis=0))[0]
    K = _Kernel(A[np.ix_(core, core)], B[core], A[np.ix_(cols, core)], B[cols], block)
    if K.rho > 1.0:  # bound the growth within one group so it cannot overflow
        group = int(max(1, min(group, np.log(1e100) / (K.L * np.log(K.rho)))))
    N, nk = W.shape[0], len(keep)
    Z = np.empty((N + 1, nk))
    Z[0] = z0[keep]
    zc = z0[core]
    s = 0
    while s < N:
        n_g = min(group * K.L, N - s)
        with np.errstate(over="ignore", invalid="ignore"):
            Y, zc = K.run(zc, W[s:s + n_g])
        Z[s + 1:s + n_g + 1] = Y[:, :nk]
        k = _first_exceed(Y[:, nk:], limit)
        if k is not None:
            return Z[:s + k + 2], s + k + 1
        s += n_g
        if progress is not None:
            progress(s / N)
    return Z, None


class _Kernel:
    """Free maps, block ends and block-Toeplitz Markov matrix for blocks of L steps."""

    def __init__(self, Ac, Bc, Cy, Dy, block: int) -> None:
        nc, m = Bc.shape
        ny = Cy.shape[0]
        rho = spectral_radius(Ac) if nc else 0.0
        L = block if rho <= 1.0 else int(max(4, min(block, np.log(1e8) / np.log(rho))))
        P = np.empty((L + 1, nc, nc))
        P[0] = np.eye(nc)
        for k in range(1, L + 1):
            P[k] = Ac @ P[k - 1]
        H = P[:L] @ Bc                                          # (L, nc, m): A^k B
        self.L, self.nc, self.m, self.ny, self.AL, self.rho = L, nc, m, ny, P[L], rho
        self.Ac, self.Bc = Ac, Bc
        self.free = (Cy @ P[:L]).reshape(L * ny, nc)            # rows j: C A^(j-1)
        self.endsT = np.transpose(H[::-1], (0, 2, 1)).reshape(L * m, nc)
        CH = Cy @ H                                             # (L, ny, m): C A^k B
        T = np.zeros((L, ny, L, m))
        for j in range(L):                                      # output step j+1
            T[j, :, j, :] = Dy
            for i in range(j):
                T[j, :, i, :] = CH[j - 1 - i]
        self.TT = T.reshape(L * ny, L * m).T.copy()             # (L m, L ny)

    def run(self, z: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Recorded outputs after each of the len(w) steps from core state z, new state."""
        L, nc, m, ny = self.L, self.nc, self.m, self.ny
        n = len(w)
        G = -(-n // L)
        wg = np.zeros((G * L, m))
        wg[:n] = w
        wg = wg.reshape(G, L * m)
        ends = wg @ self.endsT                                  # (G, nc)
        starts = np.empty((G, nc))
        for g in range(G):
            starts[g] = z
            z = self.AL @ z + ends[g]
        Y = (starts @ self.free.T + wg @ self.TT).reshape(G * L, ny)
        if n < G * L:  # the state after the last real step of a padded block
            z = starts[-1]
            for wi in wg[-1].reshape(L, m)[:n - (G - 1) * L]:
                z = self.Ac @ z + self.Bc @ wi
        return Y[:n], z
