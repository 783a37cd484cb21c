"""Benchmark: the Monte-Carlo machinery of issue 24 (compiled loop, draws/s, Dask scaling,
memory), each speed as a ratio against a baseline run in the same script.

1. Steps/s of every path of the hybrid loop (Experiment 3: the thesis 3-DOF chain +
   identified actuator, 2 ms delay, FF_if, K_I = 4028 N/m, CAA at 1 ms) against a bare
   numba loop ``z' = A z + B w`` of the same state size (dense, one input), run here:
   the compiled general path (linear spring; stiffening specimen with RK4; saturation
   with a time-varying Kp), the Python per-step loop, the LTI block kernel.
2. Draws/s of ``design --monte-carlo`` and ``simulate --monte-carlo`` (El Centro, spring
   and stiffening specimen), in process; the time 10^4 stiffening rehearsals take.
3. Scaling from 1 to 2 local Dask workers (LocalCluster, processes) on the stiffening
   rehearsals, cluster start-up excluded (``--scaling``: this section only, merged).
4. Peak memory (max RSS) of a ``design --monte-carlo`` process at N = 10^3 and 10^5.
5. Batches of draws as one compiled call (hid.simulation.batch_kernel) against the
   per-draw path on the same draws, and one real run of 10^4 stiffening rehearsals
   (``--batch``: this section only, merged into the last results; ``--no-1e4`` keeps the
   last real run).
6. The Monte-Carlo linear fast path (hid.simulation.lti_peaks) on a chunk of draws
   (SIMD across draws, hid.simulation.lti_lanes; the per-draw kernel on the same draws)
   and on one draw, against the bare numba loop (``--lti``: this section only, merged;
   ``--steps``: sections 1 and 6, merged).

Writes benchmarks/results/monte_carlo.json and monte_carlo.md. BLAS pinned to one
thread. Runtime: several minutes (the N = 10^5 memory run dominates).
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import json  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from monte_carlo_tables import markdown as _markdown  # noqa: E402
from numba import njit  # noqa: E402

from hid.models.electromagnetic import EMActuator  # noqa: E402
from hid.models.params import thesis_parameters  # noqa: E402
from hid.simulation.common import Warnings, excitation, load_structure  # noqa: E402
from hid.simulation.compiled import run_compiled  # noqa: E402
from hid.simulation.controller import ControllerSpec  # noqa: E402
from hid.simulation.hybrid import run_lti  # noqa: E402
from hid.simulation.integrators import integrator  # noqa: E402
from hid.simulation.simulate import _sim_actuator, _specimen, build_loop  # noqa: E402

ROOT = Path(__file__).resolve().parent
OUT = ROOT / "results"
STRUCTURE = str(ROOT.parent / "hid/datasets/examples/structure.toml")
H = 1e-3
GAINS = {"kp": 1400.0, "k_i": 4028.0, "scheme": "ff_if"}
SCALE_STIFF = 0.5          # El Centro x 0.5: the stiffening specimen stays stable
N_STEPS = 300_000
N_FAST = 2_000_000
N_PY = 5_000


@njit(cache=True)
def bare_loop(A, B, w, z):
    """The baseline: a dense linear recurrence of the same state size, nothing else."""
    n = A.shape[0]
    z1 = np.empty(n)
    peak = 0.0
    for m in range(w.shape[0]):
        for i in range(n):
            acc = B[i] * w[m]
            for j in range(n):
                acc += A[i, j] * z[j]
            z1[i] = acc
        z[:] = z1
        peak = max(peak, abs(z[0]))
    return peak


def _loop(kind="spring", u_max=None):
    st = load_structure(STRUCTURE)
    spec = _specimen(kind, st, None)
    act = _sim_actuator(EMActuator.from_params(thesis_parameters()), st, spec, [])
    ctrl = ControllerSpec("ff_if", GAINS["kp"], k_ff=4028.0, k_i=GAINS["k_i"], u_max=u_max)
    return build_loop(act, st, spec, ctrl, integrator("caa"), H)


def _ag(n: int, scale: float = 1.0) -> np.ndarray:
    _, ag = excitation("elcentro", scale, H, None, Warnings(None))
    return np.resize(ag, n)


def _rate(fn, steps: int) -> tuple[float, float]:
    t0 = time.perf_counter()
    fn()
    dt = time.perf_counter() - t0
    return dt, steps / dt


def _check(loop):
    L = loop.lay
    return np.r_[np.arange(L.sl["u"].start, L.sl["u"].stop), L.idx("x")], L.keep()


def bench_steps() -> dict:
    loop = _loop()
    A, B, z0 = loop.lti()
    n = A.shape[0]
    w = _ag(N_STEPS)
    bare_loop(A, B[:, 0].copy(), w[:10], np.zeros(n))          # compile
    t_bare, r_bare = _rate(lambda: bare_loop(A, B[:, 0].copy(), w, np.zeros(n)), N_STEPS)
    out = {"state_size": n, "bare_numba_loop": {"steps": N_STEPS, "time_s": t_bare,
                                                "steps_per_s": r_bare}}
    cases = {"compiled general path, linear spring": (_loop(), 1.0, None),
             "compiled general path, stiffening specimen (RK4 x10)":
                 (_loop("stiffening"), SCALE_STIFF, None),
             "compiled general path, spring + u_max + time-varying Kp":
                 (_loop("spring", 40.0), 1.0, "schedule")}
    for name, (lp, scale, sched) in cases.items():
        ag = _ag(N_STEPS, scale)
        W = lp.inputs(ag)
        check, keep = _check(lp)
        kp = GAINS["kp"] * (1 + 0.2 * np.sin(np.arange(N_STEPS) * 1e-3)) if sched else None
        run_compiled(lp, ag[:20], W[:19], 10.0, check, keep, kp=None if kp is None
                     else kp[:20])
        res = {}
        t, r = _rate(lambda lp=lp, ag=ag, W=W, check=check, keep=keep, kp=kp, res=res:
                     res.setdefault("k", run_compiled(lp, ag, W, 10.0, check, keep,
                                                      kp=kp)[1]), N_STEPS)
        out[name] = {"steps": N_STEPS, "time_s": t, "steps_per_s": r,
                     "ratio_to_bare": r / r_bare, "diverged": res["k"] is not None}
    ag = _ag(N_PY)
    W = loop.inputs(ag)
    check, keep = _check(loop)
    t, r = _rate(lambda: loop.run_loop(ag, W, 10.0, check), N_PY)
    out["python per-step loop"] = {"steps": N_PY, "time_s": t, "steps_per_s": r,
                                   "ratio_to_bare": r / r_bare}
    ag = _ag(N_FAST)
    W = loop.inputs(ag)
    t, r = _rate(lambda: run_lti(A, B, z0 * ag[0], W, 10.0, check, keep), N_FAST)
    out["LTI block kernel (linear fast path)"] = {"steps": N_FAST, "time_s": t,
                                                  "steps_per_s": r, "ratio_to_bare": r / r_bare}
    return out


def _uncertain():
    ps = thesis_parameters()
    for name, rel in (("R", 0.03), ("Bl", 0.02), ("L", 0.05), ("m", 0.02)):
        ps.parameters[name] = replace(ps.parameters[name], std=rel * ps[name])
    return ps


def bench_draws() -> dict:
    from hid.design.monte_carlo import design_monte_carlo
    from hid.simulation.monte_carlo import simulate_monte_carlo

    ps = _uncertain()
    out = {}
    t0 = time.perf_counter()
    mc = design_monte_carlo(ps, 1000, 1, "synchronous", stiffness=4028.0, dt=1e-3)
    dt = time.perf_counter() - t0
    out["design --monte-carlo (K = 4028 N/m, dt = 1 ms, delay)"] = {
        "n": 1000, "time_s": dt, "draws_per_s": 1000 / dt, "p_unstable": mc.p_unstable}
    for name, spec, scale, n in (("spring", "spring", 1.0, 40),
                                 ("stiffening", "stiffening", SCALE_STIFF, 40)):
        t0 = time.perf_counter()
        mc = simulate_monte_carlo(ps, n, 1, "synchronous", structure=STRUCTURE,
                                  specimen=spec, gains=GAINS, run={"scale": scale})
        dt = time.perf_counter() - t0
        steps = len(mc.nominal.t)
        out[f"simulate --monte-carlo, El Centro, {name}"] = {
            "n": n, "steps_per_run": steps, "time_s": dt, "draws_per_s": n / dt,
            "p_unstable": mc.p_unstable, "minutes_for_1e4_one_core": 1e4 / (n / dt) / 60}
    return out


def bench_scaling() -> dict:
    from distributed import LocalCluster

    from hid import engine
    from hid.design.draws import distribution
    from hid.design.mc_stats import Accumulator
    from hid.simulation.monte_carlo import _case, evaluate_chunk
    from hid.simulation.simulate import simulate

    ps = _uncertain()
    args = dict(structure=STRUCTURE, specimen="stiffening", gains=GAINS,
                run={"scale": SCALE_STIFF})
    dist = distribution(ps)
    case = _case(ps, dist, simulate(ps, **args), args)
    n, chunk = 512, 16      # 32 chunks: long enough that start-up and scheduling are small
    out = {}
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=":0") as cl:
            addr = cl.scheduler_address
            engine.run(evaluate_chunk, (case, dist), engine.plan(2, 0, 1),
                       lambda i, r: None, addr)                      # warm the workers
            acc = Accumulator(len(case.quantities()), len(dist.names), chunk)
            t0 = time.perf_counter()
            engine.run(evaluate_chunk, (case, dist), engine.plan(n, 3, chunk), acc.add, addr)
            dt = time.perf_counter() - t0
        out[f"{workers} worker(s)"] = {"n": n, "time_s": dt, "draws_per_s": n / dt,
                                       "n_unstable": acc.n_unstable}
    t1, t2 = out["1 worker(s)"]["time_s"], out["2 worker(s)"]["time_s"]
    out["efficiency_1_to_2"] = t1 / (2 * t2)
    return out


MEM_CODE = """
import resource, sys, time
from dataclasses import replace
from hid.design.monte_carlo import design_monte_carlo
from hid.models.params import thesis_parameters
ps = thesis_parameters()
for k in [k for k in ps.parameters if k.startswith("tau_")]:
    del ps.parameters[k]
