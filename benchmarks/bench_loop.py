"""Benchmark: the one loop (issue 20) against the two loops it replaced, side by side.

The old code is the commit before the loops were unified (``OLD_COMMIT``, unpacked with
``git archive`` into a temporary directory); the new one is this worktree. Each case runs
in a fresh interpreter of each tree in turn (old, new, old, new, ...; best of ``REPEATS``),
timed inside the process after a warm-up run (numba compilation and imports excluded):

* EM hybrid, El Centro 30 s at dt 1e-3 s, K_I = 4900 N/m (stable), linear specimen
  (blocked-LTI fast path) and stiffening specimen (compiled per-step kernel): ``simulate``
  end to end;
* vRTHS benchmark case 1, sample controller, the whole padded record (168 674 samples):
  ``vrths.run_case`` with full realism (the modal per-sample loop) and without converters
  (the new code's linear fast path);
* a tracking test (square wave, 8 s at 1e-3 s): ``simulate`` with ``reference``;
* a batch of 24 perturbed plants of case 1 (the robustness study's batch path), 20 s of the
  record, full realism: ``vrths.run_cases_batch``;
* a transfer-system run (simulate_transfer, servo-hydraulic transfer file, 8 s).

``python benchmarks/bench_loop.py [--old REV] [CASE ...]``: ``--old`` measures against
another commit (the commit before the transfer loop's compiled engine, for the second
step of the merge); each case records the commit it was measured against.

Steps/s = loop samples / CPU time of the process (the machine is shared: CPU time excludes
the time other jobs held the cores; the wall-time ratio is recorded beside it). BLAS pinned
to one thread; the load average is recorded. Writes benchmarks/results/loop.json and loop.md.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "results"
#: the last commit with the two separate compiled loops (main before the one engine)
OLD_COMMIT = "8c41053"
REPEATS = 5

#: the compiled EM kernel on its own (bench_monte_carlo's Experiment 3 loop, El Centro
#: repeated to 300 000 steps at 1 ms)
EM_KERNEL = """
from pathlib import Path
import numpy as np
import hid
from hid.models.electromagnetic import EMActuator
from hid.models.params import thesis_parameters
from hid.simulation.common import Warnings, excitation, load_structure
from hid.simulation.compiled import run_compiled
from hid.simulation.controller import ControllerSpec
from hid.simulation.integrators import integrator
from hid.simulation.simulate import _sim_actuator, _specimen, build_loop
ST = str(Path(hid.__file__).parent / "datasets/examples/structure.toml")
def _loop(kind, u_max=None):
    st = load_structure(ST)
    spec = _specimen(kind, st, None)
    act = _sim_actuator(EMActuator.from_params(thesis_parameters()), st, spec, [])
    ctrl = ControllerSpec("ff_if", 1400.0, k_ff=4028.0, k_i=4028.0, u_max=u_max)
    return build_loop(act, st, spec, ctrl, integrator("caa"), 1e-3)
def _ag(n, scale=1.0):
    return np.resize(excitation("elcentro", scale, 1e-3, None, Warnings(None))[1], n)
def check(loop):
    L = loop.lay
    return np.r_[np.arange(L.sl["u"].start, L.sl["u"].stop), L.idx("x")]
"""

CASE_CODE = {
    "em_linear": """
from hid.models.params import thesis_parameters
from hid.simulation.simulate import simulate
def run():
    r = simulate(thesis_parameters(), gains={"k_i": 4900.0}, run={
        "duration": 30.0, "compare_numerical": False, "divergence_limit": 10.0})
    return len(r.t)
""",
    "em_stiffening": """
from hid.models.params import thesis_parameters
from hid.simulation.simulate import simulate
def run():
    r = simulate(thesis_parameters(), specimen="stiffening", gains={"k_i": 4900.0}, run={
        "duration": 30.0, "compare_numerical": False, "divergence_limit": 10.0})
    return len(r.t)
""",
    "vrths_case1": """
from hid.simulation import vrths as V
defn = V.load_definition()
ctrl = V.read_controller(V.SAMPLE_CONTROLLER)
model = V.CaseModel.build(defn, 1)
ag, _ = V.prepare_ground_motion(None, 0.4, model.h, 5.0)
ref = model.reference_response(ag)
def run():
    V.run_case(model, ctrl, ag, defn, V.Realism(), 0, ref)
    return len(ag)
""",
    "vrths_case1_no_converters": """
from hid.simulation import vrths as V
defn = V.load_definition()
ctrl = V.read_controller(V.SAMPLE_CONTROLLER)
model = V.CaseModel.build(defn, 1)
ag, _ = V.prepare_ground_motion(None, 0.4, model.h, 5.0)
ref = model.reference_response(ag)
def run():
    V.run_case(model, ctrl, ag, defn, V.Realism(converters=False), 0, ref)
    return len(ag)
""",
    "vrths_batch24": """
