"""Free-decay sweep: hid against a plain scipy curve_fit baseline (issue 9).

Decays from the independent closed-form generator of the tests
(tests/identification/decay_truth.py: m x'' + c x' + k x = 0 released from rest, m =
2.275 kg, k = 210 N/m, 2 kHz, 10 s after the release), over hold 0 / 0.05 / 0.5 / 2 s,
noise none / 10 um quantised / 60 / 40 / 30 / 20 dB SNR, c = 1 / 5 / 20 N s/m, x0 = 1 / 5
/ 20 mm, for displacement, velocity and acceleration sensors; plus three releases per
file and a drifting offset. The baseline is told the release time; hid is told nothing.

A case is a success if k is within 1 % and c_m within 3 % (20 dB: 2 % and 10 %) of the
truth; for hid also its 3-sigma interval must cover the truth (4 sigma when quantised):
with ~900 noisy z-values about 2.5 fall beyond 3 sigma by chance, so the summary also
gives the coverage of the 95 % intervals.
A refused decay (an error) is a failure but never a wrong number; "silently wrong" counts
hid answers outside the tolerance without a warning.

Run:  python benchmarks/bench_decay_sweep.py [--quick]
Writes benchmarks/results/decay_sweep.json and .md.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "identification"))

from decay_truth import FS, QUANTUM, K, M, record, textbook  # noqa: E402

from hid.data.recording import Channel, Recording  # noqa: E402
from hid.errors import HidError  # noqa: E402
from hid.identification.decay import analyse_recording  # noqa: E402

HOLDS = (0.0, 0.05, 0.5, 2.0)
NOISE = (None, "quantised", 60, 40, 30, 20)
DAMPING = (1.0, 5.0, 20.0)
X0 = (1e-3, 5e-3, 20e-3)
TOL, TOL_20DB = (0.01, 0.03), (0.02, 0.10)
Z_COVER, Z_COVER_QUANT = 3.0, 4.0


def _cases(quick: bool):
    holds = HOLDS[::2] if quick else HOLDS
    for quantity in ("displacement", "velocity", "acceleration"):
        hs = holds if quantity == "displacement" else holds[::2]
        for hold, noise, c, x0 in itertools.product(hs, NOISE, DAMPING, X0):
            yield dict(quantity=quantity, hold=hold, noise=noise, c=c, x0=x0, releases=1,
                       drift=0.0)
    for noise, c in itertools.product(NOISE, DAMPING):
        yield dict(quantity="displacement", hold=0.5, noise=noise, c=c, x0=5e-3, releases=3,
                   drift=0.0)
        yield dict(quantity="displacement", hold=0.5, noise=noise, c=c, x0=5e-3, releases=1,
                   drift=1e-3)


def _run(case: dict, seed: int) -> dict:
    quant = case["noise"] == "quantised"
    snr = None if quant else case["noise"]
    t, q, t_rel = record(case["c"], case["x0"], case["hold"], snr, QUANTUM if quant else None,
                         drift=case["drift"], offset=1e-3 if case["drift"] else 0.0,
                         quantity=case["quantity"], rng=np.random.default_rng(seed),
                         releases=case["releases"],
                         duration=6.0 if case["releases"] > 1 else 10.0)
    tol = TOL_20DB if case["noise"] == 20 else TOL
    out = dict(case)
    base = textbook(t, q, t_rel[0], drift=bool(case["drift"])) if case["releases"] == 1 \
        else None
    if base is not None:
        out["base_k_err"], out["base_c_err"] = base[0] / K - 1, base[1] / case["c"] - 1
        out["base_ok"] = abs(out["base_k_err"]) < tol[0] and abs(out["base_c_err"]) < tol[1]
    else:
        out["base_ok"] = None if case["releases"] > 1 else False
    t0 = time.perf_counter()
    try:
        rec = Recording("b", FS, [Channel("q", case["quantity"], q, "m", "m")], "current-off",
                        "decay")
        an = analyse_recording(rec)
        det = an.determined()
        warned = any(d.warnings for d in an.decays)
        if not det:
            raise HidError("; ".join(w for d in an.decays for w in d.warnings))
        k, sk = M * det["k_over_m"]["value"], M * det["k_over_m"]["std"]
        cm, sc = M * det["c_over_m"]["value"], M * det["c_over_m"]["std"]
        z = Z_COVER_QUANT if quant else Z_COVER
        out.update(hid_k_err=k / K - 1, hid_c_err=cm / case["c"] - 1,
                   hid_zk=(k - K) / sk if sk > 0 else 0.0,
                   hid_zc=(cm - case["c"]) / sc if sc > 0 else 0.0,
                   n_decays=len(an.decays), warned=warned)
        acc = abs(out["hid_k_err"]) < tol[0] and abs(out["hid_c_err"]) < tol[1]
        cover = (abs(out["hid_zk"]) <= z or abs(out["hid_k_err"]) < 1e-6) and \
            (abs(out["hid_zc"]) <= z or abs(out["hid_c_err"]) < 1e-6)
        out["hid_ok"] = bool(acc and cover and out["n_decays"] == case["releases"])
        out["silently_wrong"] = bool(not acc and not warned)
    except HidError as exc:
        out.update(hid_ok=False, silently_wrong=False, error=str(exc)[:160])
    out["hid_seconds"] = time.perf_counter() - t0
    return out


def _fmt(v, pct=True):
    if v is None:
        return "–"
    return f"{100 * v:+.3f}" if pct else f"{v:+.2f}"


def _markdown(rows: list[dict], elapsed: float) -> str:
    lines = ["# Free-decay sweep: hid against scipy curve_fit (issue 9)", "",
             "Written by `benchmarks/bench_decay_sweep.py`. Errors in %; z = (estimate - "
             "truth) / reported std. Baseline = curve_fit told the release time.", ""]
    n = len(rows)
    hid_ok = sum(r["hid_ok"] for r in rows)
    base = [r for r in rows if r["base_ok"] is not None]
    base_ok = sum(bool(r["base_ok"]) for r in base)
    both = [r for r in base if r["base_ok"]]
    lines += [f"- cases: {n} ({elapsed:.0f} s)",
              f"- hid success: {hid_ok}/{n}",
              f"- curve_fit success: {base_ok}/{len(base)} (single-release cases)",
              f"- hid success where curve_fit succeeds: {sum(r['hid_ok'] for r in both)}/"
              f"{len(both)}",
              f"- hid silently wrong: {sum(r['silently_wrong'] for r in rows)}"]
    z = np.array([r[k] for r in rows for k in ("hid_zk", "hid_zc")
                  if k in r and isinstance(r["noise"], int)])     # Gaussian-noise cases
    if len(z):
        lines += [f"- coverage of hid's 95 % intervals (k and c_m, Gaussian-noise cases): "
                  f"{100 * np.mean(np.abs(z) <= 1.96):.1f} % of {len(z)}; beyond 3 sigma: "
                  f"{int(np.sum(np.abs(z) > 3))} (Gaussian expectation "
                  f"{0.0027 * len(z):.1f})"]
    lines += [""]
    lines += ["| sensor | hold s | noise | c N s/m | x0 mm | rel. | drift | hid k | hid c_m | "
              "z_k | z_c | hid ok | cf k | cf c_m | cf ok |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['quantity'][:4]} | {r['hold']:g} | {r['noise']} | {r['c']:g} | "
            f"{1e3 * r['x0']:g} | {r['releases']} | {1e3 * r['drift']:g} | "
            f"{_fmt(r.get('hid_k_err'))} | {_fmt(r.get('hid_c_err'))} | "
            f"{_fmt(r.get('hid_zk'), False)} | {_fmt(r.get('hid_zc'), False)} | "
            f"{'yes' if r['hid_ok'] else 'NO: ' + r.get('error', 'out of tolerance')[:60]} | "
            f"{_fmt(r.get('base_k_err'))} | {_fmt(r.get('base_c_err'))} | "
            f"{'–' if r['base_ok'] is None else ('yes' if r['base_ok'] else 'no')} |")
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="half the holds")
    ap.add_argument("--tables-only", action="store_true",
                    help="rewrite the .md from the last decay_sweep.json")
    args = ap.parse_args()
    out = ROOT / "benchmarks" / "results"
    if args.tables_only:
        doc = json.loads((out / "decay_sweep.json").read_text())
        (out / "decay_sweep.md").write_text(_markdown(doc["cases"], doc["elapsed_s"]))
        return 0
    t0 = time.perf_counter()
    rows = [_run(c, i) for i, c in enumerate(_cases(args.quick))]
    elapsed = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    (out / "decay_sweep.json").write_text(json.dumps({"elapsed_s": elapsed, "cases": rows},
                                                     indent=1, default=float))
    md = _markdown(rows, elapsed)
    (out / "decay_sweep.md").write_text(md)
    print("\n".join(md.splitlines()[:10]))
    both = [r for r in rows if r["base_ok"]]
    bad = [r for r in both if not r["hid_ok"]] + [r for r in rows if r["silently_wrong"]]
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
