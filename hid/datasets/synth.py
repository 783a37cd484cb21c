"""Synthetic lab data: realistic recordings generated from a parameter file.

:func:`synthesize` turns a :class:`~hid.models.params.ParameterSet` and a
:class:`SynthPlan` into a :class:`~hid.data.recording.Session` of runs as a lab
records them: current-off free decays from an initial offset, odd random-phase
multisines (several periods, for period-synchronous averaging), band-limited random
noise and logarithmic sweeps, in current and voltage mode, plus electrical impedance
FRFs with and without an added mass.

Physics: the state space of :class:`~hid.models.electromagnetic.EMActuator` (inputs
stimulus and interface force). Linear runs are exact in continuous time: multisines
are the analytic periodic steady state (per-line ``C (jwI - A)^-1 B + D`` and an inverse
FFT); other runs use a first-order hold between samples with matrix-exponential
transitions (:mod:`hid.datasets.synth_sim`). Optional rubber-band stiffening
``k3 x^3`` and Coulomb friction ``F_c tanh(x'/v_s)`` enter as an interface force and
are integrated on fine substeps (exponential integrator, exact linear part).

Delays are channel delays: the amplifier delays the coil input by ``d_a = tau_is``,
the LVDT conditioner delays the displacement by ``d_x = tau_xs - tau_is`` more, and the
current monitor adds ``d_i = 0`` (per mode, from the parameter set's ``tau_*``). The
stimulus channel is the command itself. A parameter set whose ``tau_xi_v`` differs from
``d_x - d_i`` gets a warning in the session metadata.

Sensor noise is white Gaussian with lab-like levels (:class:`NoiseLevels`); the LVDT is
read in the parameter set's displacement sensor unit (inches by default,
``original_unit = "in"``) and quantised to its resolution.
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hid.data.recording import FRF, Channel, Recording, Session
from hid.datasets.multisine import Multisine, band_noise, log_sweep, odd_multisine
from hid.datasets.synth_sim import freq_response, simulate_foh, simulate_nonlinear
from hid.display import Display
from hid.errors import SchemaError
from hid.models.electromagnetic import EMActuator
from hid.models.nonlinear import CoulombFriction
from hid.models.params import ParameterSet
from hid.units import INCH

#: two delays closer than this are "equal" for the consistency warning (s)
DELAY_TOL = 1e-7
#: Coulomb friction is smoothed as F_c tanh(v / v_s) with this v_s (m/s): 0.1 mm/s is far
#: below the run velocities (tens of mm/s) but keeps the ODE solvable at speed reversals
COULOMB_VS = 1e-4
STATE_OUT = {"displacement": 0, "velocity": 1, "acceleration": 2, "current": 3}


@dataclass
class NoiseLevels:
    """White sensor noise (standard deviations, SI) and the LVDT resolution."""

    stimulus: float = 2e-5  # V: read-back of the command (16-bit over +-0.6 V)
    current: float = 5e-4  # A: current monitor (0.5 mA)
    displacement: float = 2e-6  # m: LVDT conditioner noise
    lvdt_lsb: float = 1e-5  # LVDT read-out resolution in its unit (0 = not quantised)


@dataclass
class Run:
    """One lab run. ``level`` is the target displacement RMS (m); decays use ``offset``."""

    name: str
    mode: str  # voltage | current | current-off
    stimulus: str  # decay | multisine | random | sweep
    duration: float = 10.0  # s (multisines: period * n_periods)
    level: float = 1.5e-3  # m RMS of the displacement response
    f_lo: float = 0.25  # Hz
    f_hi: float = 40.0  # Hz
    period: float = 4.0  # s, multisine period
    n_periods: int = 6
    offset: float = 3e-3  # m, decay initial displacement


@dataclass
class ImpedanceRun:
    """An electrical impedance FRF (coil voltage over current, voltage mode)."""

    name: str
    added_mass: float = 0.0  # kg on the moving part
    f_lo: float = 1.0
    f_hi: float = 1000.0
    n_lines: int = 200
    rel_noise: float = 3e-3  # relative standard deviation of each complex line


@dataclass
class SynthPlan:
    """What to synthesise: sample rate, runs, impedance FRFs, noise and nonlinearities."""

    fs: float = 1000.0
    runs: list[Run] = field(default_factory=list)
    impedances: list[ImpedanceRun] = field(default_factory=list)
    noise: NoiseLevels | None = field(default_factory=NoiseLevels)
    cubic_stiffness: float = 0.0  # N/m^3 (rubber-band stiffening k3 x^3)
    coulomb_friction: float = 0.0  # N

    @property
    def nonlinear(self) -> bool:
        return bool(self.cubic_stiffness or self.coulomb_friction)


def default_plan(fs: float = 1000.0) -> SynthPlan:
    """Decays, multisines, random and sweep runs in both modes, and impedance FRFs."""
    runs = [Run("decay_2mm", "current-off", "decay", 8.0, offset=2e-3),
            Run("decay_4mm", "current-off", "decay", 8.0, offset=4e-3),
            Run("decay_-3mm", "current-off", "decay", 8.0, offset=-3e-3),
            Run("multisine_current", "current", "multisine", n_periods=8),
            Run("multisine_voltage", "voltage", "multisine", n_periods=8),
            Run("random_voltage", "voltage", "random", 30.0, f_lo=0.2),
            Run("sweep_current", "current", "sweep", 20.0, level=1.0e-3, f_lo=0.5, f_hi=20.0)]
    imps = [ImpedanceRun("impedance"), ImpedanceRun("impedance_added_mass", 8.017e-3)]
    return SynthPlan(fs, runs, imps)


def channel_delays(ps: ParameterSet, mode: str) -> tuple[float, float]:
    """(d_a, d_x): amplifier delay and LVDT delay of ``mode`` from the path delays."""
    letter = {"voltage": "v", "current": "c"}.get(mode)
    if letter is None:  # current-off: no amplifier in the loop; the LVDT as in voltage mode
        return 0.0, channel_delays(ps, "voltage")[1]
    d = ps.delays
    d_a = d.get(f"is_{letter}", 0.0)
    d_x = d.get(f"xs_{letter}", d_a) - d_a
    if d_a < 0 or d_x < -DELAY_TOL:
        raise SchemaError(f"tau_xs_{letter} = {d.get(f'xs_{letter}')} is smaller than "
                          f"tau_is_{letter} = {d_a}: the LVDT cannot lead the current monitor")
    return d_a, max(d_x, 0.0)


def delay_warnings(ps: ParameterSet) -> list[str]:
    """Inconsistencies between the path delays and one set of channel delays."""
    out = []
    _, dxv = channel_delays(ps, "voltage")
    _, dxc = channel_delays(ps, "current")
    d = ps.delays
    if "xi_v" in d and abs(d["xi_v"] - dxv) > DELAY_TOL:
        out.append(f"tau_xi_v = {d['xi_v']} s differs from d_x - d_i = tau_xs_v - tau_is_v "
                   f"= {dxv} s; the synthetic data use the channel delays")
    if {"xs_c", "xs_v"} <= set(d) and abs(dxv - dxc) > DELAY_TOL:
        out.append(f"the LVDT delay differs between modes ({dxc} s current, {dxv} s "
                   "voltage); each mode uses its own")
    return out


# -- one run --------------------------------------------------------------------------


def _delays(ps: ParameterSet, mode: str) -> dict[str, float]:
    d_a, d_x = channel_delays(ps, mode)
    return {"stimulus": 0.0, "current": d_a, "displacement": d_a + d_x}


def _ss(act: EMActuator, mode: str, roles: list[str]):
    A, B, C, D = act.state_space(mode)
    rows = [STATE_OUT[r] for r in roles]
    return A, B, C[rows], D[rows]


def _multisine(act, ps, run: Run, plan: SynthPlan, rng) -> tuple[dict, dict]:
    ms = odd_multisine(plan.fs, run.period, run.f_lo, run.f_hi, rng)
    roles = ["current", "displacement"]
    A, B, C, D = _ss(act, run.mode, roles)
    delays = _delays(ps, run.mode)
    H = freq_response(A, B[:, 0], C, D[:, 0], ms.freq_hz)
    H *= np.exp(-2j * np.pi * ms.freq_hz[None, :] * np.array([delays[r] for r in roles])[:, None])
    scale = run.level / ms.rms(H[1])
    ms = Multisine(ms.fs, ms.period_samples, ms.bins, ms.amplitudes * scale, ms.phases)
    if plan.nonlinear:
        n = ms.period_samples * (run.n_periods + 2)  # two settling periods, then dropped
        s = np.tile(ms.period(), run.n_periods + 2)
        y = _nonlinear(act, run.mode, s, plan, roles, delays)
        sig = {"stimulus": s, **dict(zip(roles, y, strict=True))}
        sig = {k: v[n - ms.period_samples * run.n_periods:] for k, v in sig.items()}
    else:
        sig = {"stimulus": np.tile(ms.period(), run.n_periods)}
        for r, h in zip(roles, H, strict=True):
            sig[r] = np.tile(ms.period(h), run.n_periods)
    info = {"period_s": ms.period_s, "n_periods": run.n_periods,
            "lines_hz": ms.freq_hz.tolist(), "amplitudes": ms.amplitudes.tolist(),
            "phases_rad": ms.phases.tolist(), "periodic_steady_state": not plan.nonlinear,
            "settling_periods_dropped": 2 if plan.nonlinear else 0}
    return sig, info


def _transient(act, ps, run: Run, plan: SynthPlan, rng) -> tuple[dict, dict]:
    n = int(round(run.duration * plan.fs))
    if run.stimulus == "random":
        s = band_noise(n, plan.fs, run.f_lo, run.f_hi, rng)
    elif run.stimulus == "sweep":
        s = log_sweep(n, plan.fs, run.f_lo, run.f_hi)
    else:
        s = np.zeros(n)
    roles = ["current", "displacement"]
    delays = _delays(ps, run.mode)
    x0 = None
    if run.stimulus == "decay":
        x0 = np.zeros(len(act.state_space(run.mode)[0]))
        x0[0] = run.offset
    A, B, C, D = _ss(act, run.mode, roles)
    lin = simulate_foh(A, B[:, 0], C, D[:, 0], s, 1 / plan.fs, x0,
                       [delays[r] for r in roles])
    if run.stimulus != "decay":
        scale = run.level / np.sqrt(np.mean(lin[1] ** 2))
        s, lin = s * scale, lin * scale
    y = _nonlinear(act, run.mode, s, plan, roles, delays, x0) if plan.nonlinear else lin
    info: dict[str, Any] = {"offset_m": run.offset} if run.stimulus == "decay" else {
        "band_hz": [run.f_lo, run.f_hi], "stimulus_rms": float(np.sqrt(np.mean(s ** 2)))}
    return {"stimulus": s, **dict(zip(roles, y, strict=True))}, info


def _nonlinear(act, mode, s, plan: SynthPlan, roles, delays, x0=None) -> np.ndarray:
    A, B, C, D = _ss(act, mode, roles)
    k3 = plan.cubic_stiffness
    friction = CoulombFriction(plan.coulomb_friction, COULOMB_VS)

    def force(x: float, v: float) -> float:  # interface force the actuator pushes against
        return k3 * x ** 3 + friction.force(x, v)

    return simulate_nonlinear(A, B, C, D, s, 1 / plan.fs, force, x0,
                              [delays[r] for r in roles])


def lvdt_unit(ps: ParameterSet) -> tuple[str, float]:
    """The LVDT's unit and metres per unit from the parameter set (default inches)."""
    sensor = ps.sensors.get("displacement", {})
    return str(sensor.get("unit", "in")), float(sensor.get("m_per_unit", INCH))


