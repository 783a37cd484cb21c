"""Which MCAP layout makes hid's files plottable in Foxglove at the least cost.

Foxglove's Plot panel draws one point per message; hid's blocks hold 16 384 samples, so it
drew two points per channel. Three layouts of the same sessions, measured alternately
(best of REPEATS, so other jobs on a shared machine hit all alike):

* ``blocks``: the layout before (16 384-sample blocks only) - the baseline;
* ``blocks+plot``: the same blocks plus the per-sample plot topics at PLOT_HZ (50 Hz;
  ``blocks+plot at 100 Hz`` the same at 100 Hz) (``hid.io.mcap.plot``,
  written after the blocks in chunks of their own) - what hid writes now;
* ``0.1 s blocks``: blocks of fs/10 samples and no plot topic (one message per 0.1 s).

For each: file size, write time, ``read_session`` time and ``iter_blocks`` time, and the
ratio of each to the baseline. Sessions: the bundled example (7 recordings at 1 kHz,
3 channels, 158 000 samples) and one long recording (10 min at 2 kHz, 4 channels).
Run: python benchmarks/bench_mcap_plot.py -> benchmarks/results/mcap_plot.json, .md
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from hid.data.recording import Channel, Recording, Session
from hid.io.mcap import iter_blocks, read_session, write_session
from hid.io.mcap.plot import PLOT_HZ

OUT = Path(__file__).resolve().parent / "results"
REPEATS = 3
LAYOUTS = {"blocks": {"plot_hz": None},
           "blocks+plot": {},
           "blocks+plot at 100 Hz": {"plot_hz": 100.0},
           "0.1 s blocks": {"plot_hz": None, "tenth": True}}


def _sessions() -> dict[str, Session]:
    from hid.datasets import example_session_path

    rng = np.random.default_rng(0)
    n, fs = 600 * 2000, 2000.0
    long = Recording("long", fs, [Channel(f"c{i}", r, rng.normal(size=n), u, u) for i, (r, u)
                                  in enumerate([("displacement", "m"), ("force", "N"),
                                                ("voltage", "V"), ("current", "A")])],
                     "voltage", "other")
    return {"example session": read_session(example_session_path()),
            "10 min, 2 kHz, 4 channels": Session([long])}


def _write(session: Session, path: Path, opts: dict) -> float:
    kw = {"plot_hz": opts.get("plot_hz", PLOT_HZ)}
    if opts.get("tenth"):
        kw["chunk_samples"] = max(1, int(min(r.fs for r in session.recordings) / 10))
    t0 = time.perf_counter()
    write_session(session, path, force=True, **kw)
    return time.perf_counter() - t0


def _reads(session: Session, path: Path) -> tuple[float, float]:
    t0 = time.perf_counter()
    read_session(path)
    t1 = time.perf_counter()
    for rec in session.recordings:
        for block in iter_blocks(path, rec.name):
            next(iter(block.values())).sum()
    return t1 - t0, time.perf_counter() - t1


def measure(name: str, session: Session, tmp: Path) -> dict:
    best: dict[str, dict] = {k: {} for k in LAYOUTS}
    for _ in range(REPEATS):
        for layout, opts in LAYOUTS.items():
            p = tmp / f"{layout.replace(' ', '_')}.mcap"
            w = _write(session, p, opts)
            rs, rb = _reads(session, p)
            b = best[layout]
            for key, v in (("write_s", w), ("read_session_s", rs), ("iter_blocks_s", rb)):
                b[key] = min(b.get(key, np.inf), v)
            b["bytes"] = p.stat().st_size
    base = best["blocks"]
    for b in best.values():
        b["ratio"] = {k: b[k] / base[k] for k in ("bytes", "write_s", "read_session_s",
                                                   "iter_blocks_s")}
    return {"session": name, "samples": sum(r.n_samples * len(r.channels)
                                            for r in session.recordings), "layouts": best}


def main() -> dict:
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="hid-bench-mcap-plot-") as tmp:
        cases = [measure(n, s, Path(tmp)) for n, s in _sessions().items()]
    result = {"benchmark": "MCAP layouts for Foxglove's Plot panel", "repeats": REPEATS,
              "cases": cases, "run_utc": datetime.now(UTC).isoformat(timespec="seconds"),
              "wall_s": time.perf_counter() - t0,
              "machine": {"cpus": os.cpu_count(), "loadavg_1_5_15_at_start": list(load0),
                          "loadavg_1_5_15_at_end": list(os.getloadavg())}}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "mcap_plot.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    (OUT / "mcap_plot.md").write_text(_markdown(result), encoding="utf-8")
    return result


def _markdown(result: dict) -> str:
    lines = ["# MCAP layouts for Foxglove's Plot panel", "",
             f"Best of {result['repeats']}, layouts alternated; ratios against `blocks` "
             "(the layout before) in brackets.", ""]
    for case in result["cases"]:
        lines += [f"## {case['session']} ({case['samples']:,} samples)", "",
                  "| layout | size [MB] | write [s] | read_session [s] | iter_blocks [s] |",
                  "| --- | ---: | ---: | ---: | ---: |"]
        for name, b in case["layouts"].items():
            r = b["ratio"]
            lines.append(f"| {name} | {b['bytes'] / 1e6:.2f} ({r['bytes']:.2f}x) | "
                         f"{b['write_s']:.3f} ({r['write_s']:.2f}x) | "
                         f"{b['read_session_s']:.3f} ({r['read_session_s']:.2f}x) | "
                         f"{b['iter_blocks_s']:.3f} ({r['iter_blocks_s']:.2f}x) |")
        lines.append("")
    m = result["machine"]
    lines += [f"Machine: {m['cpus']} CPUs shared with other agents' jobs; load average "
              f"{', '.join(f'{v:.2f}' for v in m['loadavg_1_5_15_at_start'])} at start, "
              f"{', '.join(f'{v:.2f}' for v in m['loadavg_1_5_15_at_end'])} at end; run "
              f"{result['run_utc']}, {result['wall_s']:.0f} s.", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    print(_markdown(main()))
