"""`hid design` (placeholder: being built)."""

from __future__ import annotations

import typer

from hid.cli.common import err

NAME = "design"
HELP = "Not built yet."
EPILOG = "Example: hid design --help"


def command() -> None:
    err("hid design: not built yet")
    raise typer.Exit(1)
