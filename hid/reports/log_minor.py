"""Minor ticks and grid lines of log axes drawn as two artists instead of dozens of Ticks.

A report figure's log axes (FRFs, robustness measures, spectra) carry eight minor grid
lines per decade. Matplotlib draws each as a :class:`~matplotlib.axis.Tick` (a grid
line, two marks and two labels, each built, styled and measured), which was a third of
the time of drawing the report. For a log axis spanning more than one decade whose
minor ticks matplotlib leaves unlabelled, :func:`lighten` replaces them, just before a figure is
rendered, by one :class:`~matplotlib.collections.LineCollection` of grid lines and one
line of tick marks at the same positions, in the same style. Axes whose minor ticks
matplotlib labels (a decade or two: the labels are needed to read the axis) keep them,
and so do axes over ten decades (matplotlib draws no minor ticks there).
"""

from __future__ import annotations

import math

import matplotlib as mpl
import numpy as np
from matplotlib import markers
from matplotlib.collections import LineCollection
from matplotlib.lines import Line2D
from matplotlib.ticker import LogLocator, NullLocator

#: replaced only between these spans of the axis [decades]
MIN_DECADES, MAX_DECADES = 1.0, 10.0


def lighten(fig) -> None:
    """Swap every eligible log axis' minor Ticks of ``fig`` for two static artists (their
    positions fixed at the current view limits: call it right before rendering)."""
    todo = [(ax, axis, name, _minor_positions(axis)) for ax in fig.axes
            for axis, name in ((ax.xaxis, "x"), (ax.yaxis, "y"))]
    # all first: shared axes share one minor locator, which the swap sets to none
    for ax, axis, name, positions in todo:
        if positions is not None:
            _draw_as_artists(ax, axis, name, positions)


def _minor_positions(axis) -> np.ndarray | None:
    if axis.get_scale() != "log" or not isinstance(axis.get_minor_locator(), LogLocator):
        return None
    lo, hi = sorted(axis.get_view_interval())
    if not (lo > 0 and math.isfinite(hi)):
        return None
    decades = math.log10(hi / lo)
    if not MIN_DECADES < decades <= MAX_DECADES:
        return None
    shown = [x for x in axis.get_minorticklocs() if lo <= x <= hi]
    if any(axis.minor.formatter.format_ticks(shown)):
        return None             # minor ticks labelled (few decades): they stay Ticks
    n = np.arange(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
    v = (np.arange(2, 10)[None, :] * 10.0 ** n[:, None]).ravel()
    return v[(v >= lo) & (v <= hi)]


def _draw_as_artists(ax, axis, name: str, v: np.ndarray) -> None:
    kw = axis.get_tick_params(which="minor")
    axis.set_minor_locator(NullLocator())     # shared axes share it: each gets artists
    grid_on = kw.get("gridOn", False)
    zorder = 0.5 if ax.get_axisbelow() is True else (1.5 if ax.get_axisbelow() else 2.5)
    if name == "x":
        trans, segs = ax.get_xaxis_transform(), [[(x, 0.0), (x, 1.0)] for x in v]
        pts, mark = np.c_[v, np.zeros_like(v)], markers.TICKDOWN
    else:
        trans, segs = ax.get_yaxis_transform(), [[(0.0, y), (1.0, y)] for y in v]
        pts, mark = np.c_[np.zeros_like(v), v], markers.TICKLEFT
    if grid_on:
        ax.add_collection(LineCollection(
            segs, transform=trans, zorder=zorder,
            colors=kw.get("grid_color", mpl.rcParams["grid.color"]),
            linewidths=kw.get("grid_linewidth", mpl.rcParams["grid.linewidth"]),
            linestyles=kw.get("grid_linestyle", mpl.rcParams["grid.linestyle"]),
            alpha=kw.get("grid_alpha", mpl.rcParams["grid.alpha"])), autolim=False)
    if kw.get("bottom" if name == "x" else "left", True):
        ax.add_artist(Line2D(
            pts[:, 0], pts[:, 1], transform=trans, linestyle="none", marker=mark,
            markersize=kw.get("size", mpl.rcParams[f"{name}tick.minor.size"]),
            markeredgewidth=kw.get("width", mpl.rcParams[f"{name}tick.minor.width"]),
            color=kw.get("color", mpl.rcParams[f"{name}tick.color"]),
            clip_on=False, zorder=2.5))
