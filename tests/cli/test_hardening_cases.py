"""Issue 12's hostile inputs, one test each: exit 0 with a valid result, or exit 2 with one
stderr line naming the place; never exit 1, never an input destroyed, never silent garbage."""

from __future__ import annotations

import hashlib
import os
import shutil

import numpy as np
import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.datasets import example_session_path, example_structure_path

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def bad(res, *words):
    """Exit 2, exactly one 'error:' line on stderr, containing every word."""
    text = res.stdout + (res.stderr or "")
    assert res.exit_code == 2, text
    assert "Traceback" not in text and "internal error" not in text, text
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1, res.stderr
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def digest(p) -> str:
    return hashlib.sha256(open(p, "rb").read()).hexdigest()


@pytest.fixture()
def session(tmp_path):
    p = tmp_path / "s.mcap"
    shutil.copy(example_session_path(), p)
    return p


@pytest.fixture()
def structure(tmp_path):
    p = tmp_path / "st.toml"
    shutil.copy(example_structure_path(), p)
    return p


def frf_table(tmp_path, name="frf.csv", coherence=None, variance=None, freq=None, lines=None):
    """An impedance FRF table (R + j w L) with optional coherence/variance columns."""
    f = np.geomspace(1.0, 200.0, 60) if freq is None else np.asarray(freq, float)
    rng = np.random.default_rng(0)
    z = 3.58 + 1j * 2 * np.pi * f * 0.08
    z = z * (1 + 0.003 * (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f))))
    head = ["frequency [Hz]", "real", "imag"]
    cols = [f, z.real, z.imag]
    if coherence is not None:
        head.append("coherence")
        cols.append(np.broadcast_to(coherence, f.shape))
    if variance is not None:
        head.append("variance")
        cols.append(np.broadcast_to(variance, f.shape))
    text = ["# input: current", "# output: voltage", "# mode: voltage", ",".join(head)]
    text += [",".join(repr(float(v)) for v in row) for row in zip(*cols, strict=True)]
    if lines is not None:
        text = lines(text)
    p = tmp_path / name
    p.write_text("\n".join(text) + "\n")
    return p


# ------------------------------------------------------------------ data loss


@pytest.mark.parametrize("cmd", [
    lambda t, s, p, st: ["fit", s, "-o", s],
    lambda t, s, p, st: ["design", p, "--stiffness", "4028", "-o", p],
    lambda t, s, p, st: ["design", p, "--structure", st, "-o", st],
    lambda t, s, p, st: ["fit", s, "--params", p, "-o", p],
    lambda t, s, p, st: ["synth", s, "-o", s],
    lambda t, s, p, st: ["simulate", p, "--set", f"structure.file={st}", "-o", t / "r.mcap",
                         "--csv", t],
    lambda t, s, p, st: ["ingest", s, "-o", s],
    lambda t, s, p, st: ["report", p, "-o", t / "link.html"],
])
def test_output_that_is_an_input_is_refused_even_with_force(tmp_path, session, params,
                                                             structure, cmd):
    argv = cmd(tmp_path, session, params, structure)
    if argv[0] == "report":  # a symbolic link to an input
        os.symlink(params, tmp_path / "link.html")
    before = {p: digest(p) for p in (session, params, structure)}
    res = run(*argv, "--force")
    bad(res, "input")
    assert {p: digest(p) for p in before} == before


def test_output_hard_linked_to_an_input_is_refused(tmp_path, session):
    link = tmp_path / "other.mcap"
    os.link(session, link)
    before = digest(session)
    bad(run("ingest", session, "-o", link, "--force"), "input")
    assert digest(session) == before


def test_frf_csv_input_as_output_is_refused(tmp_path):
    p = frf_table(tmp_path)
    before = digest(p)
    bad(run("fit", p, "-o", p, "--force"), "input")
    assert digest(p) == before


def test_csv_dir_holding_an_input_is_refused(tmp_path, params):
    d = tmp_path / "csv"
    d.mkdir()
    inner = d / "p.toml"
    shutil.copy(params, inner)
    bad(run("synth", inner, "-o", tmp_path / "x.mcap", "--csv", d, "--force"), "input")
    assert inner.exists()


# ------------------------------------------------------------------ silently wrong


