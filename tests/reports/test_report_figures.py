"""Figures draw the numbers they are given: the plotted data are the result's arrays.

Each check reads the data back out of the matplotlib artists and compares it with the
result object it was drawn from (no recomputation in the report layer).
"""

from dataclasses import replace

import numpy as np

from hid.data.recording import FRF
from hid.design.design import design
from hid.models.electromagnetic import EMActuator
from hid.models.params import thesis_parameters
from hid.reports.design_section import gain_limits_figure
from hid.reports.fig_decay import decay_figure
from hid.reports.fig_frf import frf_figure

EXACT = 1e-12  # data are copied into the artists, not recomputed: round-off only


def _line(ax, label):
    return next(line for line in ax.get_lines() if line.get_label() == label)


def test_frf_figure_plots_model_and_anchors_measured_phase():
    """The measured phase is drawn on the model's unwrapped branch, even past a band of
    noise-only lines and with a delay that turns the phase through several revolutions."""
    act = replace(EMActuator.from_params(thesis_parameters()), delays={"xs_v": 0.01})
    f = np.linspace(1.0, 400.0, 200)
    model = act.frf("xs_v", f)
    dense = act.frf("xs_v", np.geomspace(1.0, 400.0, 300))
    h = model.response.copy()
    noisy = slice(50, 90)  # a band of noise-only lines (random phase), as past a roll-off
    h[noisy] *= np.exp(2j * np.pi * np.random.default_rng(1).random(40))
    meas = FRF(f, h, model.input, model.output, model.mode, coherence=np.ones(f.size))
    fig = frf_figure(meas, model, "model", dense)
    mag, phase = fig.axes[0], fig.axes[1]
    np.testing.assert_allclose(_line(mag, "model").get_ydata(), np.abs(dense.response),
                               rtol=EXACT)
    np.testing.assert_allclose(_line(mag, "measured").get_ydata(), np.abs(h), rtol=EXACT)
    dense_phase = phase.get_lines()[0]
    measured_phase = phase.get_lines()[1].get_ydata()
    near = np.interp(f, dense_phase.get_xdata(), dense_phase.get_ydata())
    truth = np.degrees(np.unwrap(np.angle(model.response)))  # 7 deg per line: unambiguous
    assert np.ptp(truth) > 3 * 360  # the delay turns the phase several times
    clean = np.ones(f.size, bool)
    clean[noisy] = False
    # after the noisy band the measured phase is back on the model's branch (a plain
    # unwrap of the measured phase would carry a random number of turns from there on)
    np.testing.assert_allclose(measured_phase[clean], truth[clean], atol=1e-9)
    assert np.max(np.abs(measured_phase - near)) <= 180.0 + 1e-9  # never a turn away
    naive = np.degrees(np.unwrap(np.angle(h)))
    assert np.max(np.abs(naive[clean] - truth[clean])) > 180.0  # what anchoring prevents


def test_decay_figure_plots_the_fit_in_lab_units():
    from hid.identification.decay import analyse_segment

    fs, wn, zeta = 500.0, 2 * np.pi * 1.5, 0.05
    t = np.arange(4000) / fs
    x = 2e-3 * np.exp(-zeta * wn * t) * np.cos(wn * np.sqrt(1 - zeta**2) * t)
    x = x + np.random.default_rng(0).normal(0, 1e-6, t.size)
    d = analyse_segment(t, x, fs)
    fig = decay_figure(d, "in", 0.0254)
    ax = fig.axes[0]
    line = _line(ax, "fitted damped sinusoid")
    np.testing.assert_allclose(line.get_ydata(), np.asarray(d.fit)[: len(line.get_ydata())]
                               / 0.0254, rtol=EXACT)
    assert ax.get_ylabel() == "displacement [in]"


def test_gain_limit_figure_plots_the_design_curves():
    res = design(thesis_parameters(), stiffness=4028.0)
    fig = gain_limits_figure(res)
    ax = fig.axes[0]
    for scheme, label in (("none", "uncompensated"), ("ff_x", "FF_x"), ("ff_if", "FF_if")):
        line = _line(ax, f"{label} Kp_max")
        np.testing.assert_allclose(line.get_xdata(), res.stiffness_grid, rtol=EXACT)
        np.testing.assert_allclose(line.get_ydata(), res.limits_grid[scheme].kp_max,
                                   rtol=EXACT)
    star = _line(ax, "design point")
    assert star.get_xdata()[0] == res.stiffness and star.get_ydata()[0] == res.kp


def test_frf_figure_draws_the_estimators_residuals():
    act = EMActuator.from_params(thesis_parameters())
    f = np.linspace(1.0, 40.0, 50)
    model = act.frf("xs_c", f)
    given = np.linspace(0.0, 3.0, f.size)
    fig = frf_figure(model, model, "model", residual=given)
    res_ax = fig.axes[-1]
    assert res_ax.get_ylabel() == "residual [σ]"
    np.testing.assert_allclose(res_ax.get_lines()[0].get_ydata(), given, rtol=EXACT)
