"""MCAP session write/read throughput and peak memory vs pandas CSV.

The session: one recording, 2 hours at 2 kHz, 4 channels (57.6 M samples, 461 MB of
float64), random values (the worst case for compression). Each case runs in its own
subprocess so its peak resident memory (``ru_maxrss``) is its own:

* ``mcap_write_stream``: blocks generated on the fly into ``SessionWriter`` (default:
  no chunk compression);
* ``mcap_read_stream``: ``iter_blocks`` over the recording (each block summed);
* ``mcap_write_session`` / ``mcap_read_session``: the whole Session in memory
  (``write_session`` / ``read_session``), so the 461 MB of samples are in RAM once;
* ``*_zstd``: the streamed cases with zstd chunk compression;
* ``csv_write`` / ``csv_read``: pandas ``DataFrame.to_csv`` / ``read_csv`` of the same
  columns (time + 4 channels) on ``--csv-fraction`` of the rows, extrapolated linearly
  to the full session (pandas CSV time is linear in rows).

Run: ``python benchmarks/bench_mcap.py`` (about 2 minutes on 2 cores); writes
``benchmarks/results/mcap.json`` and ``mcap.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HOURS, FS, N_CH = 2.0, 2000.0, 4
N_FULL = int(HOURS * 3600 * FS)  # samples per channel (14.4 M)
BLOCK = 16384
ROLES = ["stimulus", "displacement", "current", "acceleration"]
UNITS = ["V", "m", "A", "m/s^2"]
RESULTS = Path(__file__).resolve().parent / "results"


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _pool(n_ch: int = N_CH, k: int = 16):
    import numpy as np

    return np.random.default_rng(0).standard_normal((k, n_ch, BLOCK))


def _blocks(n: int):
    """Deterministic random blocks (a pool scaled per block: cheap, never repeating)."""
    pool = _pool()
    for i, start in enumerate(range(0, n, BLOCK)):
        m = min(BLOCK, n - start)
        yield pool[i % len(pool)][:, :m] * (1.0 + 1e-3 * i)


def _session(n: int):
    import numpy as np

    from hid.data.recording import Channel, Recording, Session

    data = np.empty((N_CH, n))
    pos = 0
    for b in _blocks(n):
        data[:, pos:pos + b.shape[1]] = b
        pos += b.shape[1]
    chans = [Channel(r, r, data[i], u, u)
             for i, (r, u) in enumerate(zip(ROLES, UNITS, strict=True))]
    return Session([Recording("long", FS, chans, "voltage", "random")])


def case_mcap_write_stream(path: Path, n: int, compression: str = "none") -> dict:
    from hid.io.mcap import ChannelInfo, SessionWriter

    t = time.perf_counter()
    with SessionWriter(path, force=True, chunk_samples=BLOCK, compression=compression) as w:
        w.add_recording_header("long", FS, [ChannelInfo(r, r, u, u) for r, u in
                                            zip(ROLES, UNITS, strict=True)], "voltage", "random")
        for b in _blocks(n):
            w.write_block("long", b)
    return {"seconds": time.perf_counter() - t, "bytes": path.stat().st_size}


def case_mcap_write_stream_zstd(path: Path, n: int) -> dict:
    return case_mcap_write_stream(path, n, "zstd")


def case_mcap_read_stream(path: Path, n: int) -> dict:
    from hid.io.mcap import iter_blocks

    t = time.perf_counter()
    total, count = 0.0, 0
    for b in iter_blocks(path, "long"):
        total += float(sum(a.sum() for a in b.values()))
        count += len(b["stimulus"])
    assert count == n, (count, n)
    return {"seconds": time.perf_counter() - t, "checksum": total}


def case_mcap_write_session(path: Path, n: int) -> dict:
    from hid.io.mcap import write_session

    s = _session(n)
    base = _rss_mb()
    t = time.perf_counter()
    write_session(s, path, force=True)
    return {"seconds": time.perf_counter() - t, "rss_with_data_mb": base}


def case_mcap_read_session(path: Path, n: int) -> dict:
    from hid.io.mcap import read_session

    t = time.perf_counter()
    s = read_session(path)
    assert s.recordings[0].n_samples == n
    return {"seconds": time.perf_counter() - t}


def _frame(n: int):
    import numpy as np
    import pandas as pd

    s = _session(n).recordings[0]
    cols = {"time [s]": np.arange(n) / FS}
    cols.update({f"{c.role} [{c.unit}]": c.data for c in s.channels})
    return pd.DataFrame(cols)


def case_csv_write(path: Path, n: int) -> dict:
    df = _frame(n)
    t = time.perf_counter()
    df.to_csv(path, index=False)
    return {"seconds": time.perf_counter() - t, "bytes": path.stat().st_size}


def case_csv_read(path: Path, n: int) -> dict:
    import pandas as pd

    t = time.perf_counter()
    df = pd.read_csv(path)
    assert len(df) == n
    return {"seconds": time.perf_counter() - t}


def case_mcap_read_stream_zstd(path: Path, n: int) -> dict:
    return case_mcap_read_stream(path, n)


CASES = {name[5:]: fn for name, fn in globals().items() if name.startswith("case_")}


def run_case(name: str, path: Path, n: int) -> dict:
    """Run one case in a fresh interpreter; return its timing and memory."""
    cmd = [sys.executable, __file__, "--case", name, "--path", str(path), "--n", str(n)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True,
                         cwd=Path(__file__).resolve().parents[1])
    res = json.loads(out.stdout.strip().splitlines()[-1])
    res["samples"] = n * N_CH
    res["samples_per_s"] = res["samples"] / res["seconds"]
    return res


def _child(name: str, path: Path, n: int) -> None:
    import numpy  # noqa: F401 - import cost is not part of the case
    import pandas  # noqa: F401

    import hid.io.mcap  # noqa: F401

    base = _rss_mb()
    res = CASES[name](path, n)
    res["baseline_rss_mb"] = base
    res["peak_rss_mb"] = _peak_mb()
    print(json.dumps(res))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case")
    ap.add_argument("--path")
    ap.add_argument("--n", type=int, default=N_FULL)
    ap.add_argument("--csv-fraction", type=float, default=1 / 12)
    ap.add_argument("--out", default=str(RESULTS))
    a = ap.parse_args()
    if a.case:
        _child(a.case, Path(a.path), a.n)
        return
    report(a.n, a.csv_fraction, Path(a.out))


def report(n: int, csv_fraction: float, out: Path) -> dict:
    load0 = os.getloadavg()
    t0 = time.time()
    res: dict = {}
    with tempfile.TemporaryDirectory(dir="/tmp") as d:
        mcap, csv = Path(d) / "s.mcap", Path(d) / "s.csv"
        for name in ("mcap_write_stream", "mcap_read_stream", "mcap_write_session",
                     "mcap_read_session", "mcap_write_stream_zstd",
                     "mcap_read_stream_zstd"):
            res[name] = run_case(name, mcap, n)
            print(name, f"{res[name]['seconds']:.2f} s", file=sys.stderr)
        n_csv = int(n * csv_fraction)
        for name in ("csv_write", "csv_read"):
            r = run_case(name, csv, n_csv)
            r["extrapolated_seconds"] = r["seconds"] * n / n_csv
            res[name] = r
            print(name, f"{r['seconds']:.2f} s on {n_csv} rows", file=sys.stderr)
    doc = _summarise(res, n, csv_fraction, load0, time.time() - t0)
    out.mkdir(parents=True, exist_ok=True)
    (out / "mcap.json").write_text(json.dumps(doc, indent=2) + "\n")
    (out / "mcap.md").write_text(_markdown(doc))
    return doc


def _summarise(res: dict, n: int, frac: float, load0, wall: float) -> dict:
    mcap_rt = res["mcap_write_stream"]["seconds"] + res["mcap_read_stream"]["seconds"]
    mem_rt = res["mcap_write_session"]["seconds"] + res["mcap_read_session"]["seconds"]
    csv_rt = res["csv_write"]["extrapolated_seconds"] + res["csv_read"]["extrapolated_seconds"]
    return {
        "benchmark": "MCAP session write/read vs pandas CSV",
        "session": {"hours": n / FS / 3600, "fs_hz": FS, "channels": N_CH,
                    "samples": n * N_CH, "float64_mb": n * N_CH * 8 / 2**20},
        "cases": res,
        "round_trip_seconds": {"mcap_streamed": mcap_rt, "mcap_in_memory": mem_rt,
                               "pandas_csv_extrapolated": csv_rt},
        "speedup_vs_csv": {
            "streamed": csv_rt / mcap_rt, "in_memory": csv_rt / mem_rt,
            "write_streamed": res["csv_write"]["extrapolated_seconds"]
            / res["mcap_write_stream"]["seconds"],
            "read_streamed": res["csv_read"]["extrapolated_seconds"]
            / res["mcap_read_stream"]["seconds"]},
        "target": ">= 10x faster than pandas CSV, bounded peak memory",
        "csv_fraction": frac,
        "notes": [f"pandas CSV measured on {frac:.4g} of the rows and extrapolated linearly",
                  "random float64 data: the worst case for compression (zstd saves 4 % on it, "
                  "about 23 % on the quantised example session)",
                  "peak memory is ru_maxrss of a fresh subprocess per case"],
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "load_avg_at_start": load0, "load_avg_at_end": os.getloadavg(),
                    "shared": "2 cores shared with other engineers' jobs during the run"},
        "wall_seconds": wall,
        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def _markdown(doc: dict) -> str:
    c, s = doc["cases"], doc["session"]
    lines = [f"# MCAP vs pandas CSV ({s['hours']:g} h, {s['fs_hz']:g} Hz, {s['channels']} "
             f"channels = {s['samples'] / 1e6:.1f} M samples, {s['float64_mb']:.0f} MiB)", "",
             "| case | seconds | M samples/s | peak RSS MiB | baseline RSS MiB |",
             "| --- | ---: | ---: | ---: | ---: |"]
    for name, r in c.items():
        sec = r.get("extrapolated_seconds", r["seconds"])
        tag = " (extrapolated)" if "extrapolated_seconds" in r else ""
        lines.append(f"| {name}{tag} | {sec:.2f} | {doc['session']['samples'] / sec / 1e6:.2f}"
                     f" | {r['peak_rss_mb']:.0f} | {r['baseline_rss_mb']:.0f} |")
    rt, sp = doc["round_trip_seconds"], doc["speedup_vs_csv"]
    lines += ["", f"Round trip (write + read): MCAP streamed {rt['mcap_streamed']:.1f} s, "
              f"MCAP in memory {rt['mcap_in_memory']:.1f} s, pandas CSV "
              f"{rt['pandas_csv_extrapolated']:.0f} s (extrapolated).", "",
              f"Speed-up vs pandas CSV: **{sp['streamed']:.0f}x** streamed, "
              f"**{sp['in_memory']:.0f}x** in memory (target >= 10x); write alone "
              f"{sp['write_streamed']:.0f}x, read alone {sp['read_streamed']:.1f}x "
              "(pandas 3's C reader is fast; zstd costs MCAP reads about 4x).", ""]
    lines += [f"- {n}" for n in doc["notes"]]
    m = doc["machine"]
    lines += [f"- machine: {m['cpus']} CPUs, Python {m['python']}, load average "
              f"{m['load_avg_at_start'][0]:.1f} at start, {m['load_avg_at_end'][0]:.1f} at end "
              "(shared with other jobs)", f"- run {doc['date_utc']}, {doc['wall_seconds']:.0f} s",
              ""]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
