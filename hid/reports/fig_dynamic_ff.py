"""The dynamic force feedforward in the design report: its filter, costs and the
tracking it buys (:class:`hid.design.dynamic_ff.DynamicFeedforward`)."""

from __future__ import annotations

import numpy as np

from hid.reports.params_section import fmt
from hid.reports.plots import SCHEME_COLOURS, TITLE_Y, legend, new_figure, style_axes


def dynamic_ff_figure(dff):
    """|1 - x/r| and the deformation per external force, static ff_if vs dynamic."""
    fig = new_figure(3.8)
    ax1, ax2 = fig.subplots(1, 2)
    f = dff.freq_hz
    for ax, st, dy, ylab in ((ax1, dff.tracking_static, dff.tracking_dynamic, "|1 - x/r|"),
                             (ax2, dff.compliance_static, dff.compliance_dynamic,
                              "|x / F_ext| [m/N]")):
        ax.loglog(f, st, color=SCHEME_COLOURS["ff_if"], lw=1.2, label="static FF_if (R F/Bl)")
        ax.loglog(f, dy, color="#2b8a3e", lw=1.2,
                  label=f"dynamic, order {dff.filter.order}, {fmt(dff.filter.cutoff_hz)} Hz")
        ax.axvspan(dff.band_hz[0], dff.band_hz[-1], color="#dddddd", alpha=0.4, lw=0)
        style_axes(ax, "frequency [Hz]", ylab)
        legend(ax, loc="lower right")
    ax1.set_title(f"Tracking error, Kp = {fmt(dff.kp)} V/m", fontsize=10, y=TITLE_Y)
    ax2.set_title("Actuator deformation per external force", fontsize=10, y=TITLE_Y)
    return fig


def add_dynamic_ff(sec, res) -> None:
    """Table and figure of the design's dynamic feedforward (ff_if designs)."""
    if getattr(res, "primary", None) != "ff_if":
        return
    dff = getattr(res, "dynamic_ff", None)
    if dff is None:
        sec.para("dynamic feedforward (eq 6.1): no filter keeps the delay margin and the "
                 "load-cell noise within bounds; the static ff_if is the design", "note")
        return
    s = dff.summary()
    dm = lambda v: "∞" if not np.isfinite(v) else fmt(v * 1e3)  # noqa: E731
    sec.table(["quantity", "static ff_if", "dynamic"], [
        ["filter", "–", f"Butterworth order {dff.filter.order}, {fmt(dff.filter.cutoff_hz)} Hz"],
        ["delay margin [ms]", dm(dff.delay_margin_static), dm(dff.delay_margin)],
        ["displacement noise from the load cell [m rms]", fmt(dff.noise_x_static),
         fmt(dff.noise_x)],
        ["tracking error rms in the band", fmt(s["tracking_error_rms_static"]),
         fmt(s["tracking_error_rms_dynamic"])],
        ["deformation per force rms in the band [m/N]", fmt(s["compliance_rms_static"]),
         fmt(s["compliance_rms_dynamic"])],
        ["Kp limits with the filter [V/m]", "–",
         f"{fmt(dff.kp_limits[0])}–{fmt(dff.kp_limits[1])}"],
    ], align="lrr", caption="Dynamic force feedforward (R + L s H) F / Bl, eq 4.5 / 6.1 made "
       "proper; band " f"{fmt(dff.band_hz[0])}–{fmt(dff.band_hz[-1])} Hz")
    if dff.note:
        sec.para(dff.note, "note")
    sec.figure(dynamic_ff_figure(dff), "Tracking with and without the dynamic feedforward.",
               "dynamic-ff")
