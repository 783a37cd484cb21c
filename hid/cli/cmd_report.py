"""`hid report`: one HTML or PDF report from parameter, design, run and data files."""

from __future__ import annotations

from pathlib import Path

import typer

from hid.cli import readopts
from hid.cli.common import handle_errors

NAME = "report"
HELP = ("Write one self-contained HTML page or PDF (by the output's suffix) from any of "
        "params.toml, design.toml, run.mcap and data files. The data a parameter file was "
        "fitted from are found through its provenance and re-read (a changed sha256 is "
        "flagged); model curves are recomputed from the file's values, never refitted.")
EPILOG = ("Example: hid report params.toml design.toml run.mcap -o report.html; a data "
          "file in its own column names: hid report rig.csv --map V1=stimulus:V --map "
          "V2=displacement:mm --fs 1000 -o report.html")


@handle_errors
def command(
    inputs: list[Path] = typer.Argument(..., metavar="INPUT", show_default=False,
                                        help="params.toml, design.toml, run.mcap or data files."),
    output: Path = typer.Option(..., "-o", "--output",
                                help="report.html or report.pdf to write."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing output."),
    mapping: list[str] = readopts.map_option(),
    fs: float = readopts.fs_option(),
) -> None:
    """Write a report."""
    from hid.cli.common import progress_bar
    from hid.io.fileio import check_not_input
    from hid.reports.report import report

    check_not_input(output, inputs)
    with progress_bar("hid report") as update:   # a rich bar on a terminal, lines when piped
        path = report(inputs, output, force=force, progress=update,
                      mapping=list(mapping) if mapping else None, fs=fs)
    typer.echo(str(path))
