"""`hid demo`: the whole pipeline on the bundled example, ending in one HTML + PDF report."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from hid import interrupt
from hid.cli.common import (
    EXIT_INTERNAL,
    err,
    handle_errors,
    interrupted_line,
    print_json,
    warn,
)

NAME = "demo"
HELP = ("Ingest the bundled example session, fit it, design the controller for the bundled "
        "specimen, simulate the hybrid test under El Centro 1940, and write one combined "
        "report.html and report.pdf into DIR (with session.mcap, params.toml, design.toml "
        "and run.mcap). Prints the report paths on stdout; progress goes to stderr.")
EPILOG = "Example: hid demo -o hid-demo"


def _stamps(folder: Path) -> dict[str, tuple[int, int]]:
    """The demo's files in ``folder`` with (mtime_ns, size), to tell what a run changed."""
    from hid.pipeline import FILES

    out = {}
    for name in FILES.values():
        p = Path(folder) / name
        if p.is_file():
            st = p.stat()
            out[name] = (st.st_mtime_ns, st.st_size)
    return out


@handle_errors
def command(
    output: Path = typer.Option(Path("hid-demo"), "-o", "--output", metavar="DIR",
                                help="Folder to write the demo's files into."),
    force: bool = typer.Option(False, "--force", help="Overwrite the demo's files in DIR."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress lines on stderr."),
    json_out: bool = typer.Option(False, "--json", help="Print the summary as JSON on stdout."),
) -> None:
    """Run the whole pipeline on the bundled example."""
    from hid.cli.common import progress_bar
    from hid.pipeline import demo

    before = _stamps(output)
    try:
        # a rich bar on a terminal, a 'progress:' line per step when piped
        with progress_bar("hid demo", enabled=not quiet) as update:
            result = demo(output, force=force, progress=update)
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: say what is left
        left = sorted(n for n, st in _stamps(output).items() if before.get(n) != st)
        what = (f"left {', '.join(left)} in {output} (a rerun needs --force to replace them)"
                if left else "nothing was written")
        err(interrupted_line(exc, what))
        raise typer.Exit(interrupt.exit_code(exc)) from None
    if json_out:
        print_json(result.summary())
    else:
        for key in ("html", "pdf"):
            if result.files[key].exists():
                typer.echo(str(result.files[key]))
    for step, why in result.skipped.items():
        warn(f"{step} was skipped: " + why)
    if result.skipped:  # the report (if written) says what is missing; not a full success
        raise typer.Exit(EXIT_INTERNAL)
    if not quiet:
        total = sum(result.timings.values())
        err(f"hid demo: finished in {total:.1f} s; open {result.html}")
    sys.stdout.flush()
