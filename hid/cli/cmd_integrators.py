"""`hid integrators` (placeholder: being built)."""

from __future__ import annotations

import typer

from hid.cli.common import err

NAME = "integrators"
HELP = "Not built yet."
EPILOG = "Example: hid integrators --help"


def command() -> None:
    err("hid integrators: not built yet")
    raise typer.Exit(1)
