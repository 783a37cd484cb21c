"""A fixed, measured layout for report figures: constrained layout's result at a tenth of its cost.

Matplotlib's constrained layout finds each axes' margins by asking every axes for its
tight bounding box, which builds and measures every tick (major and minor) once more
before the figure is drawn: about half the time of drawing a report figure. The report's
figures are simple grids (``fig.subplots`` / ``add_subplot``, perhaps with gridspec
colorbars and legends anchored outside an axes), so :class:`MeasuredLayout` sizes the
margins from the texts themselves instead: the tick label strings the locators and
formatters will produce (measured as text, without building Tick artists), the axis
labels, titles, offset texts and anchored legends. It then sets one
:class:`~matplotlib.gridspec.GridSpec`'s ``left/right/bottom/top/wspace/hspace`` so that
nothing is clipped or overlaps. A figure it does not understand (figure legends,
suptitles, several grids, too little room) falls back to constrained layout.

It is a :class:`~matplotlib.layout_engine.LayoutEngine`, so it runs on every draw: a
figure a result's ``plot()`` returns lays itself out the same way in a notebook.
"""

from __future__ import annotations

import matplotlib as mpl
from matplotlib.layout_engine import ConstrainedLayoutEngine, LayoutEngine
from matplotlib.text import Text

#: white space kept around the figure's edge and between neighbouring texts [inches]
EDGE, GAP = 0.06, 0.08
SIDES = ("left", "right", "bottom", "top")


class MeasuredLayout(LayoutEngine):
    """Margins of one grid of axes sized from the measured tick labels, labels and titles."""

    _adjust_compatible = True
    _colorbar_gridspec = True     # colorbars share their parent's grid cell

    def execute(self, fig) -> None:
        grid = _single_grid(fig)
        if grid is None or not _apply(fig, grid, fig._get_renderer()):
            ConstrainedLayoutEngine().execute(fig)


def _single_grid(fig):
    """The one top-level GridSpec every axes sits in, or None (then constrained layout)."""
    if fig.legends or fig.subfigs or any(
            (t.get_text() if t is not None else "") for t in
            (getattr(fig, "_suptitle", None), getattr(fig, "_supxlabel", None),
             getattr(fig, "_supylabel", None))):
        return None
    grids = set()
    for ax in fig.axes:
        ss = ax.get_subplotspec()
        if ss is None:
            return None
        grids.add(ss.get_topmost_subplotspec().get_gridspec())
    return grids.pop() if len(grids) == 1 else None


def _apply(fig, grid, renderer) -> bool:
    """Set the grid's margins from the axes' needs (again while a legend is anchored
    outside its axes, until its overhang is covered); False if there is no room."""
    meter = _Meter(fig, renderer)
    base = {ax: meter.needs(ax) for ax in fig.axes if ax.get_visible()}
    needs = base
    for _ in range(10):   # an overhang grows as the axes shrink: converges geometrically
        if not _set_grid(fig, grid, needs):
            return False
        extra = {ax: meter.legend_overhang(ax) for ax in base}
        new = {ax: {s: max(b[s], extra[ax][s]) for s in SIDES} for ax, b in base.items()}
        if all(abs(new[ax][s] - needs[ax][s]) < 0.01 for ax in base for s in SIDES):
            return True
        needs = new
    return _set_grid(fig, grid, needs)


def _set_grid(fig, grid, needs: dict) -> bool:
    """Spread each grid row's and column's largest need into the GridSpec's parameters."""
    nrows, ncols = grid.get_geometry()
    left, right = [0.0] * ncols, [0.0] * ncols
    top, bottom = [0.0] * nrows, [0.0] * nrows
    for ax, n in needs.items():
        ss = ax.get_subplotspec()
        top_ss = ss.get_topmost_subplotspec()
        r0, r1 = top_ss.rowspan.start, top_ss.rowspan.stop - 1
        c0, c1 = top_ss.colspan.start, top_ss.colspan.stop - 1
        inner = ss.get_gridspec()   # a colorbar's nested grid: only its outer edges count
        first_col = inner is grid or ss.colspan.start == 0
        last_col = inner is grid or ss.colspan.stop == inner.ncols
        if first_col:
            left[c0] = max(left[c0], n["left"])
        if last_col:
            right[c1] = max(right[c1], n["right"])
        top[r0] = max(top[r0], n["top"])
        bottom[r1] = max(bottom[r1], n["bottom"])
    w, h = fig.get_size_inches()
    wsep = max([right[c] + left[c + 1] + GAP for c in range(ncols - 1)], default=0.0)
    hsep = max([bottom[r] + top[r + 1] + GAP for r in range(nrows - 1)], default=0.0)
    l_in, r_in = left[0] + EDGE, right[-1] + EDGE
    b_in, t_in = bottom[-1] + EDGE, top[0] + EDGE
    cell_w = (w - l_in - r_in - (ncols - 1) * wsep) / ncols
    cell_h = (h - b_in - t_in - (nrows - 1) * hsep) / nrows
    if cell_w < 0.25 * w / ncols or cell_h < 0.2 * h / nrows:
        return False
    grid.update(left=l_in / w, right=1 - r_in / w, bottom=b_in / h, top=1 - t_in / h,
                wspace=wsep / cell_w, hspace=hsep / cell_h)
    fig.subplots_adjust()     # moves every axes to its cell of the updated grid
    return True


