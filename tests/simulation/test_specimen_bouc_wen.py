"""A Bouc-Wen specimen (a specimen with memory, hid.models.hysteresis) in the tracking test
and the hybrid run.

Truths written here: scipy's solve_ivp of the Bouc-Wen ODE
``z' = x' (1 - (beta sign(x' z) + gamma) |z|^n)``, ``F = alpha k x + (1 - alpha) k z``
driven by the run's own displacement history (linear between samples), and, for the
energy, the loop's area by the shoelace formula on that oracle and in closed form (n = 1,
beta = gamma: z rises with slope 1 while negative, then as z_inf (1 - exp(-s / z_inf))
with z_inf = 1 / (beta + gamma), between reversals at +-X)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from hid.models.nonlinear import make_specimen, specimen_kinds
from hid.models.params import thesis_parameters
from hid.simulation.common import load_structure
from hid.simulation.simulate import simulate

K, ALPHA, BETA, GAMMA, N = 1e4, 0.3, 250.0, 250.0, 1.0
OPTS = {"alpha": ALPHA, "beta": BETA, "gamma": GAMMA, "n": N}
DESIGN = {"kp": 1000.0, "scheme": "none", "stiffness": K}
#: hid's per-step RK4 of z against solve_ivp, as a fraction of the peak force
FORCE_RTOL = 1e-5
#: hid's dissipated energy per cycle against the loop areas (oracle, closed form)
ENERGY_RTOL = 1e-4


def oracle_force(t, x, k=K):
    """F along x(t) (linear between samples) from solve_ivp of the Bouc-Wen ODE."""
    def rhs(_, z, xd):
        return [xd * (1 - (BETA * np.sign(xd * z[0]) + GAMMA) * abs(z[0]) ** N)]

    z = np.zeros(len(t))
    for j in range(len(t) - 1):
        xd = (x[j + 1] - x[j]) / (t[j + 1] - t[j])
        s = solve_ivp(rhs, (t[j], t[j + 1]), [z[j]], args=(xd,), rtol=1e-11, atol=1e-14)
        z[j + 1] = s.y[0, -1]
    return ALPHA * k * x + (1 - ALPHA) * k * z


def shoelace(x, F):
    """The area of the closed polygon (x, F), J, positive when traversed clockwise in
    the (x, F) plane (the upper branch loading to the right: a dissipating loop)."""
    return -0.5 * float(np.sum(x * np.roll(F, -1) - np.roll(x, -1) * F))


def closed_form_area(X):
    """The steady loop's area for reversals at +-X (n = 1, beta = gamma)."""
    zi = 1.0 / (BETA + GAMMA)
    z0 = brentq(lambda z0: zi * (1 - np.exp(-(2 * X - z0) / zi)) - z0, 0.0, min(zi, 2 * X))
    up = -z0 ** 2 / 2 + zi * (2 * X - z0) - zi * z0        # integral of z_up over [-X, X]
    return (1 - ALPHA) * K * 2 * up


def test_bouc_wen_is_a_registered_specimen():
    assert "bouc_wen" in specimen_kinds()
    bw = make_specimen("bouc_wen", K, **OPTS)
    assert (bw.k, bw.alpha, bw.beta, bw.gamma, bw.n) == (K, ALPHA, BETA, GAMMA, N)


