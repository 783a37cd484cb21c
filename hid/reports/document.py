"""A report as a renderer-independent document: sections of headings, text, tables, figures.

The same :class:`Document` is rendered to a self-contained HTML page
(:mod:`hid.reports.html`) and to a PDF (:mod:`hid.reports.pdf`). Every string in a
document is plain text; renderers escape it, so text taken from input files (channel
names, metadata, file names) can never become markup. A message that names an argument
(:class:`hid.errors.Advice`) is worded by :func:`hid.errors.worded`: with flags when
the report is written by a command of the command line, with Python arguments from
Python.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hid.errors import worded

#: paragraph kinds and how they are labelled
KINDS = ("text", "note", "warning", "ok", "skipped")


@dataclass
class Paragraph:
    """Plain text; ``kind`` marks notes, warnings, verdicts and skipped sections."""

    text: str
    kind: str = "text"


@dataclass
class Heading:
    """A sub-heading inside a section (level 3)."""

    text: str


@dataclass
class Table:
    """A table of plain-text cells; ``align`` per column, 'l' or 'r'."""

    header: list[str]
    rows: list[list[str]]
    caption: str = ""
    align: str = ""

    def alignment(self, col: int) -> str:
        return self.align[col] if col < len(self.align) else "l"


@dataclass
class FigureBlock:
    """A matplotlib :class:`~matplotlib.figure.Figure` with a caption."""

    figure: Any
    caption: str = ""
    name: str = ""
    png: bytes | None = field(default=None, repr=False)


@dataclass
class Section:
    """A titled part of the report (one per input: data, fit, design, simulation)."""

    title: str
    blocks: list[Any] = field(default_factory=list)

    def heading(self, text: str) -> Section:
        self.blocks.append(Heading(worded(text)))
        return self

    def para(self, text: str, kind: str = "text") -> Section:
        if kind not in KINDS:
            raise ValueError(f"paragraph kind {kind!r} is not one of {KINDS}")
        self.blocks.append(Paragraph(worded(text), kind))
        return self

    def table(self, header: list[str], rows: list[list[Any]], caption: str = "",
              align: str = "") -> Section:
        self.blocks.append(Table([worded(h) for h in header],
                                 [[worded(c) for c in row] for row in rows], caption, align))
        return self

    def figure(self, fig: Any, caption: str = "", name: str = "") -> Section:
        self.blocks.append(FigureBlock(fig, str(caption), name))
        return self

    @property
    def figures(self) -> list[FigureBlock]:
        return [b for b in self.blocks if isinstance(b, FigureBlock)]


@dataclass
class Document:
    """A whole report: title, facts about its making, and sections."""

    title: str
    facts: list[tuple[str, str]] = field(default_factory=list)
    sections: list[Section] = field(default_factory=list)

    def section(self, title: str) -> Section:
        sec = Section(str(title))
        self.sections.append(sec)
        return sec

    @property
    def figures(self) -> list[FigureBlock]:
        return [f for s in self.sections for f in s.figures]

    def close(self) -> None:
        """Drop the figures' contents (figures are not tracked by pyplot; this frees memory).

        Each axes is taken off its figure before the figure is cleared: clearing an axes
        first rebuilds its ticks and spines, 30 ms for a 2 x 2 figure, for nothing."""
        for f in self.figures:
            for ax in list(f.figure.axes):
                f.figure.delaxes(ax)
            f.figure.clear()
