"""The vRTHS perturbed plants (hid benchmark vrths --perturb, and simulate's
transfer.perturb) run as Dask tasks (hid.engine): the same seed gives the same runs in
this process and on a real two-worker cluster started here, however the plants are cut
into chunks; and each plant's run is the run of that plant alone (run_case), whichever
chunk carried it."""

from __future__ import annotations

import json

import numpy as np
import pytest
from dask_cluster import dask_cluster
from typer.testing import CliRunner

from hid.cli.main import app
from hid.datasets.ground_motion import el_centro
from hid.simulation import transfer_perturb as TP
from hid.simulation import vrths as V
from hid.simulation import vrths_perturbed as VP
from hid.simulation.simulate_transfer import simulate_transfer

runner = CliRunner()
SECONDS = 3.0     # the first seconds of El Centro: quick, the plants still move
N = 5
SEED = 1


def _gm():
    gm = el_centro()
    return gm.accel[:int(SECONDS / gm.dt)], gm.dt


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    with dask_cluster(tmp_path_factory.mktemp("dask")) as (address, _):
        yield address


@pytest.fixture(scope="module")
def here():
    """In this process, all plants in one chunk (the default chunk is larger than N)."""
    return V.run_benchmark(1, ground_motion=_gm(), perturb=N, seed=SEED,
                           scheduler="synchronous")


def test_two_worker_cluster_in_chunks_of_two_gives_the_same_runs(here, cluster, monkeypatch):
    monkeypatch.setattr(VP, "CHUNK", 2)          # 3 tasks over the two workers
    there = V.run_benchmark(1, ground_motion=_gm(), perturb=N, seed=SEED, scheduler=cluster)
    assert there.meta["perturb_where"] == cluster
    a, b = here.cases[0]["perturbed"], there.cases[0]["perturbed"]
    assert a["n"] == b["n"] == N
    assert a["n_stable"] == b["n_stable"]
    assert json.dumps(a["runs"], sort_keys=True) == json.dumps(b["runs"], sort_keys=True)
    assert a["mean"] == b["mean"] and a["worst"] == b["worst"]


def test_each_plant_is_its_own_run(here):
    """Plant i (the benchmark's i-th seeded draw, noise seed + 1 + i) run alone."""
    defn = V.load_definition()
    plants = V.perturbations(defn, N, SEED)
    ag, _ = V.prepare_ground_motion(_gm(), 0.4, 1 / 4096, float(defn["ground_motion"]["pad_s"]))
    ctrl = V.read_controller(V.SAMPLE_CONTROLLER)
    i = N - 1
    model = V.CaseModel.build(defn, 1, plants[i])
    alone = V.run_case(model, ctrl, ag, defn, V.Realism(), SEED + 1 + i)
    mine = here.cases[0]["perturbed"]["runs"][i]
    assert mine["plant"] == pytest.approx(plants[i], rel=1e-15)
    for k, v in alone.J.items():
        assert mine["J"][k] == pytest.approx(v, rel=1e-12, nan_ok=True), k


def test_cli_scheduler(here, cluster, tmp_path):
    a, dt = _gm()
    rec = tmp_path / "gm.csv"
    np.savetxt(rec, np.c_[np.arange(len(a)) * dt, a], delimiter=",")
    res = runner.invoke(app, ["benchmark", "vrths", "--ground-motion", str(rec), "--perturb",
                              str(N), "--seed", str(SEED), "--scheduler", cluster, "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["perturb_where"] == cluster
    theirs = here.cases[0]["perturbed"]
    mine = doc["cases"][0]["perturbed"]
    assert mine["n_stable"] == theirs["n_stable"]
    for r, s in zip(mine["runs"], theirs["runs"], strict=True):
        for k, v in s["J"].items():
            assert r["J"][k] == pytest.approx(v, rel=1e-9, nan_ok=True), k


def test_bad_scheduler_is_refused_before_any_run():
    res = runner.invoke(app, ["benchmark", "vrths", "--perturb", "2", "--scheduler", "nowhere"])
    assert res.exit_code == 2 and "--scheduler" in res.output
    assert "Traceback" not in res.output


def test_simulate_transfer_perturb_on_the_cluster(cluster, monkeypatch):
    """simulate's transfer.perturb: one plant per task on two workers = in this process."""
    kw = dict(controller=V.SAMPLE_CONTROLLER, structure=V.DATA / "structure_case1.toml",
              ground_motion=_gm(), scale=0.4, pad=1.0, seed=SEED, perturb=3)
    ts = V.DATA / "transfer_servohydraulic.toml"
    a = simulate_transfer(ts, scheduler="synchronous", **kw).perturbed
    monkeypatch.setattr(TP, "CHUNK", 1)
    b = simulate_transfer(ts, scheduler=cluster, **kw).perturbed
    assert a["where"] == "synchronous" and b["where"] == cluster
    assert json.dumps(a["runs"], sort_keys=True) == json.dumps(b["runs"], sort_keys=True)
    assert a["n_stable"] == b["n_stable"] == 3


def test_plan_scheduler_reaches_the_perturbed_plants(tmp_path):
    """simulate --set transfer.perturb=N takes its scheduler from monte_carlo.scheduler."""
    base = ["simulate", "--set", f"transfer.system={V.DATA / 'transfer_servohydraulic.toml'}",
            "--set", f"transfer.controller={V.SAMPLE_CONTROLLER}", "--set",
            f"structure.file={V.DATA / 'structure_case1.toml'}", "--duration", "1", "--set",
            "transfer.perturb=2", "-o", str(tmp_path / "r.mcap")]
    bad = runner.invoke(app, [*base, "--set", "monte_carlo.scheduler=nowhere"])
    assert bad.exit_code == 2 and "monte_carlo.scheduler" in bad.output
    ok = runner.invoke(app, [*base, "--set", "monte_carlo.scheduler=synchronous", "--json"])
    assert ok.exit_code == 0, ok.output
    assert json.loads(ok.stdout)["perturbed"]["where"] == "synchronous"
