"""Fingerprints of today's hybrid loops (issue 20, "one loop"): the cases the unified loop
must reproduce to 1e-12 relative to each channel's peak.

``python tests/simulation/loop_golden.py`` (with the worktree first on PYTHONPATH) writes
tests/simulation/data/loop_golden.json from the code as it is; it was run on the commit
before the loop was unified (5da34cd; the em_ki cases were added later, written by that
commit's code unpacked with git archive), and tests/simulation/test_loop_golden.py compares
the loop of today with it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hid.models.params import thesis_parameters
from hid.simulation import vrths as V
from hid.simulation.simulate import simulate
from hid.simulation.simulate_transfer import simulate_transfer

OUT = Path(__file__).resolve().parent / "data" / "loop_golden.json"
#: samples of each history kept in the fingerprint
SAMPLES = 257
BENCH = Path(V.__file__).resolve().parent.parent / "datasets" / "benchmarks" / "vrths"


def fingerprint(arrays: dict[str, np.ndarray]) -> dict:
    """Peak, length and SAMPLES evenly spaced values of every history."""
    out = {}
    for name, a in arrays.items():
        if a is None:
            continue
        a = np.asarray(a, float)
        if a.ndim != 1 and a.ndim != 2:
            continue
        a2 = a.reshape(len(a), -1)
        idx = np.unique(np.linspace(0, len(a2) - 1, SAMPLES).round().astype(int))
        out[name] = {"n": len(a2), "peak": float(np.nanmax(np.abs(a2))) if a2.size else 0.0,
                     "idx": idx.tolist(), "values": a2[idx].tolist()}
    return out


def _histories(res) -> dict:
    H = res.histories
    out = {k: getattr(H, k) for k in vars(H) if isinstance(getattr(H, k), np.ndarray)}
    if res.loop_spectral_radius is not None:
        out["radius"] = np.array([res.loop_spectral_radius])
    return out


def em_cases() -> dict:
    """The electromagnetic hybrid run: linear, nonlinear specimen, saturated voltage."""
    run = {"duration": 8.0}
    lin = simulate(thesis_parameters(), run=run)
    out = {"em_linear": lin, "em_linear_slow": simulate(thesis_parameters(),
                                                         run={**run, "fast": False}),
           "em_stiffening": simulate(thesis_parameters(), run=run, specimen="stiffening"),
           "em_saturated": simulate(thesis_parameters(), run=run, actuator={
               "u_max": 0.3 * float(np.max(np.abs(lin.histories.u_coil)))})}
    design = {"kp": 1000.0, "scheme": "ff_if", "stiffness": 1e4}
    ki = {"k_i": 4900.0}      # the thesis's Experiment 3 I-modification: stable runs
    stable = simulate(thesis_parameters(), run=run, gains=ki)
    out["em_ki_linear"] = stable
    out["em_ki_linear_slow"] = simulate(thesis_parameters(), run={**run, "fast": False},
                                        gains=ki)
    out["em_ki_stiffening"] = simulate(thesis_parameters(), run=run, gains=ki,
                                       specimen="stiffening")
    out["em_ki_saturated"] = simulate(thesis_parameters(), run=run, gains=ki, actuator={
        "u_max": 0.3 * float(np.max(np.abs(stable.histories.u_coil)))})
    out["tracking"] = simulate(thesis_parameters(), design=design,
                               reference="square:a=0.001,f=0.25,T=4")
    out["tracking_contact"] = simulate(thesis_parameters(), design=design, specimen="contact",
                                       reference="square:a=0.001,f=0.25,T=4")
    return {k: _histories(v) for k, v in out.items()}


def vrths_cases() -> dict:
    """The vRTHS benchmark's case 1: sample and designed controller; simulate_transfer."""
    defn = V.load_definition()
    model = V.CaseModel.build(defn, 1)
    ag, _ = V.prepare_ground_motion(None, 0.4, model.h, 5.0)
    ag = ag[:4096 * 12]
    ref = model.reference_response(ag)
    sample = V.read_controller(V.SAMPLE_CONTROLLER)
    from hid.simulation.tfcontroller import controller_from_dict

    designed = controller_from_dict(V.design_case(defn, 1, 20, seed=1).controller_doc(),
                                    "designed")
    out = {}
    for name, ctrl in (("vrths_sample", sample), ("vrths_designed", designed)):
        run = V.run_case(model, ctrl, ag, defn, V.Realism(), 0, ref, keep=True)
        out[name] = {**run.histories, "J": np.array([run.J[k] for k in sorted(run.J)]),
                     "radius": np.array([run.spectral_radius])}
    tr = simulate_transfer(BENCH / "transfer_servohydraulic.toml", V.SAMPLE_CONTROLLER,
                           BENCH / "structure_case1.toml", duration=8.0)
    out["transfer_sample"] = _histories(tr)
    return out


def main() -> None:
    cases = {**em_cases(), **vrths_cases()}
    doc = {name: fingerprint(arrs) for name, arrs in cases.items()}
    OUT.write_text(json.dumps(doc))
    import hid

    counts = ", ".join(f"{k}: {len(v)} channels" for k, v in doc.items())
    print(f"hid from {Path(hid.__file__).parent}; wrote {OUT} ({counts})")


if __name__ == "__main__":
    main()
