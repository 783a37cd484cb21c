"""The current amplifier's law (P or PI) and its two parameters fitted from the current
monitor (issue 23 item 3), against generators and a curve_fit written here.

Independent generator: the amplifier closes its current loop on the coil,
``u = K_a (e + w_i q)``, ``e = g s - i``, ``q' = e``; states [x, x', i, q] (no q for the
P loop, w_i = 0)::

    m x'' = -k x - c_m x' + Bl i,    L i' = u - R i - Bl x',

K_a = 2 pi f_ic L - R, g = G_c (PI) or G_c (K_a + R) / K_a (P). The FRF is
C (jw - A)^-1 B with the path's delay and complex noise of known variance. The textbook
baseline is scipy.optimize.curve_fit of the same state-space FRF (real and imaginary
parts stacked, sigma from the variance) over (f_ic, f_ia, G_c, tau).
"""

import numpy as np
import pytest
from scipy.optimize import curve_fit

from hid.data.recording import FRF
from hid.identification.amp_bandwidth import fit_current_bandwidth, record_bandwidth
from hid.models.electromagnetic import thesis_actuator
from hid.models.params import thesis_parameters

ACT = thesis_actuator()
F = np.geomspace(0.2, 500.0, 300)
TAU = 1.5e-3
REL_NOISE = 0.01
#: f_ic and f_ia recovered within these relative errors (1 % line noise, 300 lines) ...
F_IC_REL, F_IA_REL = 0.01, 0.05
#: ... and within this many of their own standard deviations
N_STD = 4.0
#: hid and curve_fit (the same weighted least squares) agree within this many std
SAME_FIT_STD = 0.05


def ss_monitor(f, f_ic, f_ia, g_c=ACT.G_c, tau=TAU):
    """The state-space current monitor i/s with its delay."""
    m, c, k, Bl, L, R = ACT.m, ACT.c_m, ACT.k, ACT.Bl, ACT.L, ACT.R
    Ka = 2 * np.pi * f_ic * L - R
    wi = 2 * np.pi * f_ia
    g = g_c if f_ia else g_c * (Ka + R) / Ka
    A = np.array([[0, 1, 0, 0], [-k / m, -c / m, Bl / m, 0],
                  [0, -Bl / L, -(R + Ka) / L, Ka * wi / L], [0, 0, -1.0, 0]])
    B = np.array([0, 0, Ka * g / L, g])
    n = 4 if f_ia else 3
    A, B = A[:n, :n], B[:n]
    h = np.array([np.linalg.solve(2j * np.pi * fk * np.eye(n) - A, B)[2] for fk in f])
    return h * np.exp(-2j * np.pi * f * tau)


def noisy(h, seed):
    rng = np.random.default_rng(seed)
    sd = REL_NOISE * np.abs(h)
    noise = sd * (rng.standard_normal(len(h)) + 1j * rng.standard_normal(len(h))) / np.sqrt(2)
    return FRF(F, h + noise, "stimulus", "current", "current", variance=sd ** 2,
               name="monitor")


