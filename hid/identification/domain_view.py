"""A fit in its field's words and units: a loudspeaker fit as a Thiele–Small data sheet.

Loudspeaker-style data (impedance curves, added-mass runs, cone velocity per coil
current; no recording through an amplifier) answer in Thiele–Small words: fs, Re, Le,
Bl, Mms, Cms, Rms, Qms, Qes, Qts, Vas, in the units a data sheet prints them
(``units="lab"``: Le in mH, Mms in g, Cms in mm/N, Vas in L) or in SI (``units="si"``).
Parameters that no supplied measurement could determine (the amplifier gains G_c, G_v;
c_m and K_d apart when only their sum is seen) are not rows of the table: they are
listed once, under "not measured", with the reason. Files always stay in SI; this module
only converts what is shown (the CLI table, ``--json`` and the report).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hid.errors import Fix, SchemaError

#: the data-sheet order of the Thiele–Small rows
TS_ORDER = ("fs", "Re", "Le", "Bl", "Mms", "Cms", "Rms", "Qms", "Qes", "Qts", "Vas")
#: SI unit -> (factor, lab unit) of the Thiele–Small quantities as data sheets print them
TS_LAB = {"Le": (1e3, "mH"), "Mms": (1e3, "g"), "Cms": (1e3, "mm/N"), "Vas": (1e3, "L")}
#: SI unit -> (factor, lab unit) of the model's other parameters in lab units
MODEL_LAB = {"H": (1e3, "mH"), "kg": (1e3, "g"), "N/m": (1e-3, "N/mm"), "s": (1e3, "ms")}
#: model parameters the Thiele–Small rows already show (m = Mms, Bl, R = Re)
SHOWN_AS_TS = ("m", "Bl", "R")
UNITS = ("si", "lab")
#: the amplifier gains and why a loudspeaker measurement cannot see them
AMPLIFIER = ("G_c", "G_v")
WHY_AMPLIFIER = "amplifier gains: no recording has the amplifier's command as its input"
WHY_SPLIT = ("c_m and K_d apart: only their sum c (Rms) is seen without a current-mode "
             "measurement or a current-off decay")


@dataclass(frozen=True)
class Row:
    """One displayed row: name, value, std (None if not estimated), unit, and the
    classical (IEC 60268-5 / Small) reading in the same unit when there is one."""

    name: str
    value: float
    std: float | None
    unit: str
    classic: float | None = None


def check_units(units: str) -> str:
    """``units`` if it is ``"si"`` or ``"lab"``, else a SchemaError naming it."""
    if units not in UNITS:
        raise SchemaError(Fix("units", repr(units), str(units), text=""),
                          ": use 'lab' (data-sheet units) or 'si'")
    return units


def is_loudspeaker(result) -> bool:
    """Loudspeaker-style data: a Thiele–Small result and no fitted FRF whose input is
    the amplifier's command (impedance, added masses, velocity or motion per current)."""
    if getattr(result, "thiele_small", None) is None:
        return False
    return all(ff.path[1] != "s" for ff in result.frfs)


def _ts_factor(name: str, units: str) -> tuple[float, str | None]:
    return TS_LAB[name] if units == "lab" and name in TS_LAB else (1.0, None)


def ts_rows(ts, units: str = "lab") -> list[Row]:
    """The Thiele–Small rows of ``ts`` (a ThieleSmall) in data-sheet order and ``units``."""
    check_units(units)
    classic = ts.classic or {}
    out = []
    for name in TS_ORDER:
        if name not in ts:
            continue
        q = ts[name]
        k, lab = _ts_factor(name, units)
        c = classic.get(name)
        out.append(Row(name, q.value * k, None if q.std is None else q.std * k,
                       lab or q.unit, c * k if isinstance(c, int | float) else None))
    return out


def model_rows(params, units: str = "lab", skip: tuple[str, ...] = SHOWN_AS_TS) -> list[Row]:
    """The estimated (or known) model parameters not shown as Thiele–Small rows, in
    ``units``; unidentifiable ones are left out (see :func:`not_measured`)."""
    check_units(units)
    out = []
    for name, p in params.parameters.items():
        if p.status == "unidentifiable" or name in skip:
            continue
        k, lab = MODEL_LAB.get(p.unit, (1.0, p.unit)) if units == "lab" else (1.0, p.unit)
        out.append(Row(name, p.value * k, None if p.std is None else p.std * k, lab))
    return out


