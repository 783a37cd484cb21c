"""The test plan in memory: :class:`TestPlan`, and :func:`simulate_plan` that runs it.

A plan (``hid.plan/1``, :mod:`hid.io.planfile`) is every choice of one rehearsal: the
structure and integrator, the actuator or transfer system, the controller, the
specimen, the excitation, the realism, the limits, the seed and the Monte-Carlo
settings. ``hid simulate PLAN.toml`` runs one; from Python::

    plan = hid.TestPlan.read("rehearsal.toml").set("controller.kp", 900.0)
    run = hid.simulate_plan(plan)          # the SimulationResult; run.write("run.mcap")

The result carries the plan it ran (:meth:`TestPlan.record`: the plan with absolute
paths and the sha256 of every input file), and the run file keeps it, so
:meth:`TestPlan.from_run` rebuilds the plan of a run file and refuses one whose inputs
have changed since. (Not ``hid/simulation/plan.py``, which plans a tracking test's
limits.)
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hid.errors import Fix, SchemaError, SimulationError
from hid.io import planfile
from hid.io.planfile import FIELDS

_LAB = ("realism.lab_noise", "realism.converters", "realism.force_delay")


def _sha256(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@dataclass(frozen=True)
class TestPlan:
    """One rehearsal's every choice: key (``section.key`` of :data:`FIELDS`) -> value.

    Parameters
    ----------
    values : mapping, optional
        Keys to set over the defaults (checked; a relative path is taken from the
        current folder).
    source : str, default "plan"
        Where the plan came from, named in messages (its file).
    """

    __test__ = False   # not a pytest class
    values: Mapping[str, Any] = field(default_factory=dict)
    source: str = "plan"

    def __post_init__(self) -> None:
        if not isinstance(self.values, Mapping):
            raise SchemaError(f"values: a {type(self.values).__name__} is not a mapping of "
                              "plan keys to values ({'controller.kp': 900.0, ...})")
        if not isinstance(self.source, str):
            raise SchemaError(f"source: a {type(self.source).__name__} is not a str (where "
                              "the plan came from, for messages)")
        full = planfile.defaults()
        for key, value in dict(self.values).items():
            full[key] = planfile._resolve(key, planfile.check_value(key, value, key),
                                          Path.cwd())
        object.__setattr__(self, "values", full)

    @classmethod
    def read(cls, path: str | os.PathLike) -> TestPlan:
        """The plan of a ``hid.plan/1`` file (:func:`hid.io.planfile.read_plan`).

        Parameters
        ----------
        path : str or os.PathLike
            The plan file.

        Returns
        -------
        TestPlan
            The plan, its paths absolute.
        """
        return cls(planfile.read_plan(path), str(path))

    @classmethod
    def load(cls, path: str | os.PathLike | None, replay: bool = False) -> TestPlan:
        """The plan ``hid simulate PATH`` starts from.

        Parameters
        ----------
        path : str, os.PathLike or None
            A ``hid.plan/1`` file; a ``hid.params/1`` parameter file (the default plan
            with it as ``actuator.params``); with ``replay``, a run file (MCAP); None
            for the default plan.
        replay : bool, default False
            ``path`` is a run file whose recorded plan is rerun (:meth:`from_run`).

        Returns
        -------
        TestPlan
            The plan.
        """
        from hid.io.tomldoc import load_toml

        if path is None:
            if replay:
                raise SchemaError("replay needs the run file to rerun (a .mcap)")
            return cls()
        p = Path(path)
        if p.suffix.lower() == ".mcap":
            if not replay:
                raise SchemaError(f"{p}: is a run file; to rerun the test it recorded, give ",
                                  Fix("replay", "True", text=""))
            return cls.from_run(p)
        if replay:
            raise SchemaError(f"{p}: replay reruns a run file (a .mcap hid simulate wrote); "
                              "give one")
        schema = load_toml(p, "test plan or parameter file").get("schema")
        if schema == planfile.SCHEMA:
            return cls.read(p)
        if schema == "hid.params/1":
            return cls({"actuator.params": str(p)}, str(p))
        raise SchemaError(f"{p}: schema is {schema!r}; give a test plan ({planfile.SCHEMA}) "
                          "or a parameter file (hid.params/1)")

    def inputs(self) -> list[str]:
        """The files the plan reads (its paths, and its sources that are files).

        Returns
        -------
        list of str
            Absolute paths.
        """
        return [v for k, v in self.values.items() if FIELDS[k].kind in ("path", "source")
                and v is not None and Path(v).is_absolute()]

    def __getitem__(self, key: str) -> Any:
        if key not in FIELDS:
            planfile.check_value(key, None, self.source)   # the unknown-key message
        return self.values[key]

    def set(self, key: str, value: Any) -> TestPlan:
        """A copy with ``key`` set to ``value`` (None: back to its default).

        Parameters
        ----------
        key : str
            A plan key, ``section.key`` (``controller.kp``).
        value : Any
            The value; a relative path is taken from the current folder.

        Returns
        -------
        TestPlan
            The new plan.
        """
        planfile.check_value(key, value, key)
        values = dict(self.values)
        values[key] = FIELDS[key].default if value is None else value
        return TestPlan(values, self.source)

    def write(self, path: str | os.PathLike, force: bool = False) -> Path:
        """Write the plan as ``hid.plan/1`` (:func:`hid.io.planfile.write_plan`).

        Parameters
        ----------
        path : str or os.PathLike
            The plan file to write (paths in its folder are written relative to it).
        force : bool, default False
            Overwrite an existing file.

        Returns
        -------
        Path
            The file written.
        """
        return planfile.write_plan(self.values, path, force)

    def record(self) -> dict[str, Any]:
        """The plan as a run file keeps it: the document (absolute paths) and the
        sha256 of every input file (``{"plan": ..., "inputs": {key: {path, sha256}}}``).

        Returns
        -------
        dict
            JSON-ready.
        """
        inputs = {k: {"path": v, "sha256": _sha256(v)} for k, v in self.values.items()
                  if FIELDS[k].kind in ("path", "source") and v is not None
                  and Path(v).is_absolute() and Path(v).is_file()}
        return {"plan": planfile.to_document(self.values), "inputs": inputs}

    @classmethod
    def from_record(cls, record: Mapping[str, Any], where: str) -> TestPlan:
        """The plan of :meth:`record`, refused when an input file has changed since.

        Parameters
        ----------
        record : mapping
            What :meth:`record` returned (read back from a run file).
        where : str
            The run file, named in messages.

        Returns
        -------
        TestPlan
            The plan that ran.
        """
        if not isinstance(record, Mapping) or "plan" not in record:
            raise SchemaError(f"{where}: holds no test plan (written by an older hid, or "
                              "not by hid simulate); rerun from its command line instead")
        flat = planfile.from_document(record["plan"], where, Path("/"))
        for key, info in dict(record.get("inputs", {})).items():
            p = info.get("path", "")
            if not Path(p).is_file():
                raise SchemaError(f"{where}: the run's {key} {p} is gone; restore it to "
                                  "rerun the test exactly")
            if _sha256(p) != info.get("sha256"):
                raise SchemaError(f"{where}: the run's {key} {p} has changed since the run "
                                  "(its sha256 differs); restore it to rerun the test exactly")
        return cls(flat, where)

    @classmethod
    def from_run(cls, path: str | os.PathLike) -> TestPlan:
        """The plan a run file (``hid simulate``'s MCAP) recorded.

        Parameters
        ----------
        path : str or os.PathLike
            The run file.

        Returns
        -------
        TestPlan
            The plan that ran, its inputs checked unchanged.
        """
        from hid.io.runfile import read_run_plan

        return cls.from_record(read_run_plan(path), str(path))

    def simulate_args(self) -> dict[str, Any]:
        """The keyword arguments of :func:`hid.simulation.simulate.simulate` the plan sets.

        Returns
        -------
        dict
            params, design, structure, ground_motion, gains, actuator, run, noise,
            specimen, transfer, allow_unstable, reference, measured, limits.
        """
        from hid.simulation.options import (
            ActuatorOptions,
            Gains,
            RunOptions,
            SensorNoise,
        )

        v = self.values
        g = {k: v[f"controller.{k}"] for k in ("scheme", "kp", "k_i", "pid_ki", "pid_kd",
                                                "gain_schedule", "dynamic_ff")}
        a = {k: v[f"actuator.{k}"] for k in ("kind", "delay", "u_max", "extrapolation",
                                              "extrapolation_lead")}
        limits = {q: v[f"limits.{q}"] for q in ("current", "voltage", "stroke", "velocity",
                                                "force") if v[f"limits.{q}"] is not None}
        return {"params": v["actuator.params"], "design": v["controller.design"],
                "structure": v["structure.file"],
                "ground_motion": self._ground_motion(),
                "specimen": v["specimen.kind"], "gains": Gains(**g),
                "actuator": ActuatorOptions(**a),
                "run": RunOptions(dt=v["structure.dt"], duration=v["excitation.duration"],
                                  scale=v["excitation.scale"],
                                  integrator=v["structure.integrator"],
                                  alpha=v["structure.alpha"], rho=v["structure.rho"]),
                "noise": SensorNoise(x=v["realism.noise_x"], F=v["realism.noise_f"],
                                     seed=v["seed"]),
                "transfer": self._transfer(), "allow_unstable": v["controller.allow_unstable"],
                **self._tracking_files(), "limits": limits or None}

    def _tracking_files(self) -> dict[str, Any]:
        """``reference`` and ``measured``: a recording file read with the plan's column
        map and sample rate when either is given (else passed on as it is)."""
        v = self.values
        ref, meas = v["excitation.reference"], v["excitation.measured"]
        mapping, fs = v["excitation.map"], v["excitation.fs"]
        if mapping is None and fs is None:
            return {"reference": ref, "measured": meas}
        from hid.simulation.reference import KEYS, displacement_channel, from_file

        ref_file = ref is not None and str(ref).partition(":")[0] not in KEYS
        if not ref_file and meas is None:
            raise SimulationError(f"{self.source}: excitation.map and excitation.fs apply to "
                                  "a reference or measured recording file; give ",
                                  Fix("excitation.measured", "FILE", text=""),
                                  " or leave them out")
        how = {"mapping": None if mapping is None else
               [m.strip() for m in mapping.split(",") if m.strip()], "fs": fs}
        dt = 1e-3 if v["structure.dt"] is None else v["structure.dt"]
        return {"reference": from_file(ref, dt, **how) if ref_file else ref,
                "measured": None if meas is None else
                displacement_channel(meas, command=False, **how)}

    def _ground_motion(self):
        """The ground motion spec; a .csv record read with the plan's unit, sample rate
        and column when one of them is given."""
        v = self.values
        spec = v["excitation.ground_motion"]
        how = {k: v[f"excitation.ground_motion_{k}"] for k in ("unit", "fs", "column")}
        if all(x is None for x in how.values()):
            return spec
        given = [f"excitation.ground_motion_{k}" for k, x in how.items() if x is not None]
        if spec is None or not Path(spec).is_file() or Path(spec).suffix.lower() == ".at2":
            raise SimulationError(f"{self.source}: {', '.join(given)} apply to a .csv "
                                  "record only; give ",
                                  Fix("excitation.ground_motion", "RECORD.csv", text=""),
                                  f" (it is {spec!r}) or leave them out")
        from hid.simulation.excitation import read_record

        return read_record(spec, **how)

    def _transfer(self):
        from hid.simulation.options import TransferOptions

        v = self.values
        if v["transfer.system"] is None and v["transfer.controller"] is None:
            used = [k for k in ("transfer.pad", "transfer.perturb", *_LAB)
                    if v[k] != FIELDS[k].default]
            if used:
                raise SimulationError(f"{self.source}: {', '.join(used)} apply through a "
                                      "transfer system only; give ",
                                      Fix("transfer.system", "FILE", text=""),
                                      " or leave them out")
            return None
        return TransferOptions(v["transfer.system"], v["transfer.controller"],
                               pad=v["transfer.pad"], noise=v["realism.lab_noise"],
                               converters=v["realism.converters"],
                               force_delay=v["realism.force_delay"],
                               perturb=v["transfer.perturb"],
                               scheduler=v["monte_carlo.scheduler"])

    def check(self) -> None:
        """Raise :class:`~hid.errors.SimulationError` on keys that do not go together."""
        from hid.limits import MAX_DELAY_STEPS

        v = self.values
        if v["excitation.reference"] is not None:
            if v["excitation.ground_motion"] != FIELDS["excitation.ground_motion"].default:
                raise SimulationError(f"{self.source}: ", Fix("excitation.reference", text=""),
                                      " runs a tracking test (the actuator alone): it takes "
                                      "no ", Fix("excitation.ground_motion", text=""),
                                      "; give one or the other")
            if v["monte_carlo.draws"] is not None:
                raise SimulationError(f"{self.source}: ", Fix("monte_carlo.draws", text=""),
                                      " rehearses the hybrid test; leave out ",
                                      Fix("excitation.reference", text=""),
                                      " (a tracking test is run once)")
        step = 1e-3 if v["structure.dt"] is None else v["structure.dt"]
        delay = v["actuator.delay"]
        if delay is not None and delay > MAX_DELAY_STEPS * step:
            raise SimulationError(f"{self.source}: ", Fix("actuator.delay", text=""),
                                  f" = {delay:g}: {delay / step:.3g} steps of ",
                                  Fix("structure.dt", text=""), f" = {step:g}; an actuator "
                                  f"loop delay is at most {MAX_DELAY_STEPS} steps "
                                  f"({MAX_DELAY_STEPS * step:g} s here); check the unit "
                                  "(seconds)")


def simulate_plan(plan: TestPlan | str | os.PathLike, *,
                  on_warning: Callable[[str], None] | None = None,
                  progress: Callable[[float], None] | None = None,
                  draw_progress: Callable[[int, int], None] | None = None):
    """Run a test plan: :func:`~hid.simulation.simulate.simulate` with its arguments (and,
    with ``monte_carlo.draws``, :func:`~hid.simulation.monte_carlo.simulate_monte_carlo`).

    Parameters
    ----------
    plan : TestPlan, str or os.PathLike
        The plan, or its ``hid.plan/1`` file.
    on_warning : callable, optional
        ``on_warning(msg)`` with each warning as it arises.
    progress : callable, optional
        ``progress(fraction)`` as the single run advances.
    draw_progress : callable, optional
        ``draw_progress(done, total)`` after each chunk of Monte-Carlo draws.

    Returns
    -------
    SimulationResult, SimulationMonteCarlo or CurrentTrackingResult
        The run (with ``monte_carlo.draws``: the Monte-Carlo result, whose ``nominal``
        is the run); the run's ``plan`` attribute holds :meth:`TestPlan.record`. With
        ``controller.amplifier = "current"``: the current-mode tracking run of
        :mod:`hid.simulation.current_mode_plan` (no run file: it has no ``write``).
    """
    from hid.limits import raised

    if not isinstance(plan, TestPlan):
        plan = TestPlan.read(plan)
    plan.check()
    if plan.values["controller.amplifier"] == "current":
        from hid.simulation.current_mode_plan import simulate_current_mode

        return simulate_current_mode(plan.values, plan._tracking_files()["reference"],
                                     plan.source, on_warning)
    args = plan.simulate_args()
    v = plan.values
    record = plan.record()
    with raised(v["limits.max_samples"], v["limits.max_steps"]):
        if v["monte_carlo.draws"] is None:
            res = _simulate()(**args, on_warning=on_warning, progress=progress)
            out = res
        else:
            from hid.simulation.monte_carlo import simulate_monte_carlo

            for key in ("reference", "measured"):
                args.pop(key)
            params = args.pop("params")
            out = simulate_monte_carlo(params, v["monte_carlo.draws"], v["seed"],
                                       v["monte_carlo.scheduler"], draw_progress,
                                       on_warning=on_warning, **args)
            res = out.nominal
            res.monte_carlo = out.monte_carlo_summary()   # written into the run file
    res.plan = record
    return out


def _simulate():
    from hid.simulation.simulate import simulate

    return simulate


__all__ = ["TestPlan", "simulate_plan"]
