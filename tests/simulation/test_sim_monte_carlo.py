"""`hid simulate --monte-carlo`: every draw's run is the run simulate() itself makes for
that actuator (the oracle), the draw at the estimate is the nominal run, P(unstable)
and the unstable draws' parameters, the CLI."""

import json
from dataclasses import replace

import numpy as np
import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.design.draws import with_values
from hid.io.paramfile import write_params
from hid.models.params import thesis_parameters
from hid.simulation.monte_carlo import simulate_monte_carlo
from hid.simulation.simulate import simulate

runner = CliRunner()
STRUCTURE = "hid/datasets/examples/structure.toml"
#: Kp near the hybrid loop's limit (1847 V/m for the estimate): some draws cross it
ARGS = dict(structure=STRUCTURE, gains={"kp": 1840.0, "k_i": 4028.0, "scheme": "ff_if"},
            run={"duration": 4.0}, allow_unstable=True)
PEAK_RTOL = 1e-9


def _params():
    """m and L uncertain: neither enters the controller, so a draw's run is exactly
    simulate() of the drawn parameter set (the controller's R/Bl are the estimate's)."""
    ps = thesis_parameters()
    ps.parameters["m"] = replace(ps.parameters["m"], std=0.04 * ps["m"])
    ps.parameters["L"] = replace(ps.parameters["L"], std=0.08 * ps["L"])
    return ps


@pytest.fixture(scope="module")
def mc():
    return simulate_monte_carlo(_params(), 24, seed=5, scheduler="synchronous", chunk=8,
                                **ARGS)


def test_each_draw_is_the_run_simulate_makes(mc):
    ps = _params()
    assert 0 < mc.p_unstable < 1, mc.p_unstable       # the case straddles the boundary
    first = mc.sample_unstable[:6]
    assert first.any() and not first.all()            # both verdicts are compared
    for row, bad in list(zip(mc.sample, mc.sample_unstable, strict=True))[:6]:
        ref = simulate(with_values(ps, mc.names, row), **ARGS)
        assert (not ref.stable) == bool(bad)
        i = int(np.flatnonzero(np.all(mc.sample == row, axis=1))[0])
        if not bad:
            peaks = ref.summary()["peak_displacement"]
            np.testing.assert_allclose(mc.quantities["peak_u1"].samples[i], peaks[0],
                                       rtol=PEAK_RTOL)
            np.testing.assert_allclose(mc.quantities["peak_u3"].samples[i], peaks[2],
                                       rtol=PEAK_RTOL)


def test_the_estimate_is_the_nominal_run(mc):
    s = mc.nominal.summary()
    q = mc.quantities
    assert q["peak_u2"].delta_mean == pytest.approx(s["peak_displacement"][1], rel=PEAK_RTOL)
    assert q["rms_error"].delta_mean == pytest.approx(s["tracking"]["rms_error"],
                                                      rel=PEAK_RTOL)
    lo, hi = mc.p_unstable_ci
    assert lo <= mc.p_unstable <= hi
    k = int(round(mc.p_unstable * mc.n_valid))
    assert len(mc.unstable_draws) == k
    assert all(np.any(np.all(mc.sample == r, axis=1)) for r in mc.unstable_draws)
    # a larger inductance lags more: the unstable draws have the larger L
    L = mc.sample[:, 1]
    assert np.mean(L[mc.sample_unstable]) > np.mean(L[~mc.sample_unstable])


def test_cli_json(tmp_path):
    p = tmp_path / "p.toml"
    write_params(_params(), p)
    res = runner.invoke(app, ["simulate", str(p), "--set", f"structure.file={STRUCTURE}",
                              "--kp", "1840", "--set", "controller.k_i=4028",
                              "--set", "controller.scheme=ff_if", "--duration", "4",
                              "--set", "monte_carlo.draws=8", "--seed", "5", "--set",
                              "monte_carlo.scheduler=synchronous", "-o",
                              str(tmp_path / "run.mcap"), "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    m = s["monte_carlo"]
    assert m["n"] == 8 and {"p_unstable", "p_unstable_ci", "quantities",
                            "unstable_draws"} <= set(m)
    assert set(m["parameters"]) == {"m", "L"}
    assert len(m["unstable_draws"]) == m["n_unstable"]
    assert (tmp_path / "run.mcap").exists()
    if m["n_unstable"]:
        assert "UNSTABLE in" in res.stderr
    # the run file carries the rehearsal's verdict, and its report shows it
    from hid.io.mcap import read_session

    stored = read_session(tmp_path / "run.mcap").metadata["hid.simulation"]["monte_carlo"]
    assert stored["p_unstable"] == m["p_unstable"] and stored["n_valid"] == m["n_valid"]
    out = tmp_path / "run.html"
    rep = runner.invoke(app, ["report", str(tmp_path / "run.mcap"), "-o", str(out)])
    assert rep.exit_code == 0, rep.stderr
    html = out.read_text()
    assert "P(unstable)" in html and "first-order" in html
    assert ("UNSTABLE in" in html) == (m["n_unstable"] > 0)


def test_report_of_the_rehearsal_histograms_and_boundary(mc):
    """Each histogram holds every finite draw of its quantity; the boundary plot puts the
    draws at their parameters, stable and UNSTABLE apart; the verdict is in the text."""
    figs = mc.figures()
    assert {"mc-run-histogram", "mc-run-boundary"} <= set(figs)
    keys = [k for k, q in mc.quantities.items() if q.count and len(q.samples)]
    for ax, k in zip(figs["mc-run-histogram"].axes, keys, strict=True):
        n = int(np.sum(np.isfinite(mc.quantities[k].samples)))
        assert sum(p.get_height() for p in ax.patches) == n, k
    stable, bad = figs["mc-run-boundary"].axes[0].lines[:2]
    rows = mc.sample
    assert len(bad.get_xdata()) == int(np.sum(mc.sample_unstable)) > 0
    assert len(stable.get_xdata()) + len(bad.get_xdata()) == len(rows)
    # L (the most spread relative to its value: 8 % against 4 %) is the x axis
    np.testing.assert_array_equal(np.sort(bad.get_xdata()),
                                  np.sort(rows[mc.sample_unstable, 1]))


def test_transfer_system_is_refused():
    from hid.errors import SimulationError

    with pytest.raises(SimulationError, match="transfer system"):
        simulate_monte_carlo(_params(), 4, transfer="ideal")
