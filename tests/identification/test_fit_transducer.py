"""Impedance, added-mass and laser-velocity fits of a realistic loudspeaker (issue 10).

The data come from :mod:`transducer_gen` (a lossy voice coil and a creeping suspension
written from the textbook circuit, independent of hid.models and hid.datasets.synth).
Each failure of the issue's "Why" has a test here that fails on the code before it.
"""

import json

import numpy as np
import pytest
from transducer_gen import (
    Woofer,
    impedance_frfs,
    lines,
    velocity_frf,
    write_velocity_csv,
    write_zma,
)
from typer.testing import CliRunner

from hid.cli.main import app
from hid.data.recording import FRF
from hid.errors import DataFormatError, IdentifiabilityError
from hid.identification.fit import fit
from hid.identification.fit_types import ThieleSmall

#: the issue's accuracy targets, relative
BL_TOL, MMS_TOL, RE_TOL = 0.01, 0.02, 0.02
#: |estimate - truth| must also lie within this many reported standard errors (a 4-sigma
#: event has p = 6e-5 per check)
Z_MAX = 4.0
#: Thiele–Small quantities derived from the fit: fs is sharp, the Q's a little less
FS_TOL, Q_TOL, LE_TOL, CMS_TOL = 0.005, 0.03, 0.03, 0.03
#: a classical (graphical) reading of a loss-free curve: a few % is what it is good for
CLASSICAL_TOL = 0.03
runner = CliRunner()


def _check(ts: ThieleSmall, w: Woofer):
    for name, truth, tol in (("Bl", w.Bl, BL_TOL), ("Mms", w.Mms, MMS_TOL),
                             ("Re", w.Re, RE_TOL)):
        q = ts[name]
        err = q.value - truth
        assert abs(err) < tol * truth, (name, q, truth)
        assert abs(err) < Z_MAX * q.std, (name, q, truth)


def _session(coil, seed, velocity, masses=(0.0, 8.017e-3, 16.048e-3)):
    w = Woofer(coil=coil)
    rng = np.random.default_rng(seed)
    frfs = impedance_frfs(w, rng, rel=0.01, masses=masses)
    if velocity:
        frfs.append(velocity_frf(w, rng, rel=0.02, f=lines(200, 10.0, 2000.0)))
    return w, frfs


@pytest.mark.parametrize("coil", ["semi", "l2r2"])
@pytest.mark.parametrize("velocity", [False, True], ids=["impedance", "with_velocity"])
@pytest.mark.parametrize("band", [(10.0, 200.0), (10.0, 1000.0), (10.0, 20000.0)],
                         ids=["10:200", "10:1000", "10:20000"])
def test_every_band_recovers_bl_mms_re(coil, velocity, band):
    """Old code: K_d stuck at a bound, R 10.8 ohm local minimum, Re +22 % (pure L)."""
    w, frfs = _session(coil, 3, velocity)
    r = fit(frfs, band=band)
    _check(r.thiele_small, w)
    assert r.params.parameters["c"].status == "estimated"
    selected = [m for m in r.models if m.selected]
    assert len(selected) == 1
    if band[1] == 20000.0:  # the whole band shows the coil: the criterion names it
        assert selected[0].coil == {"semi": "semi", "l2r2": "L2R2"}[coil]


def test_unsplittable_damping_is_fitted_as_c_and_reported():
    """Old code: 'K_d is stuck at its lower bound' on three impedances at 10:300."""
    w, frfs = _session("semi", 4, False)
    r = fit(frfs, band=(10.0, 300.0))
    ps = r.params.parameters
    assert ps["c"].status == "estimated"
    assert abs(ps["c"].value - w.Rms) < Z_MAX * ps["c"].std
    for name in ("c_m", "K_d"):
        assert ps[name].status == "unidentifiable" and "c_m + K_d" in ps[name].note
    assert any("c = c_m + K_d" in e for e in r.identifiability.explanations)


@pytest.mark.parametrize("band", [(10.0, 200.0), (10.0, 20000.0)])
def test_known_zero_eddy_damping_fits(band):
    """Old code: OverflowError (full band), 'm is stuck at its lower bound' (10:200)."""
    w, frfs = _session("semi", 5, False)
    r = fit(frfs, band=band, known={"K_d": 0.0})
    assert r.params.parameters["c_m"].status == "estimated"
    _check(r.thiele_small, w)


