"""Monte-Carlo accuracy of `hid fit` on synthetic sessions from `hid synth`.

Each run synthesises a session from the thesis parameters (seed = run number) with lab
noise at 2 kHz: one current-mode and one voltage-mode odd multisine (8 periods of 4 s),
two CURRENT OFF decays, and impedance curves with and without an 8.017 g added mass. The
joint fit is run on it; we collect estimates and reported standard errors.

Checks (issue 3): coverage of the 95 % intervals >= 90 % for every estimated parameter;
the spread of each estimate within 1.25x its Cramér–Rao bound, computed from the same
model and the same noise (Fisher information J^T W J at the truth, W from the known
sensor noise propagated to each FRF line, and the decay-fit CRB); delays within 0.1 ms.

Run:  python benchmarks/bench_fit_accuracy.py [--runs 200] [--budget 170]
Writes benchmarks/results/fit_accuracy.json and .md.

Standard-method cases (issue 19, with the transducer cases): drivers synthesised
independently in tests/identification/test_ts_standard.py (Wright and ladder coils, LOG
and standard-linear-solid creep; a woofer with 0/8/16 g, a PHL-like driver with laser
velocity); hid's fs, Qms, Qes against the IEC 60268-5 / Small reading of the same curves
computed there, within 3 / 15 / 12 %, and Re within 0.3 ohm of DC.

Real-transducer cases (issue 10), ``--transducer-runs N`` (``--only transducer`` skips
the thesis Monte Carlo): a 6.5-inch woofer from the tests' independent generator
(tests/identification/transducer_gen.py: semi-inductance or L2R2 voice coil, LOG creep,
1 % line noise, 386 log-spaced lines 10 Hz - 20 kHz, 0 / 8.017 g / 16.048 g added mass,
optionally a 2 % laser velocity-per-current curve), fitted over every band from 10:200
to 10:20000. Criteria: Bl within 1 %, Mms within 2 %, Re within 2 % of the DC resistance
in every run; 95 % intervals covering the truth in >= 90 % of the runs. Writes
benchmarks/results/fit_transducer.json and .md.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from hid.data.recording import FRF
from hid.datasets.synth import ImpedanceRun, NoiseLevels, Run, SynthPlan, synthesize
from hid.identification.decay import _model as decay_model
from hid.identification.fit import fit, frf_items
from hid.identification.joint_fit import jacobian
from hid.identification.problem import DecayItem, Problem
from hid.models.params import thesis_parameters
from hid.units import INCH

FS = 2000.0
PERIOD, N_PERIODS = 4.0, 8
COVERAGE_MIN = 0.90        # issue 3
CRB_RATIO_MAX = 1.25       # issue 3
DELAY_TOL = 1e-4           # s, issue 3
OUT = Path(__file__).resolve().parent / "results"


def plan() -> SynthPlan:
    runs = [Run("decay_3mm", "current-off", "decay", 8.0, offset=3e-3),
            Run("decay_-4mm", "current-off", "decay", 8.0, offset=-4e-3),
            Run("ms_current", "current", "multisine", period=PERIOD, n_periods=N_PERIODS),
            Run("ms_voltage", "voltage", "multisine", period=PERIOD, n_periods=N_PERIODS)]
    imps = [ImpedanceRun("impedance"), ImpedanceRun("impedance_added_mass", 8.017e-3)]
    return SynthPlan(FS, runs, imps, NoiseLevels())


def crb(ps, truth_values: dict[str, float], free: list[str]) -> dict[str, float]:
    """Cramér–Rao standard deviations from the true noise of every FRF line and decay."""
    noise = NoiseLevels()
    clean = synthesize(ps, SynthPlan(FS, plan().runs, plan().impedances, None), seed=0)
    items, decays = [], []
    q = (noise.lvdt_lsb * INCH) ** 2 / 12  # LVDT quantisation (read in inches)
    sig = {"displacement": noise.displacement ** 2 + q, "current": noise.current ** 2}
    for rec in clean.recordings:
        if rec.mode == "current-off":
            decays.append(_decay_crb(rec, sig["displacement"]))
            continue
        p = int(round(PERIOD * FS))
        X = np.fft.rfft(rec["stimulus"][:p])
        k = np.flatnonzero(np.abs(X) > 1e-6 * np.abs(X).max())
        for role in ("displacement", "current"):
            Y = np.fft.rfft(rec[role][:p])
            h = Y[k] / X[k]
            var = p * (sig[role] + np.abs(h) ** 2 * noise.stimulus ** 2) / (
                N_PERIODS * np.abs(X[k]) ** 2)
            items.append(FRF(k * FS / p, h, "stimulus", role, rec.mode, None, var, role))
    timed = {id(f) for f in items}   # estimated from recordings: their path delays count
    for z, imp in zip(clean.frfs, plan().impedances, strict=True):  # noise-free curves
        z.variance = (imp.rel_noise * np.abs(z.response)) ** 2       # + their true noise
        items.append(z)
    prob = Problem("electromagnetic", frf_items(items, None, [], timed=timed), decays,
                   dict(truth_values), list(free))
    jac = jacobian(prob, prob.theta())
    cov = np.linalg.inv(jac.T @ jac)
    d = np.sqrt(np.diag(cov))
    return {n: float(d[i] * (1e-3 if n.startswith("tau_") else truth_values[n]))
            for i, n in enumerate(free)}


def _decay_crb(rec, var: float) -> DecayItem:
    m = rec.metadata["parameters"]
    a = m["c_m"] / (2 * m["m"])
    wd = float(np.sqrt(m["k"] / m["m"] - a * a))
    t = np.arange(rec.n_samples) / rec.fs
    x0 = rec.metadata["offset_m"]
    p = np.array([a, wd, x0, x0 * a / wd, 0.0, 0.0])
    h = 1e-7
    J = np.column_stack([(decay_model(p + h * np.eye(6)[i] * max(abs(p[i]), 1e-3), t)
                          - decay_model(p - h * np.eye(6)[i] * max(abs(p[i]), 1e-3), t))
                         / (2 * h * max(abs(p[i]), 1e-3)) for i in range(6)])
    cov = np.linalg.inv(J.T @ J) * var
    return DecayItem(a, wd, float(np.sqrt(cov[0, 0])), float(np.sqrt(cov[1, 1])))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--budget", type=float, default=170.0, help="seconds for the MC loop")
    ap.add_argument("--transducer-runs", type=int, default=10,
                    help="seeds per real-transducer case (0: skip them)")
    ap.add_argument("--only", choices=["thesis", "transducer"], default=None)
    args = ap.parse_args()
    if args.only != "thesis" and args.transducer_runs > 0:
        transducer_cases(args.transducer_runs)
    if args.only == "transducer":
        return
    ps = thesis_parameters()
    truth = ps.values()
    t0 = time.perf_counter()
    est: dict[str, list[tuple[float, float]]] = {}
    n, free = 0, None
    times = []
    while n < args.runs and time.perf_counter() - t0 < args.budget:
        session = synthesize(ps, plan(), seed=1000 + n)
        t1 = time.perf_counter()
        r = fit(session, n_starts=1)
        times.append(time.perf_counter() - t1)
        free = free or [x for x in r.params.correlation_names]
        for name, p in r.params.parameters.items():
            if p.status == "estimated" and name in truth:
                est.setdefault(name, []).append((p.value, p.std))
        n += 1
        print(f"run {n}: {times[-1]:.2f} s", file=sys.stderr)
    bound = crb(ps, truth, free)
    rows = {}
    for name, vs in est.items():
        v = np.array(vs)
        cover = float(np.mean(np.abs(v[:, 0] - truth[name]) <= 1.96 * v[:, 1]))
        spread = float(v[:, 0].std(ddof=1))
        row = {"truth": truth[name], "mean": float(v[:, 0].mean()), "spread": spread,
               "mean_reported_std": float(v[:, 1].mean()), "coverage95": cover,
               "crb_std": bound.get(name), "spread_over_crb":
               spread / bound[name] if name in bound else None}
        row["ok"] = bool(cover >= COVERAGE_MIN and (row["spread_over_crb"] is None
                                                    or row["spread_over_crb"] <= CRB_RATIO_MAX))
        if name.startswith("tau_"):
            row["max_abs_error_s"] = float(np.max(np.abs(v[:, 0] - truth[name])))
            row["ok"] = row["ok"] and row["max_abs_error_s"] <= DELAY_TOL
        rows[name] = row
    result = {"runs": n, "runs_requested": args.runs, "fs_hz": FS,
              "plan": "2 decays, current+voltage odd multisines (8 x 4 s), 2 impedances",
              "mc_seconds": time.perf_counter() - t0, "fit_seconds_mean": float(np.mean(times)),
              "load_average": os.getloadavg(), "cpus": os.cpu_count(),
              "criteria": {"coverage95_min": COVERAGE_MIN, "spread_over_crb_max": CRB_RATIO_MAX,
                           "delay_tol_s": DELAY_TOL},
              "parameters": rows, "all_ok": all(r["ok"] for r in rows.values())}
    OUT.mkdir(exist_ok=True)
    (OUT / "fit_accuracy.json").write_text(json.dumps(result, indent=2) + "\n")
    (OUT / "fit_accuracy.md").write_text(_md(result))
    print(_md(result))


def _md(r: dict) -> str:
    lines = [f"# hid fit accuracy (Monte Carlo, {r['runs']} runs of {r['runs_requested']} "
             f"requested; {r['mc_seconds']:.0f} s; load {r['load_average'][0]:.1f} on "
             f"{r['cpus']} cores)", "",
             f"Plan: {r['plan']} at {r['fs_hz']:.0f} Hz. Criteria: coverage >= "
             f"{COVERAGE_MIN:.0%}, spread <= {CRB_RATIO_MAX}x CRB, delays within "
             f"{DELAY_TOL * 1e3:.1f} ms.", "",
             "| parameter | truth | mean | spread | mean reported std | CRB std | "
             "spread/CRB | coverage95 | ok |", "|---|---|---|---|---|---|---|---|---|"]
    for n, x in r["parameters"].items():
        ratio = f"{x['spread_over_crb']:.2f}" if x["spread_over_crb"] else "-"
        crb_s = f"{x['crb_std']:.3g}" if x["crb_std"] else "-"
        lines.append(f"| {n} | {x['truth']:.6g} | {x['mean']:.6g} | {x['spread']:.3g} | "
                     f"{x['mean_reported_std']:.3g} | {crb_s} | {ratio} | "
                     f"{x['coverage95']:.2f} | {'yes' if x['ok'] else 'NO'} |")
    lines += ["", f"All criteria met: {'yes' if r['all_ok'] else 'NO'}.", ""]
    return "\n".join(lines)


# -- real transducers (issue 10) -------------------------------------------------------------
TS_TOL = {"Bl": 0.01, "Mms": 0.02, "Re": 0.02}      # issue 10
BANDS = ((10.0, 200.0), (10.0, 500.0), (10.0, 1000.0), (10.0, 20000.0))


def _transducer_run(coil: str, band, velocity: bool, seed: int) -> dict:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "identification"))
    from transducer_gen import Woofer, impedance_frfs, lines, velocity_frf

    w = Woofer(coil=coil)
    rng = np.random.default_rng(seed)
    frfs = impedance_frfs(w, rng, rel=0.01)
    if velocity:
        frfs.append(velocity_frf(w, rng, rel=0.02, f=lines(200, 10.0, 2000.0)))
    t = time.perf_counter()
    r = fit(frfs, band=band)
    out = {"seconds": time.perf_counter() - t,
           "model": next(m.model for m in r.models if m.selected)}
    for name, truth in (("Bl", w.Bl), ("Mms", w.Mms), ("Re", w.Re)):
        q = r.thiele_small[name]
        out[name] = {"rel_error": q.value / truth - 1, "z": (q.value - truth) / q.std}
    return out


def transducer_cases(runs: int) -> dict:
    rows = []
    t0 = time.perf_counter()
    for coil in ("semi", "l2r2"):
        for velocity in (False, True):
            for band in BANDS:
                res = [_transducer_run(coil, band, velocity, 500 + i) for i in range(runs)]
                row = {"coil": coil, "velocity": velocity, "band": list(band), "runs": runs,
                       "fit_seconds_mean": float(np.mean([x["seconds"] for x in res])),
                       "models": {m: sum(x["model"] == m for x in res)
                                  for m in {x["model"] for x in res}}}
                ok = True
                for name, tol in TS_TOL.items():
                    err = np.array([x[name]["rel_error"] for x in res])
                    z = np.array([x[name]["z"] for x in res])
                    cover = float(np.mean(np.abs(z) <= 1.96))
                    row[name] = {"max_abs_rel_error": float(np.max(np.abs(err))),
                                 "mean_rel_error": float(err.mean()), "coverage95": cover,
                                 "rms_z": float(np.sqrt(np.mean(z ** 2)))}
                    ok = ok and row[name]["max_abs_rel_error"] <= tol and \
                        cover >= COVERAGE_MIN
                row["ok"] = bool(ok)
                rows.append(row)
                print(f"transducer {coil} velocity={velocity} {band}: ok={ok}", file=sys.stderr)
    standard = standard_cases(runs)
    result = {"runs_per_case": runs, "seconds": time.perf_counter() - t0,
              "load_average": os.getloadavg(), "cpus": os.cpu_count(),
              "criteria": {"max_rel_error": TS_TOL, "coverage95_min": COVERAGE_MIN},
              "cases": rows, "standard_method": standard,
              "all_ok": all(r["ok"] for r in rows) and standard["all_ok"]}
    OUT.mkdir(exist_ok=True)
    (OUT / "fit_transducer.json").write_text(json.dumps(result, indent=2) + "\n")
    (OUT / "fit_transducer.md").write_text(_transducer_md(result))
    print(_transducer_md(result))
    return result


def _transducer_md(r: dict) -> str:
    lines = [f"# hid fit on a realistic loudspeaker ({r['runs_per_case']} seeds per case; "
             f"{r['seconds']:.0f} s; load {r['load_average'][0]:.1f} on {r['cpus']} cores)",
             "", "Woofer Re 5.7 ohm, Bl 7 T m, Mms 15 g, fs 45 Hz, lossy coil, LOG creep; "
             "impedances with 0 / 8.017 / 16.048 g, optionally laser velocity. Criteria: "
             "max |error| Bl 1 %, Mms 2 %, Re 2 %; 95 % coverage >= 90 %.", "",
             "| coil | velocity | band | Bl max err | Mms max err | Re max err | "
             "coverage Bl/Mms/Re | models chosen | fit s | ok |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for c in r["cases"]:
        cov = "/".join(f"{c[n]['coverage95']:.2f}" for n in ("Bl", "Mms", "Re"))
        models = "; ".join(f"{k} x{v}" for k, v in c["models"].items())
        lines.append(f"| {c['coil']} | {'yes' if c['velocity'] else 'no'} | "
                     f"{c['band'][0]:g}:{c['band'][1]:g} | {c['Bl']['max_abs_rel_error']:.2%} | "
                     f"{c['Mms']['max_abs_rel_error']:.2%} | {c['Re']['max_abs_rel_error']:.2%} "
                     f"| {cov} | {models} | {c['fit_seconds_mean']:.1f} | "
                     f"{'yes' if c['ok'] else 'NO'} |")
    lines += _standard_md(r["standard_method"])
    lines += ["", f"All criteria met: {'yes' if r['all_ok'] else 'NO'}.", ""]
    return "\n".join(lines)


# -- against the IEC 60268-5 / Small method (issue 19) ---------------------------------------
SPREAD = {"fs": 0.03, "Qms": 0.15, "Qes": 0.12}   # issue 19, relative to the IEC reading
STD_CASES = (("woofer", "wright", "log", None), ("woofer", "wright", "log", (20.0, 200.0)),
             ("woofer", "ladder", "sls", None), ("woofer", "wright", "sls", None),
             ("phl", "ladder", "log", None))


def _standard_run(driver: str, coil: str, creep: str, band, seed: int) -> dict:
    """One independently synthesised driver (tests/identification/test_ts_standard.py:
    Wright or ladder coil, LOG or SLS creep), hid's fs/Qms/Qes against the IEC reading
    of the same curves computed there."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "identification"))
    import test_ts_standard as g

    rng = np.random.default_rng(seed)
    if driver == "phl":
        d = g.phl()
        f = np.geomspace(20, 1000, 300)
        z = g.curves(d, rng, f, masses=(0.0,))
        frfs = z + [FRF(f, g.noisy(d.velocity(f), 0.01, rng), "current", "velocity",
                        "voltage", name="laser")]
    else:
        d = g.woofer(getattr(g, coil), creep)
        frfs = z = g.curves(d, rng, np.geomspace(10, 20000, 400))
    t = time.perf_counter()
    ts = fit(frfs, band=band).thiele_small
    ref = g.iec(z, d.Re)
    return {"seconds": time.perf_counter() - t, "model": ts.model,
            **{n: {"hid": ts[n].value, "iec": ref[n], "rel": ts[n].value / ref[n] - 1}
               for n in SPREAD},
            "Re_error_ohm": ts["Re"].value - d.Re}


