"""`hid info`: what a recording file holds (recordings, channels, FRFs, problems)."""

from __future__ import annotations

from pathlib import Path

import typer

from hid.cli.common import handle_errors, print_json, progress_bar, words

NAME = "info"
HELP = ("Show what recording files hold: recordings (mode, stimulus, sample rate, duration, "
        "channels with role, unit, original unit, min/max), FRFs (roles, path, frequency "
        "range) and any problems found (clipping, assumed mode...). Reads CSV, ZMA, TDMS, "
        "LVM, UFF 58, MCAP and MATLAB .mat (v5, v7.3: variables listed; roles via --map).")
EPILOG = ("Example: hid info hid/datasets/examples/example_session.mcap --json  (from the "
          "repository root: the bundled example session)")


@handle_errors
def command(
    files: list[Path] = typer.Argument(..., metavar="FILE", help="Recording files to describe.",
                                       show_default=False),
    json_out: bool = typer.Option(False, "--json", help="Print the summary as JSON on stdout."),
    mapping: list[str] = typer.Option(
        None, "--map", help="MATLAB .mat files: VAR=ROLE:UNIT (e.g. Fe.Out.Acc[1]="
        "acceleration:m/s^2), time=VAR, fs=HZ, mode=..., or a TOML mapping file."),
) -> None:
    """Describe recording files."""
    from hid.datasets.info import info

    mp = None
    if mapping:
        from hid.io.mat_io import parse_map

        mp = parse_map(mapping)
    with progress_bar("reading") as update:
        result = info(files, progress=update, mapping=mp)
    if json_out:
        print_json(result.summary())
    else:
        typer.echo(result.render_text(words))
