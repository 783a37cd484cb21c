"""The vRTHS benchmark (Silva et al. 2020), runnable: ``run_benchmark(case=1, ...)``.

``HEADER`` and :class:`BenchmarkResult` (in :mod:`hid.simulation.vrths_result`) format
and write what it returns. PSI (the partition's, as the benchmark defines it) comes from
:mod:`hid.simulation.partition_psi`; the controlled loop's delay margin, reported
beside it under its own name, from :mod:`hid.simulation.rths_stability`.

The definition (structure, cases, specimen, plant, uncertainty, converters, sensors,
limits) is data: ``hid/datasets/benchmarks/vrths/benchmark.toml`` (provenance in
``PROVENANCE.md`` beside it). Physics comes from :mod:`hid.models.shear_building` and
:mod:`hid.models.servohydraulic`; the loop from :mod:`hid.simulation.rths_loop`, run by
:mod:`hid.simulation.transfer_engine`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal

from hid import engine
from hid.errors import SchemaError, SimulationError
from hid.io.transferfile import read_transfer
from hid.models.servohydraulic import ServoHydraulicPlant
from hid.models.shear_building import ShearBuilding
from hid.models.transfer_system import TransferSystem
from hid.simulation.loop import assemble, numerical_rk4
from hid.simulation.loop_builders import vrths_description, vrths_substructure
from hid.simulation.lti_fast import dlsim_modal
from hid.simulation.partition_psi import partition_critical_delay, psi, sensitivity
from hid.simulation.rk4 import linear_rk4
from hid.simulation.rths_linear import run_transfer
from hid.simulation.rths_loop import (
    LoopSetup,
    numerical_ag_response,
    numerical_fe_response,
    zoh,
)
from hid.simulation.rths_stability import loop_delay_margin, loop_setup_radius
from hid.simulation.tfcontroller import TFController, read_controller
from hid.simulation.vrths_criteria import criteria
from hid.simulation.vrths_result import BenchmarkResult, decimated

DATA = Path(__file__).resolve().parents[1] / "datasets" / "benchmarks" / "vrths"
DEFINITION = DATA / "benchmark.toml"
SAMPLE_CONTROLLER = DATA / "sample_controller.toml"
CASES = (1, 2, 3, 4)
#: the controller argument that asks hid to design the tracking controller
DESIGNED = "designed"
#: from this many plants on, the runs go to the engine's batch without the linear fast path
#: (the path the batched loop took before the compiled engine); fewer run one by one
#: through run_transfer
BATCH_FROM = 24


def load_definition(path: str | os.PathLike | None = None) -> dict[str, Any]:
    from hid.io.tomldoc import check_schema, load_toml

    p = Path(path) if path else DEFINITION
    doc = load_toml(p, "benchmark definition")
    check_schema(doc, "hid.benchmark/1", str(p))
    return doc


@dataclass(frozen=True)
class Realism:
    """Lab effects, each switchable; ``extra_delay`` (s) adds a pure delay on fe."""

    converters: bool = True
    noise: bool = True
    limits: bool = True
    force_delay: bool = True
    extra_delay: float = 0.0

    @classmethod
    def off(cls) -> Realism:
        return cls(False, False, False, False)


@dataclass(frozen=True)
class CaseModel:
    """Reference structure, numerical partition, specimen and plant of one case."""

    ref: ShearBuilding
    num: ShearBuilding
    plant: ServoHydraulicPlant
    h: float
    transfer: TransferSystem | None = None   # replaces the servo-hydraulic plant

    @classmethod
    def build(cls, defn: dict[str, Any], case: int, perturb: dict[str, float] | None = None
              ) -> CaseModel:
        if case not in CASES:
            raise SchemaError(f"case {case} is not one of {', '.join(map(str, CASES))}")
        st, c = defn["structure"], defn["cases"][str(case)]
        ref = ShearBuilding.modal([c["floor_mass"]] * len(st["K"]), st["K"], c["zeta"],
                                  st.get("omega_decimals"))
        sp, pl = dict(defn["specimen"]), dict(defn["plant"])
        d = {**pl, "me": sp["me"], "ke": sp["ke"]}
        d.update(perturb or {})
        if d["ke"] <= 0:
            raise SimulationError(f"perturbed ke = {d['ke']} is not positive")
        d["ce"] = 2 * sp["zeta_e"] * np.sqrt(d["ke"] * d["me"])
        plant = ServoHydraulicPlant.from_dict(d, "plant")
        num = ref.partition(plant.me, plant.ce, plant.ke, int(sp.get("dof", 0)))
        return cls(ref, num, plant, 1.0 / float(defn["loop"]["rate_hz"]))

    def numerical_rk4(self):
        """(Phi, G0, Gm, G1): one RK4 step of the numerical substructure (the loop's)."""
        return numerical_rk4(vrths_substructure(self), self.h)

    def reference_response(self, ag: np.ndarray) -> np.ndarray:
        """Exact (first-order hold) floor displacements of the reference structure."""
        A, B = self.ref.ss()
        n = self.ref.n
        C = np.hstack([np.eye(n), np.zeros((n, n))])
        Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B[:, :1], C, np.zeros((n, 1))), self.h,
                                                 method="foh")
        return dlsim_modal(Ad, Bd, Cd, Dd, ag)


