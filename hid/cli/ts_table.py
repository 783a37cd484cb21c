"""`hid fit`'s table for loudspeaker-style data: a Thiele–Small data sheet.

The rows and unit conversions come from :mod:`hid.identification.domain_view`; this
module only prints them.
"""

from __future__ import annotations

import typer

from hid.cli.common import words


def _num(x: float | None, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def print_loudspeaker(result, units: str = "lab") -> None:
    """Thiele–Small rows, the coil and suspension model's other parameters, what was
    not measured (once), then the remaining verdicts and notes."""
    from hid.identification.domain_view import (
        model_rows,
        not_measured,
        other_explanations,
        ts_rows,
    )

    ts = result.thiele_small
    typer.echo(f"{'Thiele-Small':<12}{'value':>14}{'std':>12}  {'unit':<8}{'classical':>12}")
    for r in ts_rows(ts, units):
        typer.echo(f"{r.name:<12}{r.value:>14.6g}{_num(r.std, '.3g'):>12}  {r.unit:<8}"
                   f"{_num(r.classic, '.6g'):>12}")
    rows = model_rows(result.params, units)
    if rows:
        typer.echo(f"model: {ts.model}" if ts.model else "model:")
        for r in rows:
            typer.echo(f"  {r.name:<10}{r.value:>14.6g}{_num(r.std, '.3g'):>12}  {r.unit}")
    missing = not_measured(result.params)
    if missing:
        typer.echo("not measured: " + "; ".join(missing))
    for line in other_explanations(result):
        typer.echo(f"identifiability: {words(line)}")
    if ts.model:
        typer.echo("thiele-small: classical = IEC 60268-5 / Small reading of the same curve")
    for note in ts.notes:
        typer.echo(f"thiele-small: {words(note)}")
