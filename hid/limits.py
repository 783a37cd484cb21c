"""Resource limits: refuse a request before allocating what it would need.

Every guard estimates samples, steps or bytes first and raises :class:`~hid.errors.HidError`
with the number asked for, the limit, and how to raise it (the CLI's ``--max-samples`` /
``--max-steps``, or :func:`raised` from Python). The defaults keep one run well inside a
few GB of memory.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator

from hid.errors import Fix, HidError

#: samples per synthesised or generated signal (50 M doubles = 400 MB per channel)
MAX_SAMPLES = 50_000_000
#: time steps of one simulation (each step keeps ~20 histories: 5 M steps = 800 MB)
MAX_STEPS = 5_000_000
#: a loop delay of more steps than this is not an actuator delay (tau / dt)
MAX_DELAY_STEPS = 100

_current = {"samples": MAX_SAMPLES, "steps": MAX_STEPS}


def limit(kind: str) -> int:
    """The limit in force for ``kind`` ('samples' or 'steps')."""
    return _current[kind]


@contextlib.contextmanager
def raised(samples: int | None = None, steps: int | None = None) -> Iterator[None]:
    """Use other limits inside the block (``--max-samples``, ``--max-steps``)."""
    old = dict(_current)
    if samples is not None:
        _current["samples"] = int(samples)
    if steps is not None:
        _current["steps"] = int(steps)
    try:
        yield
    finally:
        _current.update(old)


def check_count(kind: str, n: float, what: str) -> int:
    """Raise unless ``n`` (an estimate, maybe inf or NaN) is within the ``kind`` limit."""
    lim = _current[kind]
    if not math.isfinite(n) or n > lim:
        shown = "an unbounded number of" if not math.isfinite(n) else f"{n:.3g}"
        raise HidError(f"{what} needs {shown} {kind}, more than the limit {lim:.3g}; ask for "
                       "less, or raise the limit with ",
                       Fix(kind, "N", text="", command="hid.limits.raised", flag=f"--max-{kind}"))
    return int(n)