def test_velocity_with_known_zero_eddy_damping_20_500():
    """Old code: exit 0 with Bl 11 % low and L driven to 1e-9."""
    w = Woofer(coil="semi")
    rng = np.random.default_rng(6)
    frfs = impedance_frfs(w, rng, masses=(0.0,)) + [velocity_frf(w, rng)]
    r = fit(frfs, band=(20.0, 500.0), known={"K_d": 0.0})
    _check(r.thiele_small, w)
    assert r.params["L"] > 1e-5


def test_thiele_small_parameters_and_vas():
    w, frfs = _session("semi", 7, True)
    sd = 0.0132  # m^2, a 6.5-inch cone
    r = fit(frfs, sd=sd)
    ts = r.summary()["thiele_small"]
    std = w.standard()  # Small / IEC definitions on the generator's own circuit
    le = w.blocked([1000.0])[0].imag / (2 * np.pi * 1000.0)
    vas = 1.204 * 343.2 ** 2 * sd ** 2 * std["Cms"]
    for name, truth, tol in (("fs", std["fs"], FS_TOL), ("Qms", std["Qms"], Q_TOL),
                             ("Qes", std["Qes"], Q_TOL), ("Qts", std["Qts"], Q_TOL),
                             ("Le", le, LE_TOL), ("Cms", std["Cms"], CMS_TOL),
                             ("Vas", vas, CMS_TOL), ("Rms", std["Rms"], Q_TOL)):
        q = ts[name]
        assert abs(q["value"] / truth - 1) < tol, (name, q, truth)
        assert q["std"] > 0 and abs(q["value"] - truth) < Z_MAX * q["std"], (name, q, truth)


def test_classical_analysis_of_a_loss_free_curve():
    """Re, fs, Qms, Qes, Mms (added-mass shift) and Bl read off the curves directly."""
    from hid.identification.fit import frf_items
    from hid.identification.impedance_analysis import classical

    w = Woofer(coil="pure", creep=0.0)
    frfs = impedance_frfs(w, np.random.default_rng(8), rel=0.002)
    ts = classical(frf_items(frfs, None, []))
    qes = 2 * np.pi * w.fs * w.Mms * w.Re / w.Bl ** 2
    for name, truth in (("R", w.Re), ("fs", w.fs), ("Qms", w.Qms), ("Qes", qes),
                        ("m", w.Mms), ("Bl", w.Bl), ("L", w.Le)):
        assert abs(ts[name] / truth - 1) < CLASSICAL_TOL, (name, ts[name], truth)


def test_optimum_is_the_best_of_the_starts():
    """Stage 2 from every start separately never beats the returned optimum."""
    import importlib
    from dataclasses import replace
    from importlib import import_module

    # the module: ``hid.identification.fit`` as an attribute is the fit() function
    F = importlib.import_module("hid.identification.fit")
    from hid.identification.coil_models import Candidate, start_values
    from hid.identification.identifiability import analyse, choose_free
    from hid.identification.initial_guess import initial_guess
    from hid.identification.joint_fit import _refine, decimated, solve
    from hid.identification.problem import Problem

    F = import_module("hid.identification.fit")  # the module; hid.identification.fit is fit()
    from hid.identification.fit_items import base_values
    from hid.identification.fit_solve import damping_names
    w, frfs = _session("semi", 9, False)
    items = F.frf_items(frfs, (10.0, 1000.0), [])
    start = initial_guess("electromagnetic", items, [], base_values("electromagnetic", None), {})
    prob = Problem("electromagnetic", items, [], start_values(start, Candidate("semi", True),
                                                              items, {}), [], "semi", True)
    names = damping_names(prob.all_names(), items, [], {})
    prob.values["c"] = prob.values["c_m"] + prob.values["K_d"]
    prob.free = choose_free(analyse(prob, names, suggest=False), prob)
    t0 = prob.theta()
    starts = [t0 + np.random.default_rng(1).normal(0, 1.0, len(t0)) * (i > 0)
              for i in range(3)][::-1]  # a perturbed start first
    sol = solve(replace(prob), starts, multistart=True)
    small = decimated(prob)
    assert len(sol.starts) >= 1 and np.isfinite(sol.cost)
    for t in starts:
        alt = _refine(prob, np.clip(t, t0 - 9, t0 + 9), 400)
        assert sol.cost <= alt.cost * (1 + 1e-6) or not alt.success
    assert small.items[0].frf.freq_hz.size <= 150


