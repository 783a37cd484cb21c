"""The current amplifier's inner loop, fitted from the current monitor in current mode.

The model is :func:`hid.models.current_amp.monitor_shape` with the path's delay, with
``beta = 1 / (2 pi f_ic L)`` and ``dz = Z_in - R`` from the actuator's other parameters
(m, c_m, k, Bl, L, R and its coil model, from the fit)::

    P loop:   i/s = G_c e^{-j w tau} / (1 + beta dz)
    PI loop:  i/s = G_c e^{-j w tau} (1 - beta R) (s + w_i) / (s + w_i (1 - beta R) + beta s dz)

Both are fitted by weighted least squares on the real and imaginary parts of the ``is_c``
FRF (line sigma from its variance, else :data:`RELATIVE_SIGMA` of its magnitude), the
covariance ``s^2 (J^T J)^-1`` scaled by the reduced chi-square: the P loop over
``(beta, G_c, tau)``, the PI loop over ``(beta, w_i, G_c, tau)`` from several corners.

**Which law (the rule).** In the band, the PI loop with ``w_i -> 0`` is the P loop with
``G_c`` scaled by ``1 - beta R``: the models are nested, one parameter apart. The PI loop
is chosen when the F-test of the extra parameter rejects the P loop at :data:`ALPHA`,
``F = (RSS_P - RSS_PI) / (RSS_PI / (N - 4))`` (N real residuals) against F(1, N - 4),
*and* its ``w_i`` exceeds :data:`Z95` standard deviations; otherwise the P loop.

**Resolved or ideal.** ``beta`` is 0 for an ideal amplifier and is fitted unconstrained:
the bandwidth is **resolved** only when the chosen law's ``beta`` exceeds :data:`Z95`
standard deviations; otherwise the data show no finite bandwidth, only the lower bound
``f_ic > 1 / (2 pi L (max(beta, 0) + Z95 std))`` is stated, and the amplifier is kept
ideal. The standard deviations are conditional on the actuator's parameters.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats
from scipy.optimize import least_squares

from hid.data.recording import FRF
from hid.errors import DesignError
from hid.models.current_amp import describe, input_impedance, monitor_shape
from hid.models.electromagnetic import EMActuator
from hid.models.params import ParameterSet

#: relative line sigma of an FRF with no variance (the scale is re-estimated)
RELATIVE_SIGMA = 0.01
#: a resolved beta or w_i is above this many standard deviations (two-sided 95 %)
Z95 = 1.96
#: the F-test level at which the PI loop replaces the P loop
ALPHA = 0.01
#: integrator corners the PI fit starts from, as fractions of the band's top line
CORNER_STARTS = (1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3)
#: a PI start whose reduced chi-square is below this has reached the noise (later skipped)
GOOD_FIT = 1.5
#: the path the amplifier is fitted from
PATH = "is_c"


@dataclass(frozen=True)
class BandwidthFit:
    """The fitted current amplifier: its law, bandwidth (Hz), corner and what the data support.

    ``f_ic`` is inf and ``std`` None when not resolved; ``f_ic_lower`` is the 95 % lower
    bound either way. ``law`` is ``"PI"``, ``"P"`` or ``"ideal"``; ``f_ia`` (Hz, with
    ``f_ia_std``) is the PI loop's integrator corner, 0 for the P loop. ``beta`` (1/ohm)
    and its std are the fitted quantity; ``G_c`` and ``tau`` the refitted DC gain and
    delay of the path; ``f_stat`` and ``p_value`` the F-test of PI against P.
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
    law: str = "P"
    f_ia: float = 0.0
    f_ia_std: float | None = None
    f_stat: float = 0.0
    p_value: float = 1.0

    def summary(self) -> dict[str, Any]:
        """JSON-safe dict (inf as None) for the parameter file's diagnostics."""
        return {"model": self.model(), "law": self.law,
                "f_ic_hz": self.f_ic if self.resolved else None,
                "std_hz": self.std, "resolved": self.resolved,
                "f_ia_hz": self.f_ia if self.law == "PI" else None,
                "f_ia_std_hz": self.f_ia_std if self.law == "PI" else None,
                "f_ic_lower_hz": self.f_ic_lower, "beta_per_ohm": self.beta,
                "beta_std": self.beta_std, "G_c": self.G_c, "tau_s": self.tau,
                "f_test": {"F": self.f_stat, "p_value": self.p_value, "alpha": ALPHA},
                "reduced_chi2": self.reduced_chi2, "n_lines": self.n_lines, "frf": self.frf,
                "verdict": self.verdict()}

    def model(self) -> str:
        """The amplifier model fitted, in words (``"PI current loop, f_ic = ..."``,
        ``"ideal: not resolved"``)."""
        if not self.resolved:
            return "ideal: not resolved"
        return describe(self.f_ic, self.f_ia if self.law == "PI" else 0.0)

    def verdict(self) -> str:
        """One line: the law with its bandwidth and corner (with std), or 'not resolved'
        with the bound."""
        if not self.resolved:
            return (f"current amplifier bandwidth not resolved by {self.frf}: f_ic > "
                    f"{self.f_ic_lower:.4g} Hz (95 %); the amplifier is kept ideal "
                    "(ideal: not resolved)")
        text = (f"current amplifier: {self.law} current loop, bandwidth f_ic = "
                f"{self.f_ic:.4g} +- {self.std:.2g} Hz")
        if self.law == "PI":
            text += f", f_ia = {self.f_ia:.4g} +- {self.f_ia_std:.2g} Hz"
        return text + f" (from {self.frf}; F-test PI vs P p = {self.p_value:.2g})"

    def apply(self, ps: ParameterSet) -> None:
        """Write ``f_ic`` and ``f_ia`` (estimated, with their std; ``f_ia`` 0 known for
        the P loop) when resolved, else leave both out; the summary goes to
        ``ps.diagnostics["current_amplifier"]`` either way."""
        ps.parameters.pop("f_ic", None)
        ps.parameters.pop("f_ia", None)
        if self.resolved:
            ps.set("f_ic", self.f_ic, std=self.std, status="estimated",
                   note=f"{self.law} inner current loop fitted to {self.frf}")
            if self.law == "PI":
                ps.set("f_ia", self.f_ia, std=self.f_ia_std, status="estimated",
                       note=f"PI integrator corner fitted to {self.frf}")
            else:
                ps.set("f_ia", 0.0, status="estimated",
                       note=f"P loop: the F-test found no integrator in {self.frf}")
        ps.diagnostics["current_amplifier"] = self.summary()


