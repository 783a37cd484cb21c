"""The current amplifier's finite bandwidth (issue 23 item 3, Fig 5.7): fitted from the
current monitor in current mode, against an amplifier written here as a state space.

Independent generator: the amplifier is a voltage stage closing a proportional current loop
of gain K_a around the coil, states [x, x', i]::

    m x'' = -k x - c_m x' + Bl i,    L i' = u - R i - Bl x',    u = K_a (g s - i)

with g = G_c (K_a + R) / K_a (DC gain G_c); its bandwidth with the coil blocked is
(K_a + R) / (2 pi L). The current-monitor FRF is C (jw - A)^-1 B with the path's delay and
complex noise of known variance. The ideal amplifier is i = G_c s. The design limit of the
current-mode P loop s = Kp (r - x) is found here by bisection on the eigenvalues of the
closed loop's state matrix.
"""

from dataclasses import replace

import numpy as np
import pytest
from gain_oracle import largest_stable_gain, max_real

from hid.data.recording import FRF
from hid.design.current_mode import bandwidth_note, current_mode_limits
from hid.identification.amp_bandwidth import fit_current_bandwidth, record_bandwidth
from hid.models.electromagnetic import thesis_actuator
from hid.models.params import thesis_parameters
from hid.models.specimens import Specimen

#: the fitted bandwidth within this relative error of the generator's (1 % line noise)
BANDWIDTH_REL = 0.03
#: ... and within this many of its own standard deviations
N_STD = 4.0
#: the Routh limit against the eigenvalue bisection (bisection stops at 1e-10 relative)
LIMIT_REL = 1e-6
ACT = thesis_actuator()
TAU = 1.5e-3
F = np.geomspace(0.2, 500.0, 300)
REL_NOISE = 0.01


def amplifier_ss(f_ic, K=0.0):
    """(A, B, C_x, C_i) of the inner-loop amplifier + actuator (+ spring K), input s."""
    m, c, k, Bl, L, R, Gc = ACT.m, ACT.c_m, ACT.k + K, ACT.Bl, ACT.L, ACT.R, ACT.G_c
    Ka = 2 * np.pi * f_ic * L - R
    g = Gc * (Ka + R) / Ka
    A = np.array([[0, 1, 0], [-k / m, -c / m, Bl / m], [0, -Bl / L, -(R + Ka) / L]])
    B = np.array([0, 0, Ka * g / L])
    return A, B, np.array([1.0, 0, 0]), np.array([0, 0, 1.0])


def monitor_frf(f_ic, seed=0):
    if f_ic is None:
        h = np.full(len(F), ACT.G_c, complex)
    else:
        A, B, _, Ci = amplifier_ss(f_ic)
        h = np.array([Ci @ np.linalg.solve(2j * np.pi * f * np.eye(3) - A, B) for f in F])
    h = h * np.exp(-2j * np.pi * F * TAU)
    rng = np.random.default_rng(seed)
    sd = REL_NOISE * np.abs(h)
    noise = sd * (rng.standard_normal(len(F)) + 1j * rng.standard_normal(len(F))) / np.sqrt(2)
    return FRF(F, h + noise, "stimulus", "current", "current", variance=sd ** 2,
               name="monitor")


@pytest.mark.parametrize("f_ic", [40.0, 150.0, 400.0])
def test_fit_recovers_the_generator_bandwidth(f_ic):
    res = fit_current_bandwidth(monitor_frf(f_ic), thesis_parameters())
    assert res.resolved
    assert res.f_ic == pytest.approx(f_ic, rel=BANDWIDTH_REL)
    assert abs(res.f_ic - f_ic) < N_STD * res.std
    assert res.tau == pytest.approx(TAU, abs=2e-4)
    assert res.G_c == pytest.approx(ACT.G_c, rel=0.01)
    assert 0.5 < res.reduced_chi2 < 1.5          # the noise, not the model, is what is left


