"""Render a :class:`~hid.reports.document.Document` as a PDF.

Pure pip, no browser: text, tables and figures are flowed onto A4 pages and written by
:mod:`hid.reports.pdf_writer` (standard PDF fonts, nothing embedded; text stays text).
Each report figure is placed as the same PNG the HTML embeds, so both formats show
identical content, at the figure's size (shrunk to the page width, or a little to fit the
rest of a page). Tables are set in a monospaced font and split over pages with their
header repeated; long cells wrap. Every page carries the title and its number.
"""

from __future__ import annotations

import os
import textwrap

from hid.reports.document import Document, FigureBlock, Heading, Paragraph, Table
from hid.reports.pdf_fonts import text_width
from hid.reports.pdf_writer import Canvas, PdfFile
from hid.reports.png import block_png

PT = 72.0                            # points per inch
PAGE_W, PAGE_H = 595.28, 841.89      # A4 in points
MARGIN = 0.6 * PT
TEXT_W = PAGE_W - 2 * MARGIN
BODY_PT, TABLE_PT = 9.0, 7.0
#: a Courier character is 0.6 em wide: characters per table line
MONO_W = 0.6 * TABLE_PT
TABLE_CHARS = int(TEXT_W / MONO_W)
#: line advance per font size [pt]
LINE = {BODY_PT: 11.9, TABLE_PT: 8.5}
#: the baseline sits this fraction of the font size below the top of a line
ASCENT = 0.8
#: the first section starts on the title page unless the title block fills more than this
FIRST_SECTION_BREAK = 0.4
#: a figure may be shrunk to this fraction of its size to fit the rest of a page
SHRINK_TO_FIT = 0.75
KIND_STYLE = {"text": ("", "#1b1b1b"), "note": ("Note: ", "#1f3f78"),
              "warning": ("Warning: ", "#b3400c"), "ok": ("", "#1e6b30"),
              "skipped": ("Not shown: ", "#555555")}


def wrap(text: str, width: float, size: float, style: str = "regular") -> list[str]:
    """``text`` broken into lines no wider than ``width`` points (words longer than a
    line are cut)."""
    space = text_width(" ", size, style)
    lines, line, used = [], "", 0.0
    for word in text.split():
        w = text_width(word, size, style)
        if line and used + space + w <= width:
            line, used = f"{line} {word}", used + space + w
            continue
        if line:
            lines.append(line)
        while w > width and len(word) > 1:
            cut = len(word) - 1
            while cut > 1 and text_width(word[:cut], size, style) > width:
                cut -= 1
            lines.append(word[:cut])
            word = word[cut:]
            w = text_width(word, size, style)
        line, used = word, w
    if line:
        lines.append(line)
    return lines


class _Pages:
    """A cursor over A4 pages; ``need(h)`` starts a new page when ``h`` points do not fit."""

    def __init__(self, pdf: PdfFile, title: str) -> None:
        self.pdf, self.title, self.number = pdf, title, 0
        self.page: Canvas | None = None
        self.y = 0.0
        self.layout: list[dict] = []

    def new(self) -> None:
        self.flush()
        self.number += 1
        self.page = Canvas(PAGE_H)
        self.y = MARGIN
        footer = f"{self.title} - page {self.number}"
        self.page.text((PAGE_W - text_width(footer, 7)) / 2, PAGE_H - 0.3 * PT, footer, 7,
                       colour="#777777")

    def flush(self) -> None:
        if self.page is not None:
            self.pdf.page(self.page.content())
            self.page = None

    def need(self, h: float) -> None:
        if self.page is None or self.y + h > PAGE_H - MARGIN:
            self.new()

    def at_top(self) -> bool:
        return self.page is not None and self.y <= MARGIN + 1e-9

    def text(self, s: str, size: float, style: str = "regular", colour: str = "#1b1b1b",
             x: float = MARGIN) -> None:
        assert self.page is not None
        self.page.text(x, self.y + ASCENT * size, s, size, style, colour)


def render_pdf(doc: Document, path: str | os.PathLike, placed=None) -> list[dict]:
    """Write the document to ``path`` (the caller makes that atomic).

    ``placed(done, total)`` is called after each figure is placed (figures drawn in the
    background are waited for there). Returns where each figure went: ``{"page":
    1-based, "name": ..., "box": (x0, y0, w, h)}`` as fractions of the page, y from the
    top (for checking the rendered pages).
    """
    total = len(doc.figures)
    pdf = PdfFile(PAGE_W, PAGE_H)
    pages = _Pages(pdf, doc.title)
    pages.need(72)
    for line in wrap(doc.title, TEXT_W, 16, "bold"):
        pages.text(line, 16, "bold")
        pages.y += 21.6
    pages.y += 7.2
    for key, value in doc.facts:
        _lines(pages, f"{key}: {value}", BODY_PT, "#444444")
    if len(doc.sections) > 1:
        pages.y += 14.4
        pages.text("Contents", 10.5, "bold")
        pages.y += 18.7
        for number, sec in enumerate(doc.sections, 1):
            _lines(pages, f"{number}. {sec.title}", BODY_PT)
    counter = 0
    for number, sec in enumerate(doc.sections, 1):
        if not pages.at_top() and (number > 1 or pages.y > FIRST_SECTION_BREAK * PAGE_H):
            pages.new()
        for line in wrap(f"{number}. {sec.title}", TEXT_W, 13, "bold"):
            pages.need(27.4)
            pages.text(line, 13, "bold", "#1f3f78")
            pages.y += 17
        pages.y += 10.4
        for block in sec.blocks:
            if isinstance(block, FigureBlock):
                counter += 1
                _figure(pages, block, counter)
                if placed is not None:
                    placed(counter, total)
            else:
                _block(pages, block)
    pages.flush()
    pdf.write(path, doc.title)
    return pages.layout


