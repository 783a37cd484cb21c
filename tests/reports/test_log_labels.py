"""Log tick labels in plain text: the same ticks labelled as matplotlib's mathtext
formatter labels, each label read back to the number matplotlib's label reads as, and no
mathtext parsed for a log figure."""

import math
import re

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.ticker import LogFormatterSciNotation

from hid.reports.log_labels import PlainLogFormatter, plain, plain_log_labels
from hid.reports.png import png_bytes
from hid.reports.raster import MATH

#: a label and its tick agree to the label's printed digits
LABEL_REL = 1e-3
SUP = dict(zip("⁰¹²³⁴⁵⁶⁷⁸⁹⁻", "0123456789-", strict=True))


def _read_plain(label: str) -> float:
    """The number a plain label shows (written here, not by the module)."""
    text = label.replace("−", "-")
    m = re.fullmatch(r"(-?)(?:([0-9.]+)×)?10([⁰¹²³⁴⁵⁶⁷⁸⁹⁻]+)", text)
    if m is None:
        return float(text)
    sign, coeff, exp = m.groups()
    value = float(coeff or 1.0) * 10.0 ** int("".join(SUP[c] for c in exp))
    return -value if sign else value


def _read_mathtext(label: str) -> float:
    """The number one of matplotlib's log labels shows."""
    body = re.fullmatch(r"\$\\mathdefault\{(.*)\}\$", label).group(1)
    m = re.fullmatch(r"(-?)(?:([0-9.]+)\\times)?10\^\{(-?[0-9]+)\}", body)
    if m is None:
        return float(body)
    sign, coeff, exp = m.groups()
    value = float(coeff or 1.0) * 10.0 ** int(exp)
    return -value if sign else value


@pytest.mark.parametrize("lo, hi", [(1.0, 1e3), (0.3, 5.0), (4.24, 4.26), (1e-6, 1e2),
                                    (2.0, 30.0), (0.02, 0.09)])
@pytest.mark.parametrize("which", ["major", "minor"])
def test_the_same_ticks_are_labelled_with_the_same_numbers(lo, hi, which):
    fig = Figure()
    ax = fig.add_subplot()
    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    theirs = getattr(ax.xaxis, which).formatter
    assert type(theirs) is LogFormatterSciNotation
    locs = [x for x in getattr(ax.xaxis, f"get_{which}_locator")()() if lo <= x <= hi]
    expected = theirs.format_ticks(locs)
    plain_log_labels(fig)
    ours = getattr(ax.xaxis, which).formatter
    assert isinstance(ours, PlainLogFormatter)
    got = ours.format_ticks(locs)
    assert [bool(g) for g in got] == [bool(e) for e in expected]
    assert any(got) or which == "minor" or hi / lo < 10     # within a decade: minors
    for x, g, e in zip(locs, got, expected, strict=True):
        if g:
            assert "$" not in g
            assert _read_plain(g) == pytest.approx(_read_mathtext(e), rel=1e-12)
            assert _read_plain(g) == pytest.approx(x, rel=LABEL_REL)


def test_plain_labels():
    assert plain(r"$\mathdefault{10^{3}}$") == "10³"
    assert plain(r"$\mathdefault{10^{-12}}$") == "10⁻¹²"
    assert plain(r"$\mathdefault{2\times10^{1}}$") == "2×10¹"
    assert plain(r"$\mathdefault{-10^{2}}$") == "−10²"
    assert plain(r"$\mathdefault{4.255\times10^{0}}$") == "4.255"
    assert plain(r"$\mathdefault{0}$") == "0"
    assert plain("") == ""
    assert plain("1.5") == "1.5"             # not a log label: as it is


def test_a_log_figure_parses_no_mathtext():
    fig = Figure(figsize=(4, 3))
    ax = fig.add_subplot()
    f = np.logspace(-1, 4, 50)
    ax.loglog(f, 1 / f)
    before = MATH._parse_cached.cache_info().misses
    png_bytes(fig)
    assert MATH._parse_cached.cache_info().misses == before
    labels = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
    assert labels and all("$" not in t for t in labels)
    assert {_read_plain(t) for t in labels} >= {10.0 ** k for k in range(0, 4)}
    assert math.isclose(_read_plain("10⁻¹"), 0.1)