ps.parameters["R"] = replace(ps.parameters["R"], std=0.05 * ps["R"])
t = time.perf_counter()
mc = design_monte_carlo(ps, int(sys.argv[1]), 0, "synchronous", stiffness=1e4, scheme="none",
                        kp=1480.0)
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, time.perf_counter() - t,
      mc.p_unstable)
"""


def bench_memory() -> dict:
    out = {}
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    for n in (1_000, 100_000):
        line = subprocess.run([sys.executable, "-c", MEM_CODE, str(n)], capture_output=True,
                              text=True, env=env, check=True).stdout.split()
        out[f"N = {n}"] = {"max_rss_mb": int(line[0]) / 1024, "time_s": float(line[1]),
                           "p_unstable": float(line[2])}
    return out


def bench_batch(full: bool = True) -> dict:
    """Stiffening El Centro rehearsals: the per-draw path (one compiled kernel call and a
    numpy reduction per draw, as before issue 24's item 2) against the batch (one
    compiled call per chunk, hid.simulation.batch_kernel), in process, one core; then,
    with ``full``, one real run of 10^4 draws as ``simulate --monte-carlo 10000`` runs it
    (the default scheduler: an embedded local cluster of this machine's cores)."""
    from hid import engine
    from hid.design.draws import distribution
    from hid.simulation import monte_carlo as MC
    from hid.simulation.simulate import simulate

    ps = _uncertain()
    args = dict(structure=STRUCTURE, specimen="stiffening", gains=GAINS,
                run={"scale": SCALE_STIFF})
    dist = distribution(ps)
    case = MC._case(ps, dist, simulate(ps, **args), args)
    out = {"load_before": os.getloadavg()[0], "steps_per_run": len(case.ag)}
    MC.evaluate_chunk((case, dist), engine.plan(2, 0, 2)[0])        # compile
    from hid.design.draws import with_values
    from hid.simulation.monte_carlo_batch import run_batch

    rows = dist.sample(MC.CHUNK, np.random.default_rng(7))
    pss = [with_values(ps, dist.names, r) for r in rows[dist.valid(rows, ps.actuator)]]
    t_one = t_batch = np.inf
    for _ in range(3):      # the same draws, interleaved, best of 3 (the load varies)
        t0 = time.perf_counter()
        for p in pss:
            MC.run_draw(case, p)
        t_one = min(t_one, time.perf_counter() - t0)
        t0 = time.perf_counter()
        loops = {i: MC.draw_loop(case, p) for i, p in enumerate(pss)}
        run_batch(case, loops, np.zeros((len(pss), len(case.quantities()))),
                  np.zeros(len(pss), bool))
        t_batch = min(t_batch, time.perf_counter() - t0)
    n = len(pss)
    r_one, r_batch = n / t_one, n / t_batch
    out["per-draw path"] = {"n": n, "time_s": t_one, "draws_per_s": r_one,
                            "minutes_for_1e4_one_core": 1e4 / r_one / 60}
    out["batch (one compiled call per chunk)"] = {
        "n": n, "time_s": t_batch, "draws_per_s": r_batch,
        "minutes_for_1e4_one_core": 1e4 / r_batch / 60, "ratio_to_per_draw": r_batch / r_one}
    if full:
        t0 = time.perf_counter()
        mc = MC.simulate_monte_carlo(ps, 10_000, 7, None, **args)
        dt = time.perf_counter() - t0
        out["simulate --monte-carlo 10000 (default scheduler)"] = {
            "n": 10_000, "time_s": dt, "minutes": dt / 60, "draws_per_s": 1e4 / dt,
            "where": mc.where, "p_unstable": mc.p_unstable}
    out["load_after"] = os.getloadavg()[0]
    return out


def _linear_chunk(steps: int):
    """One chunk (MC.CHUNK draws) of the linear Experiment 3 loop as ``simulate
    --monte-carlo`` draws it, over ``steps`` of El Centro (repeated)."""
    from hid.design.draws import distribution, with_values
    from hid.simulation import monte_carlo as MC
    from hid.simulation.simulate import simulate

    ps, args = _uncertain(), dict(structure=STRUCTURE, specimen="spring", gains=GAINS, run={})
    dist = distribution(ps)
    case = MC._case(ps, dist, simulate(ps, **args), args)
    rows = dist.sample(MC.CHUNK, np.random.default_rng(7))
    loops = [MC.draw_loop(case, with_values(ps, dist.names, r))
             for r in rows[dist.valid(rows, ps.actuator)]]
    ag = _ag(steps)
    return [(A, B, z0 * ag[0]) for A, B, z0 in (lp.lti() for lp in loops)], loops[0], ag


def _times(fn) -> np.ndarray:
    """(wall-clock, CPU) seconds of one call (the machine is shared: both)."""
    t0, c0 = time.perf_counter(), time.process_time()
    fn()
    return np.array([time.perf_counter() - t0, time.process_time() - c0])


def bench_lti_peaks(steps: int = 1_000_000, batch_steps: int = 200_000,
                    repeat: int = 5) -> dict:
    """The Monte-Carlo linear fast path (hid.simulation.lti_peaks: the core states only,
    the reported peaks read as rows, no histories) on one chunk of draws (SIMD across
    the draws, and the per-draw kernel on the same draws) and on one draw, against the
    bare numba loop of the full state size: best of ``repeat`` each (wall and CPU time),
    interleaved; run_lti (one draw, records every history) once beside them. Steps of
    a batch are draw-steps."""
    from hid.simulation.lti_peaks import run_peaks

    systems, loop, ag = _linear_chunk(batch_steps)
    L, n, D = loop.lay, systems[0][0].shape[0], len(systems)
    check, keep = _check(loop)
    u = np.arange(L.sl["u"].start, L.sl["u"].stop)
    args = (10.0, u, L.idx("F"), L.idx("r"), L.idx("x"))
    W1, Wb = loop.inputs(_ag(steps)), loop.inputs(ag)
    stop = run_peaks(systems, Wb, *args)[2]
    A, B, z0 = systems[int(np.argmax(stop < 0))]       # a draw that runs to the end
    b0, w0 = B[:, 0].copy(), W1[:, 0].copy()
    out = {"load_before": os.getloadavg()[0], "state_size": n, "steps": steps,
           "draws": D, "batch_steps": batch_steps, "draws_diverged": int((stop >= 0).sum())}
    cases = {"bare numba loop (one draw)": (lambda: bare_loop(A, b0, w0, np.zeros(n)), steps),
             f"lti_peaks, {D} draws, SIMD across draws": (
                 lambda: run_peaks(systems, Wb, *args, lanes=True), D * batch_steps),
             f"lti_peaks, the same {D} draws one after another": (
                 lambda: run_peaks(systems, Wb, *args, lanes=False), D * batch_steps),
             "lti_peaks, one draw": (lambda: run_peaks([(A, B, z0)], W1, *args), steps),
             "run_lti, one draw (records histories)": (
                 lambda: run_lti(A, B, z0, W1, 10.0, check, keep), steps)}
    _ = bare_loop(A, b0, w0[:10], np.zeros(n)), run_peaks(systems[:1], Wb[:9], *args)  # compile
    best = {name: np.full(2, np.inf) for name in cases}
    for i in range(repeat):                  # interleaved: the load varies
        for name, (fn, _) in cases.items():
            if i == 0 or not name.startswith("run_lti"):
                best[name] = np.minimum(best[name], _times(fn))
    bare = steps / best["bare numba loop (one draw)"]
    for name, (_, k) in cases.items():
        rate = k / best[name]
        out[name] = {"steps": k, "time_s": best[name][0], "cpu_s": best[name][1],
                     "steps_per_s": rate[0], "steps_per_cpu_s": rate[1],
                     "ratio_to_bare": rate[0] / bare[0], "ratio_to_bare_cpu": rate[1] / bare[1]}
    one, many = (run_peaks(systems, Wb, *args, lanes=x) for x in (False, True))
    out["max_rel_difference_simd_vs_per_draw"] = float(max(
        np.max(np.abs(a - b) / np.abs(a)) for a, b in zip(one[:2], many[:2], strict=True)))
    out["same_divergence_steps"] = bool(np.array_equal(one[2], many[2]))
    out["load_after"] = os.getloadavg()[0]
    return out


def _batch_section() -> dict:
    old = json.loads((OUT / "monte_carlo.json").read_text()).get("batch", {})
    new = bench_batch("--no-1e4" not in sys.argv)
    key = "simulate --monte-carlo 10000 (default scheduler)"
    if key in old and key not in new:                  # the last real 1e4 run, kept
        new[key] = old[key] | {"load_during": [old["load_before"], old["load_after"]]}
    return new


def _scaling_section() -> dict:
    load0 = os.getloadavg()[0]
    return bench_scaling() | {"load_average": [load0, os.getloadavg()[0]]}


#: one section rerun on its own and merged into the last results
SECTIONS = {"--lti": ("lti_peaks", bench_lti_peaks), "--batch": ("batch", _batch_section),
            "--scaling": ("scaling", _scaling_section)}


def _write(res: dict) -> None:
    OUT.mkdir(exist_ok=True)
    (OUT / "monte_carlo.json").write_text(json.dumps(res, indent=2) + "\n")
    (OUT / "monte_carlo.md").write_text(_markdown(res))
    print(_markdown(res))


def main() -> None:
    if "--steps" in sys.argv:     # only the steps/s of every path (and the linear one), merged
        res = json.loads((OUT / "monte_carlo.json").read_text())
        load0 = os.getloadavg()[0]
        res["steps"], res["lti_peaks"] = bench_steps(), bench_lti_peaks()
        res["steps"]["load_average"] = [load0, os.getloadavg()[0]]
        return _write(res)
    for flag, (key, run) in SECTIONS.items():
        if flag in sys.argv:
            res = json.loads((OUT / "monte_carlo.json").read_text())
            res[key] = run()
            return _write(res)
    load0 = os.getloadavg()[0]
    res = {"python": sys.version.split()[0], "machine": platform.machine(),
           "cores": os.cpu_count(), "steps": bench_steps(), "draws": bench_draws(),
           "scaling": bench_scaling(), "memory": bench_memory(), "batch": bench_batch(),
           "lti_peaks": bench_lti_peaks()}
    res["load_average"] = [load0, os.getloadavg()[0]]
    _write(res)


if __name__ == "__main__":
    main()