def standard_cases(runs: int) -> dict:
    rows = []
    for driver, coil, creep, band in STD_CASES:
        res = [_standard_run(driver, coil, creep, band, 900 + i) for i in range(runs)]
        row = {"driver": driver, "coil": coil, "creep": creep,
               "band": list(band) if band else None, "runs": runs,
               "fit_seconds_mean": float(np.mean([x["seconds"] for x in res])),
               "max_abs_Re_error_ohm": float(max(abs(x["Re_error_ohm"]) for x in res))}
        for n in SPREAD:
            row[n] = float(max(abs(x[n]["rel"]) for x in res))
        row["ok"] = bool(all(row[n] <= tol for n, tol in SPREAD.items())
                         and row["max_abs_Re_error_ohm"] <= 0.3)
        rows.append(row)
        print(f"standard {driver} {coil} {creep} {band}: ok={row['ok']}", file=sys.stderr)
    return {"criteria": {**SPREAD, "Re_ohm": 0.3}, "cases": rows,
            "all_ok": all(r["ok"] for r in rows)}


def _standard_md(s: dict) -> list[str]:
    out = ["", "## Against the IEC 60268-5 / Small method on the same curves (issue 19)", "",
           "Drivers synthesised in tests/identification/test_ts_standard.py with coils and "
           "creep hid does not model (Wright K_r w^X_r + j K_i w^X_i, a three-branch "
           "eddy-current ladder; LOG or standard-linear-solid creep); the IEC reading is "
           "computed there. Criteria: max |hid - IEC| fs 3 %, Qms 15 %, Qes 12 %; Re within "
           "0.3 ohm of DC.", "",
           "| driver | coil | creep | band | fs | Qms | Qes | Re err [ohm] | fit s | ok |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for c in s["cases"]:
        band = f"{c['band'][0]:g}:{c['band'][1]:g}" if c["band"] else "all (no --band)"
        out.append(f"| {c['driver']} | {c['coil']} | {c['creep']} | {band} | {c['fs']:.1%} | "
                   f"{c['Qms']:.1%} | {c['Qes']:.1%} | {c['max_abs_Re_error_ohm']:.3f} | "
                   f"{c['fit_seconds_mean']:.1f} | {'yes' if c['ok'] else 'NO'} |")
    return out


if __name__ == "__main__":
    main()
