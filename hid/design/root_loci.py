"""Root loci with their stability bounds marked (thesis Figs 6.7, 6.28, 7.10) and the
nondimensional groups of section 3.4.

Loci (poles one row per value, sorted by real part, as
:class:`~hid.design.result_types.RootLocus`), each with the gains where a pole crosses
the imaginary axis (:class:`LocusBound`, with the poles there):

* ``kp`` — the primary scheme's closed loop against Kp (Fig 6.7 for ff_x with E_F > 1,
  where a real pole needs a minimum gain); bounds from Routh on the cubic
  (:func:`hid.design.gain_limits.kp_limits`);
* ``ki`` — the integral gain of a PI(D) controller at the design Kp, uncompensated
  (section 6.7, Figs 6.27/6.28): the extra real pole pulls the complex pair across;
  bounds from :func:`hid.design.gain_limits.gain_intervals`;
* ``k_i`` — the whole hybrid loop against the I-modification stiffness K_I at the design
  Kp (Fig 7.10): eigenvalues of :func:`hid.models.hybrid_loop.hybrid_system`, bounds from
  :class:`~hid.design.hybrid.HybridBounds` (lower: the actuator lag no longer pumps energy
  in; upper: a complex pair crosses).

Nondimensional groups (section 3.4.2, eq 3.23-3.24). The open loop of actuator + spring
``Bl / (m L s^3 + (m R + c L) s^2 + (k L + c R + Bl^2) s + k R)`` with ``S = s / w_a``::

    w_a = sqrt((Bl^2 + c R) / (L m))           zeta_a = (c L + R m) / sqrt(4 L m (Bl^2 + c R))
    R_n = R / (L w_a)      G_a = Bl / (L m w_a^3)      K_ratio = k L / (Bl^2 + c R)
    H_ol = G_a / (S^3 + 2 zeta_a S^2 + (1 + K_ratio) S + R_n K_ratio)

(m, c: actuator plus specimen mass and damping; k: the actuator's own plus the specimen
stiffness). With P feedback the closed loop adds ``Gain = Kp G_a`` to the constant term
and Routh gives ``Gain_max = 2 zeta_a (1 + K_ratio) - R_n K_ratio`` (uncompensated).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid.design.gain_limits import gain_intervals, kp_limits
from hid.design.impedance import root_locus
from hid.design.result_types import RootLocus
from hid.models.electromagnetic import EMActuator
from hid.models.hybrid_loop import HybridLoop
from hid.models.specimens import Specimen

#: points of every marked locus
N_LOCUS = 81
#: a locus runs to this multiple of its highest finite bound (or of the design value)
SPAN = 1.5
#: around each bound the locus is refined over this relative width, with N_NEAR points
NEAR, N_NEAR = 0.2, 21
#: poles within this relative distance of the axis (beyond the nearest) cross there too
CROSSING_RTOL = 1e-4
#: the Ki locus runs to this (V/(m s)) when no Ki is stable (as the plain Ki locus)
KI_TOP = 2e5


@dataclass(frozen=True)
class LocusBound:
    """One stability bound on a locus: the gain and the poles there (on the jw axis)."""

    value: float
    kind: str                      # "lower" or "upper"
    poles: np.ndarray = field(repr=False)

    def crossing(self) -> np.ndarray:
        """The poles on the imaginary axis at the bound (a real one or a complex pair)."""
        p = np.asarray(self.poles)
        p = p[np.isfinite(p)]
        if not p.size:
            return p
        tol = np.min(np.abs(p.real)) + CROSSING_RTOL * np.abs(p)
        return p[np.abs(p.real) <= tol]

    def to_dict(self) -> dict[str, Any]:
        """JSON form: value, kind, and the crossing frequency (rad/s) of its poles."""
        p = self.crossing()
        return {"value": float(self.value), "kind": self.kind,
                "crossing_rad_s": float(np.max(np.abs(p.imag))) if p.size else None}


@dataclass(frozen=True)
class MarkedLocus:
    """A root locus with its stability bounds and the design value marked."""

    name: str
    label: str                     # what varies, with its unit
    locus: RootLocus
    bounds: list[LocusBound]
    design_value: float
    figure: str                    # the thesis figure it reproduces

    @property
    def stable_at_design(self) -> bool:
        """Are all poles in the left half plane at the design value?"""
        v = np.asarray(self.locus.values, float)
        row = np.asarray(self.locus.poles)[int(np.argmin(np.abs(v - self.design_value)))]
        return bool(np.nanmax(row.real) < 0)

    def summary(self) -> dict[str, Any]:
        v = np.asarray(self.locus.values, float)
        return {"label": self.label, "figure": self.figure, "design_value": self.design_value,
                "range": [float(v[0]), float(v[-1])], "stable_at_design": self.stable_at_design,
                "bounds": [b.to_dict() for b in self.bounds]}


@dataclass(frozen=True)
class NondimensionalGroups:
    """Section 3.4 groups of the actuator + specimen (see the module doc)."""

    omega_a: float                 # rad/s
    zeta_a: float
    R_n: float
    G_a: float                     # 1/V (per coil volt, per metre: Kp G_a is the Gain)
    stiffness_ratio: float         # K_ratio = k L / (Bl^2 + c R)
    gain: float                    # Kp G_a at the design Kp
    gain_max: float                # Routh bound of the uncompensated loop, nondimensional
    mass_ratio: float              # specimen mass / actuator moving mass

    def to_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in self.__dict__.items()}

    def char_poly(self) -> np.ndarray:
        """Nondimensional closed-loop polynomial in S (uncompensated, P at ``gain``)."""
        return np.array([1.0, 2 * self.zeta_a, 1 + self.stiffness_ratio,
                         self.R_n * self.stiffness_ratio + self.gain])


def nondimensional_groups(act: EMActuator, spec: Specimen, kp: float) -> NondimensionalGroups:
    """The groups of eq 3.23-3.24 for ``act`` carrying ``spec`` at gain ``kp``."""
    m, c, k = act.m + spec.M, act.c + spec.C, act.k + spec.K
    Bl, L, R = act.Bl, act.L, act.R
    w = float(np.sqrt((Bl ** 2 + c * R) / (L * m)))
    zeta = (c * L + R * m) / np.sqrt(4 * L * m * (Bl ** 2 + c * R))
    rn, ga, kr = R / (L * w), Bl / (L * m * w ** 3), k * L / (Bl ** 2 + c * R)
    return NondimensionalGroups(w, float(zeta), float(rn), float(ga), float(kr),
                                float(kp * ga), float(2 * zeta * (1 + kr) - rn * kr),
                                float(spec.M / act.m))


def _bounds(intervals: list[tuple[float, float]], poles_at) -> list[LocusBound]:
    out = []
    for lo, hi in intervals:
        if lo > 0 and np.isfinite(lo):
            out.append(LocusBound(float(lo), "lower", poles_at(lo)))
        if np.isfinite(hi):
            out.append(LocusBound(float(hi), "upper", poles_at(hi)))
    return out


def _grid(bounds: list[LocusBound], design: float, default_top: float) -> np.ndarray:
    """0 to SPAN x the highest bound or design value (``default_top`` without either),
    refined near every bound, the bounds themselves included."""
    tops = [t for t in [b.value for b in bounds] + [design] if np.isfinite(t) and t > 0]
    top = SPAN * max(tops) if tops else default_top
    near = [np.linspace((1 - NEAR) * b.value, (1 + NEAR) * b.value, N_NEAR) for b in bounds]
    return np.unique(np.r_[np.linspace(0.0, top, N_LOCUS), [b.value for b in bounds], *near])


def kp_locus(act: EMActuator, scheme: str, spec: Specimen, kp: float,
             error_factor: float = 1.0) -> MarkedLocus:
    """Poles against Kp for ``scheme`` with Kp_min / Kp_max marked (Fig 6.7)."""
    gl = kp_limits(act, scheme, spec.K, spec.C, spec.M, error_factor)
    lo, hi = float(gl.kp_min), float(gl.kp_max)
    iv = [(lo if np.isfinite(lo) else 0.0, hi)] if np.isfinite(hi) else []

    def at(v):
        return root_locus(act, scheme, spec, [v], "kp", error_factor=error_factor)[0]

    b = _bounds(iv, at)
    v = _grid(b, kp, 1.0)
    return MarkedLocus("kp", "Kp [V/m]", RootLocus(v, root_locus(
        act, scheme, spec, v, "kp", error_factor=error_factor)), b, float(kp),
        "6.7" if scheme == "ff_x" else "6.6")


def ki_locus(act: EMActuator, spec: Specimen, kp: float) -> MarkedLocus:
    """Poles against the PI integral gain (uncompensated) at ``kp`` (Figs 6.27/6.28)."""
    iv = gain_intervals(act, "none", spec, vary="ki", kp=kp)
    iv = [(lo, hi) for lo, hi in iv if hi > 0]

    def at(v):
        return root_locus(act, "none", spec, [v], "ki", kp=kp)[0]

    b = _bounds(iv, at)
    v = _grid(b, 0.0, KI_TOP)
    return MarkedLocus("ki", "Ki [V/(m s)]", RootLocus(v, root_locus(
        act, "none", spec, v, "ki", kp=kp)), b, 0.0, "6.28")


def hybrid_ki_locus(act: EMActuator, structure, hb) -> MarkedLocus:
    """Eigenvalues of the hybrid loop ``hb`` (a :class:`~hid.design.hybrid.HybridBounds`)
    against K_I at its Kp, delay and E_F (Fig 7.10)."""
    loop = HybridLoop.prepare(act, structure, hb.scheme, hb.error_factor)

    def at(v):
        ev = loop.system(hb.kp, float(v), hb.delay).eigenvalues()
        return ev[np.lexsort((ev.imag, ev.real))]

    b = _bounds(hb.ki_intervals, at)
    v = _grid(b, hb.k_i, 1.0)
    rows = [at(x) for x in v]     # with a delay the Pade order may change along the locus
    n = max(len(r) for r in rows)
    poles = np.array([np.r_[r, np.full(n - len(r), np.nan + 0j)] for r in rows])
    return MarkedLocus("k_i", "K_I [N/m]", RootLocus(v, poles), b, float(hb.k_i), "7.10")


def basic_loci(act: EMActuator, scheme: str, spec: Specimen, stiffness: np.ndarray,
               kp: float, kp_max: float) -> dict[str, RootLocus]:
    """The design's plain loci: Kp, stiffness (``scheme``), Ki and Kd (uncompensated PID)."""
    v = np.linspace(0, 1.5 * kp_max, 61)
    v2, v3 = np.linspace(0, KI_TOP, 61), np.linspace(0, 50, 61)
    return {"kp": RootLocus(v, root_locus(act, scheme, spec, v, "kp")),
            "stiffness": RootLocus(stiffness, root_locus(act, scheme, spec, stiffness,
                                                         "stiffness", kp=kp)),
            "ki": RootLocus(v2, root_locus(act, "none", spec, v2, "ki", kp=kp)),
            "kd": RootLocus(v3, root_locus(act, "none", spec, v3, "kd", kp=kp))}