def test_zma_with_decimal_commas_is_read_right(tmp_path):
    p = tmp_path / "imp.zma"
    f = np.geomspace(1, 100, 20)
    z = 3.58 + 2j * np.pi * f * 0.08
    rows = [f"{a:.4f} {abs(b):.4f} {np.degrees(np.angle(b)):.4f}".replace(".", ",")
            for a, b in zip(f, z, strict=True)]
    p.write_text("* impedance\n" + "\n".join(rows) + "\n")
    from hid.io.frf_io import read_zma

    frf = read_zma(p)
    assert frf.freq_hz[0] == pytest.approx(1.0) and frf.freq_hz[-1] == pytest.approx(100.0)
    assert abs(frf.response[0]) == pytest.approx(abs(z[0]), rel=1e-3)


def test_frf_with_zero_coherence_everywhere_is_refused(tmp_path):
    p = frf_table(tmp_path, coherence=0.0)
    bad(run("fit", p, "-o", tmp_path / "p.toml"), "coherence")


#: R of the bundled session's parameters (example_params.toml), ohm
R_TRUE = 3.58
#: the coherence-weighted fit of a half-corrupted FRF recovers R within this
R_TOL_WEIGHTED = 0.01


def test_frf_lines_are_weighted_by_their_coherence(tmp_path):
    """Every other line of the impedance FRF is corrupted by +30 % and marked with coherence
    0.05: weighted by coherence the fit ignores them, unweighted it is pulled off."""
    from hid.identification.fit import fit
    from hid.io.frf_io import write_frf_csv
    from hid.io.mcap import read_session

    frf = next(f for f in read_session(example_session_path()).frfs
               if not f.metadata.get("added_mass"))
    frf.response = frf.response.copy()
    frf.response[::2] *= 1.3
    frf.variance = None
    frf.coherence = np.where(np.arange(len(frf.freq_hz)) % 2 == 0, 0.05, 0.999)
    p = tmp_path / "coh.csv"
    write_frf_csv(frf, p)
    weighted = fit([str(p)]).params.parameters["R"].value
    frf.coherence = None
    write_frf_csv(frf, tmp_path / "flat.csv")
    flat = fit([str(tmp_path / "flat.csv")]).params.parameters["R"].value
    assert abs(weighted - R_TRUE) / R_TRUE < R_TOL_WEIGHTED, weighted
    assert abs(flat - R_TRUE) / R_TRUE > 5 * R_TOL_WEIGHTED, flat


def test_frf_with_mostly_low_coherence_warns(tmp_path):
    from hid.identification.inputs import gather

    p = frf_table(tmp_path, coherence=np.r_[np.full(40, 0.2), np.full(20, 0.99)])
    assert any("40 of 60 lines have coherence below" in m for m in gather([str(p)]).problems)


def test_frf_line_at_negative_or_zero_frequency_is_refused(tmp_path):
    for f0, word in ((-1.0, "-1"), (0.0, "0")):
        p = frf_table(tmp_path, freq=np.r_[f0, np.geomspace(1, 200, 40)])
        bad(run("fit", p, "-o", tmp_path / "p.toml"), "frequency", word)


def test_negative_or_infinite_variance_is_refused(tmp_path):
    p = frf_table(tmp_path, variance=-0.01)
    bad(run("fit", p, "-o", tmp_path / "p.toml"), "variance")
    p = frf_table(tmp_path, variance=np.inf)
    bad(run("fit", p, "-o", tmp_path / "p.toml"), "variance")


@pytest.mark.parametrize("opt", [["--k3", "nan"], ["--friction", "nan"], ["--k3", "inf"],
                                 ["--friction", "-1"], ["--fs", "nan"], ["--fs", "inf"]])
def test_synth_non_finite_options_are_refused(tmp_path, params, opt):
    bad(run("synth", params, "-o", tmp_path / "x.mcap", *opt), opt[0])
    assert not (tmp_path / "x.mcap").exists()


def test_synth_with_absurd_delay_parameter_is_refused(tmp_path, params):
    p = tmp_path / "big.toml"
    p.write_text(params.read_text().replace("value = 0.002", "value = 1e6"))
    bad(run("synth", p, "-o", tmp_path / "x.mcap"), "tau_xs")


@pytest.mark.parametrize("value", ["1e300", "1e-300"])
def test_absurd_parameter_values_are_refused(tmp_path, params, value):
    p = tmp_path / "big.toml"
    p.write_text(params.read_text().replace("value = 210.0", f"value = {value}"))
    bad(run("design", p, "--stiffness", "4028"), "parameters.k")


