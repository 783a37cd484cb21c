"""The current amplifier's bandwidth, fitted from the current monitor in current mode.

The model is :func:`hid.models.current_amp.current_monitor` with the path's delay::

    i/s (jw) = G_c e^{-j w tau} / (1 + beta (Z_in(jw) - R)),   beta = 1 / (2 pi f_ic L)

with the actuator's other parameters (m, c_m, k, Bl, L, R and its coil model) from the
fit. ``beta``, ``G_c`` and ``tau`` are fitted by weighted least squares on the real and
imaginary parts of the ``is_c`` FRF (line sigma from its variance, else
:data:`RELATIVE_SIGMA` of its magnitude), the covariance ``s^2 (J^T J)^-1`` scaled by the
reduced chi-square. ``beta`` is linear in the conductance the loop adds and is 0 for an
ideal amplifier, so it is fitted unconstrained: the bandwidth is **resolved** only when
``beta`` exceeds :data:`Z95` standard deviations; otherwise the data show no finite
bandwidth and only a lower bound ``f_ic > 1 / (2 pi L (max(beta, 0) + Z95 std))`` is
stated (the ideal amplifier is kept).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from hid.data.recording import FRF
from hid.errors import DesignError
from hid.models.current_amp import input_impedance
from hid.models.electromagnetic import EMActuator
from hid.models.params import ParameterSet

#: relative line sigma of an FRF with no variance (the scale is re-estimated)
RELATIVE_SIGMA = 0.01
#: a resolved bandwidth has beta above this many standard deviations (two-sided 95 %)
Z95 = 1.96
#: the path the bandwidth is fitted from
PATH = "is_c"


@dataclass(frozen=True)
class BandwidthFit:
    """The fitted current-amplifier bandwidth (Hz) and what the data support.

    ``f_ic`` is inf and ``std`` None when not resolved; ``f_ic_lower`` is the 95 % lower
    bound either way. ``beta`` (1/ohm) and its std are the fitted quantity; ``G_c`` and
    ``tau`` the refitted gain and delay of the path.
    """

    f_ic: float
    std: float | None
    resolved: bool
    f_ic_lower: float
    beta: float
    beta_std: float
    G_c: float
    tau: float
    reduced_chi2: float
    n_lines: int
    frf: str

    def summary(self) -> dict[str, Any]:
        """JSON-safe dict (inf as None) for the parameter file's diagnostics."""
        return {"f_ic_hz": self.f_ic if self.resolved else None,
                "std_hz": self.std, "resolved": self.resolved,
                "f_ic_lower_hz": self.f_ic_lower, "beta_per_ohm": self.beta,
                "beta_std": self.beta_std, "G_c": self.G_c, "tau_s": self.tau,
                "reduced_chi2": self.reduced_chi2, "n_lines": self.n_lines, "frf": self.frf,
                "verdict": self.verdict()}

    def verdict(self) -> str:
        """One line: the bandwidth with its std, or 'not resolved' with the bound."""
        if self.resolved:
            return (f"current amplifier bandwidth f_ic = {self.f_ic:.4g} +- {self.std:.2g} Hz "
                    f"(from {self.frf})")
        return (f"current amplifier bandwidth not resolved by {self.frf}: f_ic > "
                f"{self.f_ic_lower:.4g} Hz (95 %); the amplifier is kept ideal")

    def apply(self, ps: ParameterSet) -> None:
        """Write ``f_ic`` (estimated, with its std) when resolved, else leave it out; the
        summary goes to ``ps.diagnostics["current_amplifier"]`` either way."""
        if self.resolved:
            ps.set("f_ic", self.f_ic, std=self.std, status="estimated",
                   note=f"inner current loop fitted to {self.frf}")
        else:
            ps.parameters.pop("f_ic", None)
        ps.diagnostics["current_amplifier"] = self.summary()


def _sigma(frf: FRF) -> np.ndarray:
    if frf.variance is not None and np.all(np.isfinite(frf.variance) & (frf.variance > 0)):
        return np.sqrt(frf.variance / 2)
    return RELATIVE_SIGMA * np.maximum(np.abs(frf.response), 1e-300)


