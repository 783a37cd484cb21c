"""The joint fit on synthetic data with known parameters (state-space truth, stated noise)."""

import numpy as np
import pytest
from fit_helpers import multisine, noisy_frf, recording, thesis

from hid.data.recording import Session
from hid.errors import ConvergenceError, DataFormatError, IdentifiabilityError
from hid.identification.fit import fit
from hid.models.params import thesis_parameters

FS = 2000.0
TRUTH = thesis_parameters()
F = np.geomspace(0.3, 60.0, 150)
#: a delay must come out within this of the truth at 2 kHz (issue 3)
DELAY_TOL = 1e-4
#: |estimate - truth| / std beyond this fails (a 4-sigma event has p = 6e-5 per parameter)
Z_MAX = 4.0
#: reduced chi^2 of ~1700 real residuals at the stated noise: 1 sigma = sqrt(2/1700) =
#: 0.034, so 0.1 is 3 sigma
CHI2_TOL = 0.1


def _frf_session(seed=0, rel=0.01, paths=("xs_c", "is_c", "xs_v", "is_v"), imp=True):
    rng = np.random.default_rng(seed)
    act = thesis()
    frfs = [noisy_frf(act, p, F, rel, rng, TRUTH.get(f"tau_{p}", 0.0)) for p in paths]
    if imp:
        fz = np.geomspace(1.0, 500.0, 120)
        frfs.append(noisy_frf(act, "ui_v", fz, 0.003, rng, name="imp"))
        frfs.append(noisy_frf(act, "ui_v", fz, 0.003, rng, added_mass=0.5, name="imp_mass"))
    return Session(frfs=frfs)


def _z(result, name):
    p = result.params.parameters[name]
    return (p.value - TRUTH[name]) / p.std


def test_joint_fit_recovers_every_parameter_within_its_interval():
    r = fit(_frf_session(), fit_delays=True)
    for name in ("m", "c_m", "K_d", "k", "Bl", "L", "R", "G_c", "G_v"):
        p = r.params.parameters[name]
        assert p.status == "estimated" and p.std > 0
        assert abs(_z(r, name)) < Z_MAX, (name, p.value, p.std)
    for path in ("xs_c", "is_c", "xs_v", "is_v"):
        assert abs(r.params[f"tau_{path}"] - TRUTH[f"tau_{path}"]) < DELAY_TOL
    assert r.convergence.reduced_chi2 == pytest.approx(1.0, abs=CHI2_TOL)
    corr = r.params.correlation
    assert np.allclose(np.diag(corr), 1.0) and np.allclose(corr, corr.T)
    s = r.summary()
    assert set(s) == {"parameters", "correlation", "identifiability", "diagnostics",
                      "thiele_small"}  # the session holds impedance curves
    assert set(s["parameters"]["m"]) == {"value", "unit", "std", "status"}


def test_time_series_recordings_and_delays_at_2khz():
    rng = np.random.default_rng(11)
    act = thesis()
    n = 8000  # 4 s periods, 0.25 Hz lines
    recs = []
    for mode in ("current", "voltage"):
        u = np.tile(multisine(n, FS, 0.2, 40.0, rng, rms=0.01 if mode == "current" else 0.05),
                    6)
        recs.append(recording(act, mode, u, FS, {"displacement": 2e-6, "current": 5e-4}, rng,
                              {"displacement": 2e-3, "current": 1.5e-3}, name=mode))
    fz = np.geomspace(1.0, 500.0, 120)
    z = [noisy_frf(act, "ui_v", fz, 0.003, rng, name="imp"),
         noisy_frf(act, "ui_v", fz, 0.003, rng, added_mass=0.5, name="imp_mass")]
    r = fit(Session(recs, z))
    for path, tau in (("xs_c", 2e-3), ("is_c", 1.5e-3), ("xs_v", 2e-3), ("is_v", 1.5e-3)):
        assert abs(r.params[f"tau_{path}"] - tau) < DELAY_TOL
    assert r.params["tau_xi_v"] == pytest.approx(0.5e-3, abs=DELAY_TOL)  # derived
    for name in ("m", "k", "Bl", "G_c", "G_v", "R", "L"):
        assert abs(_z(r, name)) < Z_MAX, name


