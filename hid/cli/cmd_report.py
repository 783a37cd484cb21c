"""`hid report` (placeholder: being built)."""

from __future__ import annotations

import typer

from hid.cli.common import err

NAME = "report"
HELP = "Not built yet."
EPILOG = "Example: hid report --help"


def command() -> None:
    err("hid report: not built yet")
    raise typer.Exit(1)
