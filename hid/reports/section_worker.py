"""Report sections built and drawn in forked processes while the next steps compute.

Building a section (its tables, and its figures as matplotlib objects) and drawing its
figures both happen after the step that made the results. In one process, building the fit
section (and importing matplotlib for it) sat on the demo's critical path while the second
core was still idle; `hid report` built every section, then drew every figure.
:class:`InBackground` forks a process (:class:`hid.reports.forked.Forked`) that builds a
section from the results as they are at the fork and draws every figure to its PNG
(:func:`draw_all`: the same bytes as :func:`hid.reports.png.png_bytes` in this
process), and hands the section back with each figure replaced by its size
(:class:`DrawnFigure`): the HTML and the PDF need only the PNG and the size. A section of
:data:`SPLIT_AT` figures or more shares them out to a second process. A process that
fails or is stopped leaves the section to be built here; an error of hid's (a file it
cannot read) is raised here as building it here would.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

from hid.errors import HidError
from hid.reports.document import FigureBlock, Section
from hid.reports.forked import Forked, can_fork

#: a section of this many figures to draw or more draws every second one in a second process
SPLIT_AT = 8

T = TypeVar("T")


class DrawnFigure:
    """What is left of a figure drawn elsewhere: its size, and no axes."""

    axes: list = []

    def __init__(self, size_inches: tuple[float, float]) -> None:
        self.size = tuple(float(v) for v in size_inches)

    def get_size_inches(self) -> tuple[float, float]:
        return self.size

    def clear(self) -> None:
        """Nothing to clear (as :meth:`matplotlib.figure.Figure.clear`)."""


def _pngs(blocks: list[FigureBlock]) -> list[bytes]:
    from hid.reports.png import png_bytes

    return [png_bytes(b.figure) for b in blocks]


def draw_all(sec: Section) -> Section:
    """Draw every figure of ``sec`` not yet drawn to its PNG and replace it by a
    :class:`DrawnFigure`; with :data:`SPLIT_AT` or more, every second one in a forked
    process while this one draws the others."""
    todo = [b for b in sec.blocks if isinstance(b, FigureBlock) and b.png is None]
    other = todo[1::2] if len(todo) >= SPLIT_AT and can_fork() else []
    helper = Forked(_pngs, other) if other else None
    try:
        for block in todo[0::2] if helper else todo:
            block.png = _pngs([block])[0]
        if helper is not None:
            try:
                pngs = helper.result()
            except Exception:  # noqa: BLE001 - a broken helper: drawn here
                pngs = _pngs(other)
            for block, png in zip(other, pngs, strict=True):
                block.png = png
    finally:
        if helper is not None:
            helper.close()
    for block in todo:
        block.figure = DrawnFigure(block.figure.get_size_inches())
    return sec


class InBackground(Generic[T]):
    """``build()`` in a forked process, started now (here, at :meth:`result`, where
    nothing forks)."""

    def __init__(self, build: Callable[[], T]) -> None:
        self.build = build
        self.job: Forked | None = Forked(build) if can_fork() else None
        self.done: tuple[T] | None = None

    def result(self) -> T:
        """What ``build()`` returned (waiting for it); built here if the process failed,
        and its HidError raised here."""
        if self.done is None:
            if self.job is None:
                value = self.build()
            else:
                try:
                    value = self.job.result()
                except HidError:
                    raise               # what building it here would raise
                except Exception:  # noqa: BLE001 - a broken or stopped process: built here
                    value = self.build()
                finally:
                    self.close()
            self.done = (value,)
        return self.done[0]

    def close(self) -> None:
        """Stop the process (if it still runs)."""
        if self.job is not None:
            self.job.close()
            self.job = None


__all__ = ["DrawnFigure", "InBackground", "draw_all"]
