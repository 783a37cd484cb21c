"""Benchmark: the tracking test on the one loop's engine (issue 20) against its own Python
per-step loop of 8ed7eb8, side by side.

The old code is ``OLD_COMMIT`` (``git archive`` unpacked into a temporary directory, run
through PYTHONPATH); the new one is this worktree. Each case runs in a fresh interpreter
of each tree in turn (old, new, old, new, ...; best of ``REPEATS``), timed inside the
process after a warm-up run (imports and numba compilation excluded): ``simulate_tracking``
end to end for a 10 s square wave (1 mm, 0.5 Hz) at dt = 1e-4 s (100 001 samples), the
thesis actuator with its delay, Kp = 1000 V/m with the interface-force feedforward, and

* ``spring``: the design's linear spring (1e4 N/m): the compiled step (exact plant);
* ``stiffening``: a stiffening spring of that stiffness: the compiled step (RK4);
* ``bouc_wen``: a Bouc-Wen specimen (memory): the Python step in both trees.

Steps/s = samples / CPU time of the process (the machine is shared: CPU time excludes the
time other jobs held the cores; the wall-time ratio is recorded beside it). BLAS pinned to
one thread; the load average is recorded. ``python benchmarks/bench_tracking.py [--old REV]
[CASE ...]`` writes benchmarks/results/tracking.json and tracking.md.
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
#: the last commit with the tracking test's own Python loop (hid.simulation.tracking)
OLD_COMMIT = "8ed7eb8"
REPEATS = 3

CASE = """
from hid.models.params import thesis_parameters
from hid.simulation.tracking import simulate_tracking
PS = thesis_parameters()
def run():
    res = simulate_tracking(PS, {{"kp": 1000.0, "scheme": "ff_if", "stiffness": 1e4}},
                            "square:a=0.001,f=0.5,T=10", run={{"dt": 1e-4}},
                            specimen={specimen!r})
    assert res.stable, res.message
    return len(res.t)
"""
CASES = {"spring": None, "stiffening": "stiffening", "bouc_wen": "bouc_wen"}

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


def _time(tree: Path, case: str) -> tuple[int, float, float]:
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1",
           "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    code = CASE.format(specimen=CASES[case]) + TIMER
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True,
                         capture_output=True, text=True, cwd=tree).stdout
    n, wall, cpu = out.split()[-3:]
    return int(n), float(wall), float(cpu)


def bench(case: str, old: Path, old_commit: str) -> dict:
    wall = {"old": float("inf"), "new": float("inf")}
    cpu = dict(wall)
    n = 0
    for _ in range(REPEATS):
        for name, tree in (("old", old), ("new", ROOT)):
            n, w, c = _time(tree, case)
            wall[name], cpu[name] = min(wall[name], w), min(cpu[name], c)
    return {"old_commit": old_commit, "samples": n, "old_wall_s": wall["old"],
            "new_wall_s": wall["new"], "old_cpu_s": cpu["old"], "new_cpu_s": cpu["new"],
            "old_steps_per_cpu_s": n / cpu["old"], "new_steps_per_cpu_s": n / cpu["new"],
            "new_over_old_speed_cpu": cpu["old"] / cpu["new"],
            "new_over_old_speed_wall": wall["old"] / wall["new"]}


def main(only: list[str], old_commit: str = OLD_COMMIT) -> None:
    """Every case, or only the named ones."""
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        old = _old_tree(Path(tmp), old_commit)
        results = {case: bench(case, old, old_commit) for case in (only or CASES)}
    out = {"old_commit": old_commit, "repeats": REPEATS, "cases": results,
           "load_average_before_after": [load0, os.getloadavg()[0]], "cores": os.cpu_count(),
           "python": sys.version.split()[0], "machine": platform.machine()}
    OUT.mkdir(exist_ok=True)
    (OUT / "tracking.json").write_text(json.dumps(out, indent=1) + "\n")
    print(write_md(out))


def write_md(out: dict) -> str:
    """tracking.md from the results ``out`` (tracking.json's content)."""
    results, (load0, load1) = out["cases"], out["load_average_before_after"]
    rows = "\n".join(f"| {c} | {r['old_commit']} | {r['samples']} | {r['old_cpu_s']:.3f} | "
                     f"{r['new_cpu_s']:.3f} | {r['new_over_old_speed_cpu']:.2f} | "
                     f"{r['new_over_old_speed_wall']:.2f} |" for c, r in results.items())
    md = f"""# bench_tracking

simulate_tracking, a 10 s square wave at dt = 1e-4 s, on the one loop's engine (this tree)
beside the tracking test's own Python loop (the old commit), each case in a fresh
interpreter of each tree in turn, best of {out["repeats"]}, after a warm-up run
(benchmarks/bench_tracking.py's docstring). spring and stiffening run the compiled step
in the new tree; bouc_wen (a specimen with memory) the Python step in both.

| case | old | samples | old CPU s | new CPU s | speed new/old (CPU) | (wall) |
| --- | --- | --- | --- | --- | --- | --- |
{rows}

Load average before/after: {load0:.2f} / {load1:.2f} on {out["cores"]} cores shared with
other jobs; BLAS pinned to one thread. The times are of the whole simulate_tracking
(setup, the loop, the metrics and result), so the compiled cases' ratio is bounded by
the work outside the loop.
"""
    md += "".join(f"\n{note}\n" for note in out.get("notes", []))
    (OUT / "tracking.md").write_text(md)
    return md


if __name__ == "__main__":
    args = sys.argv[1:]
    rev = OLD_COMMIT
    if "--old" in args:
        i = args.index("--old")
        rev = args[i + 1]
        args = args[:i] + args[i + 2:]
    main(args, rev)