def loop_setup(model: CaseModel, controller: TFController, defn: dict[str, Any],
               realism: Realism) -> LoopSetup:
    """The case's loop (:func:`hid.simulation.loop_builders.vrths_description`, assembled)."""
    return assemble(vrths_description(model, controller, defn, realism))


def prepare_ground_motion(ground_motion: str | os.PathLike | None, scale: float, h: float,
                          pad_s: float) -> tuple[np.ndarray, str]:
    """The scaled record at the loop rate (linear interpolation), padded with zeros."""
    from hid.datasets.ground_motion import el_centro, read_accel_csv, read_at2
    from hid.io.text import read_text
    from hid.simulation.motion_arg import in_memory

    gm = None if ground_motion is None else in_memory(ground_motion)   # (accel, dt)
    if gm is None and (ground_motion is None or str(ground_motion).lower() == "elcentro"):
        gm = el_centro()
    elif gm is None:
        p = Path(ground_motion)
        if p.suffix.lower() == ".at2":
            gm = read_at2(p)
        else:
            first = read_text(p, "ground-motion record").lstrip()[:200] if p.exists() else ""
            head = first.splitlines()[0] if first else ""
            numeric = all(_isnum(t) for t in head.replace(",", " ").split()) if head else True
            gm = read_accel_csv(p, unit="m/s^2" if numeric else None)
    if not (np.isfinite(scale) and scale > 0):
        raise SchemaError(f"scale = {scale} must be positive")
    t = gm.time
    tq = np.arange(0.0, t[-1] + 0.5 * h, h)
    ag = scale * np.interp(tq, t, gm.accel)
    pad = np.zeros(int(round(pad_s / h)))
    return np.r_[pad, ag, pad], gm.name


def _isnum(tok: str) -> bool:
    try:
        float(tok)
        return True
    except ValueError:
        return False


@dataclass
class CaseRun:
    """One hybrid run of one case with one plant."""

    J: dict[str, float]
    stable: bool
    diverged: bool
    spectral_radius: float
    limits_exceeded: list[str]
    histories: dict[str, np.ndarray] = field(default_factory=dict)
    plant: dict[str, float] = field(default_factory=dict)
    saturated: dict[str, int] = field(default_factory=dict)   # converter samples at +-range

    def summary(self) -> dict[str, Any]:
        return {"J": self.J, "stable": self.stable, "diverged": self.diverged,
                "spectral_radius": self.spectral_radius,
                "limits_exceeded": self.limits_exceeded, "saturated": self.saturated,
                "plant": self.plant}


def saturation_counts(res, s: LoopSetup) -> dict[str, int]:
    """Samples at which each converter sat at its range (A/D: xm, fe; D/A: command)."""
    if s.converters is None or not s.converters.saturate:
        return {}
    top = s.converters.range_v * (1 - 1e-9)
    return {name: int(np.sum(np.abs(np.nan_to_num(x)) / scale >= top))
            for name, x, scale in (("displacement", res.xm_meas, s.disp_v),
                                   ("force", res.fe_meas, s.force_v),
                                   ("command", res.command, s.disp_v))}


@dataclass
class _Prepared:
    model: CaseModel
    setup: LoopSetup
    x_ag: np.ndarray
    noise_x: np.ndarray | None
    noise_f: np.ndarray | None


