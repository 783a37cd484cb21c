"""`hid info` (placeholder: being built)."""

from __future__ import annotations

import typer

from hid.cli.common import err

NAME = "info"
HELP = "Not built yet."
EPILOG = "Example: hid info --help"


def command() -> None:
    err("hid info: not built yet")
    raise typer.Exit(1)
