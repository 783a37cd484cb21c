"""The fit's inputs as weighted items: FRF lines with their sigma (from the
variance, the coherence or a relative level), decay rows, the known values and the
starting values of :func:`hid.identification.fit.fit`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hid.data.recording import FRF
from hid.errors import (
    DataFormatError,
    Fix,
    SchemaError,
)
from hid.identification.decay import DecayAnalysis
from hid.identification.line_density import log_spaced
from hid.identification.line_density import note as line_note
from hid.identification.problem import (
    DecayItem,
    FRFItem,
    is_delay,
)
from hid.models.params import (
    ParameterSet,
    parameter_table,
    thesis_parameters,
)

#: relative std assumed for FRF lines that carry neither variance nor coherence (only
#: the shape matters: the scale is re-estimated from the residuals)
RELATIVE_SIGMA = 0.01


HYDRAULIC_BASE = {"K_act": 1e9, "p": 100.0, "zeta_a": 0.2, "omega_a": 150.0}


def _mass(value: Any, where: str) -> float:
    if isinstance(value, int | float):
        return float(value)
    from hid.units import parse_quantity

    try:
        return float(parse_quantity(str(value), "mass"))
    except Exception:  # noqa: BLE001
        raise DataFormatError(f"{where}: added_mass '{value}' is not a mass (e.g. 8.017 g)") \
            from None


def _sigma(f: FRF) -> tuple[np.ndarray, str]:
    mag = np.abs(f.response)
    if f.variance is not None and np.any(np.isfinite(f.variance) & (f.variance > 0)):
        if f.metadata.get("variance_approximate"):
            enbw = float(f.metadata.get("enbw_bins", 1.0))
            return np.sqrt(enbw * f.variance / 2), "welch"
        return np.sqrt(f.variance / 2), "variance"
    if f.coherence is not None and np.any(f.coherence > 0):
        n = float(f.metadata.get("n_averages", 1))
        coh = np.clip(f.coherence, 1e-9, 1 - 1e-9)
        return mag * np.sqrt((1 - coh) / (coh * n) / 2), "coherence"
    return RELATIVE_SIGMA * mag, "relative"


def has_time_base(f: FRF) -> bool:
    """True for an FRF estimated here from a recording (its delay is measurable)."""
    return "recording" in f.metadata or "fs" in f.metadata


def frf_items(frfs: list[FRF], band: tuple[float, float] | None,
              problems: list[str], actuator: str = "electromagnetic",
              fit_delays: bool | None = None,
              timed: set[int] | None = None) -> list[FRFItem]:
    """Band-limited fit items with per-line sigma; lines without a usable sigma dropped.

    ``fit_delays``: None fits a path delay for FRFs estimated from recordings only (an
    FRF table has no time base: its delay is fitted only when asked, True); False none.
    ``timed``: ids of the FRFs estimated from recordings (they have a time base).
    """
    from hid.models.electromagnetic import PATHS

    modelled = PATHS if actuator == "electromagnetic" else ("xs_v", "xs_c")
    items = []
    for f in frfs:
        if f.path not in modelled:
            problems.append(f"FRF '{f.name}' ({f.path}) is not a path the {actuator} model "
                            "predicts; it is not fitted")
            continue
        fb = f.band(*band) if band else f
        if len(fb.freq_hz) > 0 and not (has_time_base(f) or id(f) in (timed or ())):
            dense, fb = fb, log_spaced(fb)  # an analyser's table: every decade alike
            problems.extend(x for x in [line_note(dense, fb)] if x)
        if len(fb.freq_hz) == 0:
            problems.append(f"FRF '{f.name}' ({f.freq_hz.min():.3g}-{f.freq_hz.max():.3g} "
                            f"Hz) has no lines in the band {band[0]:g}:{band[1]:g} Hz; "
                            "it is not fitted")
            continue
        sig, src = _sigma(fb)
        ok = np.isfinite(sig) & (sig > 0) & np.isfinite(fb.response) & (fb.response != 0)
        if ok.sum() < 2:
            problems.append(f"FRF '{f.name}': fewer than two usable lines; not fitted")
            continue
        keep = FRF(fb.freq_hz[ok], fb.response[ok], fb.input, fb.output, fb.mode,
                   None if fb.coherence is None else fb.coherence[ok],
                   None if fb.variance is None else fb.variance[ok], fb.name,
                   fb.metadata, fb.source)
        mass = _mass(f.metadata.get("added_mass", 0.0) or 0.0, f"FRF '{f.name}'")
        delay = (has_time_base(f) or id(f) in (timed or ())) if fit_delays is None \
            else fit_delays
        items.append(FRFItem(keep, sig[ok], src, mass, fit_delay=delay))
    if frfs and not items and band:
        raise DataFormatError(
            f"no FRF has lines in the band {band[0]:g}:{band[1]:g} Hz (the FRFs span "
            f"{min(f.freq_hz.min() for f in frfs):.3g}-"
            f"{max(f.freq_hz.max() for f in frfs):.3g} Hz)",
            fix=Fix("band", "(LO, HI)", "LO:HI", "widen or move the band with"))
    return items


def decay_items(an: DecayAnalysis, problems: list[str] | None = None) -> list[DecayItem]:
    """Decay rows; their std is inflated when decays scatter more than their own std.

    A decay with a linear (Coulomb) envelope does not measure viscous damping: it is
    reported and left out.
    """
    items = []
    for d in an.decays:
        if problems is not None:
            problems.extend(list(d.warnings) + list(d.notes))
        if not d.reliable or d.mode:   # a further mode is reported, not used
            continue
        if d.envelope_kind == "coulomb":
            if problems is not None:
                problems.append(f"decay {d.recording}@{d.t_start:.2f}s has a linear "
                                "(Coulomb friction) envelope; it is not used for c_m and k")
            continue
        items.append(DecayItem(d.decay_rate, d.omega_d, d.std["decay_rate"],
                               d.std["omega_d"], d.added_mass,
                               f"{d.recording}@{d.t_start:.2f}s"))
    for key, skey in (("a", "std_a"), ("wd", "std_wd")):
        for mass in {d.added_mass for d in items}:
            grp = [d for d in items if d.added_mass == mass]
            if len(grp) < 2:
                continue
            x = np.array([getattr(d, key) for d in grp])
            s = np.array([getattr(d, skey) for d in grp])
            chi = np.sum(((x - np.average(x, weights=s ** -2)) / s) ** 2) / (len(grp) - 1)
            if chi > 1:
                for d in grp:
                    setattr(d, skey, getattr(d, skey) * np.sqrt(chi))
    return items


def known_values(known: dict[str, Any] | None, params_in: ParameterSet | None,
           actuator: str) -> dict[str, float]:
    table = parameter_table(actuator)
    out: dict[str, float] = {}
    if params_in is not None:
        out.update({n: p.value for n, p in params_in.parameters.items() if p.status == "known"
                    and (n in table or is_delay(n))})
    for name, value in (known or {}).items():
        if name not in table and not is_delay(name):
            raise SchemaError(Fix("known", f"['{name}']", name, "", sep=""),
                              ": unknown parameter; known: "
                              f"{', '.join(table)} and tau_<path> delays")
        try:
            out[name] = float(value)
        except (TypeError, ValueError):
            raise SchemaError(Fix("known", f"['{name}']", name, "", sep=""),
                              f" = {value!r}: not a number (SI units, e.g. ",
                              Fix("known", "{'R': 3.58}", "R=3.58", ""), ")") from None
    return out


def base_values(actuator: str, params_in: ParameterSet | None) -> dict[str, float]:
    if actuator == "hydraulic":
        base = dict(HYDRAULIC_BASE)
    else:
        base = {n: v for n, v in thesis_parameters().values().items() if not is_delay(n)}
    if params_in is not None:
        base.update({n: v for n, v in params_in.values().items() if n in base})
    return base
