"""The report's cheap figure layout and light log minor ticks show what constrained layout
and matplotlib's own minor ticks show: nothing clipped or overlapping, same positions."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import LogLocator

from hid.reports.layout import MeasuredLayout
from hid.reports.log_minor import lighten
from hid.reports.plots import new_figure, style_axes
from hid.reports.png import png_bytes


def _busy(fig):
    """A 2 x 2 grid with titles, long tick labels, a colorbar, a twin axis and a legend
    anchored below its axes (the report's hardest cases)."""
    axes = fig.subplots(2, 2).ravel()
    f = np.logspace(-1, 3, 300)
    axes[0].loglog(f, 1e-4 / np.abs(1 - (f / 12) ** 2 + 0.05j * f / 12), label="model")
    style_axes(axes[0], "frequency [Hz]", "receptance |H| [m/N]", "Delay tau = 2 ms")
    sc = axes[1].scatter(np.linspace(-60, 20, 50), np.linspace(-1e5, 1e5, 50),
                         c=np.linspace(0, 2e5, 50))
    fig.colorbar(sc, ax=axes[1], shrink=0.85, label="Ki [V/(m s)]")
    style_axes(axes[1], "Re(s) [1/s]", "Im(s) [rad/s]", "PI integral gain Ki (Fig 6.28)")
    axes[2].plot(np.linspace(0, 1e4, 20), np.linspace(1300, 2900, 20), label="FF_if Kp_max")
    axes[2].plot([4000], [1478], "*", label="design point")
    axes[2].twinx().set_ylabel("Kp [V/in controller]")
    style_axes(axes[2], "specimen stiffness K [N/m]", "Kp [V/m at the coil]", "Gains")
    axes[2].legend(loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=2,
                   fontsize=7.5)
    axes[3].plot(np.linspace(0, 30, 100), 0.0025 * np.sin(np.linspace(0, 30, 100)))
    style_axes(axes[3], "time [s]", "tracking error [m]", "Tracking error")
    return fig


def _texts(fig, renderer):
    out = []
    for ax in fig.axes:
        for t in [ax.title, ax.xaxis.label, ax.yaxis.label, *ax.get_xticklabels(),
                  *ax.get_yticklabels(), ax.xaxis.get_offset_text(),
                  ax.yaxis.get_offset_text()]:
            if t.get_visible() and t.get_text():
                out.append((ax, t, t.get_window_extent(renderer)))
        if ax.get_legend() is not None:
            out.append((ax, ax.get_legend(), ax.get_legend().get_window_extent(renderer)))
    return out


def _overlap(a, b, tol=1.0) -> bool:
    return (min(a.x1, b.x1) - max(a.x0, b.x0) > tol) and (min(a.y1, b.y1) - max(a.y0, b.y0) > tol)


def test_busy_figure_nothing_clipped_nothing_overlaps():
    fig = _busy(new_figure(6.2))
    assert isinstance(fig.get_layout_engine(), MeasuredLayout)
    png_bytes(fig)                         # as the report draws it (runs the layout)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    W, H = fig.bbox.width, fig.bbox.height
    texts = _texts(fig, renderer)
    assert len(texts) > 30
    for _, t, bb in texts:                 # inside the figure (1 px tolerance)
        assert bb.x0 >= -1 and bb.y0 >= -1 and bb.x1 <= W + 1 and bb.y1 <= H + 1, t
    # texts of different axes never overlap, nor a text another axes' plotting area
    # (a colorbar and a twin share their parent's cell)
    for (ax1, t1, b1), (ax2, t2, b2) in itertools.combinations(texts, 2):
        if ax1 is not ax2 and ax1.get_subplotspec().get_topmost_subplotspec() != \
                ax2.get_subplotspec().get_topmost_subplotspec():
            assert not _overlap(b1, b2), (t1, t2)
    for ax, t, bb in texts:
        for other in fig.axes:
            if other.get_subplotspec().get_topmost_subplotspec() != \
                    ax.get_subplotspec().get_topmost_subplotspec():
                assert not _overlap(bb, other.bbox), (t, other)


def test_axes_as_large_as_constrained_layout_gives_them():
    """Not wasteful: the plotting area is within 15 % of constrained layout's."""
    def area(fig):
        FigureCanvasAgg(fig).draw()
        return sum(ax.bbox.width * ax.bbox.height for ax in fig.axes
                   if not hasattr(ax, "_colorbar"))

    ours = area(_busy(new_figure(6.2)))
    theirs = area(_busy(Figure(figsize=(7.5, 6.2), layout="constrained")))
    assert ours == pytest.approx(theirs, rel=0.15)


def test_figure_legend_falls_back_to_constrained_layout():
    fig = new_figure(3.0)
    ax = fig.subplots()
    ax.plot([1, 2], [3, 4], label="a")
    fig.legend(loc="outside right upper")
    FigureCanvasAgg(fig).draw()
    assert fig.legends[0].get_window_extent().x1 <= fig.bbox.width + 1
    assert ax.bbox.x1 < fig.legends[0].get_window_extent().x0


@pytest.mark.parametrize("lo, hi", [(0.3, 20.0), (0.5, 2e3), (1e-3, 1e5)])
def test_light_minor_ticks_sit_where_matplotlib_puts_them(lo, hi):
    """Positions and style of the artists = matplotlib's own minor ticks (its LogLocator)."""
    fig = new_figure(3.0)
    ax = fig.subplots()
    ax.loglog([lo, hi], [1, 10])
    ax.set_xlim(lo, hi)
    style_axes(ax, "f [Hz]", "|H|")
    expected = LogLocator(subs="auto").tick_values(lo, hi)
    expected = expected[(expected >= lo) & (expected <= hi)]
    expected = expected[~np.isclose(np.log10(expected) % 1, 0) &
                        ~np.isclose(np.log10(expected) % 1, 1)]    # majors are not minor
    lighten(fig)
    grid = [c for c in ax.collections if c.get_transform() == ax.get_xaxis_transform()]
    assert len(grid) == 1
    xs = np.array([seg[0, 0] for seg in grid[0].get_segments()])
    np.testing.assert_allclose(np.sort(xs), np.sort(expected), rtol=1e-12)
    assert grid[0].get_linewidths()[0] == pytest.approx(0.6)         # style_axes' grid
    assert len(ax.xaxis.get_minorticklocs()) == 0                  # no Tick for them


def test_short_log_axis_keeps_matplotlib_minor_ticks_and_labels():
    fig = new_figure(3.0)
    ax = fig.subplots()
    ax.semilogx([2.0, 8.0], [1, 2])
    ax.set_xlim(2.0, 8.0)
    lighten(fig)
    assert isinstance(ax.xaxis.get_minor_locator(), LogLocator)
    assert not ax.collections


def test_minor_tick_labels_of_a_short_log_axis_are_measured_at_their_own_size():
    """A log axis under a decade is labelled by its minor ticks (rcParams size, not the
    major labels' 8 pt): the axis label stays clear of them and inside the figure."""
    fig = new_figure(3.0)
    ax = fig.subplots()
    ax.semilogy(np.linspace(1, 10, 50), np.linspace(4.237, 4.261, 50))
    style_axes(ax, "frequency [Hz]", "|H| [A/V]")
    png_bytes(fig)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    r = canvas.get_renderer()
    lo, hi = ax.get_ylim()
    labels = [t for t in ax.get_yticklabels(minor=True) + ax.get_yticklabels()
              if t.get_text() and lo <= t.get_position()[1] <= hi]
    assert labels
    ylabel = ax.yaxis.label.get_window_extent(r)
    assert ylabel.x0 >= -1
    assert ylabel.x1 <= min(t.get_window_extent(r).x0 for t in labels) + 1


def test_log_axis_with_labelled_minor_ticks_keeps_them():
    """1.3 decades: matplotlib labels some minor ticks (6e-1 ... 6e0); they must stay."""
    fig = new_figure(3.0)
    ax = fig.subplots()
    ax.semilogy([1, 2], [0.35, 7.0])
    ax.set_ylim(0.35, 7.0)
    lighten(fig)
    assert isinstance(ax.yaxis.get_minor_locator(), LogLocator)
    assert any(t.get_text() for t in ax.get_yticklabels(minor=True))