def _add_noise(sig: dict[str, np.ndarray], noise: NoiseLevels | None, rng,
               m_per_unit: float) -> None:
    if noise is None:
        return
    for role in sig:
        sig[role] = sig[role] + rng.normal(0.0, getattr(noise, role), len(sig[role]))
    if noise.lvdt_lsb > 0:
        lsb = noise.lvdt_lsb
        sig["displacement"] = np.round(sig["displacement"] / m_per_unit / lsb) * lsb * m_per_unit


def _channels(sig: dict[str, np.ndarray], noise: NoiseLevels | None,
              lvdt: tuple[str, float]) -> list[Channel]:
    units = {"stimulus": ("V", "V"), "current": ("A", "A"), "displacement": ("m", lvdt[0])}
    out = []
    for role in ("stimulus", "current", "displacement"):
        unit, orig = units[role]
        meta: dict[str, Any] = {"noise_std": getattr(noise, role) if noise else 0.0}
        if role == "displacement":
            meta["m_per_unit"] = lvdt[1]
            meta["sensor"] = "LVDT"
        out.append(Channel(role, role, sig[role], unit, orig, meta))
    return out


def synth_run(act: EMActuator, ps: ParameterSet, run: Run, plan: SynthPlan,
              seed: int, index: int) -> Recording:
    """One synthetic recording (reproducible from ``seed`` and the run's ``index``)."""
    if run.mode not in ("voltage", "current", "current-off"):
        raise SchemaError(f"run '{run.name}': mode '{run.mode}' is not voltage, current or "
                          "current-off")
    if (run.stimulus == "decay") != (run.mode == "current-off"):
        raise SchemaError(f"run '{run.name}': decays are current-off runs and current-off "
                          "runs are decays")
    if run.stimulus not in ("decay", "multisine", "random", "sweep"):
        raise SchemaError(f"run '{run.name}': stimulus '{run.stimulus}' is not decay, "
                          "multisine, random or sweep")
    if run.mode == "voltage" and (act.L2 is not None or not act.rational):
        raise SchemaError(f"run '{run.name}': voltage-mode time series need the plain coil "
                          "model; the parameter set has L2/R2 (extended coil), which hid "
                          "models in the frequency domain only (impedance FRFs work)")
    rng = np.random.default_rng([seed, index])
    make = _multisine if run.stimulus == "multisine" else _transient
    sig, info = make(act, ps, run, plan, rng)
    lvdt = lvdt_unit(ps)
    _add_noise(sig, plan.noise, rng, lvdt[1])
    d_a, d_x = channel_delays(ps, run.mode)
    meta = {"synthetic": True, "generator": "hid.datasets.synth", "seed": seed,
            "run": asdict(run), "parameters": ps.values(),
            "channel_delays_s": {"amplifier": d_a, "lvdt": d_x, "current_monitor": 0.0},
            "noise": asdict(plan.noise) if plan.noise else None,
            "cubic_stiffness": plan.cubic_stiffness,
            "coulomb_friction": plan.coulomb_friction, **info}
    rec = Recording(run.name, plan.fs, _channels(sig, plan.noise, lvdt), run.mode, run.stimulus,
                    0.0, meta, source="synthetic")
    meta["run"]["duration"] = rec.duration
    return rec


