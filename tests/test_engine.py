"""hid.engine: the same seed gives the same answer on a real Dask cluster (a scheduler and
two workers started here as subprocesses of this environment), on the embedded local
cluster and in-process; an unreachable scheduler is a one-line error within seconds."""

import json
import os
import time
from dataclasses import replace

import numpy as np
import pytest
from dask_cluster import dask_cluster
from typer.testing import CliRunner

from hid import engine
from hid.cli.main import app
from hid.design.monte_carlo import design_monte_carlo
from hid.errors import SchedulerError
from hid.io.paramfile import write_params
from hid.models.params import thesis_parameters

runner = CliRunner()
N = 1000      # 4 chunks of 250: enough to spread over two workers, quick
KW = dict(stiffness=1e4, scheme="none", kp=1500.0)


def _params():
    ps = thesis_parameters()
    for n in [n for n in ps.parameters if n.startswith("tau_")]:
        del ps.parameters[n]
    ps.parameters["R"] = replace(ps.parameters["R"], std=0.05 * ps["R"])
    ps.parameters["Bl"] = replace(ps.parameters["Bl"], std=0.01 * ps["Bl"])
    return ps


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """`dask scheduler` + two `dask worker` processes on 127.0.0.1; its address."""
    with dask_cluster(tmp_path_factory.mktemp("dask")) as (address, _):
        yield address


def test_two_worker_cluster_gives_the_same_answer(cluster, tmp_path):
    p = tmp_path / "p.toml"
    write_params(_params(), p)
    here = design_monte_carlo(p, N, seed=9, scheduler="synchronous", **KW)
    res = runner.invoke(app, ["design", str(p), "--stiffness", "1e4", "--scheme", "none",
                              "--kp", "1500", "--monte-carlo", str(N), "--seed", "9",
                              "--scheduler", cluster, "--json"])
    assert res.exit_code == 0, res.output
    mc = json.loads(res.stdout)["monte_carlo"]
    assert mc["where"] == cluster
    assert abs(mc["p_unstable"] - here.p_unstable) < 0.005
    assert mc["p_unstable"] == here.p_unstable          # in fact identical
    assert mc["limits"]["kp_max"] == here.monte_carlo_summary()["limits"]["kp_max"]
    assert "progress: 1000/1000 draws" in res.stderr    # piped: progress lines


def test_both_workers_take_chunks(cluster):
    """The chunks spread over the two workers (they do not all land on one)."""
    seen = {}
    engine.run(_whoami, None, engine.plan(1200, 0, 100), seen.__setitem__, cluster)
    assert len(seen) == 12 and len(set(seen.values())) == 2


def _whoami(context, chunk):
    time.sleep(0.2)
    return os.getpid()


def _late_first(context, chunk):
    """The first chunks take longest, so they finish after the later ones."""
    time.sleep(0.15 * (context - chunk.index))
    return chunk.index


def test_chunks_are_reduced_in_their_order_whatever_order_they_finish(cluster):
    """Reduced in index order although chunk 0 finishes last: an interrupted run's draws
    are then the first ones, and the sums are the same on any number of workers."""
    chunks = engine.plan(800, 0, 100)
    seen, progress = [], []
    engine.run(_late_first, len(chunks), chunks, lambda i, r: seen.append((i, r)), cluster,
               progress=lambda done, total: progress.append(done))
    assert seen == [(c.index, c.index) for c in chunks]
    assert progress == [100 * (k + 1) for k in range(len(chunks))]


def test_local_cluster_gives_the_same_answer():
    ps = _params()
    a = design_monte_carlo(ps, 500, seed=4, scheduler="synchronous", **KW)
    b = design_monte_carlo(ps, 500, seed=4, scheduler="local", **KW)
    assert b.where.startswith("local cluster")
    assert a.monte_carlo_summary()["limits"] == b.monte_carlo_summary()["limits"]
    assert a.p_unstable == b.p_unstable
    np.testing.assert_array_equal(a.unstable_draws, b.unstable_draws)


def test_reduce_order_does_not_change_the_answer():
    """Chunks reduced in reverse order give the same statistics (combined by index)."""
    from hid.design.draws import distribution
    from hid.design.mc_limits import LIMITS
    from hid.design.mc_stats import Accumulator
    from hid.design.monte_carlo import _case, evaluate_chunk

    ps = _params()
    res = design_monte_carlo(ps, 10, seed=0, scheduler="synchronous", **KW).design
    dist = distribution(ps)
    ctx = (_case(res, ps, dist), dist)
    chunks = engine.plan(700, 1, 100)
    outs = [evaluate_chunk(ctx, c) for c in chunks]
    fwd, rev = (Accumulator(len(LIMITS), 2, 100) for _ in range(2))
    for c, o in zip(chunks, outs, strict=True):
        fwd.add(c.index, o)
    for c, o in reversed(list(zip(chunks, outs, strict=True))):
        rev.add(c.index, o)
    for j in range(len(LIMITS)):
        assert fwd._combined(j) == rev._combined(j) or np.isnan(fwd._combined(j)[1])
    np.testing.assert_array_equal(fwd.unstable_rows(), rev.unstable_rows())


def test_refused_scheduler_is_a_quick_one_line_error(tmp_path):
    p = tmp_path / "p.toml"
    write_params(_params(), p)
    t0 = time.time()
    res = runner.invoke(app, ["design", str(p), "--stiffness", "1e4", "--monte-carlo", "10",
                              "--scheduler", "tcp://127.0.0.1:9"])
    assert time.time() - t0 < 10
    assert res.exit_code == 2 and "Traceback" not in res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("error")]
    assert len(lines) == 1 and "cannot reach the Dask scheduler" in lines[0]
    with pytest.raises(SchedulerError, match="tcp://127.0.0.1:9"):
        engine.run(_whoami, None, engine.plan(10, 0), lambda i, r: None, "tcp://127.0.0.1:9")


def test_bad_scheduler_word(tmp_path):
    p = tmp_path / "p.toml"
    write_params(_params(), p)
    res = runner.invoke(app, ["design", str(p), "--stiffness", "1e4", "--monte-carlo", "10",
                              "--scheduler", "everywhere"])
    assert res.exit_code == 2 and "--scheduler" in res.stderr
