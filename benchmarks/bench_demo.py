"""Wall time of `hid demo` and of `hid report` on the demo's files, as ratios against a
bare matplotlib figure loop run alongside (target: the demo under 8 s on a 2-core machine).

Each case is a fresh subprocess (import time counts, as for a user), and the cases are run
alternately REPEATS times, so other jobs on a shared machine slow them alike:

* ``baseline``: a bare matplotlib loop drawing BASE_FIGURES figures (2 x 2 log-log axes of
  1000 points, constrained layout, PNG at 140 dpi: about what one report figure is), one
  after another in one process;
* ``demo``: ``hid demo -o DIR --json --quiet`` (figures drawn in the usable cores);
* ``demo jobs=1``: the same with ``HID_JOBS=1`` (one process draws);
* ``report html`` / ``report pdf``: ``hid report params.toml design.toml run.mcap -o``
  the demo's report (each re-reads the data and redraws every figure).

The code measured is this checkout's (``PYTHONPATH``), or ``--tree DIR`` (an unpacked
``git archive`` of another commit, to measure before/after on the same machine state).
Ratios are a case's best wall time over the best baseline's. Load averages are recorded
with every run: the machine is shared. Run: python benchmarks/bench_demo.py
[--tree DIR] [--before DIR] [--repeats N] [--label NAME] -> benchmarks/results/demo.json,
demo.md (``--before DIR``: that checkout's demo runs just before this one's in every round)
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

OUT = Path(__file__).resolve().parent / "results"
ROOT = Path(__file__).resolve().parent.parent
TARGET_S = 8.0
#: the cases the target is for (issue 21: the demo, and `hid report` for the demo)
TARGETED = ("demo", "report html", "report pdf")
BASE_FIGURES = 8    # small: on a machine at load 17 the loop of 28 ran for over 12 min
BASELINE = f"""
import io
import numpy as np
from matplotlib.figure import Figure
f = np.logspace(0, 3, 1000)
for k in range({BASE_FIGURES}):
    fig = Figure(figsize=(7.5, 5.2), layout="constrained")
    for ax in fig.subplots(2, 2).flat:
        ax.loglog(f, 1 / np.abs(1 - (f / 30) ** 2 + 0.1j * f / 30))
        ax.grid(True, which="both")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("magnitude")
    fig.savefig(io.BytesIO(), format="png", dpi=140)
