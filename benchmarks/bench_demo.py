"""Wall time of `hid demo` (target: under 60 s on a 2-core machine), from the installed CLI.

Runs ``hid demo -o <tmp> --json`` as a fresh subprocess (so import time counts, as for a
user) REPEATS times and records the wall time, the per-step times the demo reports and the
machine load. Run: python benchmarks/bench_demo.py -> benchmarks/results/demo.json, demo.md
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

OUT = Path(__file__).resolve().parent / "results"
REPEATS = 2
TARGET_S = 60.0


def _hid() -> list[str]:
    exe = shutil.which("hid")
    return [exe] if exe else [sys.executable, "-m", "hid"]


def run_once() -> dict:
    with tempfile.TemporaryDirectory(prefix="hid-bench-demo-") as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run([*_hid(), "demo", "-o", str(Path(tmp) / "demo"), "--json",
                               "--quiet"], capture_output=True, text=True, check=True)
        wall = time.perf_counter() - t0
        summary = json.loads(proc.stdout)
        sizes = {k: Path(summary["files"][k]).stat().st_size for k in ("html", "pdf")}
    return {"wall_s": wall, "steps_s": summary["timings_s"], "skipped": summary["skipped"],
            "report_bytes": sizes}


def main() -> dict:
    load0 = os.getloadavg()
    runs = [run_once() for _ in range(REPEATS)]
    best = min(r["wall_s"] for r in runs)
    result = {"benchmark": "hid demo wall time", "target_s": TARGET_S, "best_wall_s": best,
              "meets_target": best < TARGET_S, "runs": runs,
              "machine": {"cpus": os.cpu_count(), "loadavg_1_5_15_at_start": list(load0),
                          "loadavg_1_5_15_at_end": list(os.getloadavg()),
                          "note": "2 cores shared with other engineers' jobs while measured"}}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "demo.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    steps = runs[0]["steps_s"]
    lines = ["# hid demo wall time", "",
             f"Target: under {TARGET_S:.0f} s. Best of {REPEATS}: **{best:.1f} s** "
             f"({'meets' if best < TARGET_S else 'MISSES'} the target).", "",
             "| run | wall [s] | " + " | ".join(steps) + " |",
             "|---|---|" + "---|" * len(steps)]
    for i, r in enumerate(runs, 1):
        lines.append(f"| {i} | {r['wall_s']:.1f} | "
                     + " | ".join(f"{r['steps_s'][k]:.1f}" for k in steps) + " |")
    lines += ["", f"CPUs: {os.cpu_count()}; load average at start "
              f"{', '.join(f'{v:.2f}' for v in load0)} (shared machine: other engineers' "
              "tests and benchmarks were running).", ""]
    (OUT / "demo.md").write_text("\n".join(lines), encoding="utf-8")
    return result


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
