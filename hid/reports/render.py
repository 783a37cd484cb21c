"""Write a document to report.html or report.pdf, atomically, chosen by the suffix."""

from __future__ import annotations

import os
from pathlib import Path

from hid.errors import HidError
from hid.io import fileio
from hid.io.fileio import atomic_output, write_text_atomic
from hid.reports.document import Document

FORMATS = (".html", ".htm", ".pdf")


def output_format(path: str | os.PathLike) -> str:
    """'html' or 'pdf' from the file name; anything else is a HidError naming the fix."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise HidError(f"{path}: a report is .html or .pdf, not '{suffix or 'no suffix'}'; "
                       "name the output report.html or report.pdf")
    return "pdf" if suffix == ".pdf" else "html"


def check_output(path: str | os.PathLike, force: bool = False) -> Path:
    """Fail early (before any work) on a bad suffix, a folder, a missing folder or an
    existing file without force (:func:`hid.io.fileio.check_output`)."""
    path = fileio.as_path(path, "output", "a report file path (.html or .pdf)")
    output_format(path)
    return fileio.check_output(path, force)


def write_document(doc: Document, path: str | os.PathLike, force: bool = False,
                   jobs: int | None = None, progress=None, placed=None) -> Path:
    """Render ``doc`` to ``path`` (HTML or PDF by suffix); nothing partial is ever left.

    Figures not yet drawn are drawn first, once, in up to ``jobs`` processes
    (:func:`hid.reports.prerender.render_figures`; ``progress(done, total)`` per figure);
    a PDF calls ``placed(done, total)`` as it places each figure.
    """
    from hid.reports.html import render_html
    from hid.reports.pdf import render_pdf
    from hid.reports.prerender import render_figures

    render_figures(doc, jobs, progress)

    if output_format(path) == "html":
        return write_text_atomic(path, render_html(doc), force)
    with atomic_output(path, force) as tmp:
        render_pdf(doc, tmp, placed)
    return Path(path)
