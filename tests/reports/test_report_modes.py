"""The report lists every mode of a record ringing in several, with 95 % intervals
(issue 19 item 5): the table beside the per-decay rows, from the same joint fit."""

import numpy as np

from hid.data.recording import Channel, Recording
from hid.identification.decay import analyse_recording
from hid.reports.document import Section, Table
from hid.reports.fit_section import add_decays

#: f_n of the two modes in the table to 0.05 %
F_REL = 5e-4


def test_report_has_a_modes_table_with_intervals():
    fs = 1000.0
    t = np.arange(6000) / fs
    x = np.zeros_like(t)
    for f, z, x0 in ((12.0, 0.01, 2e-3), (31.0, 0.02, 1e-3)):       # closed-form free decays
        w = 2 * np.pi * f
        a, wd = z * w, w * np.sqrt(1 - z * z)
        x += x0 * np.exp(-a * t) * (np.cos(wd * t) + a / wd * np.sin(wd * t))
    q = x + np.random.default_rng(1).normal(0, 1e-5, len(t))
    an = analyse_recording(Recording("two", fs, [Channel("x", "displacement", q, "m", "m")],
                                     "current-off", "decay"))
    sec = Section("fit")
    add_decays(sec, an.decays)
    (table,) = [b for b in sec.blocks if isinstance(b, Table) and b.header[0] == "mode"]
    assert len(table.rows) == 2
    for row, f in zip(table.rows, (12.0, 31.0), strict=True):
        value, interval = row[1].split(" [")
        lo, hi = (float(v) for v in interval.rstrip("]").split(", "))
        assert abs(float(value) / f - 1) < F_REL and lo < float(value) < hi
        assert row[-1] == "yes"
