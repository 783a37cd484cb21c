"""How a result shows itself: a short ``repr``, an HTML table for notebooks, a text report.

Written once for every result, from its JSON-safe dictionary (``to_dict()``): a value
with a standard deviation and a unit (``{"value": .., "std": .., "unit": ..}``, as the
fitted parameters and the Thiele-Small values are) is shown as ``26.3116 ± 0.0030 N/A``;
a number whose dictionary holds a ``<name>_unit`` beside it (``kp``, ``kp_unit``) or whose
name is in :data:`UNITS` gets that unit; arrays and long lists are shown by their size,
never printed. :class:`Display` puts these on the result classes (:class:`hid.result.Result` and the
others).

A leaf module: the standard library and :mod:`hid.value`.
"""

from __future__ import annotations

import html
from collections.abc import Mapping
from typing import Any

from hid.value import format_value

#: units of summary fields that do not carry their own (SI, as the results hold them)
UNITS = {"stiffness": "N/m", "dt": "s", "delay": "s", "delay_margin": "s",
         "duration": "s", "fs": "Hz", "total_s": "s", "elapsed_s": "s", "record_dt": "s",
         "peak_force": "N", "peak_coil_voltage": "V", "peak_displacement": "m",
         "rms_error": "m", "peak_error": "m"}
#: words that, anywhere in a result, head its repr, table and report
SAFETY_WORDS = ("UNSTABLE", "LIMIT")
#: fields a short summary leads with, when the result has them
FIRST = ("stable", "unstable", "monte_carlo.p_unstable", "monte_carlo.verdict", "p_unstable",
         "verdict", "scheme", "kp")
#: rows the short repr shows at most
REPR_ROWS = 8
#: rows the HTML table shows at most
HTML_ROWS = 60
#: a list of plain values up to this long is shown in full (longer: its length)
SHORT_LIST = 8
#: the text report shows lists of plain values up to this long in full
REPORT_LIST = 20
#: nesting levels the repr and the table descend (the text report: all)
TABLE_DEPTH = 2

Row = tuple[str, str]


def is_quantity(v: Any) -> bool:
    """A ``{"value": number, ...}`` dictionary (with ``std``, ``unit``, ``status``)."""
    return isinstance(v, Mapping) and "value" in v and _plain(v["value"]) \
        and set(v) <= {"value", "std", "unit", "status", "definition", "note", "name",
                        "spread", "n"}


def _plain(v: Any) -> bool:
    return v is None or isinstance(v, bool | int | float | str)


def _quantity(v: Mapping) -> str:
    text = format_value(v["value"], v.get("std"), v.get("unit") or "")
    status = v.get("status")
    return text + (f" ({status})" if status and status != "estimated" else "")


def _scalar(key: str, v: Any, parent: Mapping, where: str = "") -> str:
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, int | float):   # a "limits" table holds gains named by their cause
        unit = parent.get(f"{key}_unit", "" if "limits." in where else UNITS.get(key, ""))
        return format_value(v, None, unit if isinstance(unit, str) else "")
    return str(v)


def _list(v: list, limit: int = SHORT_LIST) -> str:
    if all(_plain(x) for x in v) and len(v) <= limit:
        return "[" + ", ".join(_scalar("", x, {}) for x in v) + "]"
    if v and all(isinstance(x, list) for x in v):
        return f"[{len(v)} × {len(v[0])}]"
    return f"[{len(v)} items]"


def rows(d: Mapping, depth: int = TABLE_DEPTH, prefix: str = "",
         limit: int = SHORT_LIST) -> list[Row]:
    """(name, shown value) of every field down to ``depth`` levels; None values left out.

    Parameters
    ----------
    d : dict
        A result's JSON-safe dictionary.
    depth : int, default 2
        Nesting levels to descend; a dictionary below is shown by its size.
    prefix : str, default ""
        Prepended to each name (``"parameters."``).
    limit : int, default 8
        A list of plain values up to this long is shown in full; longer, by its length.

    Returns
    -------
    list of (str, str)
        The rows, in the dictionary's order.
    """
    out: list[Row] = []
    for key, v in d.items():
        name = f"{prefix}{key}"
        if v is None or (isinstance(key, str) and key.endswith("_unit") and
                         key[:-5] in d):
            continue
        if is_quantity(v):
            out.append((name, _quantity(v)))
        elif isinstance(v, Mapping):
            if depth > 1 and v:
                out.extend(rows(v, depth - 1, f"{name}.", limit))
            elif v:
                out.append((name, f"{{{len(v)} fields}}"))
        elif isinstance(v, list) and depth > 1 and 0 < len(v) <= SHORT_LIST and \
                all(isinstance(x, Mapping) for x in v):
            out.extend(rows({str(i): x for i, x in enumerate(v)}, depth, f"{name}.", limit))
        elif isinstance(v, list):
            if v:
                out.append((name, _list(v, limit)))
        else:
            out.append((name, _scalar(str(key), v, d, name)))
    return out


