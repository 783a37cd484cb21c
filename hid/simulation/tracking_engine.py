"""The tracking test on the hybrid loop's engine: the flat-state step with its command from
the reference and the amplifier's clamps as a block of the step (no substructure).

The loop is :func:`hid.simulation.loop.assemble`'s :class:`~hid.simulation.loop.TrackingLoop`
of :func:`hid.simulation.loop_builders.tracking_description`, with the amplifier
(:class:`Amplifier`) and the dynamic feedforward. Its state is the flat state of
:class:`hid.simulation.hybrid.Layout` with one "DOF" (the actuator) and no predictor; the
step from t_m-1 to t_m (the step into sample m, input ``w = (r_m-1, noise on x_m, on F_m)``)::

    u   = coil_voltage(r_m-1, x_meas_m-1, F_meas_m-1)  (+ PID; + dynamic FF, u_max None)
    line = u, then the delay line;    u_dem = line[d]
    u_new, u_old = amp(line[d], v_m-1), amp(line[d+1], v_m-1)   (Amplifier: voltage limit,
                                      the current limit as Bl v +- R I)
    q_m = actuator step with u_old / G_v, u_new / G_v (exact, RK4, the end stops)
    memory advanced along the step; F_m at the new state; x_meas_m, F_meas_m

Registers of the tracking state (the hybrid's names): ``u``, ``v``, ``a`` of the one DOF and
``x``, ``v_act``, ``i``, ``F``, ``x_meas``, ``F_meas`` (= ``F_fb``) at t_m; ``r`` the
reference of the step, ``r_sent`` the voltage demanded at the amplifier (line[d]) and
``u_coil`` the coil voltage (u_new). The histories at index n are those of the old loop:
the state at t_n and the voltages of the step out of t_n (row n + 1), so a run of N samples
takes N steps; it stops at the first n with |x_n| past the limit (the histories up to n).

Two runs of the one step: :class:`TrackingStep` (Python; memory specimens, a lossy coil's
branch states, end stops, the dynamic feedforward) and the compiled engine
:func:`hid.simulation.loop_kernel.kernel` (its flat-state step in tracking mode, on
:func:`arguments`) for the rest (:func:`supported`).
"""

from __future__ import annotations

import math

import numpy as np

from hid.models.hardware import HardwareLimits
from hid.models.hysteresis import n_state
from hid.simulation.hybrid import Layout

#: the histories of a tracking run
KEYS = ("x", "v", "a", "i", "F", "x_meas", "F_meas", "u_coil", "u_demand", "i_demand")


class Amplifier:
    """Coil-voltage saturation: voltage limit, and the current limit against back EMF."""

    def __init__(self, u_max: float | None, limits: HardwareLimits, R: float, Bl: float):
        caps = [v for v in (u_max, limits.voltage) if v is not None]
        self.u_max = min(caps) if caps else math.inf
        self.iR = math.inf if limits.current is None else limits.current * R
        self.Bl = Bl
        self.stop = None    # the stroke's end stops (hid.simulation.saturation) or None

    def apply(self, u: float, v: float) -> float:
        if self.iR < math.inf:
            emf = self.Bl * v
            u = min(max(u, emf - self.iR), emf + self.iR)
        return min(max(u, -self.u_max), self.u_max)

    def params(self, G_v: float) -> np.ndarray:
        """The compiled step's amplifier block: [u_max, R I, Bl, G_v]."""
        return np.array([self.u_max, self.iR, self.Bl, G_v], float)