def _sigma(frf: FRF) -> np.ndarray:
    if frf.variance is not None and np.all(np.isfinite(frf.variance) & (frf.variance > 0)):
        return np.sqrt(frf.variance / 2)
    return RELATIVE_SIGMA * np.maximum(np.abs(frf.response), 1e-300)


@dataclass(frozen=True)
class _Law:
    x: np.ndarray            # (beta, [w_i,] G_c, tau)
    cov: np.ndarray
    rss: float               # weighted residual sum of squares
    dof: int


def _solve(resid, x0, scale, n_res: int) -> _Law:
    sol = least_squares(resid, x0, x_scale=scale, method="lm")
    dof = max(n_res - len(x0), 1)
    rss = float(2 * sol.cost)
    cov = np.linalg.pinv(sol.jac.T @ sol.jac) * rss / dof
    return _Law(sol.x, cov, rss, dof)


def _fit_laws(f, h, sig, dz, R: float, L: float, tau0: float,
              b_scale: float) -> tuple[_Law, _Law]:
    """The P and PI fits of the monitor ``h`` (module doc)."""
    w, s = 2 * np.pi * f, 2j * np.pi * f

    def stack(model):
        r = (model - h) / sig
        return np.r_[r.real, r.imag]

    def p_resid(p):
        b, g, tau = p
        return stack(g * np.exp(-1j * w * tau) * monitor_shape(dz, s, b, 0.0, R))

    def pi_resid(p):
        b, wi, g, tau = p
        return stack(g * np.exp(-1j * w * tau) * monitor_shape(dz, s, b, wi, R))

    n = 2 * len(f)
    g0 = float(np.median(np.abs(h[: max(3, len(h) // 10)])))
    t_scale = max(abs(tau0), 1e-4)
    p_law = _solve(p_resid, [0.0, g0, tau0], [b_scale, g0, t_scale], n)
    best = None
    for b0 in _beta_starts(f, h, g0, L, float(p_law.x[0]), b_scale):
        for frac in CORNER_STARTS:
            wi0 = 2 * np.pi * frac * f[-1]
            law = _solve(pi_resid, [b0, wi0, g0, tau0], [b_scale, wi0, g0, t_scale], n)
            if np.all(np.isfinite(law.x)) and (best is None or law.rss < best.rss):
                best = law
            if best is not None and best.rss < GOOD_FIT * best.dof:
                return p_law, best               # at the noise: no later start can do better
    return p_law, best


def _beta_starts(f, h, g0: float, L: float, b_p: float, b_scale: float) -> list[float]:
    """Starting betas of the PI fit: the P fit's (when positive), the -3 dB point of the
    monitor (the roll-off of the loop with the coil blocked is near ``f_ic``) and the
    scale of the band's top line."""
    out = [b_p] if b_p > 0 else []
    below = np.nonzero(np.abs(h) < g0 / np.sqrt(2))[0]
    if below.size:
        out.append(1.0 / (2 * np.pi * L * f[below[0]]))
    return out + [b_scale]


def _std(cov: np.ndarray, i: int) -> float:
    return float(np.sqrt(max(cov[i, i], 0.0)))


def fit_current_bandwidth(frf: FRF, params: ParameterSet | EMActuator,
                          tau0: float | None = None) -> BandwidthFit:
    """Fit the current amplifier's inner loop (P or PI) to a current-mode monitor FRF.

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
        The law (by the F-test of the module doc), the bandwidth and corner with their
        std, or "not resolved" with a lower bound.
    """
    if frf.path != PATH:
        raise DesignError(f"FRF '{frf.name}': is {frf.path}, not the current monitor over the "
                          f"stimulus in current mode ({PATH})")
    act = params if isinstance(params, EMActuator) else EMActuator.from_params(params)
    f, h, sig = frf.freq_hz, np.asarray(frf.response, complex), _sigma(frf)
    dz = input_impedance(act, f) - act.R                # Z_in - R: what beta multiplies
    t0 = act.delay(PATH) if tau0 is None else float(tau0)
    b_scale = 1.0 / (2 * np.pi * act.L * max(f[-1], 1.0))
    p_law, pi_law = _fit_laws(f, h, sig, dz, act.R, act.L, t0, b_scale)
    F = max(p_law.rss - pi_law.rss, 0.0) / (pi_law.rss / pi_law.dof)
    pval = float(stats.f.sf(F, 1, pi_law.dof))
    wi, wi_std = float(pi_law.x[1]), _std(pi_law.cov, 1)
    pi = pval < ALPHA and wi > Z95 * wi_std and pi_law.x[0] > Z95 * _std(pi_law.cov, 0)
    law = pi_law if pi else p_law
    b, b_std = float(law.x[0]), _std(law.cov, 0)
    g, tau = (float(v) for v in law.x[-2:])
    resolved = b > Z95 * b_std and b > 0
    lower = 1.0 / (2 * np.pi * act.L * (max(b, 0.0) + Z95 * b_std))
    f_ic = 1.0 / (2 * np.pi * act.L * b) if resolved else float("inf")
    std = f_ic * b_std / b if resolved else None
    name = ("PI" if pi else "P") if resolved else "ideal"
    return BandwidthFit(f_ic, std, resolved, float(lower), b, b_std, g, tau,
                        law.rss / law.dof, len(f), frf.name or PATH, name,
                        wi / (2 * np.pi) if pi and resolved else 0.0,
                        wi_std / (2 * np.pi) if pi and resolved else None, float(F), pval)


def record_bandwidth(ps: ParameterSet, frfs: list[FRF]) -> BandwidthFit | None:
    """Fit the amplifier from the first recorded ``is_c`` FRF and write it to ``ps``
    (:meth:`BandwidthFit.apply`); None (nothing written) without such an FRF, without
    the parameters the model needs, or when ``f_ic`` is a known (held) parameter."""
    mon = [x for x in frfs if x.path == PATH]
    if not mon or ps.actuator != "electromagnetic":
        return None
    held = ps.parameters.get("f_ic")
    if held is not None and held.status == "known":
        return None
    try:
        res = fit_current_bandwidth(mon[0], _without_amplifier(ps))
    except DesignError:
        return None
    res.apply(ps)
    return res


def _without_amplifier(ps: ParameterSet) -> EMActuator:
    """The actuator of ``ps`` with no amplifier of its own (the fit supplies one)."""
    from dataclasses import replace

    return replace(EMActuator.from_params(ps), f_ic=None, f_ia=None)


def fit_warning(res: BandwidthFit | None, ps: ParameterSet) -> str | None:
    """What a resolved amplifier means for the rest of the fit, in one line (None when
    not resolved or when the joint fit already contained it)."""
    in_fit = ps.diagnostics.get("amplifier_in_fit", "")
    if res is None or not res.resolved or in_fit.startswith(("P current", "PI current")):
        return None
    extra = float(ps["Bl"]) ** 2 * res.beta if "Bl" in ps else float("nan")
    return (f"{res.verdict()}; the current-mode paths were fitted with an ideal amplifier, "
            f"so c_m from current-mode data may include up to {extra:.3g} N s/m of the "
            "loop's electrical damping (Bl^2 / (2 pi f_ic L))")


__all__ = ["BandwidthFit", "fit_current_bandwidth", "record_bandwidth", "fit_warning"]