from hid.simulation import vrths as V
defn = V.load_definition()
ctrl = V.read_controller(V.SAMPLE_CONTROLLER)
ag, _ = V.prepare_ground_motion(None, 0.4, 1 / 4096, 5.0)
ag = ag[:4096 * 20]
models = [V.CaseModel.build(defn, 1, d) for d in V.perturbations(defn, 24, seed=4)]
refs = [m.reference_response(ag) for m in models]
def run():
    V.run_cases_batch(models, ctrl, ag, defn, V.Realism(), list(range(24)), refs)
    return 24 * len(ag)
""",
    "transfer_sample": """
from pathlib import Path
from hid.simulation import vrths as V
from hid.simulation.simulate_transfer import simulate_transfer
B = Path(V.__file__).resolve().parent.parent / "datasets" / "benchmarks" / "vrths"
def run():
    r = simulate_transfer(B / "transfer_servohydraulic.toml", V.SAMPLE_CONTROLLER,
                          B / "structure_case1.toml", duration=8.0)
    return len(r.t)
""",
    "em_kernel_stiffening": EM_KERNEL + """
loop = _loop("stiffening")
ag = _ag(300_000, 0.5)
def run():
    assert run_compiled(loop, ag, loop.inputs(ag), 10.0, check(loop), loop.lay.keep())[1] is None
    return len(ag)
""",
    "em_kernel_spring_umax_kp": EM_KERNEL + """
loop = _loop("spring", u_max=15.0)
ag = _ag(300_000)
kp = 1400.0 * (1 + 0.2 * np.sin(np.arange(len(ag)) * 1e-3))
def run():
    assert run_compiled(loop, ag, loop.inputs(ag), 10.0, check(loop), loop.lay.keep(),
                        kp=kp)[1] is None
    return len(ag)
""",
    "mc_batch_stiffening": """
from dataclasses import replace
import numpy as np
from pathlib import Path
import hid
from hid import engine
from hid.design.draws import distribution, with_values
from hid.models.params import thesis_parameters
from hid.simulation import monte_carlo as MC
from hid.simulation.monte_carlo_batch import run_batch
from hid.simulation.simulate import simulate
ps = thesis_parameters()
for name, rel in (("R", 0.03), ("Bl", 0.02), ("L", 0.05), ("m", 0.02)):
    ps.parameters[name] = replace(ps.parameters[name], std=rel * ps[name])
args = dict(structure=str(Path(hid.__file__).parent / "datasets/examples/structure.toml"),
            specimen="stiffening", gains={"kp": 1400.0, "k_i": 4028.0, "scheme": "ff_if"},
            run={"scale": 0.5, "duration": 30.0})
dist = distribution(ps)
case = MC._case(ps, dist, simulate(ps, **args), args)
rows = dist.sample(32, engine.plan(32, 3, 32)[0].rng())
loops = {i: MC.draw_loop(case, with_values(ps, dist.names, r)) for i, r in enumerate(rows)}
def run():
    values = np.full((len(loops), len(case.quantities())), np.nan)
    run_batch(case, loops, values, np.zeros(len(loops), bool))
    assert (values[:, 0] > 0).all()
    return len(loops) * len(case.ag)
""",
    "tracking": """
from hid.models.params import thesis_parameters
from hid.simulation.simulate import simulate
def run():
    r = simulate(thesis_parameters(), design={"kp": 1000.0, "scheme": "ff_if",
                 "stiffness": 1e4}, reference="square:a=0.001,f=0.25,T=8")
    return len(r.t)
""",
}

TIMER = """
import time
run()                                   # warm-up: imports, numba compilation
t0, c0 = time.perf_counter(), time.process_time()
n = run()
print(n, time.perf_counter() - t0, time.process_time() - c0)
"""


def _old_tree(tmp: Path, commit: str) -> Path:
    """The old commit's hid/ unpacked into tmp."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit, "hid"],
                             check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(tmp)], input=archive, check=True)
    return tmp


def time_code(tree: Path, code: str) -> tuple[int, float, float]:
    """(samples, wall s, CPU s) of ``code`` (defining ``run()``) + :data:`TIMER` in a
    fresh interpreter with ``tree`` first on the path and BLAS on one thread."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1",
           "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", code + TIMER], env=env,
                         check=True, capture_output=True, text=True, cwd=tree).stdout
    n, wall, cpu = out.split()[-3:]
    return int(n), float(wall), float(cpu)


def bench(case: str, old: Path, old_commit: str, code: str | None = None,
          repeats: int = REPEATS) -> dict:
    """Best of ``repeats`` alternated runs of the case's code (``code``, else
    :data:`CASE_CODE`'s) in the old tree and in this one."""
    code = CASE_CODE[case] if code is None else code
    wall = {"old": float("inf"), "new": float("inf")}
    cpu = dict(wall)
    n = 0
    for _ in range(repeats):
        for name, tree in (("old", old), ("new", ROOT)):
            n, w, c = time_code(tree, code)
            wall[name], cpu[name] = min(wall[name], w), min(cpu[name], c)
    return {"old_commit": old_commit, "samples": n, "old_wall_s": wall["old"],
            "new_wall_s": wall["new"],
            "old_cpu_s": cpu["old"], "new_cpu_s": cpu["new"],
            "old_steps_per_cpu_s": n / cpu["old"], "new_steps_per_cpu_s": n / cpu["new"],
            "new_over_old_speed_cpu": cpu["old"] / cpu["new"],
            "new_over_old_speed_wall": wall["old"] / wall["new"]}


