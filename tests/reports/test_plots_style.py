"""Report axes: every tick label in the same modest size, minor ones included."""

import numpy as np

from hid.reports.plots import new_figure, style_axes
from hid.reports.png import png_bytes

#: style_axes' tick label size [pt]
LABEL_PT = 8


def test_a_short_log_axis_labels_its_minor_ticks_at_the_major_size():
    fig = new_figure(5, 3)
    ax = fig.subplots()
    f = np.linspace(2, 9, 50)            # under a decade: matplotlib labels minor ticks
    ax.semilogx(f, f ** 2)
    style_axes(ax, "frequency [Hz]", "y")
    png_bytes(fig)                       # drawn as a report figure is
    minor = [t.label1 for t in ax.xaxis.get_minor_ticks() if t.label1.get_text()]
    major = [t.label1 for t in ax.xaxis.get_major_ticks() + ax.yaxis.get_major_ticks()
             if t.label1.get_text()]
    assert minor, "the axis should label its minor ticks"
    assert {t.get_fontsize() for t in minor + major} == {LABEL_PT}