def alarms(d: Any) -> list[str]:
    """Every text in ``d`` that carries UNSTABLE or LIMIT (safety words are never hidden)."""
    if isinstance(d, str):
        return [d] if any(w in d for w in SAFETY_WORDS) else []
    values = d.values() if isinstance(d, Mapping) else d if isinstance(d, list) else ()
    out: list[str] = []
    for v in values:
        out += [a for a in alarms(v) if a not in out]
    return out


def headline(d: Mapping) -> list[Row]:
    """The rows a short summary leads with: the verdicts of :data:`FIRST`, then values
    with uncertainties, then the top level's plain numbers and words."""
    rs = [r for r in rows(d) if not r[1].startswith(("[", "{"))]
    first = [r for key in FIRST for r in rs if r[0] == key]
    rest = [r for r in rs if r not in first and ("±" in r[1] or "." not in r[0])]
    rest.sort(key=lambda r: "±" not in r[1])
    return first + rest
def short_repr(kind: str, d: Mapping) -> str:
    """A few lines: the type, any UNSTABLE/LIMIT text, then the first :data:`REPR_ROWS`
    headline rows."""
    head = headline(d)
    lines = [f"{kind}:"] + [f"  ! {a}" for a in alarms(d)[:3]]
    lines += [f"  {n.rsplit('.', 1)[-1] if '±' in v else n} = {v}"
              for n, v in head[:REPR_ROWS]]
    if len(rows(d)) > len(head[:REPR_ROWS]):
        lines.append("  … .report() for everything")
    return "\n".join(lines)


def html_table(kind: str, d: Mapping) -> str:
    """An HTML table of :func:`rows` (at most :data:`HTML_ROWS`) captioned by the type,
    any UNSTABLE/LIMIT text above it."""
    rs = rows(d)
    warn = "".join(f"<p style='color:#b00'><b>{html.escape(a)}</b></p>" for a in alarms(d))
    body = "".join(f"<tr><td style='text-align:left'>{html.escape(n)}</td>"
                   f"<td style='text-align:left'>{html.escape(v)}</td></tr>"
                   for n, v in rs[:HTML_ROWS])
    more = f"<tr><td colspan='2'>… {len(rs) - HTML_ROWS} more rows: .report()</td></tr>" \
        if len(rs) > HTML_ROWS else ""
    return (f"{warn}<table><caption style='text-align:left'><b>{html.escape(kind)}</b>"
            f"</caption><tr><th>field</th><th>value</th></tr>{body}{more}</table>")


def _section(v: Any) -> bool:
    """A dictionary, or a list of dictionaries: a section of the text report."""
    return bool(v) and (isinstance(v, Mapping) or isinstance(v, list) and
                        all(isinstance(x, Mapping) for x in v))


def text_report(kind: str, d: Mapping) -> str:
    """Every field, one section per top-level dictionary (as lmfit's ``fit_report``)."""
    lines = [f"[[{kind}]]"] + [f"  ! {a}" for a in alarms(d)]
    top = {k: v for k, v in d.items() if is_quantity(v) or not _section(v)}
    lines += [f"    {n:<28s} {v}" for n, v in rows(top, 1, limit=REPORT_LIST)]
    for key, v in d.items():
        if isinstance(v, list) and _section(v):   # the cases of a benchmark, ...
            v = {str(i): x for i, x in enumerate(v)}
        if _section(v) and not is_quantity(v):
            lines.append(f"[[{key}]]")
            lines += [f"    {n:<28s} {t}" for n, t in rows(v, 99, limit=REPORT_LIST)]
    return "\n".join(lines)


class Display:
    """``to_dict()``, a short ``repr``, a notebook table (``_repr_html_``) and
    :meth:`report` text for a result that has ``summary()`` (the functions above).

    A dataclass subclass keeps this ``__repr__`` (its generated one would print every
    array): :meth:`__init_subclass__` puts it in the subclass before the decorator runs,
    and the decorator never replaces a method the class defines.
    """

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "__repr__" not in vars(cls):
            cls.__repr__ = Display.__repr__

    def summary(self) -> dict[str, Any]:  # pragma: no cover - every result defines it
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary of the result: :meth:`summary` with numpy values as Python
        ones, NaN and inf as None, complex as ``{"re", "im"}`` (:func:`hid.jsonsafe.jsonable`).

        Returns
        -------
        dict
            ``json.dumps(result.to_dict(), allow_nan=False)`` takes it.
        """
        from hid.jsonsafe import jsonable

        return jsonable(self.summary())

    def _shown(self) -> dict[str, Any]:
        from hid.jsonsafe import jsonable

        return jsonable(self.to_dict())

    def __repr__(self) -> str:
        try:
            return short_repr(type(self).__name__, self._shown())
        except Exception:  # noqa: BLE001 - a repr never raises (a half-built result)
            return f"<{type(self).__name__}>"

    def _repr_html_(self) -> str:
        return html_table(type(self).__name__, self._shown())

    def report(self) -> str:
        """The whole result as text, one line per value (``print(fit.report())``).

        Returns
        -------
        str
            Values with their standard deviations and units where the result has them.
        """
        return text_report(type(self).__name__, self._shown())