class TrackingStep:
    """The tracking loop's flat-state step (module doc) in Python."""

    def __init__(self, loop, amp: Amplifier, dff=None) -> None:
        self.dact, self.ctrl, self.spec = loop.dact, loop.ctrl, loop.specimen
        self.R, self.Bl, self.amp, self.dff = loop.R, loop.Bl, amp, dff
        self.linear = self.spec.linear() is not None
        self.lay = Layout(1, 0, self.dact.d, False, nq=self.dact.n, s=n_state(self.spec),
                          f=0 if dff is None else dff.n)

    def initial(self, nx0: float = 0.0, nF0: float = 0.0) -> np.ndarray:
        """The state at t_0: at rest, the specimen's memory at its start."""
        L, z = self.lay, np.zeros(self.lay.size)
        spec = self.spec
        if L.s:
            z[L.sl["ss"]] = self.spec.initial_state()
            spec = self.spec.at(z[L.sl["ss"]])
        F = spec.force(0.0, 0.0, 0.0)
        z[L.idx("F")] = F
        z[L.idx("x_meas")], z[L.idx("F_meas")] = 0.0 + nx0, F + nF0
        z[L.idx("F_fb")] = z[L.idx("F_meas")]
        return z

    def step(self, z: np.ndarray, w, plant: bool = True) -> np.ndarray:
        """The state at t_m from the state at t_m-1; ``plant`` False: the voltages only
        (the last step of a run, whose state is not recorded)."""
        L, sl, d, dact = self.lay, self.lay.sl, self.dact.d, self.dact
        r, nx, nF = float(w[0]), float(w[1]), float(w[2])
        z1 = z.copy()
        q = z[sl["q"]]
        v = float(q[1])
        xm, Fm = float(z[L.idx("x_meas")]), float(z[L.idx("F_meas")])
        u, e_int, e = self.ctrl.coil(r, xm, Fm, float(z[L.idx("eint")]),
                                     float(z[L.idx("eprev")]), dact.h, self.R, self.Bl)
        if self.dff is not None:     # the amplifier limits the sum below
            u, z1[sl["fs"]] = self.dff.apply(u, z[sl["fs"]], Fm, None)
        line = [u, *z[sl["sh"]].tolist()]
        u_new, u_old = self.amp.apply(line[d], v), self.amp.apply(line[d + 1], v)
        z1[sl["sh"]] = line[:d + 1]
        z1[L.idx("eint")], z1[L.idx("eprev")] = e_int, e
        for name, val in (("r", r), ("r_sent", line[d]), ("u_coil", u_new)):
            z1[L.idx(name)] = val
        if plant:
            self._plant(z, z1, u_old / dact.G_v, u_new / dact.G_v, nx, nF)
        return z1

    def _plant(self, z, z1, s_old: float, s_new: float, nx: float, nF: float) -> None:
        """The actuator and specimen over the step, the memory, the measurements."""
        L, sl, dact, spec_obj = self.lay, self.lay.sl, self.dact, self.spec
        spec = spec_obj.at(z[sl["ss"]]) if L.s else spec_obj    # memory: frozen over h
        q = z[sl["q"]]
        if self.amp.stop is not None:     # the end stops (near them: RK4)
            q1 = self.amp.stop.step(dact, q, s_old, s_new, self.linear, spec.force)
        else:
            q1 = (dact.step_linear(q, s_old, s_new) if self.linear else
                  dact.step_nonlinear(q, s_old, s_new, spec.force))
        x1, v1, i1 = float(q1[0]), float(q1[1]), float(q1[2])
        if L.s:     # the memory advanced along the step, stops or not
            z1[sl["ss"]] = spec_obj.advance(z[sl["ss"]], float(z[L.idx("x")]), x1, dact.h)
            spec = spec_obj.at(z1[sl["ss"]])
        a1 = dact.accel(q1) if self.linear else 0.0
        F1 = spec.force(x1, v1, a1)
        z1[sl["q"]] = q1
        xm1, Fm1 = x1 + nx, F1 + nF
        for name, val in (("u", x1), ("v", v1), ("a", a1), ("x", x1), ("v_act", v1),
                          ("i", i1), ("F", F1), ("x_meas", xm1), ("F_meas", Fm1),
                          ("F_fb", Fm1)):
            z1[L.idx(name)] = val

    def run(self, W: np.ndarray, z0: np.ndarray, limit: float) -> tuple[np.ndarray, int]:
        """(states at t_0 .. t_k+1, k): k the first index with |x_k| past ``limit`` (the
        last sample when none); W holds the N steps' inputs."""
        N, ix = len(W), self.lay.idx("x")
        Z = np.empty((N + 1, self.lay.size))
        Z[0] = z = z0
        k = N - 1
        for m in range(1, N):
            Z[m] = z = self.step(z, W[m - 1])
            if not abs(z[ix]) <= limit:
                k = m
                break
        Z[k + 1] = self.step(z, W[k], plant=False)
        return Z[:k + 2], k


def supported(step: TrackingStep) -> bool:
    """Whether the compiled step takes the loop: a specimen with a compiled law
    (:data:`hid.simulation.compiled.SPECIMEN_CODES`), the plain coil's three states, no
    end stops and no dynamic feedforward (and numba installed)."""
    from hid.simulation.compiled import SPECIMEN_CODES

    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a dependency
        return False
    return (type(step.spec) in SPECIMEN_CODES and step.dact.n == 3
            and step.amp.stop is None and step.dff is None)


def inputs(r: np.ndarray, noise_x=None, noise_F=None) -> np.ndarray:
    """The N steps' inputs: (r_m-1, noise on x_m, noise on F_m), m = 1..N."""
    N = len(r)
    W = np.zeros((N, 3))
    W[:, 0] = r
    if noise_x is not None:
        W[:N - 1, 1] = noise_x[1:]
    if noise_F is not None:
        W[:N - 1, 2] = noise_F[1:]
    return W


def histories(step: TrackingStep, Z: np.ndarray, k: int) -> dict[str, np.ndarray]:
    """The run's histories at t_0 .. t_k from its states (module doc)."""
    L = step.lay

    def col(name, rows):
        return Z[rows, L.idx(name)]

    now, out = slice(0, k + 1), slice(1, k + 2)
    H = {key: col(name, now) for key, name in
         (("x", "x"), ("v", "v_act"), ("a", "a"), ("i", "i"), ("F", "F"),
          ("x_meas", "x_meas"), ("F_meas", "F_meas"))}
    H["u_coil"], H["u_demand"] = col("u_coil", out), col("r_sent", out)
    H["i_demand"] = (H["u_demand"] - step.Bl * H["v"]) / step.R
    return {key: np.ascontiguousarray(H[key]) for key in KEYS}


def run_tracking(loop, amp: Amplifier, r: np.ndarray, noise_x=None, noise_F=None,
                 limit: float = math.inf, dff=None, fast: bool | None = None
                 ) -> tuple[dict[str, np.ndarray], int | None]:
    """Run the tracking loop (a :class:`~hid.simulation.loop.TrackingLoop`) on the
    reference ``r``: (histories, index at which |x| passed ``limit`` or None). Compiled
    where :func:`supported` unless ``fast`` is False (the Python step)."""
    step = TrackingStep(loop, amp, dff)
    W = inputs(np.asarray(r, float), noise_x, noise_F)
    z0 = step.initial(0.0 if noise_x is None else float(noise_x[0]),
                      0.0 if noise_F is None else float(noise_F[0]))
    if fast is not False and supported(step):
        from hid.simulation.tracking_compiled import run_compiled

        Z, k = run_compiled(step, W, z0, limit)
    else:
        Z, k = step.run(W, z0, limit)
    return histories(step, Z, k), (None if k == len(r) - 1 and abs(Z[k, step.lay.idx("x")])
                                   <= limit else k)


__all__ = ["Amplifier", "TrackingStep", "run_tracking", "supported", "inputs", "histories"]