def test_known_parameter_is_fixed_and_reported_known():
    r = fit(_frf_session(seed=2), known={"R": 3.58}, fit_delays=True)
    p = r.params.parameters["R"]
    assert p.status == "known" and p.value == 3.58 and p.std is None
    assert "R" not in r.params.correlation_names


def test_band_limits_the_lines_and_no_overlap_is_an_error():
    r = fit(_frf_session(seed=3), band=(0.5, 20.0), fit_delays=True)
    for f in r.frfs:
        assert f.freq_hz.min() >= 0.5 and f.freq_hz.max() <= 20.0
    with pytest.raises(DataFormatError, match="no FRF has lines in the band"):
        fit(_frf_session(seed=3), band=(2000.0, 3000.0))


def test_non_convergence_is_an_error():
    with pytest.raises(ConvergenceError, match="did not converge"):
        fit(_frf_session(seed=4), max_nfev=1, fit_delays=True)


def test_parameter_stuck_at_a_bound_is_an_error():
    """With K_d = 0 the log-parameter runs to its lower bound: say so, suggest fixing it
    (the library names the argument, known=...; the CLI words it as --known K_d=0)."""
    rng = np.random.default_rng(5)
    act = thesis()
    from dataclasses import replace
    act0 = replace(act, K_d=1e-9)
    frfs = [noisy_frf(act0, p, F, 0.01, rng) for p in ("xs_c", "xi_v")]
    with pytest.raises(ConvergenceError, match="K_d is stuck at its lower bound") as err:
        fit(Session(frfs=frfs), known={"tau_xs_c": 0.0, "tau_xi_v": 0.0})
    assert "known={'K_d': 0.0}" in str(err.value) and "--" not in str(err.value)
    assert "--known K_d=0" in err.value.cli_message()


def test_singular_jacobian_in_strict_mode_names_the_missing_measurement():
    s = _frf_session(seed=6, paths=(), imp=False)
    s.frfs = [noisy_frf(thesis(), "ui_v", np.geomspace(1, 500, 100), 0.003,
                        np.random.default_rng(6))]
    with pytest.raises(IdentifiabilityError, match="singular Jacobian.*Bl.*added mass"):
        fit(s, strict=True)


def test_unidentifiable_parameters_get_no_std():
    rng = np.random.default_rng(7)
    s = Session(frfs=[noisy_frf(thesis(), "xs_c", F, 0.01, rng, 2e-3)])
    r = fit(s, fit_delays=True)
    for name in ("m", "Bl", "G_c", "K_d", "L", "R", "G_v"):
        p = r.params.parameters[name]
        assert p.status == "unidentifiable" and p.std is None
    combos = {c.name: c for c in r.combinations}
    for name, truth in (("Bl*G_c/m", 26.31 * 4.25 / 2.275), ("c_m/m", 5 / 2.275),
                        ("k/m", 210 / 2.275)):
        assert abs(combos[name].value - truth) < Z_MAX * combos[name].std, name


def test_hydraulic_actuator_fit():
    from hid.data.recording import FRF
    from hid.models.hydraulic import HydraulicActuator

    truth = dict(K_act=2e9, p=80.0, zeta_a=0.15, omega_a=180.0)
    f = np.geomspace(0.5, 60.0, 200)
    h = HydraulicActuator(**truth).response_ux(f) * np.exp(-2j * np.pi * f * 1e-3)
    rng = np.random.default_rng(8)
    var = (0.01 * np.abs(h)) ** 2
    noise = np.sqrt(var / 2) * (rng.standard_normal(200) + 1j * rng.standard_normal(200))
    frf = FRF(f, h + noise, "stimulus", "displacement", "voltage", None, var, "hyd")
    r = fit([frf], actuator="hydraulic", fit_delays=True)
    for name, value in truth.items():
        p = r.params.parameters[name]
        assert abs(p.value - value) < Z_MAX * p.std, name
    assert abs(r.params["tau_xs_v"] - 1e-3) < DELAY_TOL