def fit_current_bandwidth(frf: FRF, params: ParameterSet | EMActuator,
                          tau0: float | None = None) -> BandwidthFit:
    """Fit the current amplifier's bandwidth to a current-mode current-monitor FRF.

    Parameters
    ----------
    frf : FRF
        Current over stimulus in current mode (path ``is_c``).
    params : ParameterSet or EMActuator
        The fitted actuator (m, c_m, k, Bl, L, R and its coil model).
    tau0 : float, optional
        Starting delay, s (default: the parameter set's ``tau_is_c``, else 0).

    Returns
    -------
    BandwidthFit
        The bandwidth with its std, or "not resolved" with a lower bound.
    """
    if frf.path != PATH:
        raise DesignError(f"FRF '{frf.name}': is {frf.path}, not the current monitor over the "
                          f"stimulus in current mode ({PATH})")
    act = params if isinstance(params, EMActuator) else EMActuator.from_params(params)
    f, h, sig = frf.freq_hz, np.asarray(frf.response, complex), _sigma(frf)
    w = 2 * np.pi * f
    dz = input_impedance(act, f) - act.R                # Z_in - R: what beta multiplies

    def resid(p):
        b, g, tau = p
        model = g * np.exp(-1j * w * tau) / (1.0 + b * dz)
        r = (model - h) / sig
        return np.r_[r.real, r.imag]

    g0 = float(np.median(np.abs(h[: max(3, len(h) // 10)])))
    t0 = act.delay(PATH) if tau0 is None else float(tau0)
    scale = [1.0 / (2 * np.pi * act.L * max(f[-1], 1.0)), g0, max(abs(t0), 1e-4)]
    sol = least_squares(resid, [0.0, g0, t0], x_scale=scale, method="lm")
    dof = max(2 * len(f) - 3, 1)
    s2 = float(2 * sol.cost / dof)
    cov = np.linalg.pinv(sol.jac.T @ sol.jac) * s2
    b, g, tau = (float(v) for v in sol.x)
    b_std = float(np.sqrt(max(cov[0, 0], 0.0)))
    resolved = b > Z95 * b_std and b > 0
    lower = 1.0 / (2 * np.pi * act.L * (max(b, 0.0) + Z95 * b_std))
    f_ic = 1.0 / (2 * np.pi * act.L * b) if resolved else float("inf")
    std = f_ic * b_std / b if resolved else None
    return BandwidthFit(f_ic, std, resolved, float(lower), b, b_std, g, tau, s2, len(f),
                        frf.name or PATH)


def record_bandwidth(ps: ParameterSet, frfs: list[FRF]) -> BandwidthFit | None:
    """Fit the bandwidth from the first recorded ``is_c`` FRF and write it to ``ps``
    (:meth:`BandwidthFit.apply`); None (nothing written) without such an FRF or without
    the parameters the model needs."""
    mon = [x for x in frfs if x.path == PATH]
    if not mon or ps.actuator != "electromagnetic":
        return None
    try:
        res = fit_current_bandwidth(mon[0], ps)
    except DesignError:
        return None
    res.apply(ps)
    return res


def fit_warning(res: BandwidthFit | None, ps: ParameterSet) -> str | None:
    """What a resolved bandwidth means for the rest of the fit, in one line (None when
    not resolved): the joint fit modelled the current-mode paths with an ideal amplifier,
    whose finite loop adds up to ``Bl^2 beta`` of electrical damping to them."""
    if res is None or not res.resolved:
        return None
    extra = float(ps["Bl"]) ** 2 * res.beta if "Bl" in ps else float("nan")
    return (f"{res.verdict()}; the current-mode paths were fitted with an ideal amplifier, "
            f"so c_m from current-mode data may include up to {extra:.3g} N s/m of the "
            "loop's electrical damping (Bl^2 / (2 pi f_ic L))")


__all__ = ["BandwidthFit", "fit_current_bandwidth", "record_bandwidth", "fit_warning"]