def test_mcap_with_nan_samples_is_refused_by_info(tmp_path):
    from hid.io.mcap import read_session, write_session

    s = read_session(example_session_path())
    s.recordings[0].channels[0].data[5] = np.nan
    p = tmp_path / "nan.mcap"
    write_session(s, p)
    bad(run("info", p), "NaN")


def test_truncated_uff_is_an_error_naming_the_counts(tmp_path):
    from hid.io.mcap import read_session
    from hid.io.uff_io import write_uff

    s = read_session(example_session_path())
    s.recordings = s.recordings[:1]
    for r in s.recordings:
        for c in r.channels:
            c.data = c.data[:4000]
    p = tmp_path / "a.uff"
    write_uff(s, p)
    raw = p.read_bytes()
    cut = tmp_path / "cut.uff"
    cut.write_bytes(raw[: len(raw) // 2] + b"\n    -1\n")
    res = run("info", cut)
    assert res.exit_code == 2, res.stdout + res.stderr
    assert "internal error" not in res.stderr


@pytest.mark.parametrize("value", ["0", "-0.0254", "nan", "inf"])
def test_bad_m_per_unit_is_refused(tmp_path, value):
    text = ("# mode: voltage\n# channel.displacement.m_per_unit: " + value + "\n"
            "time [s],stimulus [V],displacement [in]\n")
    text += "".join(f"{i / 100},{np.sin(i / 5):.5f},{np.sin(i / 5 - 1):.5f}\n" for i in range(400))
    p = tmp_path / "r.csv"
    p.write_text(text)
    bad(run("info", p), "m_per_unit")


@pytest.mark.parametrize("edit,key", [
    (("masses = [3.502, 3.502, 3.502]", "masses = [inf, 3.502, 3.502]"), "masses"),
    (("masses = [3.502, 3.502, 3.502]", "masses = [nan, 3.502, 3.502]"), "masses"),
    (("masses = [3.502, 3.502, 3.502]", 'masses = ["a", 3.502, 3.502]'), "masses"),
    (("masses = [3.502, 3.502, 3.502]", "masses = 3.502"), "masses"),
    (("physical_spring = 1", "physical_spring = true"), "physical_spring"),
    (("physical_spring = 1", "physical_spring = 1.5"), "physical_spring"),
    (("physical_spring = 1", 'physical_spring = "1"'), "physical_spring"),
    (("stiffnesses = [4028.0, 4028.0, 4028.0]", "stiffnesses = [4028.0, nan, 4028.0]"),
     "stiffnesses"),
    (("dampings = [17.5, 17.5, 17.5]", "dampings = [17.5, -1, 17.5]"), "dampings"),
])
@pytest.mark.parametrize("cmd", ["design", "simulate"])
def test_bad_structure_fields(tmp_path, params, structure, edit, key, cmd):
    structure.write_text(structure.read_text().replace(*edit))
    argv = ["design", params, "--structure", structure] if cmd == "design" else [
        "simulate", params, "--set", f"structure.file={structure}", "-o", tmp_path / "r.mcap",
        "--duration", "0.2"]
    bad(run(*argv), str(structure), key)


MATRIX = """schema = "hid.structure/1"
M = {M}
K = [[8056.0, -4028.0], [-4028.0, 4028.0]]
C = [[0.0, 0.0], [0.0, 0.0]]
physical_dofs = {dofs}
physical_stiffness = {ks}
"""


@pytest.mark.parametrize("M,dofs,ks,key", [
    ("[[3.5, 0.0], [0.0, 0.0]]", "[1]", "4028.0", "M"),           # singular mass matrix
    ("[[3.5, 0.0], [0.0, 3.5]]", "[1]", "-4028.0", "physical_stiffness"),
    ("[[3.5, 0.0], [0.0, 3.5]]", "[1]", "nan", "physical_stiffness"),
    ("[[3.5, 0.0], [0.0, 3.5]]", "[1.5]", "4028.0", "physical_dofs"),
    ("[[3.5, 0.0], [0.0, 3.5]]", '["a"]', "4028.0", "physical_dofs"),
    ("[[3.5, 0.0], [0.0, inf]]", "[1]", "4028.0", "M"),
    ("[[3.5, 0.0], [1.0, 3.5]]", "[1]", "4028.0", "M"),           # not symmetric
])
def test_bad_matrix_structure_in_simulate(tmp_path, params, M, dofs, ks, key):
    p = tmp_path / "m.toml"
    p.write_text(MATRIX.format(M=M, dofs=dofs, ks=ks))
    bad(run("simulate", params, "--set", f"structure.file={p}", "-o", tmp_path / "r.mcap",
            "--duration", "0.2"), str(p), key)


@pytest.mark.parametrize("mass", ["-5 g", "nan", "inf kg", "-1"])
def test_bad_added_mass_option(tmp_path, mass):
    p = frf_table(tmp_path)
    bad(run("fit", p, "-o", tmp_path / "p.toml", "--added-mass", f"frf.csv={mass}"),
        "--added-mass")


@pytest.mark.parametrize("mass", ["NaN", "-5 g", "inf"])
def test_bad_added_mass_comment(tmp_path, mass):
    p = frf_table(tmp_path, lines=lambda t: [f"# added_mass: {mass}"] + t)
    bad(run("info", p), "added_mass")


def test_std_inf_in_parameter_file_is_refused(tmp_path, params):
    p = tmp_path / "s.toml"
    p.write_text(params.read_text().replace('value = 210.0', 'value = 210.0\nstd = inf'))
    bad(run("design", p, "--stiffness", "4028"), "std")


@pytest.mark.parametrize("opt,val,word", [
    ("--kp", "0", "--kp"), ("--kp", "-5", "--kp"), ("--kp", "nan", "--kp"),
    ("--set", "structure.dt=0", "--set structure.dt"),
    ("--set", "structure.dt=nan", "--set structure.dt"), ("--scale", "nan", "--scale"),
    ("--duration", "-1", "--duration"), ("--set", "realism.noise_x=-1", "realism.noise_x"),
    ("--set", "actuator.u_max=0", "actuator.u_max"),
    ("--set", "actuator.delay=-0.1", "actuator.delay"),
    ("--set", "controller.k_i=nan", "controller.k_i")])
def test_simulate_bad_numeric_options(tmp_path, params, opt, val, word):
    bad(run("simulate", params, "-o", tmp_path / "r.mcap", "--duration", "0.2", opt, val), word)
    assert not (tmp_path / "r.mcap").exists()


@pytest.mark.parametrize("band", ["-5:40", "0:40", "nan:40", "1:inf"])
def test_fit_bad_band(tmp_path, band):
    p = frf_table(tmp_path)
    bad(run("fit", p, "-o", tmp_path / "p.toml", "--band", band), "--band")


def test_at2_with_tiny_dt_is_refused(tmp_path, params):
    p = tmp_path / "gm.AT2"
    p.write_text("PEER\nquake\nACCELERATION TIME HISTORY IN UNITS OF G\n"
                 "NPTS=   10, DT=   1e-300 SEC\n" + "0.1 0.2 0.1 0.0 -0.1\n" * 2)
    bad(run("simulate", params, "-o", tmp_path / "r.mcap", "--ground-motion", p), "DT")


# ------------------------------------------------------------------ internal errors


def test_latin1_csv_is_read_with_a_note_or_refused(tmp_path):
    text = ("# mode: voltage\n# comment: 5 \xb5m noise\ntime [s],stimulus [V],"
            "displacement [mm]\n")
    text += "".join(f"{i / 100},{np.sin(i / 5):.5f},{np.sin(i / 5 - 1):.5f}\n" for i in range(400))
    p = tmp_path / "l1.csv"
    p.write_bytes(text.encode("latin-1"))
    res = run("info", p)
    assert res.exit_code in (0, 2), res.stdout + res.stderr
    assert "internal error" not in res.stderr


def test_comma_header_over_semicolon_rows(tmp_path):
    text = "# mode: voltage\ntime [s],stimulus [V],displacement [mm]\n"
    text += "".join(f"{i / 100};{np.sin(i / 5):.5f};{np.sin(i / 5 - 1):.5f}\n"
                    for i in range(400))
    p = tmp_path / "mix.csv"
    p.write_text(text)
    bad(run("info", p), str(p), "line")


def _lvm(tmp_path, delta):
    from hid.io.lvm_io import write_lvm
    from hid.io.mcap import read_session

    rec = read_session(example_session_path()).recordings[0]
    p = tmp_path / "r.lvm"
    write_lvm(rec, p)
    lines = p.read_text().splitlines()
    i = next(i for i, ln in enumerate(lines) if ln.startswith("Delta_X"))
    lines[i] = "\t".join(["Delta_X"] + [delta] * (len(lines[i].split("\t")) - 1))
    p.write_text("\n".join(lines) + "\n")
    return p


@pytest.mark.parametrize("delta", ["0", "-0.001", "nan"])
def test_lvm_bad_delta_x(tmp_path, delta):
    p = _lvm(tmp_path, delta)
    bad(run("info", p), str(p), "Delta_X")


def test_disk_full_names_the_file(tmp_path, params, monkeypatch):
    import errno

    import hid.io.fileio as fio

    real = os.replace

    def full(a, b):
        raise OSError(errno.ENOSPC, "No space left on device", str(b))
    monkeypatch.setattr(fio.os, "replace", full)
    out = tmp_path / "d.toml"
    line = bad(run("design", params, "--stiffness", "4028", "-o", out), "d.toml", "space")
    assert "No space" in line
    monkeypatch.setattr(fio.os, "replace", real)
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_read_only_folder(tmp_path, params):
    if os.geteuid() == 0:
        pytest.skip("root writes anywhere")
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o500)
    bad(run("design", params, "--stiffness", "4028", "-o", d / "d.toml"), "ro")


@pytest.mark.parametrize("gm,word", [("sine:f=1,a=0.5,T=inf", "T"),
                                     ("sine:f=nan,a=0.5,T=1", "f"),
                                     ("multisine:f=0.001-499,a=0.5,T=20", "samples")])
def test_bad_ground_motion_specs(tmp_path, params, gm, word):
    bad(run("simulate", params, "-o", tmp_path / "r.mcap", "--ground-motion", gm), word)


# ------------------------------------------------------------------ hangs / resource guards


def test_simulate_tiny_dt_is_refused_before_allocating(tmp_path, params):
    line = bad(run("simulate", params, "-o", tmp_path / "r.mcap", "--set", "structure.dt=1e-7"),
               "steps")
    assert "--set limits.max_steps=N" in line


def test_synth_huge_fs_is_refused_before_allocating(tmp_path, params):
    line = bad(run("synth", params, "-o", tmp_path / "x.mcap", "--fs", "1e7"), "samples")
    assert "--max-samples" in line


def test_simulate_huge_delay_is_refused(tmp_path, params):
    bad(run("simulate", params, "-o", tmp_path / "r.mcap", "--set", "actuator.delay=1000"),
        "--set actuator.delay")


def test_integrators_too_many_points(tmp_path):
    bad(run("integrators", "--points", "1000000"), "--points")


def test_info_on_a_fifo_does_not_block(tmp_path):
    p = tmp_path / "f.csv"
    os.mkfifo(p)
    bad(run("info", p), "not a regular file")


# ------------------------------------------------------------------ unclear messages


def test_toml_with_bom(tmp_path, params):
    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf" + params.read_bytes())
    res = run("design", p, "--stiffness", "4028")
    assert res.exit_code == 0, res.stdout + res.stderr


def test_latin1_toml(tmp_path, params):
    p = tmp_path / "l1.toml"
    p.write_bytes(("# Pr\xfcfstand\n" + params.read_text()).encode("latin-1"))
    res = run("design", p, "--stiffness", "4028")
    assert res.exit_code == 0, res.stdout + res.stderr
    assert "Latin-1" in res.stderr


@pytest.mark.parametrize("known,word", [("R=-1", "R"), ("R=nan", "R"), ("m=inf", "m")])
def test_bad_known_names_the_parameter(tmp_path, known, word):
    p = frf_table(tmp_path)
    line = bad(run("fit", p, "-o", tmp_path / "p.toml", "--known", known), f"--known {word}")
    assert "K_d" not in line and "Jacobian" not in line


def test_integrators_svg_as_help_says(tmp_path):
    out = tmp_path / "i.svg"
    res = run("integrators", "--points", "5", "-o", out)
    assert res.exit_code == 0, res.stdout + res.stderr
    assert out.read_bytes().lstrip().startswith((b"<?xml", b"<svg"))


def test_demo_interrupted_reports_exactly_what_it_left(tmp_path, monkeypatch):
    import hid.pipeline as pipeline

    real = pipeline._fit

    def fit_then_ctrl_c(st):
        real(st)
        raise KeyboardInterrupt
    monkeypatch.setattr(pipeline, "_fit", fit_then_ctrl_c)
    out = tmp_path / "demo"
    res = run("demo", "-o", out, "--quiet")
    assert res.exit_code == 130
    left = sorted(p.name for p in out.iterdir())
    assert left and f"left {', '.join(left)}" in res.stderr, (left, res.stderr)


def test_sigterm_during_a_write_leaves_no_temporary_file(tmp_path, params):
    """SIGTERM while the output's temporary file is being written (watched for, not
    guessed with a sleep, so the test holds on a loaded machine): exit 143, nothing left."""
    import signal
    import subprocess
    import sys
    import time

    env = {**os.environ, "PYTHONPATH": os.getcwd()}
    proc = subprocess.Popen([sys.executable, "-m", "hid", "synth", str(params), "-o",
                             str(tmp_path / "x.mcap"), "--fs", "60000"], env=env,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120.0
    while proc.poll() is None and time.monotonic() < deadline:
        if any(p.name.endswith(".tmp") for p in tmp_path.iterdir()):
            break
        time.sleep(0.01)
    if proc.poll() is not None:
        pytest.skip("the write finished before its temporary file was seen")
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 143, stderr
    assert "terminated" in stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["params.toml"]


def test_concurrent_csv_runs_never_mix(tmp_path, params):
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": os.getcwd()}
    d = tmp_path / "csv"
    procs = [subprocess.Popen([sys.executable, "-m", "hid", "synth", str(params), "-o",
                               str(tmp_path / f"x{s}.mcap"), "--csv", str(d), "--force",
                               "--seed", str(s), "--fs", "200"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
             for s in range(1, 4)]
    for p in procs:
        assert p.wait(timeout=120) == 0, p.stderr.read()
    seeds = {ln for f in d.glob("*.csv") for ln in f.read_text().splitlines()
             if ln.startswith("# seed:")}
    assert len(seeds) == 1, seeds
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.parametrize("opt,val", [("--stiffness", "nan"), ("--stiffness", "-4028"),
                                     ("--kp", "0"), ("--kp-fraction", "1.5"), ("--dt", "inf"),
                                     ("--delay", "-1"), ("--stiffness-error", "nan"),
                                     ("--specimen-mass", "-1")])
def test_design_bad_numeric_options(tmp_path, params, opt, val):
    args = ["design", params, opt, val]
    if opt != "--stiffness":
        args += ["--stiffness", "4028"]
    bad(run(*args), opt.lstrip("-").split("-")[0])


def test_plain_progress_lines_when_not_a_terminal(monkeypatch, capsys):
    import hid.cli.common as common

    clock = iter([0.0, 5.0, 11.0, 12.0, 25.0])
    monkeypatch.setattr("time.monotonic", lambda: next(clock))
    with common.progress_bar("simulating") as update:
        for f in (0.1, 0.3, 0.5, 0.9):
            update(f)
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("progress:")]
    assert lines == ["progress: simulating  30% (11 s)", "progress: simulating  90% (25 s)"]


@pytest.mark.parametrize("sep", [";", "\t"])
def test_ground_motion_csv_with_decimal_commas_is_read_right(tmp_path, sep):
    from hid.datasets.ground_motion import read_accel_csv

    a = [0.1 * (i % 7 - 3) for i in range(50)]
    rows = [f"{i * 0.01:.2f}{sep}{v:.3f}".replace(".", ",") for i, v in enumerate(a)]
    p = tmp_path / "gm.csv"
    p.write_text(f"time [s]{sep}acceleration [g]\n" + "\n".join(rows) + "\n")
    gm = read_accel_csv(p)
    assert gm.dt == pytest.approx(0.01)
    assert gm.accel / 9.80665 == pytest.approx(np.round(a, 3))


def test_messages_print_numpy_scalars_as_numbers():
    from hid.cli.common import _one_line
    from hid.errors import HidError

    msg = _one_line(HidError("coherence np.float64(0.96) at line np.int64(3)"))
    assert msg == "coherence 0.96 at line 3"


def test_read_only_folder_names_the_file(tmp_path, params, monkeypatch):
    import errno

    from hid.io import fileio

    def ro(*a, **k):
        raise OSError(errno.EROFS, "Read-only file system", str(tmp_path / "d.toml"))
    monkeypatch.setattr(fileio, "_new_file", ro)
    bad(run("design", params, "--stiffness", "4028", "-o", tmp_path / "d.toml"),
        "d.toml", "Read-only")


def test_library_ingest_refuses_an_input_as_output(session):
    from hid.datasets.ingest import ingest
    from hid.errors import HidError

    before = digest(session)
    with pytest.raises(HidError, match="is the input"):
        ingest([session], session, force=True)
    assert digest(session) == before