"""


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _run(args: list[str], tree: Path, jobs: str | None = None
         ) -> tuple[float, str, list, float]:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    env.pop("HID_JOBS", None)
    if jobs is not None:
        env["HID_JOBS"] = jobs
    load = list(os.getloadavg())
    t0, c0 = time.perf_counter(), _children_cpu()
    proc = subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env,
                          cwd=tempfile.gettempdir())
    wall = time.perf_counter() - t0
    cpu = _children_cpu() - c0     # CPU seconds of the process and its forked workers
    if proc.returncode != 0:
        raise RuntimeError(f"{args} failed ({proc.returncode}): {proc.stderr[-2000:]}")
    return wall, proc.stdout, load, cpu


def one_round(tree: Path, tmp: Path, k: int, cases: list[str],
              before: Path | None = None) -> dict[str, dict]:
    out: dict[str, dict] = {}
    wall, _, load, cpu = _run(["-c", BASELINE], tree)
    out["baseline"] = {"wall_s": wall, "load1": load[0], "cpu_s": cpu}
    demo_dir = tmp / f"demo{k}"
    runs = [(name, jobs, tree) for name, jobs in (("demo", None), ("demo jobs=1", "1"))
            if name in cases or name == "demo"]
    if before is not None:      # the other code's demo right before this one's, alternately
        runs = [r for name, jobs, t in runs for r in ((f"before {name}", jobs, before),
                                                      (name, jobs, t))]
    for name, jobs, code in runs:
        wall, stdout, load, cpu = _run(["-m", "hid", "demo", "-o", str(demo_dir), "--json",
                                   "--quiet", "--force"], code, jobs)
        summary = json.loads(stdout)
        out[name] = {"wall_s": wall, "load1": load[0], "cpu_s": cpu,
                     "steps_s": summary["timings_s"],
                     "skipped": summary["skipped"]}
    inputs = [str(demo_dir / n) for n in ("params.toml", "design.toml", "run.mcap")]
    for suffix in ("html", "pdf"):
        if f"report {suffix}" not in cases:
            continue
        codes = [("before ", before), ("", tree)] if before is not None else [("", tree)]
        for prefix, code in codes:   # the same inputs, alternately
            wall, _, load, cpu = _run(["-m", "hid", "report", *inputs, "-o",
                                  str(tmp / f"r{k}.{suffix}"), "--force"], code)
            out[f"{prefix}report {suffix}"] = {"wall_s": wall, "load1": load[0],
                                               "cpu_s": cpu}
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tree", type=Path, default=ROOT, help="the hid checkout to measure")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--label", default="", help="a name for this measurement (before/after)")
    ap.add_argument("--before", type=Path, default=None,
                    help="another checkout whose demo runs alternately with this one's "
                         "(before/after in the same machine state)")
    ap.add_argument("--cases", default="demo,demo jobs=1,report html,report pdf",
                    help="which cases beside the baseline and the demo (comma-separated)")
    a = ap.parse_args(argv)
    load0, t0 = os.getloadavg(), time.perf_counter()
    cases = ["demo", *[c.strip() for c in a.cases.split(",") if c.strip()]]
    with tempfile.TemporaryDirectory(prefix="hid-bench-demo-") as tmp:
        rounds = [one_round(a.tree.resolve(), Path(tmp), k, cases,
                            a.before.resolve() if a.before else None)
                  for k in range(a.repeats)]
    best = {c: min(r[c]["wall_s"] for r in rounds) for c in rounds[0]}
    ratio = {c: best[c] / best["baseline"] for c in best}
    cpu = {c: min(r[c].get("cpu_s", float("nan")) for r in rounds) for c in rounds[0]}
    cpu_ratio = {c: cpu[c] / cpu["baseline"] for c in cpu}
    result = {"benchmark": "hid demo and hid report vs a bare matplotlib figure loop",
              "label": a.label, "tree": str(a.tree), "target_s": TARGET_S,
              "before_tree": str(a.before) if a.before else None,
              "best_wall_s": best, "ratio_to_baseline": ratio,
              "best_cpu_s": cpu, "cpu_ratio_to_baseline": cpu_ratio,
              "demo_meets_target": best["demo"] < TARGET_S,
              "meets_target": {c: best[c] < TARGET_S for c in TARGETED if c in best},
              "median_wall_s": {c: statistics.median(r[c]["wall_s"] for r in rounds)
                                for c in rounds[0]},
              "rounds": rounds,
              "run_utc": datetime.now(UTC).isoformat(timespec="seconds"),
              "wall_s": time.perf_counter() - t0,
              "machine": {"cpus": os.cpu_count(), "loadavg_1_5_15_at_start": list(load0),
                          "loadavg_1_5_15_at_end": list(os.getloadavg()),
                          "note": "a shared machine: the load averages say what else ran"}}
    OUT.mkdir(parents=True, exist_ok=True)
    stem = "demo" + (f"_{a.label}" if a.label else "")
    (OUT / f"{stem}.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    (OUT / f"{stem}.md").write_text(_markdown(result), encoding="utf-8")
    return result


def _markdown(r: dict) -> str:
    cases = list(r["best_wall_s"])
    label = f" ({r['label']})" if r["label"] else ""
    met = r.get("meets_target", {"demo": r["demo_meets_target"]})
    verdicts = "; ".join(f"`hid {c}` **{r['best_wall_s'][c]:.1f} s** "
                         f"({'meets' if ok else 'MISSES'})" for c, ok in met.items())
    lines = [f"# hid demo and hid report vs a bare matplotlib loop{label}", "",
             f"Target: `hid demo` and `hid report` of the demo under {TARGET_S:.0f} s on "
             f"this 2-core machine; best of {len(r['rounds'])} alternated rounds: "
             f"{verdicts}, at this load. The baseline draws {BASE_FIGURES} figures in one "
             "matplotlib loop.", "",
             "CPU time (user + system of the process and its drawing workers) is the "
             "measure least disturbed by the other jobs on a shared machine.", "",
             "| case | best wall [s] | median wall [s] | ratio to baseline | best CPU [s] "
             "| CPU ratio |",
             "| --- | ---: | ---: | ---: | ---: | ---: |"]
    median = r.get("median_wall_s", r["best_wall_s"])
    lines += [f"| {c} | {r['best_wall_s'][c]:.1f} | {median[c]:.1f} | "
              f"{r['ratio_to_baseline'][c]:.2f} | {r['best_cpu_s'][c]:.1f} | "
              f"{r['cpu_ratio_to_baseline'][c]:.2f} |" for c in cases]
    lines += ["", "Every run (wall s @ 1-minute load average when it started):", "",
              "| round | " + " | ".join(cases) + " |", "|---|" + "---|" * len(cases)]
    for i, rd in enumerate(r["rounds"], 1):
        lines.append(f"| {i} | " + " | ".join(f"{rd[c]['wall_s']:.1f} @ {rd[c]['load1']:.1f}"
                                              for c in cases) + " |")
    for case in [c for c in cases if c.endswith("demo")]:
        steps = r["rounds"][0][case]["steps_s"]
        lines += ["", f"{case.capitalize()} steps of round 1 [s]: " + ", ".join(
            f"{k} {v:.1f}" for k, v in steps.items())]
    if r.get("before_tree"):
        lines += ["", f"'before' cases: the code in {r['before_tree']}, run just before this "
                      "checkout's in every round."]
    lines += [""]
    m = r["machine"]
    lines += [f"Machine: {m['cpus']} CPUs, shared ({m['note']}); load average "
              f"{', '.join(f'{v:.2f}' for v in m['loadavg_1_5_15_at_start'])} at start, "
              f"{', '.join(f'{v:.2f}' for v in m['loadavg_1_5_15_at_end'])} at end; run "
              f"{r['run_utc']} ({r['wall_s']:.0f} s); code: {r['tree']}.", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    print(_markdown(main()))
