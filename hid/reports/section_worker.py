"""A demo step's report section built and drawn in a forked process while the next steps
compute.

Building a section (its tables, and its figures as matplotlib objects) and drawing its
figures both happen after the step that made the results. In one process, building the fit
section (and importing matplotlib for it) sat on the demo's critical path while the second
core was still idle. :class:`SectionInBackground` forks a process that builds the section
from the results as they are at the fork, draws every figure to its PNG (the same bytes as
:func:`hid.reports.plots.png_bytes` in this process) and hands the section back with each
figure replaced by its size (:class:`DrawnFigure`): the HTML and the PDF need only the PNG
and the size. A process that fails or is stopped leaves the section to be built here.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hid.reports.document import FigureBlock, Section

_JOB: tuple[str, Mapping[str, Any], Mapping[str, str]] | None = None   # set before a fork


class DrawnFigure:
    """What is left of a figure drawn elsewhere: its size, and no axes."""

    axes: list = []

    def __init__(self, size_inches: tuple[float, float]) -> None:
        self.size = tuple(float(v) for v in size_inches)

    def get_size_inches(self) -> tuple[float, float]:
        return self.size

    def clear(self) -> None:
        """Nothing to clear (as :meth:`matplotlib.figure.Figure.clear`)."""


def build_and_draw(step: str, objects: Mapping[str, Any], skipped: Mapping[str, str]
                   ) -> tuple[Section, dict[str, str]]:
    """The section of ``step`` (:func:`hid.reports.demo_report.step_section`) with every
    figure drawn to its PNG and replaced by a :class:`DrawnFigure`."""
    from hid.reports.demo_report import step_section
    from hid.reports.plots import png_bytes

    sec, why = step_section(step, objects, skipped)
    for block in sec.blocks:
        if isinstance(block, FigureBlock) and block.png is None:
            block.png = png_bytes(block.figure)
            block.figure = DrawnFigure(block.figure.get_size_inches())
    return sec, why


def _run_job(_: int) -> tuple[Section, dict[str, str]]:
    step, objects, skipped = _JOB
    return build_and_draw(step, objects, skipped)


class SectionInBackground:
    """:func:`build_and_draw` for ``step`` in a forked process, started now."""

    def __init__(self, step: str, objects: Mapping[str, Any],
                 skipped: Mapping[str, str]) -> None:
        global _JOB
        import hid.reports.demo_report  # noqa: F401  (matplotlib and the section builders,
        import hid.reports.plots  # noqa: F401       imported once here, not in every fork)
        from hid.reports.prerender import _fork_pool

        self.step, self.objects, self.skipped = step, objects, skipped
        _JOB = (step, objects, dict(skipped))   # the worker forks with it
        try:
            self.pool = _fork_pool(1)
        finally:
            _JOB = None
        self.pending = self.pool.map_async(_run_job, [0])
        self.done: tuple[Section, dict[str, str]] | None = None

    def result(self) -> tuple[Section, dict[str, str]]:
        """The section (waiting for it); built here if the process failed."""
        if self.done is None:
            try:
                self.done = self.pending.get()[0]
            except Exception:  # noqa: BLE001 - a broken worker: build it in this process
                self.done = build_and_draw(self.step, self.objects, self.skipped)
            finally:
                self.close()
        return self.done

    def close(self) -> None:
        """Stop the process (if it still runs)."""
        if self.pool is not None:
            self.pool.terminate()
            self.pool.join()
            self.pool = None


__all__ = ["DrawnFigure", "SectionInBackground", "build_and_draw"]
