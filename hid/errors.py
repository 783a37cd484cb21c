"""The hid exception hierarchy.

Every error a user can cause derives from :class:`HidError` and from the builtin
exception it resembles, so ``except ValueError`` keeps working. Messages say what was
received, what is allowed, and where (file, line, channel, key); the CLI prints the
message as one line on stderr and exits with code 2.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

#: command name -> its flag map (argument -> flag, or ``--set KEY=`` for a plan field);
#: each CLI command that words arguments its own way registers here, so advice that names
#: an argument of *another* command (``Fix(..., command="simulate")``) uses that
#: command's flags
COMMAND_FLAGS: dict[str, Callable[[], dict[str, str]]] = {}


@dataclass(frozen=True)
class Fix:
    """One way to fix a problem: set a Python argument (the CLI words it as its flag).

    ``Fix("known", "{'K_d': VALUE}", "K_d=VALUE", "give it with")`` reads
    ``give it with known={'K_d': VALUE}`` from Python and
    ``give it with --known K_d=VALUE`` on the command line. A value ``"True"`` is the bare
    flag (``--force``), ``"False"`` the negative one (``--no-converters``). With
    ``command="design"`` the argument belongs to another call: ``design(stiffness=K)``
    from Python, ``hid design --stiffness K`` on the command line. ``sep=""`` writes a
    subscript: ``Fix("known", "['R']", "R", "", sep="")`` is ``known['R']``, ``--known R``.
    A field of an option object is named by its path, ``Fix("gains.k_i", "K_I")``, and
    worded as the flag of the field's name (``--k-i``) unless ``flags`` says otherwise.
    ``items=("A", "B")`` are several values of a repeatable flag: ``--map A --map B``, or
    ``--set KEY=A,B`` for a plan field.
    ``flag`` names a flag of the command being run that sets what ``command`` sets from
    Python: ``Fix("steps", "N", command="hid.limits.raised", flag="--max-steps")``. A
    command whose ``flags`` map an argument (or such a flag) to ``--set KEY=`` words it
    as that plan field: ``--set structure.dt=1e-3`` (``hid simulate``).
    """

    argument: str          #: the Python argument, e.g. ``known``
    value: str = ""        #: an example value as Python writes it
    flag_value: str = ""   #: the same as the flag's value (default: ``value``)
    text: str = "give"     #: the words before the argument ("" for none)
    command: str = ""      #: the function (and CLI command) the argument belongs to
    sep: str = "="         #: between argument and value in Python (``""``: ``known['R']``)
    flag: str = ""         #: the flag of the command being run, where it is not the argument
    items: tuple = ()      #: several values of a repeatable flag (``--map A --map B``)

    def python(self) -> str:
        call = f"{self.argument}{self.sep}{self.value}" if self.value else self.argument
        if self.command:
            call = f"{self.command}({call})"
        return _join(self.text, call)

    def cli(self, flags: dict[str, str] | None = None) -> str:
        # an option object's field (``gains.k_i``) is set by the flag of the field's name
        flags = flags or {}
        if self.command in COMMAND_FLAGS and not self.flag:    # another command's words
            flags = COMMAND_FLAGS[self.command]()
        mapped = flags.get(self.argument)
        if self.command and mapped and mapped.endswith("=") \
                and self.command not in COMMAND_FLAGS:          # not another command's
            mapped = None
        flag = flags.get(self.flag, self.flag) or mapped or \
            "--" + self.argument.rpartition(".")[2].replace("_", "-")
        value = self.flag_value
        if self.items:   # a repeated flag, or one plan field of comma-separated items
            value = ",".join(self.items) if flag.endswith("=") else \
                f" {flag} ".join(self.items)
        if flag.endswith("="):   # a field of a plan file, set as --set KEY=VALUE
            value = value or self.value
            value = value.lower() if value in ("True", "False") else value
            call = flag + value if value else flag[:-1]
            if self.command and not self.flag:
                call = f"hid {self.command} ... {call}"
            return _join(self.text, call)
        if not value and self.value in ("True", "False"):  # a switch is the bare flag
            flag = flag if self.value == "True" else "--no-" + flag.removeprefix("--")
        elif not value:
            value = self.value
        call = _join(flag, value)
        other = self.command and not self.flag   # an argument of another command
        return _join(self.text, f"hid {self.command} {call}" if other else call)


def _join(*words: str) -> str:
    return " ".join(w for w in words if w)


def _python(part: object) -> str:
    return part.python() if isinstance(part, Fix) else str(part)


def _cli(part: object, flags: dict[str, str] | None) -> str:
    if isinstance(part, Fix):
        return part.cli(flags)
    if isinstance(part, Advice | HidError):
        return part.cli_message(flags)
    return str(part)


def _words(parts: tuple, fixes: tuple[Fix, ...], word) -> str:
    what = "".join(word(p) for p in parts)
    hints = [word(f) for f in fixes]
    return what + ("; " + " or ".join(hints) if hints else "")


class Advice(str):
    """A warning, problem or note that names the argument which would help.

    A ``str`` (results keep their warnings as lists of strings) whose text names the
    Python argument; :meth:`cli_message` words it with the command-line flag instead,
    as :class:`HidError` does for errors. Joining it with ``+`` keeps both wordings.

    Parameters
    ----------
    *parts : str, Fix, Advice or HidError
        The message, in pieces: text (an error keeps its two wordings too), and
        :class:`Fix` objects written inline where they stand
        (``Advice("give the mass (", Fix("known", "{'m': 2.3}", "m=2.3", ""), ")")``).
    fix : Fix, optional
        One fix appended after the message (``"...; give band=(LO, HI)"``).
    fixes : sequence of Fix, optional
        Further alternative fixes, appended after ``fix`` and joined with "or".
    """

    parts: tuple
    fixes: tuple[Fix, ...]

    def __new__(cls, *parts: object, fix: Fix | None = None,
                fixes: tuple[Fix, ...] | list[Fix] = ()) -> Advice:
        all_fixes = ((fix,) if fix else ()) + tuple(fixes)
        self = super().__new__(cls, _words(parts, all_fixes, _python))
        self.parts, self.fixes = parts, all_fixes
        return self

    def cli_message(self, flags: dict[str, str] | None = None) -> str:
        """The message with each argument worded as its flag (``flags``: argument -> flag
        where the flag is not ``--`` + the argument with dashes)."""
        return _words(self.parts, self.fixes, lambda p: _cli(p, flags))

    def __add__(self, other: object) -> Advice:
        if not isinstance(other, str):
            return NotImplemented
        return Advice(self, other)

    def __radd__(self, other: object) -> Advice:
        if not isinstance(other, str):
            return NotImplemented
        return Advice(other, self)


def joined(sep: str, items: list) -> Advice:
    """``sep.join(items)`` that keeps each :class:`Advice`'s two wordings."""
    return Advice(*[part for i, item in enumerate(items)
                    for part in ((sep, item) if i else (item,))])


