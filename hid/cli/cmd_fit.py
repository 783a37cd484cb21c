"""`hid fit` (placeholder: being built)."""

from __future__ import annotations

import typer

from hid.cli.common import err

NAME = "fit"
HELP = "Not built yet."
EPILOG = "Example: hid fit --help"


def command() -> None:
    err("hid fit: not built yet")
    raise typer.Exit(1)
