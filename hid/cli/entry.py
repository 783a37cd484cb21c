"""The process's entry point (``hid`` and ``python -m hid``): signals first, then the rest.

:func:`hid.interrupt.install` runs before typer, the commands or numpy are imported, so
Ctrl-C and SIGTERM are honoured from the first instruction to the last, even in a process
that inherited SIGINT ignored (a background job of a script). Inside a command,
:func:`hid.cli.common.handle_errors` prints the one line; an interrupt that comes before
or after it (while the command line is imported or parsed) is reported here, alike.
"""

from __future__ import annotations

import os
import sys

from hid import interrupt

#: BLAS thread pools pinned to one thread unless the user set them: every matrix a command
#: factorises is small (a 12-column Jacobian, loops of tens of states), and on a busy
#: machine OpenBLAS's pool turned a 1500 x 12 SVD of the fit from 1 ms into 0.3 s
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def main() -> None:
    """Run the command line with hid's signal handling."""
    interrupt.install()
    for name in BLAS_THREAD_VARIABLES:    # before numpy is imported, so that BLAS reads them
        os.environ.setdefault(name, "1")
    try:
        from hid.cli.main import app

        app()
    except KeyboardInterrupt as exc:  # while the command line itself was being imported
        _report(interrupt.exit_code(exc))
    except SystemExit:
        signum = interrupt.pending()  # still set: no command reported it (typer's 130)
        if signum is not None:
            _report(interrupt.EXIT_CODES[signum])
        raise


def _report(code: int) -> None:
    head = "terminated (SIGTERM)" if code == 143 else "interrupted"
    try:
        sys.stderr.write(f"{head}; nothing was written\n")
        sys.stderr.flush()
    except (OSError, ValueError):  # pragma: no cover - stderr already closed
        pass
    raise SystemExit(code)
