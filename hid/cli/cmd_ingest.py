"""`hid ingest` (placeholder: being built)."""

from __future__ import annotations

import typer

from hid.cli.common import err

NAME = "ingest"
HELP = "Not built yet."
EPILOG = "Example: hid ingest --help"


def command() -> None:
    err("hid ingest: not built yet")
    raise typer.Exit(1)