def test_the_notch_at_the_current_mode_resonance_is_the_generator_feature():
    """What the bandwidth does to the monitor at the resonance: |i/s| / G_c there is
    1 / (1 + beta Bl^2 / c_m) (Z_in - R is Bl^2 / c_m plus the small L s)."""
    f_ic = 150.0
    A, B, _, Ci = amplifier_ss(f_ic)
    fr = np.sqrt(ACT.k / ACT.m) / (2 * np.pi)
    h = Ci @ np.linalg.solve(2j * np.pi * fr * np.eye(3) - A, B)
    beta = 1 / (2 * np.pi * f_ic * ACT.L)
    zin = ACT.Bl ** 2 / ACT.c_m + 2j * np.pi * fr * ACT.L
    assert abs(h) / ACT.G_c == pytest.approx(abs(1 / (1 + beta * zin)), rel=1e-9)
    assert abs(h) / ACT.G_c < 0.85                 # a real, visible feature


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ideal_amplifier_data_give_no_finite_bandwidth(seed):
    ps = thesis_parameters()
    res = record_bandwidth(ps, [monitor_frf(None, seed)])
    assert not res.resolved and res.f_ic == float("inf") and res.std is None
    assert "f_ic" not in ps
    assert ps.diagnostics["current_amplifier"]["resolved"] is False
    assert "not resolved" in res.verdict()
    # the lower bound says what the data exclude: above the loop bandwidths they resolve
    assert res.f_ic_lower > 400.0


def test_resolved_bandwidth_is_written_to_the_parameter_set():
    ps = thesis_parameters()
    res = record_bandwidth(ps, [monitor_frf(150.0)])
    assert ps["f_ic"] == pytest.approx(res.f_ic) and ps["f_ic"].std == pytest.approx(res.std)
    assert ps.parameters["f_ic"].status == "estimated"


def _eig_limit(f_ic, K):
    """Largest Kp with every closed-loop eigenvalue in the left half plane (bisection)."""
    A, B, Cx, _ = amplifier_ss(f_ic, K)
    return largest_stable_gain(lambda kp: max_real(A - kp * np.outer(B, Cx)))


@pytest.mark.parametrize("K", [0.0, 1e4])
def test_current_mode_limit_moves_with_the_bandwidth_as_the_eigenvalues_say(K):
    spec = Specimen(K=K)
    lims = {f: current_mode_limits(ACT, f, spec).kp_max for f in (40.0, 150.0)}
    eig = {f: _eig_limit(f, K) for f in lims}
    for f, kp in lims.items():
        assert kp == pytest.approx(eig[f], rel=LIMIT_REL)
    move = lims[150.0] - lims[40.0]                # a wider loop allows more gain ...
    assert move > 0.2 * lims[40.0]
    assert move == pytest.approx(eig[150.0] - eig[40.0], rel=10 * LIMIT_REL)  # ... by this
    assert current_mode_limits(ACT, None, spec).kp_max == float("inf")


def test_lossy_coil_enters_the_current_mode_limit():
    """The L2R2 coil as its circuit (i2 the current in L2, R2 carries i - i2) inside the
    same inner loop: the limit is the eigenvalue one, and not the plain coil's."""
    L2, R2, f_ic = 0.03, 8.0, 150.0
    lossy = replace(ACT, L2=L2, R2=R2)
    m, c, k, Bl, L, R, Gc = ACT.m, ACT.c_m, ACT.k, ACT.Bl, ACT.L, ACT.R, ACT.G_c
    Ka = 2 * np.pi * f_ic * L - R
    A = np.array([[0, 1, 0, 0], [-k / m, -c / m, Bl / m, 0],
                  [0, -Bl / L, -(R + R2 + Ka) / L, R2 / L], [0, 0, R2 / L2, -R2 / L2]])
    B = np.array([0, 0, Gc * (Ka + R) / L, 0])

    def stable(kp):
        return np.max(np.linalg.eigvals(A - kp * np.outer(B, [1.0, 0, 0, 0])).real) < 0

    lo, hi = 0.0, 1.0
    while stable(hi):
        lo, hi = hi, 2 * hi
    while hi - lo > 1e-10 * hi:
        lo, hi = ((lo + hi) / 2, hi) if stable((lo + hi) / 2) else (lo, (lo + hi) / 2)
    got = current_mode_limits(lossy, f_ic).kp_max
    assert got == pytest.approx(lo, rel=LIMIT_REL)
    assert abs(got / current_mode_limits(ACT, f_ic).kp_max - 1) > 100 * LIMIT_REL