def synth_impedance(act: EMActuator, imp: ImpedanceRun, seed: int, index: int,
                    noisy: bool = True) -> FRF:
    """Electrical impedance u/i (voltage mode) from the state space, with line noise."""
    a = act.with_specimen(M=imp.added_mass)
    f = np.geomspace(imp.f_lo, imp.f_hi, imp.n_lines)
    if a.L2 is None and a.rational:
        A, B, C, D = a.state_space("voltage")
        h_is = freq_response(A, B[:, 0], C[3:4], D[3:4, 0], f)[0]  # current per stimulus V
        z = a.G_v / h_is
    else:  # the extended coil model exists in the frequency domain only
        z = a.response("ui_v", f, delay=False)
    rel = imp.rel_noise if noisy else 0.0
    rng = np.random.default_rng([seed, 1000 + index])
    noise = rel * np.abs(z) * (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f)))
    meta = {"synthetic": True, "generator": "hid.datasets.synth", "seed": seed,
            "added_mass": imp.added_mass, "rel_noise": rel}
    return FRF(f, z + noise / np.sqrt(2), "current", "voltage", "voltage",
               np.full(len(f), 1.0 / (1.0 + rel ** 2)), (rel * np.abs(z)) ** 2,
               imp.name, meta, "synthetic")


