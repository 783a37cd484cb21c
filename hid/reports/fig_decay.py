"""Decay figures (thesis Figure 5.3): a free decay with its envelope and fitted curve.

Takes the :class:`hid.identification.decay.DecayFit` the fit produced (data, fitted
curve, baseline, envelope, the peaks the log decrement used); nothing is refitted here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hid.reports.format import fmt
from hid.reports.plots import (
    C_MEAS,
    C_MODEL,
    C_THIRD,
    decimate,
    legend,
    mpl_text,
    new_figure,
    style_axes,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from hid.identification.decay import DecayFit


def decay_figure(d: DecayFit, length_unit: str = "m", m_per_unit: float = 1.0) -> Figure:
    """Measured decay, fitted damped sinusoid, baseline +- envelope, and the residual.

    ``length_unit``/``m_per_unit`` draw displacement in the lab's sensor unit.
    """
    quantity = getattr(d, "quantity", "displacement")
    if quantity != "displacement":      # a velocity or acceleration sensor: its SI unit
        length_unit, m_per_unit = d.unit, 1.0
    fig = new_figure(4.2)
    ax, axr = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    t = np.asarray(d.t)
    sl = decimate(len(t), 4000, [d.data, np.asarray(d.data) - np.asarray(d.fit)])
    scale = 1.0 / m_per_unit
    ax.plot(t[sl], np.asarray(d.data)[sl] * scale, ".", ms=1.5, color=C_MEAS, label="measured")
    ax.plot(t[sl], np.asarray(d.fit)[sl] * scale, "-", lw=1.0, color=C_MODEL,
            label="fitted damped sinusoid")
    base, env = np.asarray(d.baseline), np.asarray(d.envelope)
    for sign in (1, -1):
        ax.plot(t[sl], (base + sign * env)[sl] * scale, "--", lw=0.9, color=C_THIRD,
                label="exponential envelope" if sign == 1 else None)
    if len(getattr(d, "peaks_t", [])):
        pt = np.asarray(d.peaks_t)
        pb = np.interp(pt, t, base)
        ax.plot(pt, (pb + np.asarray(d.peaks_u)) * scale, "o", ms=3, mfc="none", color="#000000",
                label="peaks (log decrement)")
    title = (f"{mpl_text(d.recording or 'decay')}: f_d = {fmt(d.f_d)} Hz, ζ = {fmt(d.zeta)} "
             f"(log decrement {fmt(d.zeta_logdec)}), {d.envelope_kind} envelope")
    style_axes(ax, ylabel=f"{quantity} [{length_unit}]", title=title)
    legend(ax, loc="upper right")
    axr.plot(t[sl], (np.asarray(d.data) - np.asarray(d.fit))[sl] * scale, lw=0.6, color="#444444")
    style_axes(axr, xlabel="time from release [s]", ylabel=f"residual [{length_unit}]")
    return fig


def decay_rows(decays) -> list[list[str]]:
    """One row per decay: frequency, damping by both methods, envelope kind, residual."""
    rows = []
    for d in decays:
        rows.append([d.recording or "–", fmt(d.t_start), fmt(d.f_d), fmt(d.omega_n / (2 * np.pi)),
                     fmt(d.zeta), fmt(d.zeta_logdec), fmt(d.zeta_eq51), str(d.n_cycles),
                     d.envelope_kind, f"{fmt(d.residual_rms)} {_unit(d)}",
                     f"{fmt(d.noise_rms)} {_unit(d)}",
                     _used(d)])
    return rows


def _used(d) -> str:
    if not getattr(d, "reliable", True):
        return "NO (see warnings)"
    mode = getattr(d, "mode", 0)
    return "yes" if not mode else f"no (further mode {mode}: reported)"


def _unit(d) -> str:
    return getattr(d, "unit", "m")


def determined_table(decays) -> list[list[str]]:
    """What the reliable decays fix without a mass: f_d, f_n, zeta, k/m, c_m/m ± std."""
    from hid.identification.decay import DecayAnalysis
    from hid.identification.decay_result import determined_rows

    an = DecayAnalysis(list(decays))
    rows = []
    for mass in sorted({d.added_mass for d in decays if getattr(d, "reliable", True)}):
        for label, value, std, unit in determined_rows(an.determined(mass)):
            rows.append([f"{mass * 1e3:g} g" if mass else "–", label, fmt(value), fmt(std),
                         unit])
    return rows


def mode_rows(decays) -> list[list[str]]:
    """One row per mode of a record ringing in several: f_n, zeta, amplitude, 95 % intervals."""
    from hid.identification.decay import DecayAnalysis

    modes = DecayAnalysis(list(decays)).modes()
    if len(modes) < 2:
        return []
    def band(v: float, lo: float, hi: float, digits: int) -> str:
        return f"{v:.{digits}g} [{lo:.{digits}g}, {hi:.{digits}g}]"   # the interval shows

    return [[str(m["mode"]), band(m["f_n_hz"], *m["f_n_hz_95"], 7),
             band(m["zeta"], *m["zeta_95"], 4), fmt(m["amplitude_m"]), str(m["n"]),
             m["method"], "yes" if m["reliable"] else "NO (see warnings)"] for m in modes]


MODES_HEADER = ["mode", "f_n [Hz] [95 %]", "ζ [95 %]", "amplitude [m]", "decays", "method",
                "reliable"]
DECAY_HEADER = ["recording", "start [s]", "f_d [Hz]", "f_n [Hz]", "ζ (fit)", "ζ (log dec.)",
                "ζ (eq 5.1)", "cycles", "envelope", "residual rms", "noise rms", "used"]
DETERMINED_HEADER = ["added mass", "quantity", "value", "std", "unit"]
