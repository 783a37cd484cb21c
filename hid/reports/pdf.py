"""Render a :class:`~hid.reports.document.Document` as a PDF with matplotlib's PdfPages.

Pure pip, no browser: text, tables and figures are flowed onto A4 pages drawn as
matplotlib figures. Each report figure is placed as the same PNG the HTML embeds, so
both formats show identical content. Tables are set in a monospaced font and split
over pages with their header repeated; long cells wrap.
"""

from __future__ import annotations

import os
import textwrap
from datetime import UTC, datetime

from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure

from hid.reports.document import Document, FigureBlock, Heading, Paragraph, Table
from hid.reports.plots import block_png, png_pixels

PAGE_W, PAGE_H = 8.27, 11.69  # A4 in inches
MARGIN = 0.6
TEXT_W = PAGE_W - 2 * MARGIN
BODY_PT, TABLE_PT = 9.0, 7.0
#: characters per line: proportional 9 pt DejaVu Sans averages ~5.3 pt per character,
#: monospaced 7 pt is 4.2 pt per character (0.6 em); keep a safety margin
BODY_CHARS = int(TEXT_W * 72 / 5.6)
TABLE_CHARS = int(TEXT_W * 72 / 4.25)
#: the first section starts on the title page unless the title block fills more than this
FIRST_SECTION_BREAK = 0.4
#: a figure may be shrunk to this fraction of its size to fit the rest of a page
SHRINK_TO_FIT = 0.75
TITLE_CHARS = int(TEXT_W * 72 / 10.5)  # 16 pt bold
LINE = {BODY_PT: 0.165, TABLE_PT: 0.118}
KIND_STYLE = {"text": ("", "#1b1b1b"), "note": ("Note: ", "#1f3f78"),
              "warning": ("Warning: ", "#b3400c"), "ok": ("", "#1e6b30"),
              "skipped": ("Not shown: ", "#555555")}


class _Pages:
    """A cursor over A4 pages; ``need(h)`` starts a new page when ``h`` inches do not fit."""

    def __init__(self, pdf: PdfPages, title: str) -> None:
        self.pdf, self.title, self.number = pdf, title, 0
        self.page: Figure | None = None
        self.y = 0.0
        self.layout: list[dict] = []

    def new(self) -> None:
        self.flush()
        self.number += 1
        self.page = Figure(figsize=(PAGE_W, PAGE_H))
        self.y = MARGIN
        self.page.text(0.5, 0.3 / PAGE_H, f"{self.title} - page {self.number}",
                       ha="center", va="bottom", fontsize=7, color="#777777")

    def flush(self) -> None:
        if self.page is not None:
            self.pdf.savefig(self.page)
            self.page = None

    def need(self, h: float) -> None:
        if self.page is None or self.y + h > PAGE_H - MARGIN:
            self.new()

    def at_top(self) -> bool:
        return self.page is not None and self.y <= MARGIN + 1e-9

    def text(self, s: str, size: float, weight: str = "normal", color: str = "#1b1b1b",
             family: str = "sans-serif", x: float = MARGIN) -> None:
        assert self.page is not None
        self.page.text(x / PAGE_W, 1 - self.y / PAGE_H, s, ha="left", va="top",
                       fontsize=size, fontweight=weight, color=color, family=family)


def render_pdf(doc: Document, path: str | os.PathLike, placed=None) -> list[dict]:
    """Write the document to ``path`` (the caller makes that atomic).

    ``placed(done, total)`` is called after each figure is placed (figures drawn in the
    background are waited for there). Returns where each figure went: ``{"page":
    1-based, "box": (x0, y0, w, h)}`` as fractions of the page, y from the top (for
    checking the rendered pages).
    """
    total = len(doc.figures)
    with PdfPages(path, metadata={"Title": doc.title, "Creator": "hid",
                                  "CreationDate": datetime.now(UTC)}) as pdf:
        pages = _Pages(pdf, doc.title)
        pages.need(1.0)
        for line in textwrap.wrap(doc.title, TITLE_CHARS):
            pages.text(line, 16, "bold")
            pages.y += 0.3
        pages.y += 0.1
        for key, value in doc.facts:
            _lines(pages, f"{key}: {value}", BODY_PT, "#444444")
        if len(doc.sections) > 1:
            pages.y += 0.2
            pages.text("Contents", 10.5, "bold")
            pages.y += 0.26
            for number, sec in enumerate(doc.sections, 1):
                _lines(pages, f"{number}. {sec.title}", BODY_PT)
        counter = 0
        for number, sec in enumerate(doc.sections, 1):
            if not pages.at_top() and (number > 1 or pages.y > FIRST_SECTION_BREAK * PAGE_H):
                pages.new()
            pages.text(f"{number}. {sec.title}", 13, "bold", "#1f3f78")
            pages.y += 0.38
            for block in sec.blocks:
                if isinstance(block, FigureBlock):
                    counter += 1
                    _figure(pages, block, counter)
                    if placed is not None:
                        placed(counter, total)
                else:
                    _block(pages, block)
        pages.flush()
    return pages.layout


