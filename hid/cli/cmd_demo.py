"""`hid demo` (placeholder: being built)."""

from __future__ import annotations

import typer

from hid.cli.common import err

NAME = "demo"
HELP = "Not built yet."
EPILOG = "Example: hid demo --help"


def command() -> None:
    err("hid demo: not built yet")
    raise typer.Exit(1)
