"""The result of :func:`hid.design.design.design`: :class:`DesignResult` and one
scheme's :class:`SchemeDesign`, with the JSON of ``hid design --json`` (``summary()``).

Conventions: SI throughout; Kp in coil volts per metre (eq 3.21); ``stiffness`` is the
specimen's stiffness K (N/m, zero = free motion) — the actuator's own k from the
parameter file (centring rubber bands) is added by the models; ``stiffness_error`` is a
percentage: the feedforward's assumed stiffness may be off by ``E_F = 1 ± error/100``.

DesignResult (arrays for plots; ``summary()`` is the JSON of ``hid design --json``):

* ``stiffness_grid`` (N/m) and ``limits_grid[scheme]``
  (:class:`~hid.design.result_types.LimitCurve`: ``stiffness``, ``kp_max``, ``kp_min``,
  V/m, NaN where absent): continuous gain limits versus stiffness per scheme;
  ``discrete_stiffness`` and ``discrete_grid[scheme]`` (ZOH at ``dt``, when given);
* ``delay_margin_stiffness`` and ``delay_margin_grid[scheme]`` (s, inf = no crossover):
  delay margin at the scheme's Kp versus stiffness;
* ``schemes[scheme]`` (:class:`SchemeDesign`): ``kp_min``, ``kp_max``, ``kp_*_robust``,
  ``kp``, ``ff_gain``, ``kp_max_discrete``
  (:class:`~hid.design.result_types.DiscreteKpMax`: zoh, zoh_delay, tustin, tustin_delay),
  ``delay_margin``, ``kp_max_delay``; ``frf`` (:class:`~hid.design.impedance.SchemeFRF`:
  ``freq_hz``, ``h_cl``, ``compliance``, ``impedance``, ``phase_lag_deg``,
  ``tracking_error``); ``robust`` (:class:`~hid.design.delay.RobustStability`: ``omega``,
  ``thesis_curve`` = |H_cl W|, ``small_gain_curve``, ``delay_margin``, ``verdicts()``,
  ``disagreement()``);
* ``deformation`` (:class:`~hid.design.impedance.Deformation`: ``freq_hz``,
  ``uncompensated``, ``ff_if``, ``ratio``), Figs 6.10/6.11 at the design Kp;
* ``root_loci[name]`` (:class:`~hid.design.result_types.RootLocus`: ``values``,
  ``poles``) for name in kp, stiffness (primary scheme), ki, kd (uncompensated PID);
  ``poles`` has one row per value, sorted by real part;
* ``schedule`` (:class:`~hid.design.feedforward.GainSchedule`, eq 7.13 for
  K_sub = K (1 + 2|x|/inch) over |x| <= 1 in) and ``mass_limit``
  (:class:`~hid.design.result_types.MassLimit`: ``at_design_kp``, ``at_kp0``, kg);
* ``hybrid`` (:class:`~hid.design.hybrid.HybridBounds`: intervals, bounds and the scans
  ``kp_grid``/``kp_max_real``, ``ki_grid``/``ki_max_real``) with a structure;
* ``recommendation`` (:class:`~hid.design.recommend.Recommendation`, ``text()``);
* ``lab`` (:class:`~hid.design.result_types.LabUnits`: unit, per_si factor, note) when the
  parameter file has the sensor calibration;
* ``options`` (:class:`~hid.design.result_types.DesignOptions`) and ``inputs``
  (:class:`~hid.design.result_types.InputFiles`): what the design was made from.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid.design import safety
from hid.design.delay import RobustStability
from hid.design.dynamic_ff import DynamicFeedforward, dynamic_summary
from hid.design.feedforward import (
    GainSchedule,
)
from hid.design.hybrid import HybridBounds
from hid.design.impedance import Deformation, SchemeFRF
from hid.design.recommend import Recommendation
from hid.design.result_types import (
    DesignOptions,
    DiscreteKpMax,
    InputFiles,
    LabUnits,
    LimitCurve,
    MassLimit,
    RootLocus,
)
from hid.design.root_loci import MarkedLocus, NondimensionalGroups
from hid.models.specimens import Specimen
from hid.result import Result

#: points of the stiffness grid for the continuous limit curves
N_STIFF = 201


#: points of the stiffness grid for the sampled-loop limits (ZOH, no computation delay)
N_STIFF_DISCRETE = 51


#: frequency grid of the FRFs (Hz)
FREQ_HZ = np.logspace(-1, np.log10(200.0), 300)


FF_UNITS = {"none": "", "ff_r": "V/m", "ff_x": "V/m", "ff_if": "V/N"}


@dataclass
class SchemeDesign:
    """One scheme's limits, gains and curves at the nominal stiffness.

    Gains are in coil volts per metre (V/m, eq 3.21); NaN marks a limit that does not
    exist.

    Parameters
    ----------
    scheme : str
        The feedforward scheme (one of :data:`hid.models.control.SCHEMES`).
    kp_min, kp_max : float
        Continuous-loop Kp limits at the nominal stiffness, V/m.
    kp_min_robust, kp_max_robust : float
        The worst-case limits over the stiffness range and the stiffness-error band, V/m
        (``kp_max_robust`` NaN: no Kp is stable everywhere).
    kp : float
        The designed Kp, V/m (NaN when infeasible).
    ff_gain : float
        Feedforward gain: V/m for ff_r and ff_x, V/N for ff_if, 0 for none.
    ff_gain_discrete : float, optional
        The feedforward gain from the sampled (ZOH) plant's DC gain at ``dt``; None
        without ``dt``.
    kp_max_discrete : DiscreteKpMax, optional
        Sampled-loop Kp_max, V/m, by discretisation (``zoh``, ``zoh_delay``, ``tustin``,
        ``tustin_delay``; None where absent); None without ``dt``.
    delay_margin : float, default nan
        Delay margin at ``kp``, s (inf: no gain crossover).
    kp_max_delay : float, optional
        Kp_max with the loop delay, V/m; None without a delay.
    robust : RobustStability, optional
        The delay-robustness analysis (:class:`~hid.design.delay.RobustStability`); None
        without a delay.
    frf : SchemeFRF, optional
        Closed-loop frequency responses at ``kp``
        (:class:`~hid.design.impedance.SchemeFRF`); None when infeasible.
    note : str, default ""
        Why the scheme is infeasible or ``kp`` outside the stable range; "" when fine.
    limits : dict of str to float, optional
        Every upper Kp limit of the case (continuous, delay, sampled, sampled_delay), V/m
        (see :mod:`hid.design.safety`).
    """

    scheme: str
    kp_min: float
    kp_max: float
    kp_min_robust: float
    kp_max_robust: float
    kp: float
    ff_gain: float
    ff_gain_discrete: float | None = None
    kp_max_discrete: DiscreteKpMax | None = None
    delay_margin: float = float("nan")
    kp_max_delay: float | None = None
    robust: RobustStability | None = None
    frf: SchemeFRF | None = None
    note: str = ""
    limits: dict[str, float] = field(default_factory=dict)

    @property
    def binding_limit(self) -> tuple[str, float]:
        """(name, V/m) of the lowest upper limit (see :mod:`hid.design.safety`)."""
        return safety.binding(self.limits)

    @property
    def feasible(self) -> bool:
        return bool(np.isfinite(self.kp_max_robust))

    def summary(self) -> dict[str, Any]:
        out = {"kp_max": self.kp_max, "kp_min": finite_or_none(self.kp_min),
               "kp_max_robust": self.kp_max_robust,
               "kp_min_robust": finite_or_none(self.kp_min_robust),
               "kp": self.kp, "kp_max_discrete": None, "ff_gain": self.ff_gain,
               "ff_gain_unit": FF_UNITS[self.scheme], "ff_gain_discrete": self.ff_gain_discrete,
               "delay_margin": self.delay_margin,
               "delay_margin_infinite": bool(np.isinf(self.delay_margin)),
               "kp_max_delay": self.kp_max_delay, "note": self.note,
               "limits": {k: finite_or_none(v) for k, v in self.limits.items()},
               "binding_limit": self.binding_limit[0] or None,
               "kp_fraction_of_binding": finite_or_none(self.kp / self.binding_limit[1])
               if safety.finite(self.binding_limit[1]) else None}
        if self.kp_max_discrete is not None:
            out["kp_max_discrete"] = self.kp_max_discrete.zoh
            out["kp_max_discrete_all"] = self.kp_max_discrete.to_dict()
        return out


def finite_or_none(v: float) -> float | None:
    return None if v is None or not np.isfinite(v) else float(v)


@dataclass
class DesignResult(Result):
    """Everything ``hid design`` computes; arrays for the report, ``summary()`` for JSON.

    The module docstring describes the curves in more detail. Gains are in V/m.

    Parameters
    ----------
    actuator : str
        The actuator kind, ``"electromagnetic"`` or ``"hydraulic"``.
    stiffness : float
        The specimen stiffness K designed for, N/m.
    stiffness_range : tuple of float, optional
        (lo, hi) the specimen stiffness may take, N/m; None for the nominal only.
    specimen : Specimen
        The specimen (stiffness, damping, mass).
    schemes : dict of str to SchemeDesign
        The design of each scheme considered.
    primary : str
        The recommended scheme (``ff_if`` when all were designed).
    kp : float
        The primary scheme's Kp, V/m.
    kp_fraction : float
        The fraction of the binding Kp limit used when Kp was not given.
    dt : float or None
        The controller step, s; None for a continuous-only design.
    delay : float or None
        The loop delay used, s; None for none.
    delay_source : str
        Where the delay came from: ``"given"``, ``"parameter file tau_xs_v"``, ``"none"``.
    stiffness_error : float or None
        The feedforward stiffness uncertainty, percent; None for none.
    stiffness_grid : numpy.ndarray
        Stiffness grid of the continuous limit curves, N/m.
    limits_grid : dict of str to LimitCurve
        ``limits_grid[scheme]``: Kp_max and Kp_min on ``stiffness_grid``, V/m (NaN where
        absent).
    discrete_grid : dict of str to numpy.ndarray, optional
        Sampled-loop (ZOH) Kp_max per scheme on ``discrete_stiffness``, V/m.
    discrete_stiffness : numpy.ndarray, optional
        Stiffness grid of ``discrete_grid``, N/m; None without ``dt``.
    delay_margin_grid : dict of str to numpy.ndarray, optional
        Delay margin (s) at each scheme's Kp on ``delay_margin_stiffness``.
    delay_margin_stiffness : numpy.ndarray, optional
        Stiffness grid of ``delay_margin_grid``, N/m.
    freq_hz : numpy.ndarray, optional
        Frequency grid of the FRFs, Hz.
    deformation : Deformation, optional
        Specimen deformation per interface force, uncompensated and ff_if (Figs 6.10,
        6.11), at the design Kp.
    root_loci : dict of str to RootLocus, optional
        ``root_loci[name] = RootLocus(values, poles)`` for kp, stiffness, ki and kd.
    marked_loci, groups : dict of str to MarkedLocus, NondimensionalGroups, optional
        Loci with their stability bounds (Figs 6.7, 6.28, 7.10); the section 3.4 groups.
    dynamic_ff, amplifier_gain : DynamicFeedforward, float, optional
        The filtered eq 6.1 feedforward of ff_if (None: none); G_v, for the C export.
    schedule : GainSchedule, optional
        The eq 7.13 gain schedule of ff_r; None when not computed.
    mass_limit : MassLimit, optional
        Largest stable specimen mass for ff_if, kg (at the design Kp and at Kp = 0);
        None when not computed (hydraulic actuator).
    hybrid : HybridBounds, optional
        The hybrid-loop Kp and k_i bounds; None without a structure.
    recommendation : Recommendation, optional
        The recommended controller and its reasons.
    lab : LabUnits, optional
        Lab units (``unit``, ``per_si`` factor, ``note``); None without a sensor
        calibration.
    inputs : InputFiles, optional
        Parameter and structure files with their sha256.
    options : DesignOptions, optional
        The arguments :func:`design` was called with; None for a hydraulic actuator.
    stiffness_ff : float, default nan
        The stiffness ff_r and ff_x compensate (k of the actuator + K), N/m.
    warnings : list of str, optional
        Every warning of the design; UNSTABLE lines first.
    """

    actuator: str
    stiffness: float
    stiffness_range: tuple[float, float] | None
    specimen: Specimen
    schemes: dict[str, SchemeDesign]
    primary: str
    kp: float
    kp_fraction: float
    dt: float | None
    delay: float | None
    delay_source: str
    stiffness_error: float | None
    stiffness_grid: np.ndarray
    limits_grid: dict[str, LimitCurve]
    discrete_grid: dict[str, np.ndarray] = field(default_factory=dict)
    discrete_stiffness: np.ndarray | None = None
    delay_margin_grid: dict[str, np.ndarray] = field(default_factory=dict)
    delay_margin_stiffness: np.ndarray | None = None
    freq_hz: np.ndarray = field(default_factory=lambda: FREQ_HZ)
    deformation: Deformation | None = None
    root_loci: dict[str, RootLocus] = field(default_factory=dict)
    marked_loci: dict[str, MarkedLocus] = field(default_factory=dict)
    groups: NondimensionalGroups | None = None
    dynamic_ff: DynamicFeedforward | None = None
    amplifier_gain: float | None = None     # G_v, V at the coil per controller volt
    schedule: GainSchedule | None = None
    mass_limit: MassLimit | None = None
    hybrid: HybridBounds | None = None
    recommendation: Recommendation | None = None
    lab: LabUnits | None = None
    inputs: InputFiles = field(default_factory=InputFiles)
    options: DesignOptions | None = None
    stiffness_ff: float = float("nan")   # N/m, k_actuator + K: what ff_r/ff_x compensate
    warnings: list[str] = field(default_factory=list)

    @property
    def delay_margin(self) -> float:
        return self.schemes[self.primary].delay_margin

    @property
    def unstable_reason(self) -> str:
        """The first UNSTABLE warning ('' when the recommended loop is stable)."""
        return next((w for w in self.warnings if w.startswith(safety.UNSTABLE)), "")

    @property
    def unstable(self) -> bool:
        """Is the recommended loop flagged unstable (``hid simulate`` then refuses it)?"""
        return bool(self.unstable_reason)

    def to_lab(self, kp: float) -> float | None:
        return None if self.lab is None else float(kp) * self.lab.per_si

    def summary(self) -> dict[str, Any]:
        """JSON-safe dict (SI; lab units in ``lab_units``)."""
        out: dict[str, Any] = {
            "stiffness": self.stiffness, "stiffness_range": float_list(self.stiffness_range),
            "actuator": self.actuator,
            "specimen": {"K": self.specimen.K, "C": self.specimen.C, "M": self.specimen.M},
            "schemes": {s: d.summary() for s, d in self.schemes.items()},
            "scheme": self.primary, "kp": self.kp, "kp_unit": "V/m",
            "delay_margin": self.delay_margin, "dt": self.dt, "delay": self.delay,
            "delay_margin_infinite": bool(np.isinf(self.delay_margin)),
            "delay_source": self.delay_source, "stiffness_error": self.stiffness_error,
            "robust_stability": self._robust_summary(), "hybrid": self._hybrid_summary(),
            "mass_limit": {} if self.mass_limit is None else self.mass_limit.to_dict(),
            "recommendation": None if self.recommendation is None
            else self.recommendation.summary(),
            "inputs": self.inputs.to_dict(), "warnings": list(self.warnings),
            "nondimensional": None if self.groups is None else self.groups.to_dict(),
            "root_loci": {k: v.summary() for k, v in self.marked_loci.items()},
            "dynamic_ff": dynamic_summary(self.dynamic_ff, self.primary),
            "unstable": self.unstable,
            "closed_loop_frf": SchemeFRF.json_of(self.schemes[self.primary].frf),
        }
        if self.lab:
            out["lab_units"] = self._lab_summary()
        return out

    def _robust_summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"delay": self.delay, "source": self.delay_source}
        for s, d in self.schemes.items():
            if d.robust is None:
                continue
            rs = d.robust
            v = rs.verdicts()
            out[s] = {"kp": rs.kp, "thesis_peak": rs.thesis_peak, "thesis_robust": v["thesis"],
                      "small_gain_peak": rs.small_gain_peak, "small_gain_robust": v["small_gain"],
                      "delay_margin": rs.delay_margin, "exact_stable": v["exact"],
                      "agree": len(set(v.values())) == 1, "note": rs.disagreement()}
        return out

    def _hybrid_summary(self) -> dict[str, Any] | None:
        h = self.hybrid
        if h is None:
            return None
        kp_lo, kp_hi = h.kp_bounds
        ki_lo, ki_hi = h.ki_bounds
        return {"scheme": h.scheme, "kp": h.kp, "k_i": h.k_i,
                "kp_min": finite_or_none(kp_lo), "kp_max": finite_or_none(kp_hi),
                "kp_intervals": [list(i) for i in h.kp_intervals],
                "kp_interval_is_sliver": h.kp_slivers(),
                "partition": None if self.options is None else self.options.partition,
                "kp_intervals_without_imod": [list(i) for i in h.kp_intervals_without_imod],
                "k_i_min": finite_or_none(ki_lo), "k_i_max": finite_or_none(ki_hi),
                "k_i_intervals": [list(i) for i in h.ki_intervals],
                "stable_without_imod": bool(h.ki_max_real[0] < 0),
                "max_real_at_design": h.max_real_at_design,
                "stable_at_design": bool(h.max_real_at_design < 0),
                "delay": h.delay,
                "inputs": self.inputs.structure}

    def _lab_summary(self) -> dict[str, Any]:
        f = self.lab.per_si
        conv = {s: {k: (None if v is None else v * f) for k, v in (
            ("kp_max", finite_or_none(d.kp_max)), ("kp_min", finite_or_none(d.kp_min)),
            ("kp", finite_or_none(d.kp)))}
            for s, d in self.schemes.items()}
        return {**self.lab.to_dict(), "kp": self.kp * f, "schemes": conv}


def float_list(v):
    return None if v is None else [float(x) for x in v]