def _block(pages: _Pages, block) -> None:
    if isinstance(block, Heading):
        pages.need(0.7)
        pages.y += 0.08
        pages.text(block.text, 10.5, "bold")
        pages.y += 0.26
    elif isinstance(block, Paragraph):
        prefix, color = KIND_STYLE[block.kind]
        _lines(pages, prefix + block.text, BODY_PT, color)
        pages.y += 0.06
    elif isinstance(block, Table):
        _table(pages, block)


def _lines(pages: _Pages, text: str, size: float, color: str = "#1b1b1b") -> None:
    for line in textwrap.wrap(text, BODY_CHARS) or [""]:
        pages.need(LINE[size])
        pages.text(line, size, color=color)
        pages.y += LINE[size]


def _table(pages: _Pages, t: Table) -> None:
    widths = _column_widths(t)
    header = _row_lines(t.header, widths, "l" * len(widths))
    rule = "-" * (sum(widths) + 2 * (len(widths) - 1))
    if t.caption:
        pages.need(LINE[BODY_PT] + LINE[TABLE_PT] * (len(header) + 3))
        _lines(pages, t.caption, BODY_PT, "#444444")
    fresh = True
    for row in t.rows:
        lines = _row_lines(row, widths, t.align)
        if fresh or pages.y + LINE[TABLE_PT] * len(lines) > PAGE_H - MARGIN:
            pages.need(LINE[TABLE_PT] * (len(header) + 1 + len(lines)))
            for h in header:
                _mono(pages, h, "bold")
            _mono(pages, rule)
            fresh = False
        for line in lines:
            _mono(pages, line)
    pages.y += 0.12


def _mono(pages: _Pages, line: str, weight: str = "normal") -> None:
    pages.need(LINE[TABLE_PT])
    pages.text(line, TABLE_PT, weight, family="monospace")
    pages.y += LINE[TABLE_PT]


def _column_widths(t: Table) -> list[int]:
    """Natural widths, then the widest columns shrunk until the table fits the page."""
    n = len(t.header)
    widths = [max([len(t.header[j])] + [len(r[j]) for r in t.rows if j < len(r)])
              for j in range(n)]
    budget = TABLE_CHARS - 2 * (n - 1)
    while sum(widths) > budget and max(widths) > 6:
        widths[widths.index(max(widths))] -= 1
    return widths


def _row_lines(cells: list[str], widths: list[int], align: str) -> list[str]:
    wrapped = [textwrap.wrap(c, w, break_long_words=True) or [""]
               for c, w in zip(cells, widths, strict=False)]
    height = max(len(w) for w in wrapped)
    lines = []
    for i in range(height):
        parts = []
        for j, w in enumerate(widths):
            piece = wrapped[j][i] if j < len(wrapped) and i < len(wrapped[j]) else ""
            right = j < len(align) and align[j] == "r"
            parts.append(piece.rjust(w) if right else piece.ljust(w))
        lines.append("  ".join(parts).rstrip())
    return lines


def _figure(pages: _Pages, block: FigureBlock, number: int) -> None:
    png = block_png(block)
    # decoded by the process that drew it, when one did (hid.reports.prerender)
    img, block.pixels = (png_pixels(png) if block.pixels is None else block.pixels), None
    fw, fh = block.figure.get_size_inches()
    w = min(fw, TEXT_W)
    h = w * fh / fw
    caption = textwrap.wrap(f"Figure {number}. {block.caption}", BODY_CHARS)
    cap_h = LINE[BODY_PT] * len(caption) + 0.1
    max_h = PAGE_H - 2 * MARGIN - cap_h - 0.2
    if h > max_h:
        w, h = w * max_h / h, max_h
    room = PAGE_H - MARGIN - pages.y - cap_h - 0.1
    if pages.page is not None and SHRINK_TO_FIT * h <= room < h:
        w, h = w * room / h, room  # shrink a little rather than leave half a page empty
    pages.need(h + cap_h + 0.1)
    page = pages.page
    assert page is not None
    x0 = MARGIN + (TEXT_W - w) / 2
    ax = page.add_axes((x0 / PAGE_W, 1 - (pages.y + h) / PAGE_H, w / PAGE_W, h / PAGE_H))
    ax.imshow(img, interpolation="none", aspect="auto")
    ax.set_axis_off()
    pages.layout.append({"page": pages.number, "name": block.name,
                         "box": (x0 / PAGE_W, pages.y / PAGE_H, w / PAGE_W, h / PAGE_H)})
    pages.y += h + 0.08
    for line in caption:
        pages.text(line, BODY_PT, color="#333333")
        pages.y += LINE[BODY_PT]
    pages.y += 0.15