def test_tiny_negative_delay_on_1hz_lines_is_clamped_with_a_note():
    """Old code: 'tau_vi_v = -0.003 ms is significantly negative' (noise, 1 Hz lines)."""
    w = Woofer(coil="semi")
    rng = np.random.default_rng(10)
    f = np.arange(20.0, 2001.0, 1.0)
    z = impedance_frfs(w, rng, masses=(0.0,))
    v = velocity_frf(w, rng, rel=0.01, f=f)
    v = FRF(f, v.response * np.exp(2j * np.pi * f * 3e-6), v.input, v.output, v.mode,
            name="laser")  # leads by 3 us: far below the 250 us of a 1 Hz, 2 kHz table
    r = fit(z + [v], fit_delays=True)
    p = r.params.parameters["tau_vi_v"]
    assert p.value == 0.0 and "clamped" in p.note
    r = fit(z + [v])  # a table has no time base: no delay unless asked
    assert "tau_vi_v" not in r.params.parameters


def test_single_impedance_asked_for_bl_or_vas_says_what_to_measure():
    w = Woofer()
    z = impedance_frfs(w, np.random.default_rng(11), masses=(0.0,))
    with pytest.raises(IdentifiabilityError, match="added mass.*velocity"):
        fit(z, strict=True)
    with pytest.raises(IdentifiabilityError, match="Vas.*added mass.*velocity"):
        fit(z, sd=0.0132)
    r = fit(z)  # without the ask: Bl^2/m, fs, Q's, Re, Le; no Bl, Mms
    assert "Bl" not in r.thiele_small and "Qes" in r.thiele_small
    assert abs(r.thiele_small["Re"].value / w.Re - 1) < RE_TOL


def test_no_resonance_in_band_and_unmoved_added_mass_are_refused():
    w = Woofer()
    frfs = impedance_frfs(w, np.random.default_rng(12))
    with pytest.raises(DataFormatError, match="no resonance in the band"):
        fit(frfs, band=(2000.0, 20000.0))
    same = FRF(frfs[0].freq_hz, frfs[0].response, "current", "voltage", "voltage",
               name="mass8g", metadata={"added_mass": 8e-3})
    with pytest.raises(DataFormatError, match="mass8g.*does not move"):
        fit([frfs[0], same])


# -- the command line ------------------------------------------------------------------------
def _cli(*args):
    res = runner.invoke(app, ["fit", *map(str, args)])
    return res, res.stdout + (res.stderr or "")


def _files(tmp_path, w, rng, masses=(0.0, 8.017e-3, 16.048e-3)):
    out = []
    for frf in impedance_frfs(w, rng, masses=masses):
        out.append(write_zma(tmp_path / f"{frf.name}.zma", frf.freq_hz, frf.response))
    return out


def test_cli_impedances_with_added_masses_and_thiele_small(tmp_path):
    w = Woofer()
    files = _files(tmp_path, w, np.random.default_rng(13))
    res, text = _cli(*files, "-o", tmp_path / "p.toml", "--json", "--units", "si",
                     "--band", "10:300",
                     "--added-mass", "mass8g.zma=8.017 g", "--added-mass",
                     "mass16g.zma=16.048 g", "--sd", "132 cm^2")
    assert res.exit_code == 0, text
    s = json.loads(res.stdout)
    _check(ThieleSmall.from_dict(s["thiele_small"]), w)
    assert "Vas" in s["thiele_small"]
    assert s["parameters"]["c"]["status"] == "estimated"
    res, text = _cli(*files, "-o", tmp_path / "q.toml", "--added-mass", "mass8g.zma=8.017 g",
                     "--added-mass", "mass16g.zma=16.048 g")
    assert res.exit_code == 0, text
    assert "Thiele-Small" in text and "selected" in text


def test_cli_velocity_table_in_m_per_s_per_a(tmp_path):
    """Old code: "unit 'm' is not accepted for a velocity channel"."""
    w = Woofer(coil="l2r2")
    rng = np.random.default_rng(14)
    (z,) = _files(tmp_path, w, rng, masses=(0.0,))
    vel = velocity_frf(w, rng)
    v_mm = FRF(vel.freq_hz, vel.response * 1e3, vel.input, vel.output, vel.mode)
    v = write_velocity_csv(tmp_path / "laser.csv", v_mm, unit="mm/s/A")
    res, text = _cli(z, v, "-o", tmp_path / "p.toml", "--json", "--units", "si")
    assert res.exit_code == 0, text
    s = json.loads(res.stdout)
    _check(ThieleSmall.from_dict(s["thiele_small"]), w)
    assert not any(n.startswith("tau_") for n in s["parameters"])


