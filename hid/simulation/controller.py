"""The digital displacement controller of the hybrid loop: P/PID with feedforward.

The control law is :func:`hid.models.control.coil_voltage` (the one definition), plus
optional PID terms ``Ki * integral(e) + Kd * de/dt`` (backward rectangle and backward
difference at the controller step); every gain is in coil volts (per m, per m s, per
m/s). The controller output is ``coil volts / G_v``, optionally clipped at the amplifier
limit ``u_max`` (coil volts).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.errors import SimulationError
from hid.models.control import SCHEMES, coil_voltage
from hid.models.digital import bisect_gain_limit
from hid.simulation.actuator import DiscreteActuator
from hid.simulation.loop_linear import spectral_radius

#: fraction of the largest stable gain used when no gain is given
DEFAULT_GAIN_FRACTION = 0.5
#: relative width of the bracket of the largest stable gain (a few ulp)
SEARCH_RTOL = 1e-15


@dataclass(frozen=True)
class ControllerSpec:
    """Gains and scheme of the controller, and the I-modification stiffness."""

    scheme: str = "ff_if"
    kp: float = 0.0
    ki: float = 0.0
    kd: float = 0.0
    k_ff: float = 0.0
    k_i: float = 0.0          # I-modification stiffness K_I (N/m), eq 7.15
    u_max: float | None = None

    def __post_init__(self) -> None:
        if self.scheme not in SCHEMES:
            raise SimulationError(f"unknown scheme '{self.scheme}'; use one of "
                                  f"{', '.join(SCHEMES)}")

    def coil(self, r: float, x: float, F: float, e_int: float, e_prev: float, h: float,
             R: float, Bl: float) -> tuple[float, float, float]:
        """(coil voltage, new integral, error) for reference r and measured x, F."""
        e = r - x
        e_int = e_int + h * e if self.ki else 0.0  # no dead accumulator state without Ki
        u = coil_voltage(self.scheme, self.kp, r, x, F, self.k_ff, R, Bl)
        if self.ki or self.kd:
            u += self.ki * e_int + self.kd * (e - e_prev) / h
        if self.u_max is not None:
            u = min(max(u, -self.u_max), self.u_max)
        return u, e_int, e


def actuator_loop_radius(dact: DiscreteActuator, scheme: str, kp: float, k_ff: float,
                         R: float, Bl: float, K_spec: float) -> float:
    """Spectral radius of the sampled actuator loop (r = 0) with its delay line."""
    return spectral_radius(actuator_loop_matrix(dact, scheme, kp, k_ff, R, Bl, K_spec))


def actuator_loop_matrix(dact: DiscreteActuator, scheme: str, kp: float, k_ff: float,
                         R: float, Bl: float, K_spec: float) -> np.ndarray:
    """The sampled actuator loop's matrix (state q, then s_{n-1} ... s_{n-d-1}), written out
    (the gain bisection calls it often); equal to :func:`hid.simulation.loop.linear_map` of
    the step (tests/simulation/test_loop.py)."""
    d, nq = dact.d, dact.n     # nq: 3 states, more with a lossy coil's branch
    n = nq + d + 1
    T = np.zeros((n, n))
    ctrl = np.zeros(n)     # s_n = coil(0, x_n, K x_n) / G_v, linear in q
    ctrl[0] = (coil_voltage(scheme, kp, 0.0, 1.0, K_spec, k_ff, R, Bl)) / dact.G_v
    full = np.vstack([ctrl, np.eye(n)[nq:]])  # rows: s_n, s_{n-1}, ..., s_{n-d-1}
    T[:nq, :nq] = dact.Phi
    T[:nq] += np.outer(dact.G0, full[d]) + np.outer(dact.G1, full[d + 1])
    T[nq:] = full[:d + 1]
    return T


def tracking_loop_matrix(loop) -> np.ndarray:
    """:func:`actuator_loop_matrix` of a tracking loop (hid.simulation.loop.TrackingLoop)."""
    c = loop.ctrl
    return actuator_loop_matrix(loop.dact, c.scheme, c.kp, c.k_ff, loop.R, loop.Bl,
                                loop.specimen.initial_stiffness)


def default_kp(dact: DiscreteActuator, scheme: str, k_ff: float, R: float, Bl: float,
               K_spec: float) -> tuple[float, float]:
    """(DEFAULT_GAIN_FRACTION x the largest stable Kp, that largest Kp) by bisection."""
    def stable(kp):
        return actuator_loop_radius(dact, scheme, kp, k_ff, R, Bl, K_spec) < 1.0

    hi = 1.0
    while stable(hi) and hi < 1e9:
        hi *= 2.0
    lo, _ = bisect_gain_limit(lambda kp: stable(float(kp)), 0.0, hi, SEARCH_RTOL)
    lo = float(lo)
    return DEFAULT_GAIN_FRACTION * lo, lo
