"""Shared CLI plumbing: error handling, JSON output, progress bars, option types.

Library code never imports this module (nor typer) and never exits the process.
"""

from __future__ import annotations

import functools
import json
import math
import os
import re
import sys
import warnings
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import typer

from hid import interrupt
from hid.errors import HidError, HidNote, cli_wording, cli_words
from hid.io.fileio import check_output  # noqa: F401 - the commands import it from here

EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 1


def err(msg: str) -> None:
    """One line on stderr."""
    typer.echo(msg, err=True)


def handle_errors(func: Callable | None = None, *,
                  flags: Callable[[], dict[str, str]] | None = None) -> Callable:
    """Turn hid errors into one stderr line and exit code 2, never a traceback.

    Set HID_DEBUG=1 to see the traceback of an unexpected error. ``flags()`` (argument ->
    flag, called when the command runs, so ``--help`` stays light) words the messages for
    a command whose flags differ from :data:`FLAGS` (``@handle_errors(flags=...)``).
    """
    if func is None:
        return functools.partial(handle_errors, flags=flags)

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        words_as = FLAGS if flags is None else flags()
        previous = interrupt.install()
        try:
            with warnings.catch_warnings(), cli_wording(words_as):
                warnings.simplefilter("always", HidNote)
                warnings.showwarning = functools.partial(_show_note, warnings.showwarning)
                return func(*args, **kwargs)
        except typer.Exit:
            raise
        except HidError as exc:
            err(f"error: {_one_line(exc.cli_message(words_as))}")
            raise typer.Exit(EXIT_BAD_INPUT) from None
        except BrokenPipeError:
            _quiet_stdout()
            raise typer.Exit(0) from None
        except (FileNotFoundError, IsADirectoryError, NotADirectoryError, FileExistsError,
                PermissionError) as exc:
            name = getattr(exc, "filename", "") or ""
            err(f"error: {name}: {exc.strerror or exc}; check the path")
            raise typer.Exit(EXIT_BAD_INPUT) from None
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM (interrupt.Terminated)
            err(interrupted_line(exc))
            raise typer.Exit(interrupt.exit_code(exc)) from None
        except MemoryError:
            err("error: out of memory; ask for fewer samples or steps (a shorter run, a "
                "lower rate or a larger step)")
            raise typer.Exit(EXIT_BAD_INPUT) from None
        except OSError as exc:  # disk full, read-only folder, I/O error: name the file
            name = getattr(exc, "filename", "") or ""
            where = f"{name}: " if name else ""
            err(f"error: {where}{exc.strerror or _one_line(exc)}; free some space, check "
                "the folder's permissions or write somewhere else")
            raise typer.Exit(EXIT_BAD_INPUT) from None
        except Exception as exc:  # noqa: BLE001 - last line of defence for the CLI
            if os.environ.get("HID_DEBUG"):
                raise
            err(f"internal error: {type(exc).__name__}: {_one_line(exc)} "
                "(set HID_DEBUG=1 for the traceback and please report it)")
            raise typer.Exit(EXIT_INTERNAL) from None
        finally:
            interrupt.restore(previous)

    return wrapper


def words(message: object) -> str:
    """A library message (warning, problem, note, error) in the command line's words: each
    Python argument it names (an :class:`hid.errors.Advice` or HidError fix) as its flag."""
    from hid.errors import _CLI_FLAGS

    return cli_words(message, _CLI_FLAGS.get() or FLAGS)   # the running command's flags


def warn(message: object, kind: str = "warning") -> None:
    """Print a library warning, problem or note as one ``kind: ...`` line on stderr, in
    :func:`words` (``kind=""``: the message alone, e.g. an ``UNSTABLE:`` line)."""
    text = words(message)
    err(f"{kind}: {text}" if kind else text)


def _show_note(default: Callable, message, category, *args: Any, **kwargs: Any) -> None:
    """A HidNote as one ``note:`` line; other warnings as Python shows them."""
    if issubclass(category, HidNote):
        text = message.args[0] if isinstance(message, Warning) and message.args else message
        warn(" ".join(words(text).split()), "note")
    else:
        default(message, category, *args, **kwargs)


def interrupted_line(exc: BaseException, what: str = "nothing was written") -> str:
    """The one line an interrupted command prints (Ctrl-C or SIGTERM)."""
    head = "terminated (SIGTERM)" if interrupt.is_sigterm(exc) else "interrupted"
    return f"{head}; {what}"