def textbook(frf, p0):
    """curve_fit of the state-space monitor: (f_ic, f_ia, G_c, tau) and their std."""
    def model(f, f_ic, f_ia, g_c, tau):
        h = ss_monitor(f[: len(f) // 2], f_ic, f_ia, g_c, tau)
        return np.r_[h.real, h.imag]

    sig = np.sqrt(frf.variance / 2)
    y = np.r_[frf.response.real, frf.response.imag]
    p, cov = curve_fit(model, np.r_[F, F], y, p0=p0, sigma=np.r_[sig, sig],
                       absolute_sigma=False)
    return p, np.sqrt(np.diag(cov))


@pytest.mark.parametrize("f_ic, f_ia, seed", [(200.0, 20.0, 0), (100.0, 5.0, 1),
                                              (400.0, 40.0, 2)])
def test_pi_loop_is_chosen_and_both_parameters_recovered(f_ic, f_ia, seed):
    frf = noisy(ss_monitor(F, f_ic, f_ia), seed)
    res = fit_current_bandwidth(frf, thesis_parameters())
    assert res.resolved and res.law == "PI" and res.p_value < 1e-6
    assert res.f_ic == pytest.approx(f_ic, rel=F_IC_REL)
    assert res.f_ia == pytest.approx(f_ia, rel=F_IA_REL)
    assert abs(res.f_ic - f_ic) < N_STD * res.std
    assert abs(res.f_ia - f_ia) < N_STD * res.f_ia_std
    assert res.G_c == pytest.approx(ACT.G_c, rel=0.005)       # the DC gain
    assert res.tau == pytest.approx(TAU, abs=5e-5)
    assert 0.8 < res.reduced_chi2 < 1.2
    # the textbook fit of the same FRF, from 20 % off and the parameter set's delay (as
    # hid starts), gives the same answer
    p, sd = textbook(frf, [1.2 * f_ic, 0.8 * f_ia, ACT.G_c, ACT.delay("is_c")])
    assert abs(res.f_ic - p[0]) < SAME_FIT_STD * sd[0]
    assert abs(res.f_ia - p[1]) < SAME_FIT_STD * sd[1]
    assert res.std == pytest.approx(sd[0], rel=0.05)
    assert res.f_ia_std == pytest.approx(sd[1], rel=0.05)
    assert res.model() == f"PI current loop, f_ic = {res.f_ic:.4g} Hz, f_ia = {res.f_ia:.4g} Hz"


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_p_loop_data_keep_the_p_law(seed):
    """A P amplifier: the F-test finds no integrator; f_ic against curve_fit of the P
    state space (f_ia fixed at 0)."""
    frf = noisy(ss_monitor(F, 150.0, 0.0), seed)
    res = fit_current_bandwidth(frf, thesis_parameters())
    assert res.resolved and res.law == "P" and res.f_ia == 0.0 and res.p_value > 0.01
    assert res.f_ic == pytest.approx(150.0, rel=F_IC_REL)

    def model(f, f_ic, g_c, tau):
        h = ss_monitor(f[: len(f) // 2], f_ic, 0.0, g_c, tau)
        return np.r_[h.real, h.imag]

    sig = np.sqrt(frf.variance / 2)
    p, cov = curve_fit(model, np.r_[F, F], np.r_[frf.response.real, frf.response.imag],
                       p0=[120.0, 4.0, ACT.delay("is_c")], sigma=np.r_[sig, sig])
    assert abs(res.f_ic - p[0]) < SAME_FIT_STD * np.sqrt(cov[0, 0])
    assert res.model() == f"P current loop, f_ic = {res.f_ic:.4g} Hz"


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_ideal_amplifier_is_not_resolved_under_either_law(seed):
    rng = np.random.default_rng(100 + seed)
    h = np.full(len(F), ACT.G_c, complex) * np.exp(-2j * np.pi * F * TAU)
    sd = REL_NOISE * np.abs(h)
    frf = FRF(F, h + sd * (rng.standard_normal(len(F)) + 1j * rng.standard_normal(len(F)))
              / np.sqrt(2), "stimulus", "current", "current", variance=sd ** 2, name="mon")
    ps = thesis_parameters()
    res = record_bandwidth(ps, [frf])
    assert not res.resolved and res.law == "ideal" and res.f_ic == float("inf")
    assert res.std is None and res.f_ia_std is None
    assert "f_ic" not in ps and "f_ia" not in ps
    assert res.model() == "ideal: not resolved" and "not resolved" in res.verdict()
    assert ps.diagnostics["current_amplifier"]["model"] == "ideal: not resolved"
    assert res.f_ic_lower > 400.0          # what the data exclude


def test_pi_fit_is_written_to_the_parameter_set_with_its_unit(tmp_path):
    from hid.io.paramfile import read_params, write_params

    ps = thesis_parameters()
    res = record_bandwidth(ps, [noisy(ss_monitor(F, 200.0, 20.0), 4)])
    assert ps["f_ic"] == pytest.approx(res.f_ic) and ps["f_ia"] == pytest.approx(res.f_ia)
    assert ps["f_ia"].std == pytest.approx(res.f_ia_std)
    back = read_params(write_params(ps, tmp_path / "fit.toml"))
    assert back["f_ia"] == pytest.approx(res.f_ia) and back.parameters["f_ia"].unit == "Hz"
    assert "PI current loop" in back.diagnostics["current_amplifier"]["model"]
