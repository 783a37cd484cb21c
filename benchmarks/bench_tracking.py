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
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
from bench_loop import _old_tree, bench, cases_and_old  # noqa: E402  (the same timing)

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

def main(only: list[str], old_commit: str = OLD_COMMIT) -> None:
    """Every case, or only the named ones."""
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        old = _old_tree(Path(tmp), old_commit)
        results = {case: bench(case, old, old_commit, CASE.format(specimen=CASES[case]),
                                 REPEATS) for case in (only or CASES)}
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
    main(*cases_and_old(sys.argv[1:], OLD_COMMIT))
