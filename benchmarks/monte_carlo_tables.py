"""The tables of benchmarks/results/monte_carlo.md, from the results of
bench_monte_carlo.py (kept apart: the script measures, this module writes)."""

from __future__ import annotations

import numpy as np

#: El Centro's scale in the stiffening rehearsals (bench_monte_carlo.SCALE_STIFF)
SCALE_STIFF = 0.5


def markdown(res: dict) -> str:
    """The Markdown page of ``res`` (monte_carlo.json's content)."""
    s = res["steps"]
    lines = ["# bench_monte_carlo", "",
             f"Experiment 3 loop (3-DOF chain + actuator, 2 ms delay, FF_if, K_I = 4028 N/m, "
             f"CAA, h = 1 ms), state size {s['state_size']}. Baseline: a bare numba loop "
             "z' = A z + B w of the same state size, run in the same script.", "",
             "| path | steps | steps/s | ratio to bare numba loop |", "| --- | --- | --- | --- |"]
    for name, v in s.items():
        if isinstance(v, dict):
            lines.append(f"| {name} | {v['steps']} | {v['steps_per_s']:.3g} | "
                         f"{v.get('ratio_to_bare', 1.0):.3g} |")
    if "load_average" in s:
        lines += ["", f"The steps/s table was measured on its own (``--steps``) at load "
                  f"{s['load_average'][0]:.2f} / {s['load_average'][1]:.2f} (before/after) on "
                  f"{res.get('cores', 2)} cores."]
    lines += ["", "| Monte-Carlo (in process, one core) | n | draws/s | 1e4 draws (min) |",
              "| --- | --- | --- | --- |"]
    for name, v in res["draws"].items():
        lines.append(f"| {name} | {v['n']} | {v['draws_per_s']:.3g} | "
                     f"{v.get('minutes_for_1e4_one_core', 1e4 / v['draws_per_s'] / 60):.3g} |")
    sc = res["scaling"]
    lines += ["", f"Dask LocalCluster, stiffening rehearsals: 1 worker "
              f"{sc['1 worker(s)']['draws_per_s']:.3g} draws/s, 2 workers "
              f"{sc['2 worker(s)']['draws_per_s']:.3g} draws/s: efficiency "
              f"{sc['efficiency_1_to_2']:.2f}"
              + (f" (load average {sc['load_average'][0]:.2f} / {sc['load_average'][1]:.2f}"
                 " before/after, ``--scaling``)" if "load_average" in sc else "") + ".", "",
              "| memory (design --monte-carlo, in process) | max RSS (MB) | time (s) |",
              "| --- | --- | --- |"]
    for name, v in res["memory"].items():
        lines.append(f"| {name} | {v['max_rss_mb']:.0f} | {v['time_s']:.3g} |")
    lines += _batch_lines(res.get("batch")) + _lti_lines(res.get("lti_peaks"))
    la = res["load_average"]
    lines += ["", f"Load average before/after the full run (the sections without their "
              f"own): {la[0]:.2f} / {la[1]:.2f} on {res['cores']} "
              "cores, shared with up to 8 other agents' jobs: absolute speeds are low and "
              "noisy, and the 1 -> 2 worker efficiency is bounded by the cores the other "
              "jobs leave; the ratios to the baseline run alongside are the figures to "
              "compare. BLAS pinned to one thread.", ""]
    return "\n".join(lines)


def _lti_lines(b: dict | None) -> list[str]:
    if not b:
        return []
    lines = ["", f"Linear fast path of the Monte-Carlo draws ({b['state_size']}-state "
             f"Experiment 3 loop; a chunk of {b.get('draws', 1)} drawn actuators over "
             f"{b.get('batch_steps', b['steps'])} steps ({b.get('draws_diverged', 0)} diverged), "
             f"one draw (stable) over {b['steps']}; "
             "steps of a batch are draw-steps; best of 5, interleaved; load average "
             f"{b['load_before']:.2f} before, {b['load_after']:.2f} after; CPU time beside "
             "wall-clock, as the machine is shared):", "",
             "| path | steps | steps/s | ratio to bare numba loop | steps/CPU-s | ratio (CPU) |",
             "| --- | --- | --- | --- | --- | --- |"]
    for name, v in b.items():
        if isinstance(v, dict):
            lines.append(f"| {name} | {v.get('steps', b['steps'])} | {v['steps_per_s']:.3g} | "
                         f"{v['ratio_to_bare']:.3g} | {v.get('steps_per_cpu_s', np.nan):.3g} | "
                         f"{v.get('ratio_to_bare_cpu', np.nan):.3g} |")
    if "max_rel_difference_simd_vs_per_draw" in b:
        lines += ["", "SIMD across draws against the per-draw kernel on the same draws: peaks "
                  f"and rms differ by {b['max_rel_difference_simd_vs_per_draw']:.2g} relative "
                  f"at most; the same divergence steps: {b['same_divergence_steps']}."]
    return lines


def _load_during(full: dict, b: dict) -> list[float]:
    """The load average around the real 1e4 run: its own, else its section's."""
    return full.get("load_during", [b["load_before"], b["load_after"]])


def _batch_lines(b: dict | None) -> list[str]:
    if not b:
        return []
    lines = ["", f"Batches of draws as one compiled call (stiffening specimen, El Centro x "
             f"{SCALE_STIFF}, {b['steps_per_run']} steps per run; the same chunk of draws "
             "both ways, interleaved, best of 3; in process, one core; "
             f"load average {b['load_before']:.2f} before, {b['load_after']:.2f} after):", "",
             "| path | n | draws/s | 1e4 draws (min, one core) | ratio to per-draw |",
             "| --- | --- | --- | --- | --- |"]
    for name in ("per-draw path", "batch (one compiled call per chunk)"):
        v = b[name]
        lines.append(f"| {name} | {v['n']} | {v['draws_per_s']:.3g} | "
                     f"{v['minutes_for_1e4_one_core']:.3g} | {v.get('ratio_to_per_draw', 1):.3g} |")
    full = b.get("simulate --monte-carlo 10000 (default scheduler)")
    if full:
        lines += ["", f"One real run of simulate --monte-carlo 10000 (stiffening, default "
                  f"scheduler: {full['where']}): {full['minutes']:.3g} min "
                  f"({full['draws_per_s']:.3g} draws/s), P(unstable) = "
                  f"{full['p_unstable']:.4g}; load average "
                  f"{'/'.join(f'{x:.1f}' for x in _load_during(full, b))}"
                  " (before/after its benchmark section)."]
    return lines
