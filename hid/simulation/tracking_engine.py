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

Registers of the flat state (the hybrid's names): ``u``, ``v``, ``a`` of the one DOF and
``x``, ``v_act``, ``i``, ``F``, ``x_meas``, ``F_meas`` (= ``F_fb``) at t_m; ``r`` the
reference of the step, ``r_sent`` the voltage demanded at the amplifier (line[d]) and
``u_coil`` the coil voltage (u_new). The histories at index n are those of the old loop:
the state at t_n and the voltages of the step out of t_n (row n + 1), so a run of N samples
takes N steps (the last one's plant unused); it stops at the first n with |x_n| past the
limit (the histories up to n).

Two runs of the one step: the compiled engine :func:`hid.simulation.loop_kernel.kernel`
(its flat-state step in tracking mode, :mod:`hid.simulation.tracking_compiled`) wherever
:func:`supported`, and :class:`TrackingStep` in Python for the rest (memory specimens, a
lossy coil's branch states, end stops, the dynamic feedforward): the same step in its two
blocks, command and plant, on the same quantities held as Python values (a flat numpy
state cost the Python step 23 % (Bouc-Wen) to 68 % (a spring) more time per step).
"""

from __future__ import annotations

import math

import numpy as np

from hid.models.hardware import HardwareLimits
from hid.models.hysteresis import n_state
from hid.simulation.hybrid import Layout
from hid.simulation.tracking_compiled import KEYS, run_compiled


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
    """The tracking loop's step (module doc) in Python, in its two blocks, command
    (controller, dynamic feedforward, delay line, amplifier) and plant (actuator, end
    stops, specimen, its memory), written out in :meth:`run` on the quantities of the
    flat state's slots held as Python values: method calls per step cost the Bouc-Wen
    run 3 % (the time of the old loop is the bound)."""

    def __init__(self, loop, amp: Amplifier, dff=None) -> None:
        self.dact, self.ctrl, self.spec = loop.dact, loop.ctrl, loop.specimen
        self.R, self.Bl, self.amp, self.dff = loop.R, loop.Bl, amp, dff
        self.linear = self.spec.linear() is not None
        self.mem = n_state(self.spec)
        self.lay = Layout(1, 0, self.dact.d, False, nq=self.dact.n, s=self.mem,
                          f=0 if dff is None else dff.n)
        self._h, self._d, self._G_v = self.dact.h, self.dact.d, self.dact.G_v

    def run(self, r: np.ndarray, noise_x=None, noise_F=None, limit: float = math.inf
            ) -> tuple[dict[str, np.ndarray], int | None]:
        """The step over the reference r, the histories recorded (module doc)."""
        N, dact, linear, Bl, R, d = len(r), self.dact, self.linear, self.Bl, self.R, self._d
        coil, ff, amp, accel, h = self.ctrl.coil, self.dff, self.amp.apply, dact.accel, self._h
        stop, mem, spec_obj, G_v = self.amp.stop, self.mem, self.spec, self._G_v
        out = {k: np.zeros(N) for k in KEYS}
        X, V, A, I, Fs, XM, FM, UC, UD, ID = (out[k] for k in KEYS)
        state = spec_obj.initial_state() if mem else None
        spec = spec_obj.at(state) if mem else spec_obj
        q, line, e_int, e_prev = np.zeros(dact.n), [0.0] * (d + 2), 0.0, 0.0
        w = None if self.dff is None else np.zeros(self.dff.n)
        for n in range(N):
            x, v, i = float(q[0]), float(q[1]), float(q[2])
            a = accel(q) if linear else 0.0
            F = spec.force(x, v, a)
            xm = x + (noise_x[n] if noise_x is not None else 0.0)
            Fm = F + (noise_F[n] if noise_F is not None else 0.0)
            # the command block: controller, dynamic feedforward, delay line, amplifier
            u, e_int, e_prev = coil(float(r[n]), xm, Fm, e_int, e_prev, h, R, Bl)
            if ff is not None:     # the amplifier limits the sum below
                u, w = ff.apply(u, w, Fm, None)
            line = [u, *line[:-1]]
            u_dem = line[d]
            u_new, u_old = amp(u_dem, v), amp(line[d + 1], v)
            X[n], V[n], A[n], I[n], Fs[n] = x, v, a, i, F
            XM[n], FM[n], UC[n], UD[n], ID[n] = xm, Fm, u_new, u_dem, (u_dem - Bl * v) / R
            if not abs(x) <= limit:
                return {k: val[:n + 1] for k, val in out.items()}, n
            if n + 1 == N:
                break
            # the plant block: actuator (end stops), the specimen frozen over the step
            if stop is not None:     # the end stops (near them: RK4)
                q = stop.step(dact, q, u_old / G_v, u_new / G_v, linear, spec.force)
            else:
                q = (dact.step_linear(q, u_old / G_v, u_new / G_v) if linear else
                     dact.step_nonlinear(q, u_old / G_v, u_new / G_v, spec.force))
            if mem:     # the memory advanced along the step, stops or not
                state = spec_obj.advance(state, x, float(q[0]), h)
                spec = spec_obj.at(state)
        return out, None


def supported(step: TrackingStep) -> bool:
    """Whether the compiled step takes the loop: a specimen with a compiled law
    (:data:`hid.simulation.compiled.SPECIMEN_CODES`), the plain coil's three states, no
    end stops and no dynamic feedforward (numba, a dependency, is imported with
    :mod:`hid.simulation.tracking_compiled`)."""
    from hid.simulation.compiled import SPECIMEN_CODES

    return (type(step.spec) in SPECIMEN_CODES and step.dact.n == 3
            and step.amp.stop is None and step.dff is None)


def run_tracking(loop, amp: Amplifier, r: np.ndarray, noise_x=None, noise_F=None,
                 limit: float = math.inf, dff=None, fast: bool | None = None
                 ) -> tuple[dict[str, np.ndarray], int | None]:
    """Run the tracking loop (a :class:`~hid.simulation.loop.TrackingLoop`) on the
    reference ``r``: (histories, index at which |x| passed ``limit`` or None). Compiled
    where :func:`supported` unless ``fast`` is False (the Python step)."""
    step = TrackingStep(loop, amp, dff)
    r = np.asarray(r, float)
    if fast is False or not supported(step):
        return step.run(r, noise_x, noise_F, limit)
    return run_compiled(step, r, noise_x, noise_F, limit)


__all__ = ["Amplifier", "TrackingStep", "run_tracking", "supported", "KEYS"]
