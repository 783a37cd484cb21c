"""Benchmark: Kp limits for 10^6 stiffness values (< 1 s on one core), side by side with
python-control computing the same margins on a sample (extrapolated per value).

Run: python benchmarks/bench_design.py  ->  benchmarks/results/design.json and design.md
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")  # one core

import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import control  # noqa: E402
import numpy as np  # noqa: E402

from hid.design.delay import delay_margin  # noqa: E402
from hid.design.discrete import discrete_kp_limits, kp_max_bisect_batch  # noqa: E402
from hid.design.gain_limits import kp_limits  # noqa: E402
from hid.models import closed_loop, thesis_actuator  # noqa: E402
from hid.models.control import SCHEMES  # noqa: E402
from hid.models.loop import loop_polys  # noqa: E402
from hid.models.specimens import spring  # noqa: E402

N = 1_000_000
N_SAMPLE = 300          # python-control sample size per scheme
N_REPEAT = 5            # best-of for the vectorised timing
OUT = Path(__file__).parent / "results"


def best_time(fn, repeat=N_REPEAT) -> float:
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> dict:
    act = thesis_actuator()
    K = np.linspace(0.0, 1e5, N)
    load = os.getloadavg()
    rows = {}
    sample = np.linspace(0.0, 1e5, N_SAMPLE)
    for scheme in SCHEMES:
        t_vec = best_time(lambda s=scheme: kp_limits(act, s, K, error_factor=1.0))
        ours = kp_limits(act, scheme, sample).kp_max
        t0 = time.perf_counter()
        gm = np.array([control.stability_margins(control.tf(
            [act.Bl], closed_loop(act, 0.0, scheme, spring(k)).den))[0] for k in sample])
        t_pc = (time.perf_counter() - t0) / N_SAMPLE
        rows[scheme] = {"hid_seconds_for_1e6": t_vec,
                        "python_control_seconds_per_value": t_pc,
                        "python_control_seconds_for_1e6_extrapolated": t_pc * N,
                        "speedup": t_pc * N / t_vec,
                        "max_rel_diff_vs_python_control": float(np.max(np.abs(ours / gm - 1)))}
    t_all = best_time(lambda: [kp_limits(act, s, K) for s in SCHEMES], 3)
    # per-value analyses (not vectorised): delay margin and sampled-loop limit
    lp = [loop_polys(act, "none", spring(k)) for k in sample[:100]]
    kp = 0.5 * kp_limits(act, "none", sample[:100]).kp_max
    t0 = time.perf_counter()
    dm = [delay_margin(p, g) for p, g in zip(lp, kp, strict=True)]
    t_dm = (time.perf_counter() - t0) / 100
    t0 = time.perf_counter()
    pm = []
    for p, g in zip(lp, kp, strict=True):
        _, ph, _, _, wgc, _ = control.stability_margins(control.tf(g * p.fb1, p.plant))
        pm.append(np.deg2rad(ph) / wgc if np.isfinite(wgc) else np.inf)
    t_dm_pc = (time.perf_counter() - t0) / 100
    finite = np.isfinite(dm) & np.isfinite(pm)
    t0 = time.perf_counter()
    for k in sample[:50]:
        discrete_kp_limits(act, "none", spring(k), 1e-3, "zoh", 1)
    t_disc = (time.perf_counter() - t0) / 50
    k_batch = np.linspace(0.0, 1e5, 10_000)
    t0 = time.perf_counter()
    kp_max_bisect_batch(act, "none", k_batch, 1e-3, 1)
    t_batch = time.perf_counter() - t0
    result = {
        "n_stiffness_values": N, "schemes": rows,
        "all_four_schemes_seconds_for_1e6": t_all,
        "delay_margin": {"hid_seconds_per_value": t_dm,
                         "python_control_seconds_per_value": t_dm_pc,
                         "max_rel_diff": float(np.max(np.abs(np.array(dm)[finite]
                                                             / np.array(pm)[finite] - 1)))},
        "discrete_zoh_one_step_delay_seconds_per_value": t_disc,
        "discrete_zoh_one_step_delay_batched_seconds_for_1e4": t_batch,
        "machine": {"python": platform.python_version(), "numpy": np.__version__,
                    "control": control.__version__, "cpu_count": os.cpu_count(),
                    "loadavg_1_5_15_at_start": list(load),
                    "threads": "OMP/OPENBLAS/MKL_NUM_THREADS=1",
                    "note": "2 cores shared with other engineers' jobs while measured"},
    }
    OUT.mkdir(exist_ok=True)
    (OUT / "design.json").write_text(json.dumps(result, indent=2) + "\n")
    (OUT / "design.md").write_text(markdown(result))
    return result


def markdown(r: dict) -> str:
    lines = ["# bench_design: Kp limits for 10^6 stiffness values", "",
             f"Load average at start: {r['machine']['loadavg_1_5_15_at_start']} "
             f"({r['machine']['cpu_count']} cores shared; one thread).", "",
             "| scheme | hid, 10^6 values (s) | python-control per value (s) | "
             "python-control 10^6 extrapolated (s) | speed-up | max rel. diff |",
             "|---|---|---|---|---|---|"]
    for s, row in r["schemes"].items():
        lines.append(f"| {s} | {row['hid_seconds_for_1e6']:.3f} | "
                     f"{row['python_control_seconds_per_value']:.2e} | "
                     f"{row['python_control_seconds_for_1e6_extrapolated']:.0f} | "
                     f"{row['speedup']:.0f}x | {row['max_rel_diff_vs_python_control']:.1e} |")
    dm = r["delay_margin"]
    lines += ["", f"All four schemes together: {r['all_four_schemes_seconds_for_1e6']:.3f} s "
              "for 10^6 values.", "",
              f"Delay margin (per value, Nyquist crossover polynomial): hid "
              f"{dm['hid_seconds_per_value'] * 1e3:.2f} ms, python-control "
              f"{dm['python_control_seconds_per_value'] * 1e3:.2f} ms, max rel. diff "
              f"{dm['max_rel_diff']:.1e}.",
              f"Sampled loop (ZOH, one step of delay, Jury): "
              f"{r['discrete_zoh_one_step_delay_seconds_per_value'] * 1e3:.2f} ms per value; "
              f"vectorised bisection on max |z| (batched expm/eigvals): "
              f"{r['discrete_zoh_one_step_delay_batched_seconds_for_1e4']:.2f} s for 10^4 values.",
              ""]
    return "\n".join(lines)


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