def not_measured(params) -> list[str]:
    """Each parameter group no measurement determined, once, with the reason."""
    bad = [n for n, p in params.parameters.items() if p.status == "unidentifiable"]
    out = []
    amp = [n for n in AMPLIFIER if n in bad]
    if amp:
        out.append(f"{', '.join(amp)} ({WHY_AMPLIFIER})")
    if "c_m" in bad and "K_d" in bad and "c" in params.parameters:
        out.append(WHY_SPLIT)
    rest = [n for n in bad if n not in AMPLIFIER and not (n in ("c_m", "K_d") and
                                                          "c" in params.parameters)]
    if rest:
        out.append(f"{', '.join(rest)} (the data cannot separate them; see the notes)")
    return out


def other_explanations(result) -> list:
    """The identifiability lines that are not about the parameters :func:`not_measured`
    already lists (no advice about amplifier recordings a loudspeaker lab has not got)."""
    quiet = set(AMPLIFIER) | {"c_m", "K_d"}
    keep = []
    for line in result.identifiability.explanations:
        text = str(line)
        if any(n in text for n in quiet) and not _names_others(text, quiet):
            continue
        keep.append(line)
    return keep


def determined(params):
    """A copy of the parameter set without its unidentifiable rows (for the report's
    table of loudspeaker data; :func:`not_measured` says what is left out)."""
    from dataclasses import replace

    return replace(params, parameters={n: p for n, p in params.parameters.items()
                                       if p.status != "unidentifiable"})


def quiet_identifiability(result) -> dict[str, Any]:
    """The identifiability summary without the verdicts and suggestions about the
    parameters :func:`not_measured` lists (the amplifier gains, the c_m / K_d split)."""
    quiet = set(AMPLIFIER) | {"c_m", "K_d"}
    s = result.identifiability.summary()
    s["explanations"] = [str(e) for e in other_explanations(result)]
    s["suggestions"] = [x for x in s["suggestions"] if set(x["pins"]) - quiet]
    for key in ("unidentifiable", "unmeasured"):
        s[key] = [n for n in s[key] if n not in quiet]
    return s


def _names_others(text: str, quiet: set[str]) -> bool:
    """Whether a verdict line names a model parameter outside ``quiet`` (e.g. Bl, m)."""
    import re

    words = set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", text))
    return bool(words & ({"m", "Bl", "k", "L", "R", "L2", "R2", "K_e", "K_s", "creep"} -
                         quiet))


def ts_summary(ts, units: str = "lab") -> dict[str, Any]:
    """``ts.to_dict()`` with its values, standard errors, units and classical readings
    in ``units`` (the JSON's ``thiele_small``)."""
    d = ts.to_dict()
    for row in ts_rows(ts, units):
        d[row.name] = {**d[row.name], "value": row.value, "std": row.std, "unit": row.unit}
        if row.classic is not None and isinstance(d.get("classic"), dict):
            d["classic"] = {**d["classic"], row.name: row.classic}
    return d


def domain_summary(result, units: str = "lab") -> dict[str, Any]:
    """``result.summary()`` in the data's own words: for loudspeaker-style data the
    ``thiele_small`` in ``units`` and the ``not_measured`` list; ``parameters`` in SI.

    Parameters
    ----------
    result : FitResult
        A fit.
    units : str, default "lab"
        ``"lab"`` (Le in mH, Mms in g, Cms in mm/N, Vas in L) or ``"si"``.

    Returns
    -------
    dict
        JSON-safe summary; ``units`` says which units ``thiele_small`` is in.
    """
    check_units(units)
    out = result.summary()
    if result.thiele_small is not None:
        out["thiele_small"] = ts_summary(result.thiele_small, units)
        out["units"] = {"thiele_small": units, "parameters": "si"}
    if is_loudspeaker(result):
        out["not_measured"] = not_measured(result.params)
    return out
