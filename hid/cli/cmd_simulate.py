"""`hid simulate` (placeholder: being built)."""

from __future__ import annotations

import typer

from hid.cli.common import err

NAME = "simulate"
HELP = "Not built yet."
EPILOG = "Example: hid simulate --help"


def command() -> None:
    err("hid simulate: not built yet")
    raise typer.Exit(1)
