"""Old against new, bit for bit: every output of the hybrid loop's compiled engine in this
worktree beside the same outputs of an older commit (issue 20: the results of today's paths
are preserved when the kernels merge).

The outputs: the compiled EM loop's single runs (15 loops: every specimen law, integrator,
controller scheme, coil-voltage limit, extrapolation, the ideal actuator; stable and
diverging, a time-varying Kp, progress chunks; every state recorded), four Monte-Carlo
batches (stiffening, contact, friction, the exact plant with a voltage limit; 12 draws,
diverging draws among them) and every history of the golden cases of
tests/simulation/loop_golden.py (EM, tracking, vRTHS case 1 with the sample and the designed
controller, a transfer-system run). Each tree computes them in its own interpreter; the
arrays must be equal (NaN where NaN).

``python benchmarks/compare_loop_outputs.py [--old REV]`` writes
benchmarks/results/loop_outputs.md.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
OLD_COMMIT = "ae9c4bc"

DUMP = r'''
import sys
from dataclasses import replace
import numpy as np
sys.path.insert(0, sys.argv[2])
import loop_golden as G
from hid import engine
from hid.design.draws import distribution, with_values
from hid.models.electromagnetic import EMActuator
from hid.models.params import thesis_parameters
from hid.simulation import monte_carlo as MC
from hid.simulation.common import Warnings, excitation, load_structure
from hid.simulation.compiled import run_compiled
from hid.simulation.controller import ControllerSpec
from hid.simulation.integrators import integrator
from hid.simulation.monte_carlo_batch import run_batch
from hid.simulation.simulate import _sim_actuator, _specimen, build_loop, simulate

import hid
from pathlib import Path
STRUCTURE = str(Path(hid.__file__).parent / "datasets/examples/structure.toml")
out = {}
st = load_structure(STRUCTURE)
ag = excitation("elcentro", 1.0, 1e-3, None, Warnings(None))[1][:6000]

def _loop(kind="spring", ideal=False, integ="caa", order=0, **ctrl):
    spec = _specimen(kind, st, None)
    act = None if ideal else _sim_actuator(EMActuator.from_params(thesis_parameters()), st,
                                           spec, [])
    c = ControllerSpec(**{"scheme": "ff_if", "kp": 1400.0, "k_ff": 4028.0, "k_i": 4028.0,
                          **ctrl})
    return build_loop(act, st, spec, c, integrator(integ), 1e-3, order, 0.002)

CASES = [dict(kind="spring"), dict(kind="stiffening"), dict(kind="friction"),
         dict(kind="contact"), dict(kind="spring", u_max=15.0),
         dict(kind="stiffening", scheme="ff_x", ki=2e4, kd=3.0),
         dict(kind="spring", scheme="ff_r", order=2), dict(kind="spring", scheme="none", k_i=0),
         dict(kind="stiffening", integ="hht"), dict(kind="spring", integ="chang"),
         dict(kind="spring", integ="modified_newmark"), dict(kind="spring", integ="cd"),
         dict(kind="stiffening", ideal=True), dict(kind="friction", ideal=True),
         dict(kind="contact", ideal=True, order=1)]
for ci, case in enumerate(CASES):
    loop = _loop(**case)
    W, L = loop.inputs(ag), loop.lay
    check = np.r_[np.arange(L.sl["u"].start, L.sl["u"].stop), L.idx("x")]
    for scale, lim in ((1.0, 10.0), (50.0, 0.05)):
        Z, k = run_compiled(loop, scale * ag, loop.inputs(scale * ag), lim, check, None)
        out[f"single{ci}_{scale}"] = Z
        out[f"single{ci}_{scale}_k"] = np.array(-1 if k is None else k)
    kp = 1400.0 * (1 + 0.3 * np.sin(np.arange(len(ag)) * 1e-3))
    out[f"kp{ci}"] = run_compiled(loop, ag, W, 10.0, check, L.keep(), kp=kp)[0]
    out[f"prog{ci}"] = run_compiled(loop, ag, W, 10.0, check, L.keep(),
                                    progress=lambda f: None)[0]

ps = thesis_parameters()
for name, rel in (("R", 0.03), ("Bl", 0.02), ("L", 0.05), ("m", 0.02)):
    ps.parameters[name] = replace(ps.parameters[name], std=rel * ps[name])
for specimen, scale, dur, extra in (("stiffening", 0.5, 30.0, {}), ("contact", 1.0, 6.0, {}),
                                     ("friction", 1.0, 6.0, {}),
                                     ("spring", 1.0, 6.0, {"actuator": {"u_max": 40.0}})):
    args = dict(structure=STRUCTURE, specimen=specimen,
                gains={"kp": 1400.0, "k_i": 4028.0, "scheme": "ff_if"},
                run={"scale": scale, "duration": dur}, **extra)
    dist = distribution(ps)
    case = MC._case(ps, dist, simulate(ps, **args), args)
    rows = dist.sample(12, engine.plan(12, 3, 12)[0].rng())
    loops = {i: MC.draw_loop(case, with_values(ps, dist.names, r)) for i, r in enumerate(rows)}
    values = np.full((12, len(case.quantities())), np.nan)
    bad = np.zeros(12, bool)
    run_batch(case, loops, values, bad)
    out[f"batch_{specimen}"], out[f"batch_{specimen}_bad"] = values, bad
for name, arrs in {**G.em_cases(), **G.vrths_cases()}.items():
    for k, v in arrs.items():
        out[f"golden:{name}:{k}"] = np.asarray(v)
np.savez(sys.argv[1], **out)
'''


def _dump(tree: Path, path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
    subprocess.run([sys.executable, "-c", DUMP, str(path), str(ROOT / "tests/simulation")],
                   env=env, check=True, cwd=tree)


def main(old_commit: str = OLD_COMMIT) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", old_commit, "hid"],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(tmp)], input=archive, check=True)
        _dump(tmp, tmp / "old.npz")
        _dump(ROOT, tmp / "new.npz")
        old, new = np.load(tmp / "old.npz"), np.load(tmp / "new.npz")
        names = sorted(old.files)
        assert names == sorted(new.files), "the two trees computed different outputs"
        differ = [k for k in names if not (old[k].shape == new[k].shape and np.array_equal(
            old[k], new[k], equal_nan=True))]
        values = sum(old[k].size for k in names)
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                          check=True, capture_output=True, text=True).stdout.strip()
    verdict = ("all bit for bit equal" if not differ else
               f"{len(differ)} differ: {', '.join(differ)}")
    md = f"""# compare_loop_outputs

{old_commit} (old) against {head} (new): {len(names)} arrays, {values} values;
{verdict}. Module docstring of benchmarks/compare_loop_outputs.py: what is compared.
"""
    (ROOT / "benchmarks" / "results" / "loop_outputs.md").write_text(md)
    print(md)
    if differ:
        sys.exit(1)


if __name__ == "__main__":
    args = sys.argv[1:]
    main(args[args.index("--old") + 1] if "--old" in args else OLD_COMMIT)