def marked_loci(act: EMActuator, act0: EMActuator, scheme: str, spec: Specimen, kp: float,
                error_factor: float, structure=None, hybrid=None) -> dict[str, MarkedLocus]:
    """The marked loci of one design (``k_i`` only with a structure and its bounds)."""
    out = {"kp": kp_locus(act, scheme, spec, kp, error_factor), "ki": ki_locus(act, spec, kp)}
    if structure is not None and hybrid is not None:
        out["k_i"] = hybrid_ki_locus(act0, structure, hybrid)
    return out


def annotate_loci(res, act: EMActuator, act0: EMActuator, spec: Specimen, structure,
                  error_factor: float) -> None:
    """Set ``res.groups`` and ``res.marked_loci`` of a DesignResult (``error_factor``:
    E_F of the specimen, used when the primary scheme is ff_r or ff_x)."""
    ef = error_factor if res.primary in ("ff_r", "ff_x") else 1.0
    res.groups = nondimensional_groups(act, spec, res.kp)
    res.marked_loci = marked_loci(act, act0, res.primary, spec, res.kp, ef, structure,
                                  res.hybrid)


__all__ = ["annotate_loci", "LocusBound", "MarkedLocus", "NondimensionalGroups",
           "nondimensional_groups", "kp_locus", "ki_locus", "hybrid_ki_locus", "basic_loci",
           "marked_loci"]
