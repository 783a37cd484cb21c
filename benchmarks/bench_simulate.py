"""Benchmark: hybrid-loop controller steps per second on one core, next to OpenSees.

The loop is the thesis's 3-DOF structure (Fig 7.1, experiment 3) + identified actuator
(exact ZOH, 2 ms delay) + P + FF_if + I-modification, CAA at h = 1 ms. It is linear, so
hid runs it as one discrete LTI system with the blocked BLAS kernel
(:func:`hid.simulation.hybrid.run_lti`); the per-step Python loop (the general path) and
openseespy's transient analysis of the same 3-DOF structure (numerical part only, Newmark
0.5/0.25, linear algorithm) are timed beside it. BLAS is pinned to one thread.

Writes benchmarks/results/simulate.json and simulate.md. Runtime about a minute.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from hid.models.electromagnetic import thesis_actuator  # noqa: E402
from hid.models.nonlinear import LinearSpecimen  # noqa: E402
from hid.models.params import thesis_parameters  # noqa: E402
from hid.models.structure import thesis_structure  # noqa: E402
from hid.simulation.controller import ControllerSpec  # noqa: E402
from hid.simulation.excitation import ground_motion, on_grid  # noqa: E402
from hid.simulation.hybrid import run_lti  # noqa: E402
from hid.simulation.integrators import integrator  # noqa: E402
from hid.simulation.options import Gains  # noqa: E402
from hid.simulation.simulate import build_loop, simulate  # noqa: E402

OUT = Path(__file__).resolve().parent / "results"
H, KP, K_I = 1e-3, 925.0, 4900.0
N_FAST = 2_000_000
N_LOOP = 20_000


def _loop():
    act, st = thesis_actuator(), thesis_structure()
    spec = LinearSpecimen(K=st.physical_stiffness)
    ctrl = ControllerSpec("ff_if", KP, k_ff=act.k + spec.K, k_i=K_I)
    return build_loop(act, st, spec, ctrl, integrator("caa"), H)


def _excitation(n: int) -> np.ndarray:
    ag, _ = on_grid(ground_motion("elcentro"), H)
    return np.resize(ag, n)


def bench_fast() -> dict:
    loop = _loop()
    t0 = time.perf_counter()
    A, B, z0 = loop.lti()
    t_asm = time.perf_counter() - t0
    ag = _excitation(N_FAST)
    W = loop.inputs(ag)
    check = np.r_[0, 1, 2]
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        Z, k = run_lti(A, B, z0 * ag[0], W, 1e3, check, loop.lay.keep())
        times.append(time.perf_counter() - t0)
    assert k is None
    best = min(times)
    return {"steps": N_FAST, "state_size": int(A.shape[0]), "assemble_s": t_asm,
            "run_s_best_of_3": best, "run_s_all": times, "steps_per_second": N_FAST / best}


def bench_loop_and_agreement() -> dict:
    loop = _loop()
    ag = _excitation(N_LOOP)
    W = loop.inputs(ag)
    check = np.r_[0, 1, 2]
    t0 = time.perf_counter()
    Zl, _ = loop.run_loop(ag, W, 1e3, check)
    t = time.perf_counter() - t0
    A, B, z0 = loop.lti()
    Zf, _ = run_lti(A, B, z0 * ag[0], W, 1e3, check, loop.lay.keep())
    Zl = Zl[:, loop.lay.keep()]
    scale = np.maximum(np.max(np.abs(Zl), axis=0), 1e-300)
    return {"steps": N_LOOP, "run_s": t, "steps_per_second": N_LOOP / t,
            "fast_vs_loop_max_rel_diff": float(np.max(np.max(np.abs(Zf - Zl), axis=0) / scale))}


def bench_opensees() -> dict:
    try:
        import openseespy.opensees as ops
    except (ImportError, RuntimeError) as exc:
        return {"error": f"openseespy not usable: {exc}"}
    st = thesis_structure()
    ag, _ = on_grid(ground_motion("elcentro"), H)
    n = st.n
    k = [st.K[0, 0] + st.K[0, 1]] + [-st.K[i, i - 1] for i in range(1, n)]
    c = [st.C[0, 0] + st.C[0, 1]] + [-st.C[i, i - 1] for i in range(1, n)]
    ops.wipe()
    ops.model("basic", "-ndm", 1, "-ndf", 1)
    ops.node(0, 0.0)
    ops.fix(0, 1)
    for i in range(n):
        ops.node(i + 1, 0.0, "-mass", st.M[i, i])
        ops.uniaxialMaterial("Elastic", 100 + i, k[i])
        ops.uniaxialMaterial("Viscous", 200 + i, c[i], 1.0)
        ops.element("zeroLength", 300 + i, i, i + 1, "-mat", 100 + i, 200 + i, "-dir", 1, 1)
    ops.timeSeries("Path", 1, "-dt", H, "-values", *ag.tolist(), float(ag[-1]))
    ops.pattern("UniformExcitation", 1, 1, "-accel", 1)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.algorithm("Linear")
    ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    steps = len(ag) - 1
    t0 = time.perf_counter()
    ok = ops.analyze(steps, H)
    t = time.perf_counter() - t0
    u_top = ops.nodeDisp(n, 1)
    ops.wipe()
    return {"steps": steps, "run_s": t, "us_per_step": t / steps * 1e6,
            "steps_per_second": steps / t, "ok": ok == 0, "u3_end": u_top,
            "what": "numerical 3-DOF structure only (no actuator loop), one analyze() call"}


def bench_end_to_end() -> dict:
    t0 = time.perf_counter()
    res = simulate(thesis_parameters(), gains=Gains(kp=KP, k_i=K_I))
    t = time.perf_counter() - t0
    s = res.summary()
    return {"what": "simulate() on El Centro incl. numerical reference run, 31180 steps",
            "wall_s": t, "stable": s["stable"], "peak_displacement": s["peak_displacement"],
            "tracking": s["tracking"], "energy_error": s["energy_error"]}


def main() -> None:
    load0 = os.getloadavg()
    fast = bench_fast()
    loop = bench_loop_and_agreement()
    osees = bench_opensees()
    e2e = bench_end_to_end()
    load1 = os.getloadavg()
    res = {
        "benchmark": "hybrid loop: 3-DOF + actuator (exact ZOH, 2 ms delay) + P + FF_if + "
                     "I-modification, CAA, h = 1 ms",
        "target_steps_per_second": 1e6, "fast_path": fast, "per_step_loop": loop,
        "openseespy": osees, "end_to_end": e2e,
        "speedup_vs_opensees": (fast["steps_per_second"] / osees["steps_per_second"]
                                if "steps_per_second" in osees else None),
        "machine": {"python": sys.version.split()[0], "platform": platform.platform(),
                    "cpus": os.cpu_count(), "blas_threads": 1,
                    "load_average_before": load0, "load_average_after": load1,
                    "note": "2 cores shared with other engineers' jobs while measuring"},
    }
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "simulate.json").write_text(json.dumps(res, indent=2) + "\n")
    md = [
        "# bench_simulate",
        "",
        f"Loop: {res['benchmark']}.",
        "",
        "| path | steps | time (s) | steps/s |",
        "| --- | --- | --- | --- |",
        f"| hid fast path (LTI block kernel) | {fast['steps']} | {fast['run_s_best_of_3']:.3f} | "
        f"{fast['steps_per_second']:.3g} |",
        f"| hid per-step loop (general path) | {loop['steps']} | {loop['run_s']:.3f} | "
        f"{loop['steps_per_second']:.3g} |",
    ]
    if "steps_per_second" in osees:
        md.append(f"| openseespy, 3-DOF structure only | {osees['steps']} | {osees['run_s']:.3f} "
                  f"| {osees['steps_per_second']:.3g} |")
    md += ["", f"Target: 1e6 steps/s. Fast path vs loop, max relative difference: "
           f"{loop['fast_vs_loop_max_rel_diff']:.2e}. Loop assembly: {fast['assemble_s']:.4f} s "
           f"(state size {fast['state_size']}).",
           f"End to end `simulate()` on El Centro (with the numerical reference): "
           f"{e2e['wall_s']:.2f} s.",
           f"Load average before/after: {load0[0]:.2f} / {load1[0]:.2f} on {os.cpu_count()} "
           "cores shared with other jobs; BLAS pinned to one thread.", ""]
    (OUT / "simulate.md").write_text("\n".join(md))
    print("\n".join(md))


if __name__ == "__main__":
    main()