def test_textbook_first_order_fit_of_the_roll_off_agrees():
    """The textbook method: |H| = G / sqrt(1 + (f/f_c)^2) by curve_fit on the lines above
    the mechanical resonance (20 Hz up), shown beside hid's fit of the whole record."""
    from scipy.optimize import curve_fit

    f_ic = 150.0
    frf = monitor_frf(f_ic)
    hid_fit = fit_current_bandwidth(frf, thesis_parameters())
    sel = frf.freq_hz > 20.0

    def mag(f, g, fc):
        return g / np.sqrt(1 + (f / fc) ** 2)

    (g, fc), _ = curve_fit(mag, frf.freq_hz[sel], np.abs(frf.response[sel]), p0=[4.0, 100.0],
                           sigma=REL_NOISE * np.abs(frf.response[sel]))
    assert fc == pytest.approx(f_ic, rel=BANDWIDTH_REL)      # the textbook method works here
    assert hid_fit.f_ic == pytest.approx(f_ic, rel=BANDWIDTH_REL)  # ... and so does hid
    assert abs(hid_fit.f_ic - f_ic) <= abs(fc - f_ic) + N_STD * hid_fit.std


def test_design_note_names_the_limit():
    ps = thesis_parameters()
    assert bandwidth_note(ps) is None
    ps.set("f_ic", 150.0)
    note = bandwidth_note(ps)
    assert "150 Hz" in note and f"{_eig_limit(150.0, 0.0):.4g}" in note


def _displacement(f_ic, f, rng):
    """xs_c of the same amplifier (ideal: Bl G_c / (m s^2 + c_m s + k)), 2 ms delay, 1 %."""
    s = 2j * np.pi * f
    if f_ic is None:
        h = ACT.Bl * ACT.G_c / (ACT.m * s ** 2 + ACT.c_m * s + ACT.k)
    else:
        A, B, Cx, _ = amplifier_ss(f_ic)
        h = np.array([Cx @ np.linalg.solve(sk * np.eye(3) - A, B) for sk in s])
    h = h * np.exp(-s * 2e-3)
    sd = 0.01 * np.abs(h)
    noise = sd * (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f))) / np.sqrt(2)
    return FRF(f, h + noise, "stimulus", "displacement", "current", variance=sd ** 2,
               name="xs_c")


def _session(monitor, f_ic):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from fit_helpers import noisy_frf

    from hid.data.recording import Session

    rng = np.random.default_rng(5)
    f = np.geomspace(0.3, 60.0, 80)
    fz = np.geomspace(1.0, 500.0, 80)
    frfs = [_displacement(f_ic, f, rng), monitor,
            noisy_frf(ACT, "ui_v", fz, 0.005, rng, name="z0"),
            noisy_frf(ACT, "ui_v", fz, 0.005, rng, added_mass=0.5, name="z1")]
    return Session(frfs=frfs)


@pytest.mark.parametrize("f_ic", [None, 150.0])
def test_hid_fit_records_the_bandwidth_when_the_monitor_is_recorded(f_ic):
    from hid.identification.fit import fit

    res = fit(_session(monitor_frf(f_ic), f_ic), n_starts=1, fit_delays=True)
    diag = res.params.diagnostics["current_amplifier"]
    if f_ic is None:
        assert "f_ic" not in res.params and diag["resolved"] is False
        assert res.params.diagnostics["amplifier_in_fit"] == "ideal current amplifier"
    else:   # the joint fit contains the P loop it resolved (and says which)
        assert res.params["f_ic"] == pytest.approx(f_ic, rel=BANDWIDTH_REL)
        assert res.params.diagnostics["amplifier_in_fit"].startswith("P current loop")
        assert res.params["f_ia"] == 0.0 and diag["law"] == "P"
        assert res.params["c_m"] == pytest.approx(ACT.c_m, rel=0.03)
        assert not any("ideal amplifier" in p for p in res.problems)


def test_design_and_simulation_say_where_the_bandwidth_enters():
    from hid.design import design
    from hid.models.coil_state import simulation_notes

    ps = thesis_parameters()
    ps.set("f_ic", 150.0)
    res = design(ps, stiffness=1e4)
    lim = current_mode_limits(ACT, 150.0, Specimen(K=1e4)).kp_max
    assert any(f"{lim:.4g}" in w and "current mode" in w for w in res.warnings)
    assert lim == pytest.approx(_eig_limit(150.0, 1e4), rel=LIMIT_REL)
    assert any("voltage mode" in n for n in simulation_notes(ACT, 150.0))
