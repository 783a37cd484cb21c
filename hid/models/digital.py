"""The displacement loop with a digital controller of step h (thesis section 7.3.1).

The plant of :func:`hid.models.loop.plant_state_space` is discretised with a zero-order
hold (``"zoh"``: exact for a held coil voltage) or Tustin's rule (``"tustin"``, eq 7.4:
the bilinear map, which moves the continuous stability boundary onto the unit circle, so
without a computation delay it reproduces the continuous gain limits exactly). The
controller samples ``y = [x, F]`` at t = nh and applies ``u_n`` at once, or one step
later (``delay_steps = 1``, one sample of computation delay).

Closed-loop state (``delay_steps = 1``): ``[plant states, u_{n-1}]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import cont2discrete

from hid.errors import DesignError
from hid.models.electromagnetic import EMActuator
from hid.models.loop import feedback_row, plant_state_space
from hid.models.specimens import Specimen

METHODS = ("zoh", "tustin")


@dataclass(frozen=True)
class DiscretePlant:
    """``q_{n+1} = Phi q_n + Gamma u_n``, ``y_n = Cd q_n + Dd u_n`` (y = [x, F])."""

    Phi: np.ndarray
    Gamma: np.ndarray
    Cd: np.ndarray
    Dd: np.ndarray
    h: float
    method: str


def discrete_plant(act: EMActuator, spec: Specimen | None, h: float,
                   method: str = "zoh") -> DiscretePlant:
    """Discretise actuator + specimen at step ``h`` (s) with ``method``."""
    if method not in METHODS:
        raise DesignError(f"unknown discretisation '{method}'; use zoh or tustin")
    if not h > 0:
        raise DesignError(f"controller step h = {h} s must be > 0")
    ss = plant_state_space(act, spec)
    Phi, Gam, Cd, Dd, _ = cont2discrete((ss.A, ss.B, ss.C, np.zeros((2, 1))), h,
                                        method="bilinear" if method == "tustin" else method)
    return DiscretePlant(Phi, Gam, Cd, Dd, h, method)


def discrete_closed_loop_matrix(dp: DiscretePlant, act: EMActuator, kp: float,
                                scheme: str = "none", spec: Specimen | None = None,
                                error_factor: float = 1.0, delay_steps: int = 0) -> np.ndarray:
    """Closed-loop transition matrix of the sampled loop (0 or 1 step of delay)."""
    ky = feedback_row(act, kp, scheme, spec, error_factor)[None, :]
    if delay_steps == 0:
        # u = ky (Cd q + Dd u)  ->  u = (1 - ky Dd)^-1 ky Cd q
        gain = np.linalg.solve(np.eye(1) - ky @ dp.Dd, ky @ dp.Cd)
        return dp.Phi + dp.Gamma @ gain
    if delay_steps != 1:
        raise DesignError(f"delay_steps = {delay_steps}; use 0 or 1")
    top = np.hstack([dp.Phi, dp.Gamma])
    # u_n computed from y_n = Cd q_n + Dd u_{n-1} (u_{n-1} is the input held in step n)
    bottom = np.hstack([ky @ dp.Cd, ky @ dp.Dd])
    return np.vstack([top, bottom])


def discrete_char_poly(dp: DiscretePlant, act: EMActuator, scheme: str = "none",
                       spec: Specimen | None = None, error_factor: float = 1.0,
                       delay_steps: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``(p0, p1)`` with characteristic polynomial ``p0(z) + Kp p1(z)`` (exactly affine).

    Kp enters through a rank-one term, so det(zI - Phi_cl) is affine in Kp; for Tustin
    without delay the normalising factor 1/(1 - ky Dd) is removed by working with the
    numerator polynomial ``det(zI - Phi - Gamma ky Cd)(1 - ky Dd) + ...``, computed here
    by sampling Kp at two points of the cleared form.
    """
    def cleared(kp: float) -> np.ndarray:
        a = discrete_closed_loop_matrix(dp, act, kp, scheme, spec, error_factor, delay_steps)
        poly = np.real(np.poly(a))
        if delay_steps == 0:
            ky = feedback_row(act, kp, scheme, spec, error_factor)[None, :]
            poly = poly * float((1.0 - ky @ dp.Dd).item())
        return poly

    p0 = cleared(0.0)
    return p0, cleared(1.0) - p0
