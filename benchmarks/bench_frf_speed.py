"""Speed of the identification: the joint fit, and streamed FRF estimation of 2 hours.

1. A joint fit over five FRFs of 2000 lines each (xs_c, is_c, xs_v, is_v, ui_v; stated
   noise), timed end to end (`hid.identification.fit.fit`, identifiability included)
   and the least-squares solve alone. Target: < 1 s.
2. FRF estimation (Welch H1 + H2 + coherence, Hann, 8192-sample segments, 50 % overlap)
   of a 2-hour 2 kHz recording (stimulus, displacement, current: 14.4 M samples per
   channel), streamed in blocks, side by side with scipy.signal.csd on the same
   in-memory data, and streamed from an MCAP session file through
   `hid.io.mcap.iter_blocks`. Peak memory from tracemalloc (numpy buffers are
   traced), excluding the input arrays themselves.

Run:  python benchmarks/bench_frf_speed.py [--hours 2]
Writes benchmarks/results/frf_speed.json and .md.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
from scipy import signal

from hid.data.recording import FRF, Session
from hid.identification.frf_estimation import estimate_from_blocks
from hid.models import thesis_actuator

FS = 2000.0
NPERSEG = 8192
BLOCK = 1 << 18
OUT = Path(__file__).resolve().parent / "results"
FIT_TARGET_S = 1.0


def five_frfs(seed: int = 0) -> Session:
    act = thesis_actuator()
    rng = np.random.default_rng(seed)
    roles = {"x": "displacement", "i": "current", "s": "stimulus", "u": "voltage"}
    modes = {"c": "current", "v": "voltage"}
    frfs = []
    for path in ("xs_c", "is_c", "xs_v", "is_v", "ui_v"):
        f = np.geomspace(0.3, 500.0 if path == "ui_v" else 80.0, 2000)
        h = act.response(path, f)
        var = (0.01 * np.abs(h)) ** 2
        h = h + np.sqrt(var / 2) * (rng.standard_normal(2000) + 1j * rng.standard_normal(2000))
        frfs.append(FRF(f, h, roles[path[1]], roles[path[0]], modes[path[3]], None, var, path))
    return Session(frfs=frfs)


def bench_fit(repeats: int = 3) -> dict:
    from importlib import import_module

    from hid.identification import joint_fit

    fitmod = import_module("hid.identification.fit")  # the module, not the fit() function
    total, solve_t = [], []
    orig = joint_fit.solve

    def timed_solve(*a, **k):
        t = time.perf_counter()
        out = orig(*a, **k)
        solve_t.append(time.perf_counter() - t)
        return out

    fitmod.solve = timed_solve
    try:
        for i in range(repeats):
            s = five_frfs(i)
            t = time.perf_counter()
            r = fitmod.fit(s)
            total.append(time.perf_counter() - t)
    finally:
        fitmod.solve = orig
    return {"frfs": 5, "lines_each": 2000, "parameters": len(r.params.correlation_names),
            "fit_seconds": total, "fit_seconds_median": float(np.median(total)),
            "solve_seconds_median": float(np.median(solve_t)),
            "target_s": FIT_TARGET_S, "meets_target": bool(np.median(total) < FIT_TARGET_S)}


def make_data(n: int, seed: int = 1) -> dict[str, np.ndarray]:
    """Band-limited random stimulus through discretised xs_v and is_v models."""
    act = thesis_actuator()
    rng = np.random.default_rng(seed)
    u = signal.lfilter(*signal.butter(4, 100.0, fs=FS), rng.standard_normal(n)) * 0.05
    out = {"stimulus": u}
    for role, path in (("displacement", "xs_v"), ("current", "is_v")):
        num, den = act.tf(path)
        bz, az = signal.bilinear(num, den, FS)
        out[role] = signal.lfilter(bz, az, u) + rng.normal(0, 2e-6 if role == "displacement"
                                                            else 5e-4, n)
    return out


def _blocks(data, roles):
    n = len(data["stimulus"])
    for i in range(0, n, BLOCK):
        yield {r: data[r][i:i + BLOCK] for r in roles}


def _peak(fn):
    tracemalloc.start()
    t = time.perf_counter()
    out = fn()
    dt = time.perf_counter() - t
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return out, dt, peak


def bench_stream(hours: float) -> dict:
    n = int(hours * 3600 * FS)
    data = make_data(n)
    roles = ["stimulus", "displacement", "current"]
    est, t_ours, mem_ours = _peak(lambda: estimate_from_blocks(
        lambda r: _blocks(data, r), FS, "voltage", roles, stimulus="random",
        nperseg=NPERSEG, n_samples=n))
    # untraced timings (tracemalloc slows numpy allocation bookkeeping)
    t0 = time.perf_counter()
    estimate_from_blocks(lambda r: _blocks(data, r), FS, "voltage", roles, stimulus="random",
                         nperseg=NPERSEG, n_samples=n)
    t_ours_plain = time.perf_counter() - t0
    x, y = data["stimulus"], data["displacement"]
    _, t_csd, mem_csd = _peak(lambda: signal.csd(x, y, FS, nperseg=NPERSEG))
    t0 = time.perf_counter()
    signal.csd(x, y, FS, nperseg=NPERSEG)
    t_csd_plain = time.perf_counter() - t0
    t0 = time.perf_counter()  # what scipy needs for the same outputs (2 paths + coherence)
    for r in ("displacement", "current"):
        signal.csd(x, data[r], FS, nperseg=NPERSEG)
        signal.welch(data[r], FS, nperseg=NPERSEG)
    signal.welch(x, FS, nperseg=NPERSEG)
    t_scipy_all = time.perf_counter() - t0
    # agreement with scipy: H1 = Pxy / Pxx
    f, pxy = signal.csd(x, y, FS, nperseg=NPERSEG)
    _, pxx = signal.welch(x, FS, nperseg=NPERSEG)
    ours = next(fr for fr in est.frfs if fr.path == "xs_v")
    band = (f[1:] > 0.5) & (f[1:] < 80)
    rel = float(np.max(np.abs(ours.response[band] / (pxy[1:] / pxx[1:])[band] - 1)))
    res = {"hours": hours, "samples_per_channel": n, "channels": 3, "nperseg": NPERSEG,
           "hid_stream_s": t_ours_plain, "hid_stream_traced_s": t_ours,
           "hid_peak_mb": mem_ours / 1e6,
           "scipy_csd_one_pair_s": t_csd_plain, "scipy_csd_traced_s": t_csd,
           "scipy_csd_peak_mb": mem_csd / 1e6, "scipy_same_outputs_s": t_scipy_all,
           "input_data_mb": 3 * n * 8 / 1e6, "max_rel_diff_vs_scipy_H1": rel,
           "outputs_hid": "H1 (and H2) + coherence + variance for xs_v, is_v; derived xi_v",
           "n_averages": est.n_averages}
    res.update(bench_mcap(data, n))
    return res


def bench_mcap(data: dict, n: int) -> dict:
    from hid.io.mcap import ChannelInfo, SessionWriter, iter_blocks

    path = Path(os.environ.get("TMPDIR", "/tmp")) / "hid_bench_frf_2h.mcap"
    roles = ["stimulus", "displacement", "current"]
    units = {"stimulus": "V", "displacement": "m", "current": "A"}
    t0 = time.perf_counter()
    with SessionWriter(path, force=True) as w:
        w.add_recording_header("long", FS, [ChannelInfo(r, r, units[r], units[r])
                                            for r in roles], "voltage", "random")
        for blk in _blocks(data, roles):
            w.write_block("long", blk)
    t_write = time.perf_counter() - t0
    del data
    _, t_read, mem = _peak(lambda: estimate_from_blocks(
        lambda r: iter_blocks(path, "long", r), FS, "voltage", roles, stimulus="random",
        nperseg=NPERSEG, n_samples=n))
    t0 = time.perf_counter()
    estimate_from_blocks(lambda r: iter_blocks(path, "long", r), FS, "voltage", roles,
                         stimulus="random", nperseg=NPERSEG, n_samples=n)
    t_plain = time.perf_counter() - t0
    size = path.stat().st_size
    path.unlink()
    return {"mcap_write_s": t_write, "mcap_file_mb": size / 1e6,
            "hid_from_mcap_stream_s": t_plain, "hid_from_mcap_peak_mb": mem / 1e6}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--hours", type=float, default=2.0)
    args = ap.parse_args()
    res = {"load_average_start": os.getloadavg(), "cpus": os.cpu_count()}
    res["joint_fit"] = bench_fit()
    print(json.dumps(res["joint_fit"], indent=1), file=sys.stderr)
    res["frf_stream"] = bench_stream(args.hours)
    res["load_average_end"] = os.getloadavg()
    OUT.mkdir(exist_ok=True)
    (OUT / "frf_speed.json").write_text(json.dumps(res, indent=2) + "\n")
    (OUT / "frf_speed.md").write_text(_md(res))
    print(_md(res))


def _md(r: dict) -> str:
    j, s = r["joint_fit"], r["frf_stream"]
    return "\n".join([
        f"# Identification speed (load {r['load_average_start'][0]:.1f} -> "
        f"{r['load_average_end'][0]:.1f} on {r['cpus']} shared cores)", "",
        f"Joint fit, 5 FRFs x 2000 lines, {j['parameters']} parameters: "
        f"**{j['fit_seconds_median']:.2f} s** end to end (least squares alone "
        f"{j['solve_seconds_median']:.2f} s); target < {j['target_s']:.0f} s: "
        f"{'met' if j['meets_target'] else 'NOT met'}.", "",
        f"FRF estimation, {s['hours']:g} h at 2 kHz, 3 channels ({s['samples_per_channel']:,} "
        f"samples each, {s['input_data_mb']:.0f} MB of input):", "",
        "| what | seconds | peak extra memory (MB) |", "|---|---|---|",
        f"| hid, streamed in {BLOCK}-sample blocks (H1, H2, coherence, variance; 2 paths) | "
        f"{s['hid_stream_s']:.2f} | {s['hid_peak_mb']:.0f} |",
        f"| hid, streamed from an MCAP file (iter_blocks) | {s['hid_from_mcap_stream_s']:.2f}"
        f" | {s['hid_from_mcap_peak_mb']:.0f} |",
        f"| scipy.signal.csd, one pair, in memory | {s['scipy_csd_one_pair_s']:.2f} | "
        f"{s['scipy_csd_peak_mb']:.0f} |",
        f"| scipy for the same outputs (2 csd + 3 welch) | {s['scipy_same_outputs_s']:.2f} | "
        "- |", "",
        f"hid H1 agrees with scipy's Pxy/Pxx to {s['max_rel_diff_vs_scipy_H1']:.1e} "
        f"(relative, 0.5-80 Hz). MCAP write of the session: {s['mcap_write_s']:.1f} s, "
        f"{s['mcap_file_mb']:.0f} MB.", ""])


if __name__ == "__main__":
    main()