def _block(pages: _Pages, block) -> None:
    if isinstance(block, Heading):
        pages.need(50)
        pages.y += 5.8
        for line in wrap(block.text, TEXT_W, 10.5, "bold"):
            pages.text(line, 10.5, "bold")
            pages.y += 13.5
        pages.y += 5.2
    elif isinstance(block, Paragraph):
        prefix, colour = KIND_STYLE[block.kind]
        _lines(pages, prefix + block.text, BODY_PT, colour)
        pages.y += 4.3
    elif isinstance(block, Table):
        _table(pages, block)


def _lines(pages: _Pages, text: str, size: float, colour: str = "#1b1b1b") -> None:
    for line in wrap(text, TEXT_W, size) or [""]:
        pages.need(LINE[size])
        pages.text(line, size, colour=colour)
        pages.y += LINE[size]


def _table(pages: _Pages, t: Table) -> None:
    widths = _column_widths(t)
    header = _row_lines(t.header, widths)
    if t.caption:
        pages.need(LINE[BODY_PT] + LINE[TABLE_PT] * (len(header) + 3))
        _lines(pages, t.caption, BODY_PT, "#444444")
    fresh = True
    for row in t.rows:
        lines = _row_lines(row, widths)
        if fresh or pages.y + LINE[TABLE_PT] * len(lines) > PAGE_H - MARGIN:
            pages.need(LINE[TABLE_PT] * (len(header) + 1 + len(lines)))
            for h in header:
                _mono(pages, h, widths, "l" * len(widths), "mono-bold")
            assert pages.page is not None
            pages.page.rule(MARGIN, MARGIN + MONO_W * (sum(widths) + 2 * (len(widths) - 1)),
                            pages.y + 0.4 * LINE[TABLE_PT])
            pages.y += LINE[TABLE_PT]
            fresh = False
        for line in lines:
            _mono(pages, line, widths, t.align)
    pages.y += 8.6


def _mono(pages: _Pages, pieces: list[str], widths: list[int], align: str,
          style: str = "mono") -> None:
    """One table line: each cell's piece at its column (right-aligned ones measured, so a
    Greek letter set in Symbol does not shift the columns after it)."""
    pages.need(LINE[TABLE_PT])
    x = MARGIN
    for j, (piece, w) in enumerate(zip(pieces, widths, strict=True)):
        if piece:
            right = j < len(align) and align[j] == "r"
            shift = MONO_W * w - text_width(piece, TABLE_PT, style) if right else 0.0
            pages.text(piece, TABLE_PT, style, x=x + shift)
        x += MONO_W * (w + 2)
    pages.y += LINE[TABLE_PT]


def _column_widths(t: Table) -> list[int]:
    """Natural widths in characters, then the widest columns shrunk until the table fits
    the page."""
    n = len(t.header)
    widths = [max([len(t.header[j])] + [len(r[j]) for r in t.rows if j < len(r)])
              for j in range(n)]
    budget = TABLE_CHARS - 2 * (n - 1)
    while sum(widths) > budget and max(widths) > 6:
        widths[widths.index(max(widths))] -= 1
    return widths


def _row_lines(cells: list[str], widths: list[int]) -> list[list[str]]:
    """A row's cells wrapped to their columns: a list of lines of one piece per column."""
    wrapped = [textwrap.wrap(c, w, break_long_words=True) or [""]
               for c, w in zip(cells, widths, strict=False)]
    wrapped += [[""]] * (len(widths) - len(wrapped))
    height = max(len(w) for w in wrapped)
    return [[w[i] if i < len(w) else "" for w in wrapped] for i in range(height)]


def _figure(pages: _Pages, block: FigureBlock, number: int) -> None:
    name, _, _ = pages.pdf.image(block_png(block))
    fw, fh = (v * PT for v in block.figure.get_size_inches())
    w = min(fw, TEXT_W)
    h = w * fh / fw
    caption = wrap(f"Figure {number}. {block.caption}", TEXT_W, BODY_PT)
    cap_h = LINE[BODY_PT] * len(caption) + 7.2
    max_h = PAGE_H - 2 * MARGIN - cap_h - 14.4
    if h > max_h:
        w, h = w * max_h / h, max_h
    room = PAGE_H - MARGIN - pages.y - cap_h - 7.2
    if pages.page is not None and SHRINK_TO_FIT * h <= room < h:
        w, h = w * room / h, room  # shrink a little rather than leave half a page empty
    pages.need(h + cap_h + 7.2)
    assert pages.page is not None
    x0 = MARGIN + (TEXT_W - w) / 2
    pages.page.image(name, x0, pages.y, w, h)
    pages.layout.append({"page": pages.number, "name": block.name,
                         "box": (x0 / PAGE_W, pages.y / PAGE_H, w / PAGE_W, h / PAGE_H)})
    pages.y += h + 5.8
    for line in caption:
        pages.text(line, BODY_PT, colour="#333333")
        pages.y += LINE[BODY_PT]
    pages.y += 10.8