@pytest.mark.parametrize("args,needles", [
    (["--band", "2000:20000"], ["no resonance", "widen the band"]),
    (["--strict"], ["added mass", "velocity", "--added-mass"]),
    (["--sd", "0.0132"], ["Vas", "--sd", "added mass"]),
])
def test_cli_bad_transducer_input_one_line_exit_2(tmp_path, args, needles):
    (z,) = _files(tmp_path, Woofer(), np.random.default_rng(15), masses=(0.0,))
    res, text = _cli(z, "-o", tmp_path / "p.toml", *args)
    assert res.exit_code == 2, text
    error = [ln for ln in text.strip().splitlines() if not ln.startswith("progress: ")]
    assert "Traceback" not in text and len(error) == 1, text   # progress lines aside
    for n in needles:
        assert n in text, text
    assert not (tmp_path / "p.toml").exists()


def test_cli_added_mass_that_does_not_move_is_refused(tmp_path):
    w = Woofer()
    (z,) = _files(tmp_path, w, np.random.default_rng(16), masses=(0.0,))
    copy = tmp_path / "loaded.zma"
    copy.write_text(z.read_text())
    res, text = _cli(z, copy, "-o", tmp_path / "p.toml", "--added-mass", "loaded.zma=8 g")
    assert res.exit_code == 2, text
    assert "loaded" in text and "does not move" in text and "Traceback" not in text


def test_report_shows_thiele_small_and_the_model_comparison(tmp_path):
    from hid.io.paramfile import read_params
    from hid.reports.document import Section, Table
    from hid.reports.fit_section import add_fit, add_fit_result

    w, frfs = _session("semi", 17, False)
    r = fit(frfs, band=(10.0, 2000.0), sd=0.0132)
    sec = Section("fit")
    add_fit_result(sec, r)
    tables = {b.caption.split(" ")[0]: b for b in sec.blocks if isinstance(b, Table)}
    ts = {row[0]: row for row in tables["Small-signal"].rows}
    assert set(ts) == {"fs", "Re", "Le", "Qms", "Qes", "Qts", "Bl", "Mms", "Cms", "Rms", "Vas"}
    assert float(ts["Bl"][1]) == pytest.approx(r.thiele_small["Bl"].value, rel=1e-3)
    models = tables["Coil"].rows
    assert sum(row[-1] == "selected" for row in models) == 1 and len(models) == 10
    back = read_params(r.write(tmp_path / "p.toml"))  # the file carries it for hid report
    sec2 = Section("file")
    add_fit(sec2, back)
    assert any(isinstance(b, Table) and b.caption.startswith("Small-signal")
               for b in sec2.blocks)


def test_extended_coil_option_at_10_300():
    """Old code: --extended-coil at 10:300 failed with 'm is stuck at its lower bound'."""
    w, frfs = _session("l2r2", 18, False)
    r = fit(frfs, band=(10.0, 300.0), extended_coil=True)
    assert {m.coil for m in r.models} == {"L2R2"}
    _check(r.thiele_small, w)


def test_cli_unknown_coil_model_is_one_line(tmp_path):
    (z,) = _files(tmp_path, Woofer(), np.random.default_rng(19), masses=(0.0,))
    res, text = _cli(z, "-o", tmp_path / "p.toml", "--coil", "LR3")
    assert res.exit_code == 2 and "--coil 'LR3'" in text and "semi" in text, text


def test_impedance_without_resonance_still_serves_an_actuator_session():
    """With current-mode FRFs giving the mechanics, an impedance above the resonance is
    used for R and L only (the no-resonance refusal is for impedance-only data)."""
    from fit_helpers import noisy_frf, thesis

    from hid.models.params import thesis_parameters

    truth = thesis_parameters()
    rng = np.random.default_rng(20)
    f = np.geomspace(0.3, 60.0, 150)
    frfs = [noisy_frf(thesis(), p, f, 0.01, rng) for p in ("xs_c", "is_c", "xs_v", "is_v")]
    frfs.append(noisy_frf(thesis(), "ui_v", np.geomspace(20.0, 500.0, 80), 0.003, rng))
    r = fit(frfs)
    for name in ("R", "L", "m", "Bl"):
        p = r.params.parameters[name]
        assert abs(p.value - truth[name]) < Z_MAX * p.std, name