def _quiet_stdout() -> None:
    """After a closed pipe (``hid ... | head``): send what is left of stdout nowhere."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # pragma: no cover - stdout without a file descriptor
        pass


def check_output_dir(path: Path | None, option: str, inputs: Iterable = (),
                     force: bool = False, outputs: Iterable = ()) -> None:
    """An output folder (``--csv DIR``) must not be an existing file nor hold an input, and
    an existing one holding files hid did not write needs ``--force`` (``outputs``: the
    run's other outputs, which may lie in it)."""
    from hid.io.fileio import check_dir_free, check_dir_not_input

    if path is None:
        return
    if Path(path).exists() and not Path(path).is_dir():
        raise HidError(f"{option} {path}: is a file, not a folder; give a folder for the "
                       "CSV files")
    check_dir_not_input(path, inputs, option)
    check_dir_free(path, force, outputs, option)


#: Python arguments whose flag is not ``--`` + the argument with dashes
FLAGS = {"params_in": "--params", "mapping": "--map", "output": "-o", "csv_dir": "--csv",
         "transfer": "--transfer-system", "noise.x": "--noise-x", "noise.F": "--noise-f",
         "actuator.kind": "--actuator", "transfer.system": "--transfer-system"}
_NP_REPR = re.compile(r"np\.(?:float|int|uint|complex|bool_?)\d*\(([^()]*)\)")


def _one_line(exc: BaseException | str) -> str:
    """The message on one line, numpy scalar reprs (``np.float64(0.96)``) as plain numbers."""
    text = _NP_REPR.sub(r"\1", str(exc))
    return " ".join(text.split()) or type(exc).__name__


def print_json(obj: Any) -> None:
    """Print a result summary as JSON on stdout (NaN/inf become null)."""
    from hid.jsonsafe import jsonable

    sys.stdout.write(json.dumps(jsonable(obj, words), indent=2) + "\n")


@contextmanager
def progress_bar(description: str, enabled: bool = True) -> Iterator[Callable[..., None]]:
    """A progress bar on stderr; yields ``update(fraction, text="")`` with fraction in
    [0, 1] and ``text`` what is being done (shown beside the bar).

    Not on a terminal (a log, CI), a plain ``progress:`` line is printed when ``text``
    changes and otherwise at most every :data:`PROGRESS_EVERY_S` seconds, so a long run
    shows it is alive without flooding; none in the first :data:`PROGRESS_QUIET_S`
    seconds, so a quick command's error stays one line.
    """
    if not enabled:
        yield lambda fraction, *a: interrupt.check()
        return
    if not sys.stderr.isatty():
        yield _plain_progress(description)
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn(
            "{task.percentage:>3.0f}%"), TimeElapsedColumn(),
            console=Console(stderr=True), transient=True) as prog:
        task = prog.add_task(description, total=1.0)
        def update(fraction: float, text: Any = "", *a: Any) -> None:
            interrupt.check()
            shown = f"{description}: {text}" if isinstance(text, str) and text else description
            prog.update(task, completed=min(max(fraction, 0.0), 1.0), description=shown)
        yield update


@contextmanager
def partial_on_interrupt(json_out: bool, text: Callable[[Any], str]) -> Iterator[None]:
    """A Monte-Carlo batch stopped by Ctrl-C or SIGTERM (its workers already stopped):
    print the result over the draws that finished, labelled PARTIAL (JSON on stdout with
    ``--json``), then let the interrupt end the command (exit 130 or 143, nothing written)."""
    from hid.engine import Interrupted

    try:
        yield
    except Interrupted as stop:
        if stop.partial is not None:
            if json_out:
                print_json(stop.partial.summary())
            else:
                err(text(stop.partial))
        raise


#: seconds between two plain progress lines when stderr is not a terminal
PROGRESS_EVERY_S = 10.0
#: no plain progress line in a command's first seconds: a quick command (an answer, or a
#: one-line error) prints nothing else
PROGRESS_QUIET_S = 2.0


def _plain_progress(description: str) -> Callable[..., None]:
    import time

    t0 = time.monotonic()
    last = [t0, ""]

    def update(fraction: float, text: Any = "", *a: Any) -> None:
        interrupt.check()
        now = time.monotonic()
        text = _step(text)
        if now - t0 < PROGRESS_QUIET_S:
            return
        if (text != last[1] or now - last[0] >= PROGRESS_EVERY_S) and 0.0 <= fraction < 1.0:
            last[:] = [now, text]
            err(f"progress: {description} {100 * fraction:3.0f}% ({now - t0:.0f} s)"
                + (f" {text}" if text else ""))
    return update


def _step(text: Any) -> str:
    """The step a progress text names, without a running count such as '(3/28)' (a new
    step gets a line when piped; a count that moves on does not)."""
    import re

    return re.sub(r"\s*\(\d+/\d+\)$", "", text) if isinstance(text, str) else ""


def parse_assignments(items: list[str] | None, what: str) -> dict[str, str]:
    """Parse ``NAME=VALUE`` options into a dict; a malformed item is a HidError."""
    out: dict[str, str] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise HidError(f"{what} '{item}' is not NAME=VALUE (for example R=3.58)")
        out[name.strip()] = value.strip()
    return out


def parse_range(text: str, what: str, positive: bool = False) -> tuple[float, float]:
    """Parse ``LO:HI`` into finite floats, LO < HI (and 0 < LO if ``positive``)."""
    lo, sep, hi = text.partition(":")
    try:
        a, b = float(lo), float(hi)
    except ValueError:
        raise HidError(f"{what} '{text}' is not LO:HI (for example 0.5:40)") from None
    if positive and not (math.isfinite(a) and math.isfinite(b)):
        raise HidError(f"{what} '{text}' needs finite numbers LO:HI (for example 0.5:40)")
    if not sep or not a < b:
        raise HidError(f"{what} '{text}' needs LO < HI (for example 0.5:40)")
    if positive and a <= 0:
        raise HidError(f"{what} '{text}' needs 0 < LO < HI (for example 0.5:40)")
    return a, b


def check_number(value: float | None, option: str, lo: float | None = None,
                 hi: float | None = None, lo_open: bool = False, example: str = "") -> None:
    """A numeric option must be finite and in range; ``None`` (not given) passes."""
    if value is None:
        return
    eg = f" (for example {option} {example})" if example else ""
    if not math.isfinite(value):
        raise HidError(f"{option} {value}: not a finite number; give a number{eg}")
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise HidError(f"{option} {value:g}: must be {'>' if lo_open else '>='} {lo:g}{eg}")
    if hi is not None and value > hi:
        raise HidError(f"{option} {value:g}: must be <= {hi:g}{eg}")
