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

from hid.errors import DesignError
from hid.models.electromagnetic import EMActuator
from hid.models.loop import feedback_row, feedforward_gains, plant_state_space
from hid.models.sampling import METHODS, discretise, zoh
from hid.models.specimens import Specimen

__all__ = ["METHODS", "DiscretePlant", "discrete_plant", "discrete_closed_loop_matrix",
           "discrete_char_poly", "zoh_plant_batch", "displacement_feedback",
           "closed_loop_batch", "discrete_closed_loop_batch"]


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
    if not h > 0:
        raise DesignError(f"controller step h = {h} s must be > 0")
    ss = plant_state_space(act, spec)
    Phi, Gam, Cd, Dd = discretise(ss.A, ss.B, ss.C, np.zeros((2, 1)), h, method)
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


def zoh_plant_batch(act: EMActuator, K: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """ZOH ``(Phi, Gamma)`` of actuator + spring for every stiffness in ``K``: (N,3,3), (N,3,1).

    The plant of :func:`hid.models.loop.plant_state_space` is affine in K, so its state
    matrix is read off at K = 0 and K = 1 and extended to every K (no entry patched here).
    """
    K = np.atleast_1d(np.asarray(K, dtype=float))
    p0, p1 = plant_state_space(act, Specimen()), plant_state_space(act, Specimen(K=1.0))
    A = p0.A + K[:, None, None] * (p1.A - p0.A)
    return zoh(A, np.broadcast_to(p0.B, (len(K),) + p0.B.shape), h)


def displacement_feedback(act: EMActuator, scheme: str, K: np.ndarray,
                          error_factor: float = 1.0) -> np.ndarray:
    """``g(K)`` with ``u = (-Kp + g) x`` for a spring K (F = K x): ``g_x + g_F K``, read off
    the control law at K = 0 and K = 1 (it is affine in K)."""
    def fb(k: float) -> float:
        g = feedforward_gains(act, scheme, Specimen(K=k), error_factor)
        return g.g_x + g.g_F * k

    return fb(0.0) + (fb(1.0) - fb(0.0)) * np.atleast_1d(np.asarray(K, dtype=float))


def closed_loop_batch(phi: np.ndarray, gam: np.ndarray, gain: np.ndarray,
                      delay_steps: int = 0) -> np.ndarray:
    """Transition matrices of ``u_n = gain * x_n`` (0 or 1 step of delay), batched."""
    n_k = phi.shape[0]
    row = np.zeros((n_k, 1, phi.shape[-1]))   # states [x, x', i] (+ coil branch)
    row[:, 0, 0] = gain
    if delay_steps == 0:
        return phi + gam @ row
    top = np.concatenate([phi, gam], axis=2)
    bottom = np.concatenate([row, np.zeros((n_k, 1, 1))], axis=2)
    return np.concatenate([top, bottom], axis=1)


def discrete_closed_loop_batch(act: EMActuator, scheme: str, K: np.ndarray, kp: np.ndarray,
                               h: float, delay_steps: int = 0,
                               error_factor: float = 1.0) -> np.ndarray:
    """ZOH closed-loop transition matrices for spring stiffnesses ``K`` and gains ``kp``,
    shape (N, n, n): the batched form of :func:`discrete_closed_loop_matrix`."""
    K = np.atleast_1d(np.asarray(K, dtype=float))
    phi, gam = zoh_plant_batch(act, K, h)
    gain = -np.broadcast_to(np.asarray(kp, dtype=float), K.shape) + displacement_feedback(
        act, scheme, K, error_factor)
    return closed_loop_batch(phi, gam, gain, delay_steps)


#: relative width at which :func:`bisect_gain_limit` stops
BISECT_RTOL = 1e-9


def bisect_gain_limit(stable, lo, hi, rtol: float = BISECT_RTOL,
                      max_iter: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Bracket ``(lo, hi)`` of the stability limit of a sampled loop, narrowed by bisection.

    ``stable(kp)`` says (elementwise, for arrays of gains) whether the loop at ``kp`` is
    stable, e.g. ``max |z| < 1`` of its transition matrix; ``lo`` must be stable and ``hi``
    unstable. Stops when ``(hi - lo) / hi <= rtol`` everywhere: the one Kp_max search of
    design (:mod:`hid.design.discrete`) and simulation (:mod:`hid.simulation.controller`).
    """
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    for _ in range(max_iter):
        with np.errstate(divide="ignore", invalid="ignore"):
            if not np.nanmax(np.atleast_1d((hi - lo) / hi)) > rtol:
                break
        mid = 0.5 * (lo + hi)
        ok = np.asarray(stable(mid), dtype=bool)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return lo, hi
