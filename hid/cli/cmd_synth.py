"""`hid synth` (placeholder: being built)."""

from __future__ import annotations

import typer

from hid.cli.common import err

NAME = "synth"
HELP = "Not built yet."
EPILOG = "Example: hid synth --help"


def command() -> None:
    err("hid synth: not built yet")
    raise typer.Exit(1)
