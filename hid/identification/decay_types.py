"""The results of a free-decay analysis: one decay (:class:`DecayFit`) and several
(:class:`DecayAnalysis`: their means, spreads, what they determine without a mass).

Data types only; :mod:`hid.identification.decay` computes them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid.display import Display
from hid.models.electromagnetic import mechanics_from_poles

UNIT = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2"}

__all__ = ["DecayFit", "DecayAnalysis", "DETERMINED", "UNIT"]


@dataclass
class DecayFit:
    """One analysed free decay: data, fitted curve, envelope and the estimates.

    ``data``, ``fit``, ``envelope`` and ``baseline`` are in the measured quantity
    (``quantity``, SI unit ``UNIT[quantity]``).
    """

    t: np.ndarray                 # s, time of each sample (from the segment start)
    data: np.ndarray              # measured quantity
    fit: np.ndarray               # fitted damped sinusoid with offset and drift
    envelope: np.ndarray          # fitted exponential envelope amplitude (about the baseline)
    baseline: np.ndarray          # fitted offset + drift
    t_start: float                # s, start of the segment in the recording's time
    omega_d: float                # rad/s
    decay_rate: float             # 1/s, a = zeta * omega_n
    std: dict[str, float]         # standard errors of omega_d, decay_rate, zeta, omega_n, ...
    offset: float                 # sensor offset (measured quantity)
    drift: float                  # its drift per second
    zeta_logdec: float            # exact log-decrement damping ratio (nan: too few peaks)
    zeta_eq51: float              # eq 5.1's small-damping form
    n_cycles: int                 # cycles spanned by the log decrement
    peaks_t: np.ndarray           # s, times of the envelope points used
    peaks_u: np.ndarray           # their amplitudes about the baseline
    envelope_kind: str            # 'viscous', 'coulomb' or 'undetermined'
    envelope_rss: dict[str, float]
    residual_rms: float
    noise_rms: float              # estimated sensor noise
    recording: str = ""
    added_mass: float = 0.0       # kg on the moving part during this decay
    quantity: str = "displacement"
    cov: np.ndarray = field(default_factory=lambda: np.full((2, 2), np.nan))  # (a, w_d)
    amplitude_m: float = 0.0      # m, displacement amplitude at the segment start
    warnings: list[str] = field(default_factory=list)
    #: what the user should know about a decay that is still used (amplitude dependence,
    #: a second opinion that disagrees, error bars limited by the model)
    notes: list[str] = field(default_factory=list)
    explained: float = float("nan")   # fraction of the signal's power the fit explains
    backbone: Any = None          # hid.identification.backbone.Backbone (or None)
    opinion: Any = None           # hid.identification.decay_opinion.Opinion (or None)
    whiteness: dict[str, Any] = field(default_factory=dict)   # runs test of the residual
    std_basis: str = "noise"      # 'noise' or 'robust': what the std are computed from
    mode: int = 0                 # 0: the mode the mechanics use; 1, 2...: further modes
    #: the joint multi-mode fit this decay is one mode of (hid.identification.multimode
    #: .ModeFit), None for a single damped-sine fit
    joint: Any = None

    @property
    def omega_n(self) -> float:
        return float(np.hypot(self.omega_d, self.decay_rate))

    @property
    def zeta(self) -> float:
        return self.decay_rate / self.omega_n

    @property
    def f_d(self) -> float:
        return self.omega_d / (2 * np.pi)

    @property
    def reliable(self) -> bool:
        """False if the model does not explain the data (see ``warnings``)."""
        return not self.warnings

    @property
    def unit(self) -> str:
        return UNIT[self.quantity]

    def ratios(self) -> dict[str, tuple[float, float]]:
        """k/m = w_n^2 and c_m/m = 2a with standard errors (from the (a, w_d) covariance)."""
        a, wd = self.decay_rate, self.omega_d
        g_k = np.array([2 * a, 2 * wd])
        return {"k_over_m": (a * a + wd * wd, float(np.sqrt(g_k @ self.cov @ g_k))),
                "c_over_m": (2 * a, 2 * self.std["decay_rate"])}

    def summary(self) -> dict[str, Any]:
        r = self.ratios()
        return {"recording": self.recording, "t_start": self.t_start,
                "duration": float(self.t[-1] - self.t[0]), "quantity": self.quantity,
                "f_d_hz": self.f_d, "f_n_hz": self.omega_n / (2 * np.pi), "zeta": self.zeta,
                "decay_rate": self.decay_rate, "std": dict(self.std),
                "k_over_m": r["k_over_m"][0], "c_over_m": r["c_over_m"][0],
                "zeta_logdec": self.zeta_logdec, "zeta_eq5_1": self.zeta_eq51,
                "n_cycles": self.n_cycles, "offset": self.offset, "drift_per_s": self.drift,
                "unit": self.unit, "amplitude_m": self.amplitude_m,
                "envelope": self.envelope_kind, "envelope_rss": dict(self.envelope_rss),
                "residual_rms": self.residual_rms, "noise_rms": self.noise_rms,
                "added_mass_kg": self.added_mass, "reliable": self.reliable,
                "warnings": list(self.warnings), "notes": list(self.notes),
                "explained": self.explained, "mode": self.mode,
                "std_basis": self.std_basis, "whiteness": dict(self.whiteness),
                "backbone": self.backbone.summary() if self.backbone is not None else None,
                "second_opinion": self.opinion.summary() if self.opinion is not None
                else None, "interval95": self.interval95(),
                "joint_fit": self.joint.summary() if self.joint is not None else None}

    def interval95(self) -> dict[str, list[float]]:
        """95 % intervals (value +- 1.96 std) of f_n (Hz), zeta and the amplitude (m)."""
        f, sf = _quantity(self, "f_n")
        z, sz = _quantity(self, "zeta")
        out = {"f_n_hz": [f - Z95 * sf, f + Z95 * sf], "zeta": [z - Z95 * sz, z + Z95 * sz]}
        md = _joint_mode(self)
        if md is not None:
            amp, sa = md.amplitude / self.omega_n ** self.joint.order, \
                md.amplitude_std / self.omega_n ** self.joint.order
            out["amplitude_m"] = [amp - Z95 * sa, amp + Z95 * sa]
        return out


#: two-sided 95 % normal quantile
Z95 = 1.959964


def _joint_mode(d: DecayFit):
    """The joint fit's Mode of decay ``d`` (None for a single damped-sine fit)."""
    if d.joint is None:
        return None
    return min(d.joint.modes, key=lambda m: abs(m.omega_d - d.omega_d))


