"""FRF figures: magnitude and phase, measured against model, coherence and residuals.

The thesis's Figures 5.5-5.15 style: one figure per measured path, the model's prediction
(computed by :mod:`hid.models` from a parameter set, never here) drawn over the data.
"""

from __future__ import annotations

import re

import numpy as np

from hid.data.recording import FRF
from hid.reports.plots import (
    C_MEAS,
    C_MODEL,
    C_WARN,
    legend,
    mpl_text,
    new_figure,
    style_axes,
)

ROLE_UNIT = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s²", "current": "A",
             "stimulus": "V", "voltage": "V", "force": "N"}
MODE_WORD = {"voltage": "voltage mode", "current": "current mode", "current-off": "current off"}
#: coherence below this is drawn as a warning band (a common rule of thumb for H1 FRFs)
LOW_COHERENCE = 0.8
#: colour of poorly measured (low-coherence) lines
POOR_COLOUR = "#b8c4d6"


def frf_unit(frf: FRF) -> str:
    out, inp = ROLE_UNIT.get(frf.output, "?"), ROLE_UNIT.get(frf.input, "?")
    if out == inp:
        return "1"
    return f"{out}/{inp}"


def frf_title(frf: FRF) -> str:
    """'xs_c: displacement / stimulus, current mode (name)'."""
    name = f" ({frf.name})" if frf.name else ""
    return f"{frf.path}: {frf.output} / {frf.input}, {MODE_WORD.get(frf.mode, frf.mode)}{name}"


def figure_names(frfs: list) -> list[str]:
    """A figure name per FRF (anything with ``path`` and ``name``): ``frf-<path>``, and
    ``frf-<path>-<name>`` where several FRFs share a path (impedances with added masses),
    so every curve has its own figure name."""
    paths = [f.path for f in frfs]
    out: list[str] = []
    for i, f in enumerate(frfs):
        name = f"frf-{f.path}"
        if paths.count(f.path) > 1:
            tag = re.sub(r"[^\w.+-]+", "_", str(f.name or "")).strip("_") or str(i + 1)
            name += f"-{tag}"
        while name in out:
            name += f"-{i + 1}"
        out.append(name)
    return out


def normalised_residual(measured: FRF, model: np.ndarray) -> tuple[np.ndarray, str]:
    """Residual per line: in standard deviations when the variance is known, else relative."""
    diff = np.abs(measured.response - model)
    if measured.variance is not None and np.all(measured.variance > 0):
        return diff / np.sqrt(measured.variance), "residual [σ]"
    return diff / np.maximum(np.abs(model), 1e-300), "rel. residual"


def frf_figure(measured: FRF, model: FRF | None = None, model_label: str = "model",
               dense: FRF | None = None, residual: np.ndarray | None = None):
    """Magnitude, phase, coherence (if known) and residual (if a model is given).

    ``model`` is the model at the measured lines (for the residuals); ``dense``, when
    given, is the same model on a fine grid and is what the model line shows (sparse
    multisine lines would otherwise cut the resonance peak). ``residual``: normalised
    residuals per line computed by the estimator (else |H - model| / sigma from the
    FRF's variance, or relative).
    """
    rows = ["mag", "phase"] + (["coh"] if measured.coherence is not None else []) + (
        ["res"] if model is not None else [])
    ratios = {"mag": 2.2, "phase": 1.6, "coh": 0.9, "res": 0.9}
    fig = new_figure(1.0 + 1.2 * sum(ratios[r] for r in rows) / 1.6)
    axes = fig.subplots(len(rows), 1, sharex=True,
                        gridspec_kw={"height_ratios": [ratios[r] for r in rows]})
    ax = dict(zip(rows, np.atleast_1d(axes), strict=True))
    f = measured.freq_hz
    ok = f > 0
    line = dense if dense is not None else model
    phase = np.degrees(np.unwrap(np.angle(measured.response[ok])))
    if line is not None:
        fm = line.freq_hz > 0
        lphase = np.degrees(np.unwrap(np.angle(line.response[fm])))
        ax["mag"].loglog(line.freq_hz[fm], np.abs(line.response[fm]), "-", lw=1.3,
                         color=C_MODEL, label=model_label, zorder=3)
        ax["phase"].semilogx(line.freq_hz[fm], lphase, "-", lw=1.3, color=C_MODEL, zorder=3)
        # measured phase drawn next to the model's branch: noisy lines cannot make the
        # unwrapped phase wander off by whole turns
        anchor = np.interp(f[ok], line.freq_hz[fm], lphase)
        phase = anchor + np.degrees(np.angle(measured.response[ok]
                                             * np.exp(-1j * np.radians(anchor))))
    _measured_points(ax, measured, ok, phase)
    style_axes(ax["mag"], ylabel=f"|H| [{frf_unit(measured)}]",
               title=mpl_text(frf_title(measured)))
    style_axes(ax["phase"], ylabel="phase [deg]")
    legend(ax["mag"], loc="best")
    if "coh" in ax:
        _coherence(ax["coh"], f[ok], measured.coherence[ok])
    if "res" in ax and model is not None:
        _residual(ax["res"], measured, model, ok, residual)
    style_axes(ax[rows[-1]], xlabel="frequency [Hz]")
    return fig


def _measured_points(ax: dict, measured: FRF, ok: np.ndarray, phase: np.ndarray) -> None:
    """Dots: well-measured lines in blue, low-coherence lines pale."""
    f, h = measured.freq_hz, measured.response
    good = ok if measured.coherence is None else ok & (measured.coherence >= LOW_COHERENCE)
    ph = np.full(f.shape, np.nan)
    ph[ok] = phase
    for sel, colour, label in ((good, C_MEAS, "measured"),
                               (ok & ~good, POOR_COLOUR, f"coherence < {LOW_COHERENCE}")):
        if np.any(sel):
            ax["mag"].loglog(f[sel], np.abs(h[sel]), ".", ms=2.5, color=colour, label=label)
            ax["phase"].semilogx(f[sel], ph[sel], ".", ms=2.5, color=colour)


def _same_lines(a: FRF, b: FRF) -> bool:
    return a.freq_hz.shape == b.freq_hz.shape and bool(np.allclose(a.freq_hz, b.freq_hz))


def _coherence(ax, f: np.ndarray, coh: np.ndarray) -> None:
    ax.semilogx(f, coh, "-", lw=1.0, color="#555555")
    ax.axhline(LOW_COHERENCE, color=C_WARN, lw=0.8, ls="--")
    low = coh < LOW_COHERENCE
    if np.any(low):
        ax.semilogx(f[low], coh[low], ".", ms=3, color=C_WARN)
    ax.set_ylim(-0.02, 1.05)
    style_axes(ax, ylabel="coherence")


def _residual(ax, measured: FRF, model: FRF, ok: np.ndarray,
              given: np.ndarray | None = None) -> None:
    if given is not None and len(given) == len(measured.freq_hz):
        res, label = np.asarray(given, float), "residual [σ]"
    elif _same_lines(measured, model):
        res, label = normalised_residual(measured, model.response)
    else:
        ax.text(0.5, 0.5, "model lines differ from measured lines", transform=ax.transAxes,
                ha="center", va="center", fontsize=8)
        style_axes(ax, ylabel="residual")
        return
    ax.semilogx(measured.freq_hz[ok], res[ok], ".", ms=2.5, color="#444444")
    if label.endswith("[σ]"):
        ax.axhline(2.0, color=C_WARN, lw=0.8, ls="--")
    style_axes(ax, ylabel=label)
