"""`hid integrators`: spectral radius, numerical damping, period elongation vs Omega."""

from __future__ import annotations

from pathlib import Path

import typer

from hid.cli.common import check_output, err, handle_errors, parse_range, print_json

#: more Omega values than this cannot be told apart on a plot or in a table
MAX_POINTS = 10_000

NAME = "integrators"
HELP = ("Amplification-matrix properties of every integrator (spectral radius, numerical "
        "damping, period elongation) versus Omega = omega h, including the RK4 of the "
        "transfer-system path.")
EPILOG = "Example: hid integrators --omega-h 0.01:3 --json"


@handle_errors
def command(
    omega_h: str = typer.Option("0.01:3", "--omega-h", help="Range LO:HI of Omega = omega h."),
    points: int = typer.Option(40, "--points", help="Number of (log-spaced) Omega values."),
    names: str = typer.Option(None, "--names", help="Comma-separated integrators (default all)."),
    zeta: float = typer.Option(0.0, "--zeta", help="Structural damping ratio of the SDOF."),
    output: Path = typer.Option(None, "-o", "--output", help="Also write the plot "
                                "(.png, .svg or .pdf)."),
    json_out: bool = typer.Option(False, "--json", help="Print the data as JSON."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing plot."),
) -> None:
    import numpy as np

    from hid.errors import HidError
    from hid.simulation.amplification import integrator_properties

    lo, hi = parse_range(omega_h, "--omega-h")
    if lo <= 0:
        raise HidError(f"--omega-h '{omega_h}' must be positive (for example 0.01:3)")
    if not 2 <= points <= MAX_POINTS:
        raise HidError(f"--points {points}: give at least 2 and at most {MAX_POINTS} Omega "
                       "values (for example 40)")
    if not 0.0 <= zeta < 1.0:
        raise HidError(f"--zeta {zeta:g}: the damping ratio must be in [0, 1) (for example "
                       "0.02)")
    if output is not None:
        check_output(output, force, (".png", ".svg", ".pdf"), "-o integrators.png")
    W = np.geomspace(lo, hi, points)
    sel = [n.strip() for n in names.split(",")] if names else None
    props = integrator_properties(sel, W, zeta)
    if output is not None:
        _plot(props, output, force)
    if json_out:
        print_json({"omega_h": W.tolist(), "zeta": zeta,
                    "integrators": {p.name: p.summary() for p in props}})
        return
    pick = [i for i in (0, len(W) // 2, len(W) - 1)]
    typer.echo(f"{'integrator':24s} {'stable up to':>13s}  " + "  ".join(
        f"rho/zeta/PE @ {W[i]:.3g}" for i in pick))
    for p in props:
        lim = p.limit
        cells = "  ".join(f"{p.spectral_radius[i]:.4f}/{_f(p.numerical_damping[i])}/"
                          f"{_f(p.period_elongation[i])}" for i in pick)
        typer.echo(f"{p.name:24s} {('any' if lim is None else f'{lim:.4g}'):>13s}  {cells}")


def _f(v: float) -> str:
    import math

    return "nan" if not math.isfinite(v) else f"{v:.4f}"


def _plot(props, output: Path, force: bool) -> None:
    from hid.reports.integrators import plot_integrators

    plot_integrators(props, output, force=force)
    err(f"wrote {output}")
