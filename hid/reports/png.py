"""A figure block's PNG for the HTML and the PDF, without importing matplotlib.

A report whose figures were all drawn elsewhere (forked processes,
:mod:`hid.reports.section_worker`) is written from their PNG bytes alone; only a block
not yet drawn brings in matplotlib (:func:`png_bytes`).
"""

from __future__ import annotations

import base64

#: resolution of the PNG rendered once per figure and embedded in HTML and PDF: sharp
#: on a laptop screen and on paper (A4 width ~7 in -> ~1000 px), files stay a few MB
PNG_DPI = 140
#: CSS pixels per figure inch in the HTML (the browser scales the PNG down: crisp text)
DISPLAY_DPI = 110


def png_bytes(fig, dpi: int = PNG_DPI) -> bytes:
    """The figure as an RGB PNG on white, drawn once (Agg renderer; no display needed:
    :func:`hid.reports.raster.png_rgb`); log axes labelled in plain text
    (:func:`hid.reports.log_labels.plain_log_labels`) and their minor ticks drawn as two
    artists each (:func:`hid.reports.log_minor.lighten`)."""
    from hid.reports.log_labels import plain_log_labels
    from hid.reports.log_minor import lighten
    from hid.reports.raster import png_rgb

    plain_log_labels(fig)
    lighten(fig)
    return png_rgb(fig, dpi)


def block_png(block) -> bytes:
    """PNG of a :class:`~hid.reports.document.FigureBlock`, rendered once and cached (a
    block drawn by a forked process, :mod:`hid.reports.section_worker`, has it already)."""
    if block.png is None:
        block.png = png_bytes(block.figure)
    return block.png


def png_data_uri(block) -> str:
    """A figure block as a ``data:image/png;base64,...`` URI for inline embedding."""
    return "data:image/png;base64," + base64.b64encode(block_png(block)).decode("ascii")


__all__ = ["DISPLAY_DPI", "PNG_DPI", "block_png", "png_bytes", "png_data_uri"]
