"""A report figure drawn once to an opaque 8-bit RGB PNG.

``Figure.savefig`` draws a figure that has a layout engine twice: once with drawing
disabled, so that the engine can measure the texts, then for real. The first pass builds,
styles and measures every tick, label and line as the second does: the demo's 28
figures took 25.6 s under cProfile drawn so, 14.3 s drawn once. The report's layout
(:class:`hid.reports.layout.MeasuredLayout`, or constrained layout) needs only a
renderer to measure texts with, not a drawn figure, so :func:`render_rgb` runs the
layout engine itself with the Agg renderer at the output resolution and then draws
once, with the same pixels as ``savefig`` (tests/reports/test_raster.py).

The figures are drawn on white, so the PNG is RGB (no alpha channel: a quarter less to
compress, and a PDF can embed an RGB PNG as it is), encoded by
:func:`hid.reports.png_encode.encode_rgb`: the demo's 28 figures encode in a fifth of the CPU
time of matplotlib's RGBA at PIL's default level 6 (0.21 s against 1.04 s).

Mathtext is parsed by pyparsing, about 20 ms a string (hid's log axes are labelled in
plain text instead: :mod:`hid.reports.log_labels`). Matplotlib caches the parses per
renderer, and every figure has its own, so each figure parsed its labels again; here
every figure a process draws shares one parser (:data:`MATH`, with a larger cache).
Parsing them in the parent before the drawing processes fork would not be safe: a parse
holds open fonts, see :data:`MATH`. The measured sizes of texts are shared likewise by
every figure drawn at one dpi (:func:`_share_metrics`). Over the demo's 28 figures in
one process, the time inside :func:`hid.reports.png.png_bytes` fell from 8.5 s CPU
(savefig) to 5.9 s.
"""

from __future__ import annotations

import functools
import io
import os
import weakref

import numpy as np
from matplotlib import cbook
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.mathtext import MathTextParser

from hid.reports.png_encode import COMPRESS_LEVEL, encode_rgb


class _SharedMath(MathTextParser):
    """Matplotlib's parser with a cache of 1024 parses instead of 50."""

    _parse_cached = functools.lru_cache(1024)(MathTextParser._parse_cached.__wrapped__)


#: the one mathtext parser of every Agg renderer :func:`render_rgb` makes (as Agg's own)
MATH = _SharedMath("path")
# a parse holds the FT2Font objects of its glyphs, which read the font file through a file
# descriptor a forked process shares with its parent: as matplotlib does for its font
# cache, a fork starts with none (reading a font from both sides of a fork garbles glyphs)
if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=MATH._parse_cached.cache_clear)


def _share_metrics(renderer) -> None:
    """Give ``renderer`` the text metrics cache every renderer at its dpi shares.

    Matplotlib caches the measured sizes of texts per renderer (one per figure), so each
    figure measured its tick labels, axis labels and legends again; the sizes depend only
    on the text, its font and the dpi. Skipped if matplotlib's cache is not where it was
    (3.11): the figure is the same, measured per figure."""
    from matplotlib import text as mtext

    defaults = getattr(mtext._get_text_metrics_function, "__defaults__", None) or (None,)
    if not isinstance(defaults[0], weakref.WeakKeyDictionary):
        return
    dpi = renderer.dpi
    if dpi not in _METRICS:
        meter = RendererAgg(1, 1, dpi)       # measures as any Agg renderer at this dpi
        meter.mathtext_parser = MATH

        @functools.lru_cache(4096)
        def metrics(text, fontprop, ismath, dpi_):
            return meter.get_text_width_height_descent(text, fontprop, ismath)
        _METRICS[dpi] = metrics
    defaults[0][renderer] = _METRICS[dpi]


#: text metrics by dpi (:func:`_share_metrics`)
_METRICS: dict[float, object] = {}


def render_rgb(fig, dpi: float) -> np.ndarray:
    """``fig`` drawn once at ``dpi`` on white: (rows, columns, 3) uint8 pixels.

    The same pixels as ``fig.savefig(..., dpi=dpi, facecolor="white")`` less its alpha
    channel (opaque: everything is drawn onto the white face). Drawing once uses
    matplotlib's private helpers (3.11); where they are gone, ``savefig`` draws it."""
    try:
        return _drawn_once(fig, dpi)
    except AttributeError:            # a matplotlib without them: drawn twice, same pixels
        return _saved(fig, dpi)


def _saved(fig, dpi: float) -> np.ndarray:
    """``fig`` through ``savefig`` (public API only): the pixels of its Agg canvas."""
    old_canvas = fig.canvas
    canvas = FigureCanvasAgg(fig)
    try:
        fig.savefig(io.BytesIO(), format="png", dpi=dpi, facecolor="white")
        rgb = np.ascontiguousarray(np.asarray(canvas.buffer_rgba())[..., :3])
    finally:
        fig.set_canvas(old_canvas)
    return rgb


def _drawn_once(fig, dpi: float) -> np.ndarray:
    old_canvas = fig.canvas
    canvas = FigureCanvasAgg(fig)          # attaches itself to fig until restored below
    try:
        with cbook._setattr_cm(fig, dpi=dpi), fig._cm_set(facecolor="white"):
            renderer = canvas.get_renderer()   # the renderer draw() uses
            renderer.mathtext_parser = MATH
            _share_metrics(renderer)
            engine = fig.get_layout_engine()
            if engine is not None and fig.axes:   # measured with that renderer
                try:
                    engine.execute(fig)
                except ValueError:         # as Figure.draw: a figure with no room left
                    pass
            with fig._cm_set(layout_engine="none"):   # laid out: draw once
                canvas.draw()
            rgb = np.ascontiguousarray(np.asarray(canvas.buffer_rgba())[..., :3])
    finally:
        fig.set_canvas(old_canvas)
    return rgb


def png_rgb(fig, dpi: float, compress_level: int = COMPRESS_LEVEL) -> bytes:
    """``fig`` as an RGB PNG drawn once (:func:`render_rgb`; encoded by
    :func:`hid.reports.png_encode.encode_rgb`)."""
    return encode_rgb(render_rgb(fig, dpi), compress_level)
