"""`hid info`: what a recording file holds (recordings, channels, FRFs, problems)."""

from __future__ import annotations

from pathlib import Path

import typer

from hid.cli import readopts
from hid.cli.common import handle_errors, print_json, progress_bar, words
from hid.io.formats import names

NAME = "info"
HELP = ("Show what recording files hold: recordings (mode, stimulus, sample rate, duration, "
        "channels with role, unit, original unit, min/max), FRFs (roles, path, frequency "
        "range) and any problems found (clipping, assumed mode...). Reads "
        f"{names()} (a MATLAB file's variables are listed; roles via --map).")
EPILOG = ("Example: hid info hid/datasets/examples/example_session.mcap --json  (from the "
          "repository root: the bundled example session)")


@handle_errors
def command(
    files: list[Path] = typer.Argument(..., metavar="FILE", help="Recording files to describe.",
                                       show_default=False),
    json_out: bool = typer.Option(False, "--json", help="Print the summary as JSON on stdout."),
    mapping: list[str] = readopts.map_option(),
    fs: float = readopts.fs_option(),
) -> None:
    """Describe recording files."""
    from hid.datasets.info import info

    mp = readopts.mapping(mapping, fs)
    with progress_bar("reading") as update:
        result = info(files, progress=update, mapping=mp)
    if json_out:
        print_json(result.summary())
    else:
        typer.echo(result.render_text(words))
