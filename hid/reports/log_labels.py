"""Log axes' tick labels as plain text ("10³", "2×10¹") instead of mathtext.

Matplotlib labels a log axis with mathtext (``$\\mathdefault{10^{3}}$``): every new label
string is parsed by a pyparsing grammar (about 25 ms each, in every process that draws)
and laid out box by box on every draw; in the demo's report that was about a tenth of
the time of drawing its figures. :func:`plain_log_labels` gives each log axis a
formatter that chooses which ticks to label exactly as matplotlib's does (it *is*
matplotlib's :class:`~matplotlib.ticker.LogFormatterSciNotation`, with the same
settings) and writes the label with Unicode superscripts, which DejaVu Sans (the
report's font) has; a coefficient times 10⁰ (the ticks of an axis within one decade) is
written as the number alone.
"""

from __future__ import annotations

import re

from matplotlib.ticker import LogFormatterSciNotation

_SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")
#: what LogFormatterSciNotation writes: [sign][coefficient\times]base^{exponent}, or a
#: plain number (an exponent under axes.formatter.min_exponent, or zero)
_MATH = re.compile(r"^\$\\mathdefault\{(-?)(?:([0-9.e+-]+)\\times)?"
                   r"(?:([0-9.]+)\^\{(-?[0-9]+)\})?([0-9.e+-]*)\}\$$")


def plain(label: str) -> str:
    """A label of matplotlib's log formatter as plain text with superscripts (a label
    in any other form is returned as it is)."""
    m = _MATH.match(label)
    if m is None:
        return label
    sign, coeff, base, exponent, number = m.groups()
    text = "−" if sign else ""
    if coeff and exponent == "0":        # 4.255×10⁰ (a log axis within a decade)
        return text + coeff
    if coeff:
        text += coeff + "×"
    if base:
        text += base + exponent.translate(_SUPERSCRIPT)
    return text + number.replace("-", "−")


class PlainLogFormatter(LogFormatterSciNotation):
    """:class:`~matplotlib.ticker.LogFormatterSciNotation` whose labels are plain text."""

    def __call__(self, x, pos=None) -> str:
        return plain(super().__call__(x, pos))


def plain_log_labels(fig) -> None:
    """Make every log-axis formatter of ``fig`` that is matplotlib's default (major and
    minor ticks) a :class:`PlainLogFormatter`: the same object, so every setting and
    the state matplotlib keeps in it stay (the subclass adds none)."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for ticker in (axis.major, axis.minor):
                if type(ticker.formatter) is LogFormatterSciNotation:
                    ticker.formatter.__class__ = PlainLogFormatter


__all__ = ["PlainLogFormatter", "plain", "plain_log_labels"]