def _prepare(model: CaseModel, controller: TFController, ag: np.ndarray,
             defn: dict[str, Any], realism: Realism, seed: int) -> _Prepared:
    rk = model.numerical_rk4()
    setup = loop_setup(model, controller, defn, realism)
    n = model.num.n
    x_ag = numerical_ag_response(*rk, np.hstack([np.eye(n), np.zeros((n, n))]), ag)
    nx = nf = None
    if realism.noise:
        rng = np.random.default_rng(seed)
        rms = float(defn["sensors"]["noise_rms_v"])
        nx = rms * setup.disp_v * rng.standard_normal(len(ag))
        nf = rms * setup.force_v * rng.standard_normal(len(ag))
    return _Prepared(model, setup, x_ag, nx, nf)


def _finish(p: _Prepared, res, defn: dict[str, Any], realism: Realism, ref: np.ndarray,
            keep: bool) -> CaseRun:
    model, n = p.model, p.model.num.n
    radius = loop_setup_radius(p.setup)
    if res.diverged:
        J = {f"J{i}": float("nan") for i in range(1, 10)}
        floors = np.full((len(res.target), n), np.nan)
        limits: list[str] = []
    else:
        floors = p.x_ag + numerical_fe_response(p.setup.numerical, res.fe_in)[:, 1:n + 1]
        floors[:, 0] = res.xm_meas
        J = criteria(res.target, res.xm_meas, floors, ref, model.h)
        limits = check_limits(model, res.command, defn) if realism.limits else []
    stable = bool(not res.diverged and radius < 1.0)
    hist = {}
    if keep:
        hist = {"target": res.target, "xm": res.xm_meas, "fe": res.fe_meas,
                "command": res.command, "floors": floors, "ref": ref}
    plant = {k: float(getattr(model.plant, k)) for k in ("a3", "b1", "b2", "ke")}
    return CaseRun(J, stable, bool(res.diverged), radius, limits, hist, plant,
                   saturation_counts(res, p.setup))


def run_case(model: CaseModel, controller: TFController, ag: np.ndarray,
             defn: dict[str, Any], realism: Realism = Realism(), seed: int = 0,
             ref: np.ndarray | None = None, keep: bool = False) -> CaseRun:
    """Run the hybrid loop for one plant; J1-J9 against the reference response."""
    p = _prepare(model, controller, ag, defn, realism, seed)
    res = run_transfer(p.setup, p.x_ag[:, 0], p.noise_x, p.noise_f)
    ref = model.reference_response(ag) if ref is None else ref
    return _finish(p, res, defn, realism, ref, keep)


def run_perfect(model: CaseModel, ag: np.ndarray, ref: np.ndarray | None = None) -> CaseRun:
    """A perfect transfer system: xm equals the target at every instant, no delay, no
    noise. The specimen then returns its exact force me x1'' + ce x1' + ke x1, so the
    hybrid loop is the RK4 solution of the reassembled reference structure."""
    n = model.ref.n
    A, B = model.num.ss(load_mass=model.ref.M)
    E = np.zeros((n, n))
    E[0, 0] = 1.0
    whole = ShearBuilding(model.num.M + model.plant.me * E, model.num.C + model.plant.ce * E,
                          model.num.K + model.plant.ke * E)
    A, B = whole.ss(load_mass=model.ref.M)
    rk = linear_rk4(A, B, model.h)
    floors = numerical_ag_response(*rk, np.hstack([np.eye(n), np.zeros((n, n))]), ag)
    ref = model.reference_response(ag) if ref is None else ref
    J = criteria(floors[:, 0], floors[:, 0], floors, ref, model.h)
    return CaseRun(J, True, False, 0.0, [], {"floors": floors, "ref": ref})


def run_cases_batch(models: list[CaseModel], controller: TFController | list[TFController],
                    ag: np.ndarray, defn: dict[str, Any], realism: Realism, seeds: list[int],
                    refs: list[np.ndarray]) -> list[CaseRun]:
    """Many plants (any cases): one batched loop, or one loop each for a few plants.
    ``controller``: one for all, or one per model."""
    from hid.simulation.transfer_engine import run_loop_batch

    ctrls = controller if isinstance(controller, list) else [controller] * len(models)
    preps = [_prepare(m, c, ag, defn, realism, sd)
             for m, c, sd in zip(models, ctrls, seeds, strict=True)]
    if len(preps) < BATCH_FROM:
        results = [run_transfer(p.setup, p.x_ag[:, 0], p.noise_x, p.noise_f) for p in preps]
    else:
        xag = np.array([p.x_ag[:, 0] for p in preps])        # (plants, samples)
        nx = nf = None
        if realism.noise:
            nx = np.array([p.noise_x for p in preps])
            nf = np.array([p.noise_f for p in preps])
        results = run_loop_batch([p.setup for p in preps], xag, nx, nf)
    return [_finish(p, r, defn, realism, ref, False)
            for p, r, ref in zip(preps, results, refs, strict=True)]


