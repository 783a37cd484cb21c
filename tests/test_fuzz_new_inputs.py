"""Fuzz suite, the inputs this release adds (issue 25, item 5): hardware limits and a
covariance in the parameter file, controller files, specimen files, tracking references,
the new command-line options (limits, --monte-carlo, --perturb, --gain-schedule,
--reference, --scheduler) and the generated C controller.

Each property accepts a valid result or a HidError (one line, exit code 2 at the command
line); any other exception is an internal error and fails. Hypothesis runs derandomized.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_fuzz_hostile_inputs import HOSTILE, _one_line_or_ok, _paths, _swap, fast
from typer.testing import CliRunner

from hid.cli.main import app
from hid.datasets import example_params_path
from hid.errors import HidError

SAMPLE_CONTROLLER = (Path(__file__).resolve().parents[1] / "hid" / "datasets" / "benchmarks"
                     / "vrths" / "sample_controller.toml")
runner = CliRunner()


def _params_doc() -> dict:
    doc = tomllib.loads(Path(example_params_path()).read_text())
    doc["limits"] = {"current": 3.0, "voltage": 10.0, "stroke": 0.02, "velocity": 0.5,
                     "force": 200.0}
    doc["covariance"] = {"names": ["R", "Bl"], "matrix": [[0.01, 0.0], [0.0, 0.04]]}
    return doc


def test_parameter_limits_and_covariance_with_type_swaps():
    from hid.io.paramfile import params_from_dict

    doc = _params_doc()
    params_from_dict(doc, "p.toml")                       # the base document is valid
    paths = [p for p in _paths(doc) if p and p[0] in ("limits", "covariance")]

    @fast(600)
    @given(path=st.sampled_from(paths), value=HOSTILE)
    def check(path, value):
        try:
            ps = params_from_dict(_swap(doc, path, value), "p.toml")
        except HidError:
            return
        for p in ps.parameters.values():
            assert math.isfinite(p.value)

    check()


def test_controller_documents_with_type_swaps():
    from hid.simulation.tfcontroller import controller_from_dict

    doc = tomllib.loads(SAMPLE_CONTROLLER.read_text())
    controller_from_dict(doc)
    paths = [p for p in _paths(doc) if p]

    @fast(600)
    @given(path=st.sampled_from(paths), value=HOSTILE)
    def check(path, value):
        try:
            controller_from_dict(_swap(doc, path, value), "ctl.toml")
        except HidError:
            pass

    check()


def test_specimen_files_with_type_swaps(tmp_path):
    import tomli_w

    from hid.io.specimenfile import read_specimen

    doc = {"schema": "hid.specimen/1", "model": "polynomial", "residual_rms_N": 0.01,
           "n_samples": 100, "values": {"k1": 4028.0, "k2": 0.0, "k3": 1e9},
           "stderr": {"k1": 1.0, "k2": 1.0, "k3": 1e6}}
    p = tmp_path / "s.toml"
    p.write_text(tomli_w.dumps(doc))
    read_specimen(p)
    paths = [q for q in _paths(doc) if q]

    @fast(300)
    @given(path=st.sampled_from(paths), value=HOSTILE)
    def check(path, value):
        try:
            p.write_text(tomli_w.dumps(_swap(doc, path, value)))
        except (TypeError, ValueError):
            return                                        # not writable as TOML at all
        try:
            read_specimen(p)
        except HidError:
            pass

    check()


NUM = st.sampled_from(["1", "0.25", "nan", "inf", "-1", "0", "1e300", "1e-300", "x", "",
                       "1-50", "50-1", "1e9"])


def test_tracking_references_answer_every_string():
    from hid.simulation.reference import reference

    @fast(800)
    @given(kind=st.sampled_from(["square", "sine", "chirp", "ramp", ""]), a=NUM, f=NUM, T=NUM,
           junk=st.text(max_size=6))
    def check(kind, a, f, T, junk):
        for spec in (f"{kind}:a={a},f={f},T={T}", f"{kind}:{junk}", junk):
            try:
                ref = reference(spec, 1e-3)
            except HidError:
                continue
            r = np.asarray(ref.r if hasattr(ref, "r") else ref.command)
            assert r.size > 0 and np.isfinite(r).all()

    check()


NUMBER = st.sampled_from(["nan", "inf", "-inf", "1e300", "-1e-300", "-1", "0", "1e-7", "x",
                          "3"])


def test_new_simulate_options_exit_0_or_2(tmp_path):
    from hid.io.paramfile import write_params
    from hid.models.params import thesis_parameters

    params = tmp_path / "p.toml"
    write_params(thesis_parameters(), params)
    before = params.read_bytes()

    @fast(120)
    @given(opt=st.sampled_from(["limits.current", "limits.voltage", "limits.stroke",
                                "limits.velocity", "limits.force", "monte_carlo.draws",
                                "transfer.perturb", "controller.gain_schedule", "--reference",
                                "excitation.reference"]),
           value=st.one_of(NUMBER, st.sampled_from(["law", "online", "square:a=nan,f=1,T=1",
                                                    "chirp:a=1,f=50-1,T=2", "sine:"])))
    def check(opt, value):
        out = tmp_path / "o.mcap"
        given_as = [opt, value] if opt.startswith("--") else ["--set", f"{opt}={value}"]
        res = runner.invoke(app, ["simulate", str(params), "-o", str(out), *given_as,
                                  "--duration", "0.05", "--set", "limits.max_steps=1"])
        if out.exists():
            out.unlink()
        _one_line_or_ok(res)
        assert params.read_bytes() == before

    check()


@pytest.mark.parametrize("address", ["nonsense", "tcp://", "tcp://127.0.0.1",
                                     "tcp://127.0.0.1:9", "tcp://256.0.0.1:80",
                                     "tls://127.0.0.1:9", "local:x", ""])
def test_a_refused_or_malformed_scheduler_is_one_line_within_seconds(tmp_path, address):
    from hid.io.paramfile import write_params
    from hid.models.params import thesis_parameters

    params = tmp_path / "p.toml"
    write_params(thesis_parameters(), params)
    t0 = time.monotonic()
    res = runner.invoke(app, ["design", str(params), "--stiffness", "1e4", "--monte-carlo",
                              "20", "--scheduler", address])
    assert time.monotonic() - t0 < 20, address          # never a hang
    _one_line_or_ok(res)
    assert res.exit_code == 2, res.output


CC = shutil.which("cc")

UB_HARNESS = r"""
#include <math.h>
#include <stdio.h>
#include "ctrl.c"
int main(void) {
    @N@_state s; @N@_reset(&s);
    double good[@NU@], y[@NY@];
    for (int i = 0; i < @NU@; ++i) good[i] = 1e-3;
    const double bad[] = {NAN, INFINITY, -INFINITY, 1e308, -1e308, 5e-324, 0.0};
    int rejected = 0;
    for (int k = 0; k < 7; ++k) {
        for (int j = 0; j < @NU@; ++j) {
            double u[@NU@];
            for (int i = 0; i < @NU@; ++i) u[i] = good[i];
            u[j] = bad[k];
            if (@N@_step(&s, u, y) != 0) { ++rejected; continue; }
            for (int i = 0; i < @NY@; ++i) if (isnan(y[i]) && !isnan(bad[k])) return 3;
        }
    }
    printf("%d\n", rejected);
    return 0;
}
"""


@pytest.mark.skipif(CC is None, reason="no system C compiler (cc)")
def test_generated_c_rejects_non_finite_input_without_undefined_behaviour(tmp_path):
    """Under UBSan (and -ftrapv), NaN and inf inputs are rejected (-1), huge finite ones
    step without undefined behaviour."""
    from hid.design.ccode import c_from_ss

    A = np.array([[0.9, 0.05], [0.0, 0.8]])
    B = np.array([[0.1, 0.0], [0.0, 0.2]])
    C = np.array([[1.0, 0.5]])
    D = np.array([[0.01, 0.0]])
    fn = c_from_ss(A, B, C, D, name="ub")
    (tmp_path / "ctrl.c").write_text(fn.source)
    (tmp_path / "main.c").write_text(UB_HARNESS.replace("@N@", fn.name)
                                     .replace("@NU@", str(fn.n_inputs))
                                     .replace("@NY@", str(fn.n_outputs)))
    exe = tmp_path / "ub"
    cc = subprocess.run([CC, "-std=c99", "-O1", "-g", "-fsanitize=undefined",
                         "-fno-sanitize-recover=all", "-ftrapv", "-Wall", "-Wextra",
                         "-Werror", "-o", str(exe), "main.c", "-lm"], cwd=tmp_path,
                        capture_output=True, text=True)
    if cc.returncode != 0 and "sanitize" in cc.stderr:
        pytest.skip(f"this cc has no UBSan runtime: {cc.stderr.strip()[:120]}")
    assert cc.returncode == 0, cc.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and "runtime error" not in run.stderr, run.stderr
    assert int(run.stdout) == 3 * fn.n_inputs             # NaN, inf, -inf in each input