def cli_words(message: object, flags: dict[str, str] | None = None) -> str:
    """``message`` as the command line words it: an :class:`Advice` or :class:`HidError`
    with flags, anything else as ``str()``."""
    if isinstance(message, Advice | HidError):
        return message.cli_message(flags)
    return str(message)


#: the flags of the command being run (None outside hid's command line)
_CLI_FLAGS: ContextVar[dict[str, str] | None] = ContextVar("hid_cli_flags", default=None)


@contextmanager
def cli_wording(flags: dict[str, str]) -> Iterator[None]:
    """Inside the block, :func:`worded` words messages with flags: every command of hid's
    command line runs in it, so what it writes (files, reports, JSON) names flags.

    Parameters
    ----------
    flags : dict of str to str
        Python argument -> flag, where the flag is not ``--`` + the argument.
    """
    token = _CLI_FLAGS.set(dict(flags))
    try:
        yield
    finally:
        _CLI_FLAGS.reset(token)


def worded(message: object) -> str:
    """``message`` as its reader needs it: with flags inside :func:`cli_wording` (a
    command of hid's command line), with Python arguments otherwise.

    Parameters
    ----------
    message : object
        A message; an :class:`Advice` or :class:`HidError` carries both wordings.

    Returns
    -------
    str
        The message as plain text.
    """
    flags = _CLI_FLAGS.get()
    return str(message) if flags is None else cli_words(message, flags)


class HidError(Exception):
    """Base class of every error hid raises on purpose.

    ``HidError(what, fix=Fix(...))`` (or ``fixes=[...]``) keeps what is wrong apart
    from the argument that would fix it: ``str(exc)`` names the Python argument,
    :meth:`cli_message` the command-line flag.

    Parameters
    ----------
    *args : object
        What is wrong, as for :class:`Exception` (usually one message string); several
        pieces (text, :class:`Fix` written inline, :class:`Advice`) are joined.
    fix : Fix, optional
        The one argument that would fix the error; None when no argument would.
    fixes : sequence of Fix, optional
        Further alternative fixes, appended after ``fix`` and joined with "or".

    Notes
    -----
    The subclasses below take the same arguments.
    """

    def __init__(self, *args: object, fix: Fix | None = None,
                 fixes: tuple[Fix, ...] | list[Fix] = ()) -> None:
        super().__init__(*args)
        self.fixes: tuple[Fix, ...] = ((fix,) if fix else ()) + tuple(fixes)

    def _pieces(self) -> tuple:
        # several pieces are one message, joined (never Exception's tuple repr)
        if len(self.args) > 1 or any(isinstance(a, Fix | Advice) for a in self.args):
            return self.args
        return (super().__str__(),)

    def __str__(self) -> str:
        return _words(self._pieces(), self.fixes, _python)

    def cli_message(self, flags: dict[str, str] | None = None) -> str:
        """The message with each fix worded as a flag (``flags``: argument -> flag where
        the flag is not ``--`` + the argument with dashes)."""
        return _words(self._pieces(), self.fixes, lambda p: _cli(p, flags))


class DataFormatError(HidError, ValueError):
    """An input file is malformed: empty, non-numeric, non-uniform, corrupted..."""


class UnitError(DataFormatError):
    """A unit is not recognised or does not fit the channel's quantity."""


class MissingChannelError(DataFormatError):
    """A recording lacks a channel that the requested analysis needs."""


class SchemaError(HidError, ValueError):
    """A parameter, design or structure file does not follow its schema."""


class ConvergenceError(HidError, RuntimeError):
    """An estimator did not converge."""


class IdentifiabilityError(HidError, ValueError):
    """The supplied measurements cannot determine the requested parameters."""


class DesignError(HidError, ValueError):
    """A design request is impossible (no stable gain, missing parameter...)."""


class SimulationError(HidError, RuntimeError):
    """A simulation could not run or diverged."""


class SchedulerError(HidError, ConnectionError):
    """A Dask scheduler could not be reached, or its workers failed a batch."""


class OutputExistsError(HidError, FileExistsError):
    """An output file exists and ``force`` was not given."""


class HidNote(UserWarning):
    """Something hid did on the user's behalf that they should know (a Latin-1 file read,
    a decimal comma understood...); the CLI prints it as one ``note:`` line on stderr."""
