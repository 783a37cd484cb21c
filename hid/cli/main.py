"""The ``hid`` command line: one module per command, each a thin call into the library.

Command modules import numpy, scipy and the rest inside their bodies, so ``hid --help``
stays instant.
"""

from __future__ import annotations

import typer

from hid.cli import (
    cmd_benchmark,
    cmd_demo,
    cmd_design,
    cmd_fit,
    cmd_info,
    cmd_ingest,
    cmd_integrators,
    cmd_report,
    cmd_simulate,
    cmd_synth,
)
from hid.version import __version__

app = typer.Typer(
    name="hid",
    help="From actuator recordings to a safe, accurate hybrid test: ingest, fit, design, "
    "simulate, report.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"hid {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    """hid: hybrid-testing actuator identification, design, simulation and reports."""


for _mod in (cmd_info, cmd_ingest, cmd_synth, cmd_fit, cmd_design, cmd_simulate,
             cmd_integrators, cmd_report, cmd_demo, cmd_benchmark):
    app.command(name=_mod.NAME, help=_mod.HELP, epilog=_mod.EPILOG)(_mod.command)
