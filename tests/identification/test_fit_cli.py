"""`hid fit` end to end: the bundled example session, and every bad input -> exit 2."""

import json

import numpy as np
import pytest
from fit_helpers import decay_signal, noisy_frf, thesis
from typer.testing import CliRunner

from hid.cli.main import app
from hid.datasets import example_params, example_session_path
from hid.io.frf_io import write_zma

#: a delay is recovered within this at the example's 1 kHz (issue: 0.1 ms at 2 kHz)
DELAY_TOL = 1e-4
#: the bundled example (fixed seed) lies inside every parameter's 95 % interval; kept this
#: tight on purpose, so a fit that drifts by a fraction of its error shows here
Z_EXAMPLE = 1.96
#: fresh synthetic data: |estimate - truth| beyond 4 standard errors fails (p = 6e-5)
Z_MAX = 4.0
runner = CliRunner()


def _run(*args):
    res = runner.invoke(app, ["fit", *map(str, args)])
    return res, res.stdout + (res.stderr or "")


def _bad(args, *needles):
    res, out = _run(*args)
    assert res.exit_code == 2, out
    assert "Traceback" not in out
    for n in needles:
        assert n in out, out
    return out


def test_example_session_recovers_generating_parameters(tmp_path):
    out = tmp_path / "p.toml"
    res, text = _run(example_session_path(), "-o", out, "--json")
    assert res.exit_code == 0, text
    s = json.loads(res.stdout)
    assert set(s) == {"parameters", "correlation", "identifiability", "diagnostics",
                      "thiele_small", "units"}  # the session holds impedance curves
    truth = example_params()
    for name in ("m", "c_m", "K_d", "k", "Bl", "L", "R", "G_c", "G_v"):
        p = s["parameters"][name]
        assert p["status"] == "estimated"
        assert abs(p["value"] - truth[name]) < Z_EXAMPLE * p["std"], (name, p)
    for name in ("tau_xs_c", "tau_is_c", "tau_xs_v", "tau_is_v", "tau_xi_v"):
        assert abs(s["parameters"][name]["value"] - truth[name]) < DELAY_TOL
    assert out.exists()
    _bad([example_session_path(), "-o", out], "exists", "--force")