def test_extended_coil_model():
    """Z = R + L s + R2 L2 s / (R2 + L2 s) + Bl^2 s / (m s^2 + c s + k), with added mass."""
    from hid.data.recording import FRF

    a = thesis()
    rng = np.random.default_rng(9)
    fz = np.geomspace(1.0, 2000.0, 200)
    s = 2j * np.pi * fz
    frfs = []
    for mass in (0.0, 0.5):
        z = (a.R + a.L * s + 15.0 * 0.02 * s / (15.0 + 0.02 * s)
             + a.Bl ** 2 * s / ((a.m + mass) * s ** 2 + a.c * s + a.k))
        var = (0.003 * np.abs(z)) ** 2
        z = z + np.sqrt(var / 2) * (rng.standard_normal(200) + 1j * rng.standard_normal(200))
        frfs.append(FRF(fz, z, "current", "voltage", "voltage", None, var, f"imp{mass}",
                        {"added_mass": mass}))
    r = fit(frfs, extended_coil=True)
    for name, value in (("L2", 0.02), ("R2", 15.0), ("L", 0.08), ("R", 3.58)):
        p = r.params.parameters[name]
        assert p.status == "estimated" and abs(p.value - value) < Z_MAX * p.std, name


def test_written_parameter_file_round_trips(tmp_path):
    from hid.errors import OutputExistsError
    from hid.io.paramfile import read_params

    r = fit(_frf_session(seed=10), fit_delays=True)
    out = r.write(tmp_path / "p.toml")
    back = read_params(out)
    assert back["m"] == pytest.approx(r.params["m"], rel=1e-12)
    assert back.parameters["m"].std == pytest.approx(r.params.parameters["m"].std)
    assert back.correlation_names == r.params.correlation_names
    assert "inputs" in back.provenance and back.provenance["hid_version"]
    with pytest.raises(OutputExistsError):
        r.write(out)


def test_whiteness_flags_a_wrong_delay():
    r = fit(_frf_session(seed=12), known={"tau_xs_c": 0.0}, fit_delays=True)
    by = {f.path: f for f in r.frfs}
    assert by["xs_c"].whiteness["white"] is False
    assert by["is_c"].whiteness["white"] is True


def test_velocity_and_acceleration_channels_enter_the_fit():
    rng = np.random.default_rng(13)
    act = thesis()
    u = np.tile(multisine(8000, FS, 0.2, 40.0, rng, rms=0.05), 5)
    rec = recording(act, "voltage", u, FS, {"velocity": 1e-5, "acceleration": 1e-3,
                                            "current": 5e-4}, rng,
                    {"velocity": 1e-3, "acceleration": 1e-3, "current": 1.5e-3},
                    roles=("velocity", "acceleration", "current"))
    fz = np.geomspace(1.0, 500.0, 120)
    r = fit(Session([rec], [noisy_frf(act, "ui_v", fz, 0.003, rng, name="imp")]))
    paths = {f.path for f in r.frfs}
    assert {"vs_v", "as_v", "is_v", "ui_v"} <= paths
    for name in ("m", "Bl", "k", "G_v", "R", "L"):
        assert abs(_z(r, name)) < Z_MAX, name
    assert abs(r.params["tau_vs_v"] - 1e-3) < DELAY_TOL


def test_params_in_known_values_are_fixed_and_others_carried(tmp_path):
    from hid.io.paramfile import write_params

    ps = thesis_parameters()
    for n in ps.parameters:
        ps.parameters[n].status = "estimated"
    ps.parameters["R"].status = "known"
    path = write_params(ps, tmp_path / "in.toml")
    rng = np.random.default_rng(14)
    s = Session(frfs=[noisy_frf(thesis(), "xs_c", F, 0.01, rng, 2e-3),
                      noisy_frf(thesis(), "is_c", F, 0.01, rng, 1.5e-3)])
    r = fit(s, params_in=str(path))
    assert r.params.parameters["R"].status == "known"
    carried = r.params.parameters["L"]   # no supplied measurement depends on L
    assert carried.value == ps["L"] and "carried" in carried.note
    assert r.params.parameters["m"].status == "unidentifiable"  # xs_c fixes only ratios
