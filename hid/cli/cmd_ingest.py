"""`hid ingest`: convert and validate recordings into one session MCAP."""

from __future__ import annotations

from pathlib import Path

import typer

from hid.cli import readopts
from hid.cli.common import check_output, handle_errors, print_json, progress_bar, warn
from hid.io.formats import names

NAME = "ingest"
HELP = (f"Read and validate recording files ({names()}) and write them into one session "
        "MCAP with provenance (input files with sha256, hid version, date). Columns or "
        "MATLAB variables the files do not name are given with --map, the sample rate of a "
        "file without time column with --fs. Non-uniform sampling is an error unless "
        "--resample is given.")
EPILOG = ("Example: hid ingest csv/*.csv -o session.mcap  (csv/ as written by the "
          "hid synth example; any mix of the formats works; a MATLAB file: hid ingest rig.mat "
          "-o rig.mcap --map Fe.Out.Acc[1]=acceleration:g --map time=Fe.t)")


@handle_errors
def command(
    files: list[Path] = typer.Argument(..., metavar="FILE", help="Recording files to ingest.",
                                       show_default=False),
    output: Path = typer.Option(..., "-o", "--output", help="Session MCAP file to write."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing output."),
    resample: bool = typer.Option(False, "--resample",
                                  help="Resample non-uniformly sampled time series onto a "
                                       "uniform grid (linear interpolation) instead of failing."),
    json_out: bool = typer.Option(False, "--json", help="Print the summary as JSON on stdout."),
    mapping: list[str] = readopts.map_option(),
    fs: float = readopts.fs_option(),
) -> None:
    """Convert recordings into a session MCAP."""
    from hid.datasets.ingest import ingest

    check_output(output, force, (".mcap",), "-o session.mcap", inputs=files)
    mp = readopts.mapping(mapping, fs)
    with progress_bar("ingesting") as update:
        result = ingest(files, output, force=force, resample=resample, progress=update,
                        mapping=mp)
    if json_out:
        print_json(result.summary())
    else:
        typer.echo(result.render_text())
    for p in result.problems:
        if "resampled" in p:
            warn(p, "note")