def check_limits(model: CaseModel, command: np.ndarray, defn: dict[str, Any]) -> list[str]:
    """Which actuator limits the true stroke, velocity or force exceeded."""
    A, B, C, D = model.plant.ss()
    pd = zoh(A, B, C, D, model.h)
    y = dlsim_modal(pd.A, pd.B, pd.C, pd.D, command)
    lim = defn["limits"]
    out = []
    for j, (key, what, unit, scale) in enumerate((("stroke_m", "stroke", "mm", 1e3),
                                                  ("velocity_m_s", "velocity", "mm/s", 1e3),
                                                  ("force_n", "force", "N", 1.0))):
        peak = float(np.max(np.abs(y[:, j])))
        if peak > lim[key]:
            out.append(f"{what} {peak * scale:.4g} {unit} > {lim[key] * scale:.4g} {unit}")
    return out


def perturbations(defn: dict[str, Any], n: int, seed: int) -> list[dict[str, float]]:
    """``n`` random plants (normal, the definition's standard deviations)."""
    rng = np.random.default_rng(seed)
    sd = defn["uncertainty"]
    nominal = {**defn["plant"], "ke": defn["specimen"]["ke"]}
    keys = ("a3", "b1", "b2", "ke")
    out = []
    for _ in range(n):
        out.append({k: float(nominal[k] + sd[k] * rng.standard_normal()) for k in keys})
    return out


def run_benchmark(case: int | list[int] = 1, ground_motion: str | os.PathLike | None = None,
                  scale: float | None = None, controller: str | os.PathLike | None = None,
                  perturb: int = 0, seed: int = 0, realism: Realism = Realism(),
                  definition: str | os.PathLike | None = None,
                  transfer_system: str | os.PathLike | None = None,
                  save_controller: str | os.PathLike | None = None,
                  force: bool = False, progress=None,
                  scheduler: str | None = None) -> BenchmarkResult:
    """Run the vRTHS benchmark: J1-J9, PSI (the partition's) and the controlled loop's
    delay margin per case, nominal and ``perturb`` plants.

    ``ground_motion``: None or ``"elcentro"`` (bundled), or a two-column time /
    acceleration file (m/s^2 unless its header names a unit), a PEER .AT2 file, or
    samples in memory ``(accel, dt[, unit])`` (:mod:`hid.simulation.motion_arg`).
    ``scale`` defaults to the definition's 0.4; 5 s of zeros pad both ends.
    ``transfer_system``: a ``hid.transfer/1`` file replacing the servo-hydraulic plant
    (the partition keeps the benchmark's specimen; not with ``perturb``).
    ``controller="designed"``: hid designs one from each case's nominal plant model
    (:mod:`hid.simulation.vrths_design`), checked against the perturbed plants;
    ``save_controller`` then writes each (``STEM_caseN.toml`` and ``.c``).
    ``progress``: ``progress(fraction, text)`` as the cases run; None for silence.
    ``scheduler``: where the perturbed plants run, as Dask tasks (:mod:`hid.engine`: None
    auto, ``"synchronous"``, ``"local"`` or a Dask address; the same seed, the same
    answer on any number of workers; :mod:`hid.simulation.vrths_perturbed`).
    """
    say = progress or (lambda fraction, text="": None)
    defn = load_definition(definition)
    cases = [case] if isinstance(case, int) else list(case)
    ctrl, ts = _check_arguments(cases, perturb, controller, transfer_system)
    engine.check_run(1, seed, scheduler, SchemaError)   # the seed and the scheduler
    designs: dict[int, Any] = {}
    if ctrl is None:
        from hid.simulation.vrths_design import MIN_PLANTS, controllers

        designs = controllers({c: design_case(defn, c, perturb or MIN_PLANTS, seed, ts)
                               for c in cases}, save_controller, force)
    ctrls = {c: designs[c][0] if designs else ctrl for c in cases}
    scale = float(defn["ground_motion"]["scale"] if scale is None else scale)
    h = 1.0 / float(defn["loop"]["rate_hz"])
    ag, gm_name = prepare_ground_motion(ground_motion, scale, h,
                                        float(defn["ground_motion"]["pad_s"]))
    out, hist, refs = [], {}, {}
    share = 0.5 if perturb else 1.0          # the perturbed plants take the other half
    for k, c in enumerate(cases):
        say(share * k / len(cases), f"case {c}, nominal plant")
        model = replace(CaseModel.build(defn, c), transfer=ts)
        refs[c] = model.reference_response(ag)
        run = run_case(model, ctrls[c], ag, defn, realism, seed, refs[c], keep=True)
        out.append({"case": c, "nominal": _with_psi(run, model, ctrls[c], defn, realism)})
        if designs:
            out[-1]["design"] = designs[c][1].summary()
        hist[c] = decimated(run.histories, h)
    where = None
    if perturb:
        from hid.simulation.vrths_perturbed import run_perturbed

        say(share, "perturbed plants")
        where = run_perturbed(out, refs, ctrls, ag, defn, realism,
                              perturbations(defn, perturb, seed), seed,
                              (CaseModel, _with_psi, run_cases_batch), scheduler,
                              lambda done, total: say(share + (1 - share) * done / total,
                                                      "perturbed plants"))
    say(1.0, "done")
    first = ctrls[cases[0]]
    meta = {"ground_motion": gm_name, "scale": scale,
            "transfer_system": ts.name if ts else "servohydraulic",
            "controller": "designed by hid per case" if designs else
            (first.name or first.source),
            "controller_blocks": {str(c): k.to_dict() for c, k in ctrls.items()} if designs
            else first.to_dict(), "perturb": perturb, "seed": seed,
            "rate_hz": 1.0 / h, "duration_s": len(ag) * h, "perturb_where": where,
            "realism": {k: getattr(realism, k) for k in ("converters", "noise", "limits",
                                                          "force_delay", "extra_delay")}}
    return BenchmarkResult(out, meta, hist)