def _csv(path, header, rows, meta):
    lines = [f"# {k}: {v}" for k, v in meta.items()] + [",".join(header)]
    lines += [",".join(f"{v:.9g}" for v in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_recording_without_needed_channels(tmp_path):
    t = np.arange(4000) / 1000.0
    f = _csv(tmp_path / "stim_only.csv", ["time [s]", "stimulus [V]"],
             np.c_[t, np.sin(2 * np.pi * 3 * t)], {"mode": "voltage", "stimulus": "random"})
    _bad([f, "-o", tmp_path / "p.toml"], "stim_only", "response")
    assert not (tmp_path / "p.toml").exists()


def test_decay_too_short(tmp_path):
    t = np.arange(0, 0.4, 1e-3)
    x = decay_signal(t, 3e-3, 9.608, 0.1144) / 0.0254
    f = _csv(tmp_path / "short_decay.csv", ["time [s]", "displacement [in]"], np.c_[t, x],
             {"mode": "current-off", "stimulus": "decay"})
    _bad([f, "-o", tmp_path / "p.toml"], "short_decay", "decay")


def _zma(tmp_path, name="imp.zma"):
    frf = noisy_frf(thesis(), "ui_v", np.geomspace(1, 500, 100), 0.003,
                    np.random.default_rng(0))
    return write_zma(frf, tmp_path / name)


def test_band_without_overlap(tmp_path):
    _bad([_zma(tmp_path), "-o", tmp_path / "p.toml", "--band", "2000:3000"], "band",
         "--band")


def test_strict_singular_jacobian_says_what_to_measure(tmp_path):
    _bad([_zma(tmp_path), "-o", tmp_path / "p.toml", "--strict"], "singular Jacobian",
         "added mass")


def test_impedance_alone_reports_unidentifiable(tmp_path):
    out = tmp_path / "p.toml"
    res, text = _run(_zma(tmp_path), "-o", out, "--json")
    assert res.exit_code == 0, text
    s = json.loads(res.stdout)
    assert s["parameters"]["m"]["status"] == "unidentifiable"
    assert s["parameters"]["m"]["std"] is None
    assert s["parameters"]["R"]["status"] == "estimated"
    assert any("added mass" in e for e in s["identifiability"]["explanations"])


@pytest.mark.parametrize("mass", ["500 g", "500g"])  # a unit with or without the space
def test_added_mass_option_separates_m_and_bl(tmp_path, mass):
    rng = np.random.default_rng(1)
    f = np.geomspace(1, 500, 100)
    a = write_zma(noisy_frf(thesis(), "ui_v", f, 0.003, rng), tmp_path / "free.zma")
    b = write_zma(noisy_frf(thesis(), "ui_v", f, 0.003, rng, added_mass=0.5),
                  tmp_path / "mass.zma")
    res, text = _run(a, b, "-o", tmp_path / "p.toml", "--json", "--added-mass",
                     f"mass.zma={mass}")
    assert res.exit_code == 0, text
    s = json.loads(res.stdout)
    for name, truth in (("m", 2.275), ("Bl", 26.31), ("k", 210.0)):
        p = s["parameters"][name]
        assert p["status"] == "estimated" and abs(p["value"] - truth) < Z_MAX * p["std"], name


def test_single_decay_without_mass_reports_what_it_determines(tmp_path):
    """A decay fixes f_d, f_n, zeta, k/m and c_m/m (exit 0, table and JSON); m, c_m and k
    are unidentifiable, with the --known m / added-mass measurement that pins them."""
    t = np.arange(0, 8, 1e-3)
    m, k, c = 2.275, 210.0, 5.0
    wn, zeta = np.sqrt(k / m), c / (2 * np.sqrt(k * m))
    x = decay_signal(t, 3e-3, wn, zeta) + np.random.default_rng(3).normal(0, 2e-6, len(t))
    f = _csv(tmp_path / "decay.csv", ["time [s]", "displacement [in]"], np.c_[t, x / 0.0254],
             {"mode": "current-off", "stimulus": "decay"})
    res, out = _run(f, "-o", tmp_path / "p.toml")
    assert res.exit_code == 0, out
    for label in ("f_n", "zeta", "k/m", "c_m/m"):
        assert label in out
    assert "--known m=" in out
    res, out = _run(f, "-o", tmp_path / "p2.toml", "--json")
    s = json.loads(res.stdout)
    det = s["diagnostics"]["determined"]
    truth = {"f_n": wn / (2 * np.pi), "zeta": zeta, "k_over_m": k / m, "c_over_m": c / m,
             "f_d": wn * np.sqrt(1 - zeta ** 2) / (2 * np.pi)}
    for name, value in truth.items():
        assert abs(det[name]["value"] - value) < Z_MAX * det[name]["std"], name
    for name in ("m", "c_m", "k"):
        assert s["parameters"][name]["status"] == "unidentifiable"
    _bad([f, "-o", tmp_path / "p3.toml", "--strict"], "k/m", "--known m=")


def test_added_mass_naming_no_input_is_an_error(tmp_path):
    """A misspelt --added-mass target must not be ignored: m and Bl would stay unseparated."""
    a = _zma(tmp_path)
    _bad([a, "-o", tmp_path / "p.toml", "--added-mass", "typo.zma=8g"], "typo.zma",
         "hid info")
    assert not (tmp_path / "p.toml").exists()


@pytest.mark.parametrize("known", ["X=3", "R=abc", "R"])
def test_bad_known_values(tmp_path, known):
    _bad([_zma(tmp_path), "-o", tmp_path / "p.toml", "--known", known], "--known")


def test_decays_with_known_mass_give_c_m_and_k(tmp_path):
    """Thesis 5.2.1.1: CURRENT OFF decays with a known moving mass -> c_m and k."""
    rng = np.random.default_rng(2)
    t = np.arange(0, 8, 1e-3)
    wn, zeta = np.sqrt(210 / 2.275), 5 / (2 * np.sqrt(210 * 2.275))
    files = []
    for i, x0 in enumerate((3e-3, -4e-3)):
        x = (decay_signal(t, x0, wn, zeta, offset=1e-4 * i) + rng.normal(0, 2e-6, len(t)))
        files.append(_csv(tmp_path / f"decay{i}.csv", ["time [s]", "displacement [in]"],
                          np.c_[t, x / 0.0254], {"mode": "current-off", "stimulus": "decay"}))
    res, text = _run(*files, "-o", tmp_path / "p.toml", "--json", "--known", "m=2275 g")
    assert res.exit_code == 0, text
    s = json.loads(res.stdout)
    assert s["parameters"]["m"]["status"] == "known"
    for name, truth in (("c_m", 5.0), ("k", 210.0)):
        p = s["parameters"][name]
        assert p["status"] == "estimated" and abs(p["value"] - truth) < Z_MAX * p["std"], (name, p)
    assert s["parameters"]["Bl"]["status"] == "unidentifiable"


def test_a_decay_without_mass_names_known_from_python_and_the_flag_from_the_cli(tmp_path):
    """What pins m: the library's explanation names known={'m': ...} and added_mass, never a
    flag; the same fit through the CLI prints --known m=2.275 and --added-mass FILE=MASS."""
    from hid.identification.fit import fit

    t = np.arange(0, 8, 1e-3)
    x = decay_signal(t, 3e-3, np.sqrt(210.0 / 2.275), 5.0 / (2 * np.sqrt(210.0 * 2.275)))
    x = x + np.random.default_rng(4).normal(0, 2e-6, len(t))
    f = _csv(tmp_path / "decay.csv", ["time [s]", "displacement [m]"], np.c_[t, x],
             {"mode": "current-off", "stimulus": "decay"})
    text = "; ".join(fit([str(f)]).identifiability.explanations)
    assert "known={'m': 2.275}" in text and "added_mass={FILE: MASS}" in text, text
    assert "--" not in text
    res, out = _run(f, "-o", tmp_path / "p.toml")
    assert res.exit_code == 0, out
    assert "--known m=2.275" in out and "--added-mass FILE=MASS" in out
    assert "known={" not in out


def test_an_unknown_coil_names_the_argument_from_python_and_the_flag_from_the_cli(tmp_path):
    from hid.errors import SchemaError
    from hid.identification.fit import fit

    with pytest.raises(SchemaError) as err:
        fit([str(example_session_path())], coil="LR3")
    assert str(err.value).startswith("coil='LR3': use auto") and "--" not in str(err.value)
    _bad([example_session_path(), "-o", tmp_path / "p.toml", "--coil", "LR3"],
         "--coil 'LR3': use auto")


def test_a_decay_band_above_nyquist_is_one_line_naming_the_limit(tmp_path):
    """--band 5000:6000 on 1 kHz decays was an internal error from the band-pass design."""
    out = tmp_path / "p.toml"
    _bad([example_session_path(), "-o", out, "--band", "5000:6000"], "Nyquist", "450 Hz")
    assert not out.exists()


def test_library_messages_name_arguments_and_the_cli_words_them_as_flags(tmp_path):
    """A band that leaves no FRF line: the library names band=, the CLI --band."""
    from hid.errors import HidError
    from hid.identification.fit import fit

    rng = np.random.default_rng(3)
    zma = write_zma(noisy_frf(thesis(), "ui_v", np.geomspace(5, 500, 80), 0.003, rng),
                    tmp_path / "z.zma")
    with pytest.raises(HidError) as err:
        fit([str(zma)], band=(1000.0, 2000.0))
    assert "band=(LO, HI)" in str(err.value) and "--band" not in str(err.value)
    _bad([zma, "-o", tmp_path / "p.toml", "--band", "1000:2000"], "--band LO:HI")
