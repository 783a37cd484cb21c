"""Report figures are drawn once, to an 8-bit RGB PNG with the pixels savefig gives.

``Figure.savefig`` draws a figure with a layout engine twice (a dry draw for the layout,
then the real one); :func:`hid.reports.raster.render_rgb` lays it out and draws it once.
The oracle is matplotlib's own ``savefig`` on an identical figure, decoded to pixels.
"""

import io
import multiprocessing as mp

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from hid.reports.document import Document
from hid.reports.plots import legend, new_figure, style_axes
from hid.reports.png import PNG_DPI, png_bytes
from hid.reports.prerender import render_figures
from hid.reports.raster import MATH, render_rgb


def _figure(layout="measured"):
    """A report-like figure: log axes, legend, title, 2 x 2 grid."""
    fig = new_figure(4.0) if layout == "measured" else Figure(figsize=(7.5, 4.0),
                                                              layout="constrained")
    f = np.logspace(0, 3, 400)
    for k, ax in enumerate(fig.subplots(2, 2).flat):
        ax.loglog(f, 1 / np.abs(1 - (f / (30 + k)) ** 2 + 0.1j * f / 30), label="model")
        ax.semilogx(f, np.ones_like(f), "--", label="one")
        style_axes(ax, "frequency [Hz]", "magnitude", f"panel {k}")
        legend(ax)
    return fig


def _pixels(png: bytes) -> tuple[str, np.ndarray]:
    with Image.open(io.BytesIO(png)) as im:
        return im.mode, np.asarray(im.convert("RGB"))


def _savefig_pixels(fig) -> np.ndarray:
    from hid.reports.log_labels import plain_log_labels
    from hid.reports.log_minor import lighten

    plain_log_labels(fig)        # as png_bytes does before drawing
    lighten(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=PNG_DPI, facecolor="white")
    mode, px = _pixels(buf.getvalue())
    with Image.open(io.BytesIO(buf.getvalue())) as im:
        assert np.asarray(im)[..., 3].min() == 255      # opaque: dropping alpha loses nothing
    return px


@pytest.mark.parametrize("layout", ["measured", "constrained"])
def test_the_png_has_the_pixels_of_savefig_in_rgb(layout):
    png = png_bytes(_figure(layout))
    mode, px = _pixels(png)
    with Image.open(io.BytesIO(png)) as im:
        assert im.mode == "RGB" and im.info.get("interlace", 0) == 0   # 8-bit, plain
    expected = _savefig_pixels(_figure(layout))
    assert px.shape == expected.shape
    assert np.array_equal(px, expected)


def _count_draws(monkeypatch):
    counts: dict[int, int] = {}
    real = Figure.draw

    def draw(self, renderer):
        counts[id(self)] = counts.get(id(self), 0) + 1
        return real(self, renderer)
    monkeypatch.setattr(Figure, "draw", draw)
    return counts


def test_each_figure_of_a_report_is_drawn_once(monkeypatch):
    doc = Document("t")
    figs = [_figure(), _figure("constrained"), _figure()]
    for fig in figs:
        doc.section("s").figure(fig, "c")
    counts = _count_draws(monkeypatch)
    render_figures(doc, jobs=1)
    assert counts == {id(f): 1 for f in figs}
    assert all(b.png.startswith(b"\x89PNG") for b in doc.figures)
    counts.clear()           # the oracle: savefig draws a laid-out figure twice
    _figure().savefig(io.BytesIO(), format="png", dpi=PNG_DPI)
    assert list(counts.values()) == [2]


def test_the_figure_keeps_its_canvas_layout_and_dpi():
    fig = _figure()
    canvas, engine, dpi = fig.canvas, fig.get_layout_engine(), fig.dpi
    rgb = render_rgb(fig, 70)
    assert rgb.dtype == np.uint8 and rgb.shape == (round(4.0 * 70), round(7.5 * 70), 3)
    assert fig.canvas is canvas and fig.get_layout_engine() is engine and fig.dpi == dpi


def _math_figure():
    """A report-like figure with a mathtext label (log tick labels are plain text:
    hid.reports.log_labels)."""
    fig = _figure()
    fig.axes[0].set_ylabel(r"$\omega_n\,\zeta$ [rad/s]")
    return fig


def test_figures_share_parsed_mathtext_and_a_fork_starts_without_it():
    png_bytes(_math_figure())
    before = MATH._parse_cached.cache_info()
    png_bytes(_math_figure())
    after = MATH._parse_cached.cache_info()
    assert before.currsize > 0
    assert after.misses == before.misses and after.hits > before.hits   # parsed once
    if "fork" not in mp.get_all_start_methods():
        return
    with mp.get_context("fork").Pool(1) as pool:   # a parse holds open fonts: not inherited
        assert pool.apply(_cache_size) == 0


def _cache_size() -> int:
    return MATH._parse_cached.cache_info().currsize


def test_figures_share_measured_text_sizes(monkeypatch):
    from matplotlib.backends.backend_agg import RendererAgg

    png_bytes(_figure())
    calls = []
    real = RendererAgg.get_text_width_height_descent

    def measure(self, s, prop, ismath):
        calls.append(s)
        return real(self, s, prop, ismath)
    monkeypatch.setattr(RendererAgg, "get_text_width_height_descent", measure)
    first = png_bytes(_figure())
    assert calls == []              # every text of an identical figure measured already
    png_bytes(_figure(), dpi=PNG_DPI + 1)
    assert calls                    # another resolution: measured again
    assert _pixels(first)[1].shape == _savefig_pixels(_figure()).shape


def test_without_matplotlibs_private_helpers_savefig_draws_the_same_pixels(monkeypatch):
    """A matplotlib whose private helpers moved (AttributeError) still gets the figure,
    through savefig, pixel for pixel."""
    import hid.reports.raster as raster

    def moved(fig, dpi):
        raise AttributeError("'Figure' object has no attribute '_cm_set'")

    monkeypatch.setattr(raster, "_drawn_once", moved)
    mode, px = _pixels(png_bytes(_figure("constrained")))
    assert mode == "RGB" and np.array_equal(px, _savefig_pixels(_figure("constrained")))