class _Meter:
    """Text extents in inches, measured with the figure's renderer (cached by matplotlib)."""

    def __init__(self, fig, renderer) -> None:
        self.fig, self.renderer, self.dpi = fig, renderer, fig.dpi
        self.text = Text(0, 0, "")
        self.text.set_figure(fig)

    def size(self, s: str, fontsize, rotation: float = 0.0) -> tuple[float, float]:
        if not s:
            return 0.0, 0.0
        self.text.set_text(s)
        self.text.set_fontsize(fontsize)
        self.text.set_rotation(rotation)
        bb = self.text.get_window_extent(self.renderer)
        return bb.width / self.dpi, bb.height / self.dpi

    def artist(self, t) -> tuple[float, float]:
        if not t.get_visible() or not t.get_text():
            return 0.0, 0.0
        bb = t.get_window_extent(self.renderer)
        return bb.width / self.dpi, bb.height / self.dpi

    def needs(self, ax) -> dict[str, float]:
        """Inches each side of ``ax``'s box needs for its ticks, labels and titles."""
        need = dict.fromkeys(SIDES, 0.0)
        for axis, (lo, hi), across in ((ax.xaxis, ("bottom", "top"), 1),
                                       (ax.yaxis, ("left", "right"), 0)):
            band, first, last, offset = self._ticks(axis, across)
            label = self.artist(axis.label)[across] + axis.labelpad / 72 if \
                axis.label.get_text() else 0.0
            sides = {lo: band[0], hi: band[1]}
            sides[axis.get_label_position()] += label
            for side, v in sides.items():
                need[side] = max(need[side], v)
            # end tick labels stick out along the axis by half their size
            along = ("left", "right") if across == 1 else ("bottom", "top")
            need[along[0]] = max(need[along[0]], first / 2)
            need[along[1]] = max(need[along[1]], last / 2)
            if offset:   # "1e-3" at the axis' far end (x: below, right; y: above, left)
                side = "bottom" if across == 1 else "top"
                need[side] = max(need[side], band[0] + offset)
        titles = [self.artist(t)[1] for t in (ax.title, ax._left_title, ax._right_title)]
        if max(titles) > 0:
            need["top"] = max(need["top"], max(titles) + mpl.rcParams["axes.titlepad"] / 72)
        return need

    def _ticks(self, axis, across: int):
        """((near band, far band), first label's, last label's size along the axis, offset
        text height) in inches, from the labels the locators and formatters will make."""
        kw = axis.get_tick_params(which="major")
        near_on = kw.get("labelbottom", kw.get("labelleft", True))
        far_on = kw.get("labeltop", kw.get("labelright", False))
        name = "xtick" if across == 1 else "ytick"
        rc_size = mpl.rcParams[f"{name}.labelsize"]
        fontsize = {"major": kw.get("labelsize", rc_size),     # minor labels have their own
                    "minor": axis.get_tick_params(which="minor").get("labelsize", rc_size)}
        rotation = kw.get("labelrotation", 0.0)
        pad = (kw.get("size", mpl.rcParams[f"{name}.major.size"])
               + kw.get("pad", mpl.rcParams[f"{name}.major.pad"])) / 72
        labels = _tick_labels(axis) if (near_on or far_on) else []
        sizes = [self.size(s, fontsize[which], rotation) for s, which in labels]
        if not sizes:
            return (pad if near_on else 0.0, 0.0), 0.0, 0.0, 0.0
        extent = max(s[across] for s in sizes) + pad
        offset = axis.major.formatter.get_offset() if hasattr(
            axis.major.formatter, "get_offset") else ""
        off_h = self.size(offset, fontsize["major"])[1] + 0.04 if offset else 0.0
        return ((extent if near_on else 0.0, extent if far_on else 0.0),
                sizes[0][1 - across], sizes[-1][1 - across], off_h)

    def legend_overhang(self, ax) -> dict[str, float]:
        """How far a legend anchored outside ``ax`` sticks out of its box [inches]."""
        out = dict.fromkeys(SIDES, 0.0)
        leg = ax.get_legend()
        if leg is None or not leg.get_visible() or \
                tuple(leg.get_bbox_to_anchor().bounds) == tuple(ax.bbox.bounds):
            return out
        box, lb = ax.get_position(original=True).transformed(self.fig.transFigure), \
            leg.get_window_extent(self.renderer)
        d = self.dpi
        out["left"] = max(0.0, (box.x0 - lb.x0) / d)
        out["right"] = max(0.0, (lb.x1 - box.x1) / d)
        out["bottom"] = max(0.0, (box.y0 - lb.y0) / d)
        out["top"] = max(0.0, (lb.y1 - box.y1) / d)
        return out


def _tick_labels(axis) -> list[tuple[str, str]]:
    """The tick labels the axis will draw, as (text, 'major' or 'minor'), in order along
    the axis, without creating Tick artists."""
    lo, hi = sorted(axis.get_view_interval())
    tol = 1e-9 * max(abs(lo), abs(hi), 1e-300)

    def shown(locs):
        return [x for x in locs if lo - tol <= x <= hi + tol]

    major = shown(axis.get_majorticklocs())
    pairs = [(x, s, "major") for x, s in
             zip(major, axis.major.formatter.format_ticks(major), strict=True)]
    minor = shown(axis.get_minorticklocs())
    if minor:
        pairs += [(x, s, "minor") for x, s in
                  zip(minor, axis.minor.formatter.format_ticks(minor), strict=True)]
        # format_ticks set the major formatter's state last for the draw that follows
        axis.major.formatter.format_ticks(major)
    return [(s, which) for _, s, which in sorted(pairs) if s]