#: what a decay determines (name -> (DecayFit attribute or ratio, unit, std key))
DETERMINED = {"f_d": "Hz", "f_n": "Hz", "zeta": "-", "k_over_m": "1/s^2", "c_over_m": "1/s"}


@dataclass
class DecayAnalysis(Display):
    """Several decays: each fit, their mean and spread, and c_m, k for a given mass."""

    decays: list[DecayFit] = field(default_factory=list)

    def _stat(self, name: str, decays: list[DecayFit] | None = None) -> tuple[float, float]:
        ds_ = self.decays if decays is None else decays
        v = np.array([getattr(d, name) for d in ds_])
        return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else float("nan")

    def mechanical(self, m: float) -> dict[str, float]:
        """c_m = 2 m a and k = m w_n^2 from the mean decay, for a known moving mass m."""
        a, _ = self._stat("decay_rate")
        wn, _ = self._stat("omega_n")
        c_m, k = mechanics_from_poles(m, a, wn)
        return {"c_m": c_m, "k": k}

    def determined(self, added_mass: float = 0.0) -> dict[str, dict[str, float]]:
        """What the reliable decays at one added mass fix without knowing m: f_d, f_n,
        zeta, k/m, c_m/m -- the inverse-variance mean, its standard error (inflated by
        the scatter between decays when that is larger) and the spread."""
        grp = [d for d in self.decays if d.reliable and d.added_mass == added_mass
               and d.mode == 0]
        out: dict[str, dict[str, float]] = {}
        if not grp:
            return out
        for name, unit in DETERMINED.items():
            vals, errs = zip(*(_quantity(d, name) for d in grp), strict=True)
            v, s = np.array(vals), np.array(errs)
            w = 1 / np.maximum(s, 1e-300) ** 2
            mean = float(np.sum(w * v) / np.sum(w))
            se = float(np.sqrt(1 / np.sum(w)))
            spread = float(v.std(ddof=1)) if len(v) > 1 else float("nan")
            if len(v) > 1:
                chi = float(np.sum(w * (v - mean) ** 2) / (len(v) - 1))
                se *= max(np.sqrt(chi), 1.0)
            out[name] = {"value": mean, "std": se, "spread": spread, "n": len(v),
                         "unit": unit}
        return out

    def modes(self) -> list[dict[str, Any]]:
        """Every mode the decays rang in: f_n, zeta (mean over its decays), the number of
        decays; mode 0 is the one the mechanics use."""
        out = []
        for m in sorted({d.mode for d in self.decays}):
            grp = [d for d in self.decays if d.mode == m]
            row: dict[str, Any] = {"mode": m, "n": len(grp),
                                   "reliable": all(d.reliable for d in grp),
                                   "amplitude_m": float(np.mean([d.amplitude_m for d in grp]))}
            for key, name in (("f_n_hz", "f_n"), ("zeta", "zeta")):
                v, s = np.array([_quantity(d, name) for d in grp]).T
                w = 1 / np.maximum(s, 1e-300) ** 2
                mean, se = float(np.sum(w * v) / np.sum(w)), float(np.sqrt(1 / np.sum(w)))
                row[key], row["std_" + key] = mean, se
                row[key + "_95"] = [mean - Z95 * se, mean + Z95 * se]
            row["method"] = "joint multi-mode fit" if any(d.joint is not None for d in grp) \
                else "damped sine per band"
            out.append(row)
        return out

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"n": len(self.decays), "decays": [d.summary() for d in
                                                                self.decays]}
        if self.decays:
            for name in ("omega_n", "zeta", "decay_rate", "zeta_logdec"):
                mean, spread = self._stat(name)
                out[name] = {"mean": mean, "spread": spread}
        if any(d.mode for d in self.decays):
            out["modes"] = self.modes()
        masses = sorted({d.added_mass for d in self.decays})
        out["determined"] = {f"{m:g}": self.determined(m) for m in masses}
        return out


def _quantity(d: DecayFit, name: str) -> tuple[float, float]:
    two_pi = 2 * np.pi
    if name == "f_d":
        return d.f_d, d.std["omega_d"] / two_pi
    if name == "f_n":
        return d.omega_n / two_pi, d.std["omega_n"] / two_pi
    if name == "zeta":
        return d.zeta, d.std["zeta"]
    return d.ratios()[name]