def synthesize(params: ParameterSet, plan: SynthPlan | None = None, seed: int = 0,
               progress=None) -> Session:
    """Synthetic lab session from a parameter set (default plan: :func:`default_plan`)."""
    from hid.version import __version__

    plan = default_plan() if plan is None else plan
    if plan.coulomb_friction < 0:
        raise SchemaError(f"Coulomb friction {plan.coulomb_friction} N must be >= 0")
    act = EMActuator.from_params(params)
    recs = []
    for i, run in enumerate(plan.runs):
        recs.append(synth_run(act, params, run, plan, seed, i))
        if progress:
            progress((i + 1) / max(len(plan.runs), 1))
    frfs = [synth_impedance(act, imp, seed, i, plan.noise is not None)
            for i, imp in enumerate(plan.impedances)]
    meta = {"synthetic": True, "generator": "hid.datasets.synth", "hid_version": __version__,
            "seed": seed, "fs": plan.fs, "parameters": params.summary(),
            "warnings": delay_warnings(params),
            "nonlinear": {"cubic_stiffness": plan.cubic_stiffness,
                          "coulomb_friction": plan.coulomb_friction}}
    return Session(recs, frfs, meta, "synthetic")


@dataclass
class SynthResult(Display):
    """What :func:`synth` wrote."""

    params_path: Path
    output: Path
    csv_files: list[Path]
    session: Session

    def summary(self) -> dict[str, Any]:
        return {"params": str(self.params_path), "output": str(self.output),
                "csv": [str(p) for p in self.csv_files],
                "warnings": self.session.metadata.get("warnings", []),
                "recordings": [{"name": r.name, "mode": r.mode, "stimulus": r.stimulus,
                                "fs": r.fs, "duration_s": r.duration, "channels": r.roles}
                               for r in self.session.recordings],
                "frfs": [{"name": f.name, "path": f.path, "added_mass": f.metadata.get(
                    "added_mass"), "f_range_hz": [float(f.freq_hz[0]), float(f.freq_hz[-1])]}
                         for f in self.session.frfs]}


