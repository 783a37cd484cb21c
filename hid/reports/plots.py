"""Figure helpers: matplotlib figures without pyplot, one consistent style.

Figures are :class:`matplotlib.figure.Figure` objects created directly (no pyplot global
state, no global rcParams changes); styles are passed per artist. This module and its
siblings in :mod:`hid.reports` are the only places hid imports matplotlib.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

#: width of a full-width figure in inches (fits A4 portrait with margins, and a laptop)
WIDTH = 7.5
#: colours: measured, model, third series, warning
C_MEAS, C_MODEL, C_THIRD, C_WARN = "#1f5fa8", "#d0481a", "#2b8a3e", "#b00020"
SCHEME_COLOURS = {"none": "#333333", "ff_r": "#1f5fa8", "ff_x": "#2b8a3e", "ff_if": "#d0481a"}
#: titles sit just above the axes (given explicitly, matplotlib skips measuring every tick
#: to see whether the title must move up: no report figure has ticks on top)
TITLE_Y = 1.0
SCHEME_LABELS = {"none": "uncompensated", "ff_r": "FF_r", "ff_x": "FF_x", "ff_if": "FF_if"}


def mpl_text(text: object) -> str:
    """Text from an input file, safe for matplotlib: '$' would start mathtext (and an
    unbalanced one fails the whole figure)."""
    return str(text).replace("$", r"\$")


def new_figure(height: float = 4.0, width: float = WIDTH) -> Figure:
    """An empty figure whose margins are sized from its texts on every draw (no clipped or
    overlapping labels, at a fraction of constrained layout's cost:
    :class:`hid.reports.layout.MeasuredLayout`)."""
    from hid.reports.layout import MeasuredLayout

    return Figure(figsize=(width, height), layout=MeasuredLayout())


def style_axes(ax, xlabel: str = "", ylabel: str = "", title: str = "") -> None:
    """Grid, labels and a modest font on one axes."""
    ax.grid(True, which="both", color="#dddddd", linewidth=0.6)
    ax.tick_params(which="both", labelsize=8)     # minor labels too (a short log axis)
    if xlabel:
        ax.set_xlabel(xlabel, fontsize=9)
    if ylabel:
        ax.set_ylabel(ylabel, fontsize=9)
    if title:
        ax.set_title(title, fontsize=10, y=TITLE_Y)


def legend(ax, **kw) -> None:
    """A small legend, only if something is labelled."""
    handles, labels = ax.get_legend_handles_labels()
    if labels:
        ax.legend(fontsize=7.5, framealpha=0.85, **kw)


def decimate(n: int, limit: int = 4000, keep=()) -> slice | np.ndarray:
    """The points to plot of ``n``: at most about ``limit`` of them.

    Without ``keep``, a slice taking every k-th point. With ``keep`` (series of length
    ``n``), the indices of each series' minimum and maximum in every bucket of
    consecutive points (min/max decimation: a figure ~1000 pixels wide loses no peak,
    spike or clipping of a long record), with the first and last point.
    """
    if not len(keep) or n <= limit:
        return slice(None, None, max(1, int(np.ceil(n / limit))))
    buckets = max(1, limit // (2 * len(keep)))
    edges = np.linspace(0, n, buckets + 1).astype(int)
    size = int(np.max(np.diff(edges)))
    out = [np.array([0, n - 1])]
    for y in keep:
        y = np.asarray(y, dtype=float)[:n]
        starts = edges[:-1]
        idx = starts[:, None] + np.arange(size)[None, :]
        valid = idx < edges[1:, None]
        pad = np.where(valid, y[np.minimum(idx, n - 1)], np.nan)
        if np.isnan(pad).all():
            continue
        filled = np.where(np.isnan(pad), np.inf, pad)
        lo = np.argmin(filled, axis=1)
        hi = np.argmax(np.where(np.isnan(pad), -np.inf, pad), axis=1)
        out += [starts + lo, starts + hi]
    return np.unique(np.concatenate(out))


def empty_note(ax, text: str) -> None:
    """Write ``text`` in the middle of an axes that has nothing to show."""
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=9,
            color="#666666")
    ax.set_xticks([])
    ax.set_yticks([])