def main(only: list[str], old_commit: str = OLD_COMMIT) -> None:
    """Every case, or re-run only the named ones (the others kept from loop.json)."""
    load0 = os.getloadavg()[0]
    results = {}
    if only and (OUT / "loop.json").exists():
        results = json.loads((OUT / "loop.json").read_text())["cases"]
    with tempfile.TemporaryDirectory() as tmp:
        old = _old_tree(Path(tmp), old_commit)
        results.update({case: bench(case, old, old_commit) for case in (only or CASE_CODE)})
    load1 = os.getloadavg()[0]
    out = {"old_commit": OLD_COMMIT, "repeats": REPEATS, "cases": results,
           "load_average_before_after": [load0, load1], "cores": os.cpu_count(),
           "python": sys.version.split()[0], "machine": platform.machine()}
    OUT.mkdir(exist_ok=True)
    (OUT / "loop.json").write_text(json.dumps(out, indent=1) + "\n")
    print(write_md(out))


def write_md(out: dict) -> str:
    """loop.md from the results ``out`` (loop.json's content)."""
    results, (load0, load1) = out["cases"], out["load_average_before_after"]
    rows = "\n".join(f"| {c} | {r.get('old_commit', OLD_COMMIT)} | {r['samples']} | "
                     f"{r['old_steps_per_cpu_s']:.4g} | "
                     f"{r['new_steps_per_cpu_s']:.4g} | {r['new_over_old_speed_cpu']:.3f} | "
                     f"{r['new_over_old_speed_wall']:.3f} |" for c, r in results.items())
    md = f"""# bench_loop

The one loop (issue 20) beside the code it replaced (the old commit of each row: {OLD_COMMIT}
has the two separate loops; a62a99c the transfer loop's generated modal loop and numpy batch,
before the compiled engine), each case in a fresh interpreter of each tree in turn, best of
{out["repeats"]}, after a warm-up run.

| case | old | samples | old steps/CPU s | new steps/CPU s | new/old (CPU) | new/old (wall) |
| --- | --- | --- | --- | --- | --- | --- |
{rows}

Load average before/after: {load0:.2f} / {load1:.2f} on {out["cores"]} cores shared with
other jobs; BLAS pinned to one thread.

Against a62a99c only the transfer loop's per-sample engine changed (the compiled engine of
hid.simulation.transfer_engine for the generated modal loop and the numpy batch):
vrths_case1, vrths_batch24 and transfer_sample run it; vrths_case1_no_converters runs the
linear fast path, the same code in both trees, so its ratio is the machine's noise.

Against ae9c4bc (the EM loop's single-run and Monte-Carlo batch kernels each with their own
copy of the step; the transfer loop's own kernel) the EM loop's compiled step is one set of
functions (hid.simulation.em_step) that the single run and the batch share:
em_kernel_stiffening (RK4 with the stiffening specimen) and em_kernel_spring_umax_kp (the
exact plant, a coil-voltage limit and a time-varying Kp) time run_compiled alone (300 000
steps), mc_batch_stiffening one Monte-Carlo batch of 32 draws (run_batch, 30 s of El
Centro each), em_stiffening the whole simulate.

Against 8c41053 (main: the EM loop's compiled kernel, hid.simulation.compiled_kernel, and
the transfer loop's, hid.simulation.transfer_kernel, two compiled loops in two modules) the
engine is ONE compiled function, hid.simulation.loop_kernel.kernel, with one loop over the
samples whose step the loop selects: em_stiffening, em_kernel_*, vrths_case1,
vrths_batch24 and transfer_sample run it. em_linear and vrths_case1_no_converters (the
linear fast paths) and mc_batch_stiffening (the Monte-Carlo batch kernel, the same step
functions) are the same code in both trees, so their ratios are the machine's noise;
tracking ran the tracking loop's own per-step Python loop up to 8ed7eb8 and runs the
kernel's flat-state step in tracking mode since (benchmarks/results/tracking.md).
Of each tree's {out["repeats"]} processes all but the old tree's first
load the compiled functions from numba's disk cache, which is how users run it (freshly
compiled and cache-loaded, the engine runs equally fast: hid.simulation.loop_kernel's
docstring). The ratios scatter by a few per cent from run to run on the shared cores.
"""
    md += "".join(f"\n{note}\n" for note in out.get("notes", []))
    (OUT / "loop.md").write_text(md)
    return md


def cases_and_old(argv: list[str], default: str) -> tuple[list[str], str]:
    """(the case names, the old commit) of a command line ``[CASE ...] [--old REV]``."""
    args, rev = list(argv), default
    if "--old" in args:
        i = args.index("--old")
        rev = args[i + 1]
        args = args[:i] + args[i + 2:]
    return args, rev


if __name__ == "__main__":
    main(*cases_and_old(sys.argv[1:], OLD_COMMIT))