def synth(params_path: str | os.PathLike, output: str | os.PathLike,
          csv_dir: str | os.PathLike | None = None, seed: int = 0, force: bool = False,
          plan: SynthPlan | None = None, progress=None, fs: float = 1000.0,
          cubic_stiffness: float = 0.0, coulomb_friction: float = 0.0,
          noise: bool = True, compression: str = "none") -> SynthResult:
    """Read a parameter file, synthesise a session and write it as MCAP (and CSV).

    Without ``plan`` the :func:`default_plan` at ``fs`` is used, with the given
    nonlinearities and with (``noise``) or without sensor noise.
    """
    if plan is None:
        if not 0 < fs < float("inf"):
            raise SchemaError(f"sample rate fs = {fs} must be a finite number > 0 (Hz)")
        for name, val in (("cubic_stiffness", cubic_stiffness),
                          ("coulomb_friction", coulomb_friction)):
            if not abs(val) < float("inf") or (name == "coulomb_friction" and val < 0):
                raise SchemaError(f"{name} = {val} must be a finite number"
                                  + (" >= 0 (N)" if name == "coulomb_friction" else ""))
        plan = default_plan(fs)
        plan.cubic_stiffness, plan.coulomb_friction = cubic_stiffness, coulomb_friction
        plan.noise = NoiseLevels() if noise else None
    from hid.io.csv_io import write_session_csv
    from hid.io.fileio import check_not_input, check_writable
    from hid.io.mcap import write_session
    from hid.io.paramfile import read_params
    from hid.limits import check_count

    top = max((r.f_hi for r in plan.runs if r.stimulus != "decay"), default=0.0)
    if not plan.fs > 2 * top:
        raise SchemaError(f"sample rate fs = {plan.fs:g} Hz must exceed twice the highest "
                          f"excitation frequency ({top:g} Hz); for example fs = 1000")
    check_count("samples", plan.fs * sum(r.period * r.n_periods if r.stimulus == "multisine"
                                         else r.duration for r in plan.runs),
                f"the synthetic session at fs = {plan.fs:g} Hz")
    ps = read_params(params_path)
    check_not_input(output, [params_path])
    check_writable(output, force)
    session = synthesize(ps, plan, seed, progress)
    session.metadata["parameter_file"] = str(params_path)
    # CSV first: write_session_csv checks every target before it writes, so an existing
    # CSV stops the run before the MCAP (checked above) is written
    csvs = write_session_csv(session, csv_dir, force) if csv_dir is not None else []
    out = write_session(session, output, force, compression=compression)
    return SynthResult(Path(params_path), out, csvs, session)