def test_tracking_force_matches_solve_ivp_and_the_loop_area():
    res = simulate(thesis_parameters(), design=DESIGN, reference="sine:a=0.01,f=1,T=6",
                   specimen="bouc_wen", specimen_options=OPTS)
    t, x, F = res.t, res.histories.x, res.histories.F
    F_ref = oracle_force(t, x)
    np.testing.assert_allclose(F, F_ref, rtol=0, atol=FORCE_RTOL * np.max(np.abs(F_ref)))
    # the hysteresis is there: the force is not a function of x alone
    assert np.max(np.abs(F - ALPHA * K * x)) > 0.1 * np.max(np.abs(F))
    e = res.summary()["specimen_energy"]
    assert e["period_s"] == 1.0
    last = t >= t[-1] - 1.0 - 1e-9
    area = shoelace(x[last], F_ref[last])
    W = e["dissipated_per_cycle_J"]
    assert abs(W - area) <= ENERGY_RTOL * area
    xs = x[last]
    X = 0.5 * (np.max(xs) - np.min(xs))
    assert abs(np.max(xs) + np.min(xs)) < 0.01 * X                 # symmetric reversals
    assert abs(W - closed_form_area(X)) <= ENERGY_RTOL * W


def test_hybrid_run_carries_the_hysteresis():
    res = simulate(thesis_parameters(), gains={"kp": 925.0, "k_i": 4900.0},
                   run={"duration": 4.0}, specimen="bouc_wen", specimen_options=OPTS)
    assert res.stable and res.config.path == "per-step"
    t, x, F = res.t, res.histories.x, res.histories.F
    k = load_structure(None).physical_stiffness            # the bouc_wen's k here
    F_ref = oracle_force(t, x, k)
    np.testing.assert_allclose(F, F_ref, rtol=0, atol=FORCE_RTOL * np.max(np.abs(F_ref)))
    assert np.max(np.abs(F - ALPHA * k * x)) > 0.1 * np.max(np.abs(F))


def test_a_bouc_wen_specimen_file_runs(tmp_path):
    from hid.identification.specimen_fit import SpecimenFit
    from hid.io.specimenfile import write_specimen

    vals = {"k": K, **OPTS}
    fit = SpecimenFit("bouc_wen", vals, dict.fromkeys(vals, 0.0), 0.0, 100,
                      make_specimen("bouc_wen", K, **OPTS))
    path = write_specimen(fit, tmp_path / "bw.toml")
    by_file = simulate(thesis_parameters(), design=DESIGN, reference="sine:a=0.01,f=1,T=2",
                       specimen=str(path))
    by_name = simulate(thesis_parameters(), design=DESIGN, reference="sine:a=0.01,f=1,T=2",
                       specimen="bouc_wen", specimen_options=OPTS)
    np.testing.assert_array_equal(by_file.histories.F, by_name.histories.F)


def test_cli_runs_a_bouc_wen_file_in_tracking_and_hybrid_mode(tmp_path):
    import json

    from typer.testing import CliRunner

    from hid.cli.main import app
    from hid.identification.specimen_fit import SpecimenFit
    from hid.io.paramfile import write_params
    from hid.io.specimenfile import write_specimen

    runner = CliRunner()
    p = tmp_path / "params.toml"
    write_params(thesis_parameters(), p)
    d = tmp_path / "design.toml"
    r = runner.invoke(app, ["design", str(p), "--stiffness", "1e4", "--scheme", "none",
                            "--kp", "1000", "-o", str(d)])
    assert r.exit_code == 0, r.stderr
    vals = {"k": K, **OPTS}
    spec = write_specimen(SpecimenFit("bouc_wen", vals, dict.fromkeys(vals, 0.0), 0.0, 100),
                          tmp_path / "bw.toml")
    r = runner.invoke(app, ["simulate", str(p), "--design", str(d), "--reference",
                            "sine:a=0.01,f=1,T=3", "--set", f"specimen.kind={spec}",
                            "-o", str(tmp_path / "t.mcap"), "--json"])
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["config"]["specimen"] == "bouc_wen"
    assert s["specimen_energy"]["dissipated_per_cycle_J"] > 0
    r = runner.invoke(app, ["simulate", str(p), "--set", "specimen.kind=bouc_wen",
                            "--set", "controller.kp=925", "--set", "controller.k_i=4900",
                            "--set", "excitation.duration=1", "-o", str(tmp_path / "h.mcap"),
                            "--json"])
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["stable"]
