"""Decay figures (thesis Figure 5.3): a free decay with its envelope and fitted curve.

Takes the :class:`hid.identification.decay.DecayFit` the fit produced (data, fitted
curve, baseline, envelope, the peaks the log decrement used); nothing is refitted here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hid.reports.params_section import fmt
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
    fig = new_figure(4.2)
    ax, axr = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    t = np.asarray(d.t)
    sl = decimate(len(t))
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
    style_axes(ax, ylabel=f"displacement [{length_unit}]", title=title)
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
                     d.envelope_kind, fmt(d.residual_rms), fmt(d.noise_rms)])
    return rows


DECAY_HEADER = ["recording", "start [s]", "f_d [Hz]", "f_n [Hz]", "ζ (fit)", "ζ (log dec.)",
                "ζ (eq 5.1)", "cycles", "envelope", "residual rms [m]", "noise rms [m]"]