def design_case(defn: dict[str, Any], case: int, n_plants: int = 20, seed: int = 0,
                transfer: TransferSystem | None = None):
    """hid's tracking controller for ``case`` (a TrackingDesign) from its nominal plant
    model, checked against ``n_plants`` perturbed plants (the seeded draws a run with
    ``perturb=n_plants, seed=seed`` uses); ``transfer`` replaces the plant's model."""
    from hid.simulation.vrths_design import design_from_plants

    others = [CaseModel.build(defn, case, p).plant.tf()
              for p in perturbations(defn, n_plants, seed)]
    return design_from_plants(CaseModel.build(defn, case).plant.tf(), others,
                              float(defn["loop"]["rate_hz"]),
                              f"vRTHS case {case} nominal servo-hydraulic plant", transfer)


def _check_arguments(cases: list[int], perturb: int, controller, transfer_system
                     ) -> tuple[TFController | None, TransferSystem | None]:
    """The controller (None: to be designed) and the transfer system, checked."""
    for c in cases:
        if c not in CASES:
            raise SchemaError(f"case {c} is not one of {', '.join(map(str, CASES))}")
    if isinstance(perturb, bool) or not isinstance(perturb, int | np.integer) or perturb < 0:
        raise SchemaError(f"perturb = {perturb!r} must be a whole number >= 0")
    designed = isinstance(controller, str) and controller.lower() == DESIGNED
    ctrl = None if designed else read_controller(controller or SAMPLE_CONTROLLER)
    ts = read_transfer(transfer_system) if transfer_system else None
    if ts is not None and perturb:
        raise SchemaError("perturb applies to the benchmark's servo-hydraulic plant; run a "
                          "transfer-system file without it")
    return ctrl, ts


def _with_psi(run: CaseRun, model: CaseModel, ctrl: TFController, defn: dict[str, Any],
              realism: Realism) -> dict[str, Any]:
    """A run's summary with the partition's tau_cr, PSI and band, and the controlled
    loop's delay margin (0 for a diverged run)."""
    tau = partition_tau_cr(model)
    margin = loop_delay_margin(loop_setup(model, ctrl, defn, realism)) \
        if not run.diverged else 0.0
    p = psi(tau)
    return {**run.summary(), "tau_cr_s": tau, "PSI": p, "sensitivity": sensitivity(p),
            "loop_delay_margin_ms": 1e3 * margin}


def partition_tau_cr(model: CaseModel) -> float:
    """tau_cr (s) of the case's ideal partition (numerical substructure + specimen)."""
    b = np.zeros(model.num.n)
    b[0] = 1.0
    pl = model.plant
    return partition_critical_delay(model.num.M, model.num.C, model.num.K, pl.me, pl.ce,
                                    pl.ke, b)
