"""simulate's grouped options: typed, frozen, given as objects or dicts, checked with a
message naming the argument; a design result and an option override chain in memory."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

import hid
from hid.errors import HidError, SimulationError
from hid.models.params import thesis_parameters
from hid.models.structure import thesis_structure
from hid.simulation import ActuatorOptions, Gains, RunOptions, SensorNoise, TransferOptions
from hid.simulation.designinput import DesignGains
from hid.simulation.options import as_options
from hid.simulation.simulate import simulate
from hid.simulation.simulate_transfer import simulate_transfer

SINE = "sine:f=1,a=0.5,T=2"
#: two runs of the same loop from the same inputs agree to the last bit
SAME = 0.0


def test_a_dict_gives_the_same_object_and_none_the_defaults():
    assert as_options(Gains, {"kp": 2e4, "pid_ki": 3.0}, "gains") == Gains(kp=2e4, pid_ki=3.0)
    assert as_options(RunOptions, None, "run") == RunOptions()
    g = Gains(k_i=10.0)
    assert as_options(Gains, g, "gains") is g
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.kp = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("argument, value, words", [
    ("gains", {"ki": 1.0}, ["gains: unknown key(s) 'ki'", "scheme, kp, k_i, pid_ki, pid_kd"]),
    ("run", {"integrator_name": "cd"}, ["run: unknown key(s) 'integrator_name'", "dt,"]),
    ("noise", {"noise_x": 1e-6}, ["noise: unknown key(s) 'noise_x'", "x, F, seed"]),
    ("actuator", {"delay": 0.0, "tau": 1}, ["actuator: unknown key(s) 'tau'", "kind"]),
    ("gains", 42, ["gains: a int is not a Gains", "kp"]),
    ("actuator", "ideal", ["actuator: a str is not a ActuatorOptions", "kind"]),
    ("design", 42, ["design: a int is not a design file", "DesignResult"]),
])
def test_an_unknown_key_or_a_wrong_group_names_the_argument(argument, value, words):
    with pytest.raises(SimulationError) as exc:
        simulate(thesis_parameters(), **{argument: value})
    for w in words:
        assert w in str(exc.value)


@pytest.mark.parametrize("make, words", [
    (lambda: Gains(kp=-5.0), "gains.kp = -5.0 must be a number >= 0"),
    (lambda: Gains(k_i=float("nan")), "gains.k_i = nan must be a number >= 0"),
    (lambda: Gains(kp="900"), "gains.kp = '900' must be a number"),
    (lambda: Gains(pid_ki=None), "gains.pid_ki = None must be a number"),
    (lambda: Gains(scheme=3), "gains.scheme = 3 must be a scheme name"),
    (lambda: ActuatorOptions(kind="perfect"), "actuator.kind 'perfect' is not 'model' or 'ideal'"),
    (lambda: ActuatorOptions(u_max=0.0), "actuator.u_max = 0.0 must be > 0 (leave it out"),
    (lambda: ActuatorOptions(extrapolation=-2), "actuator.extrapolation = -2 must be"),
    (lambda: RunOptions(dt=0.0), "run.dt = 0.0 must be > 0"),
    (lambda: RunOptions(duration=-1.0), "run.duration = -1.0 must be a number >= 0"),
    (lambda: RunOptions(scale=float("inf")), "run.scale = inf must be a finite number"),
    (lambda: RunOptions(fast="yes"), "run.fast = 'yes' must be True, False or None"),
    (lambda: SensorNoise(x=-1.0), "noise.x = -1.0 must be a number >= 0"),
    (lambda: SensorNoise(seed=1.5), "noise.seed = 1.5 must be a whole number >= 0"),
    (lambda: TransferOptions("ideal", pad=-1.0), "transfer.pad = -1.0 must be a number >= 0"),
    (lambda: TransferOptions(3), "transfer.system = 3 must be a hid.transfer/1 file"),
    (lambda: TransferOptions(None, "c.toml"), "transfer.controller applies with"),
])
def test_a_bad_value_is_a_hid_error_naming_the_argument(make, words):
    with pytest.raises(SimulationError) as exc:
        make()
    assert isinstance(exc.value, HidError) and words in str(exc.value)


def test_a_bad_value_in_a_dict_is_refused_by_simulate():
    with pytest.raises(SimulationError, match=r"run\.dt = -0\.001 must be > 0"):
        simulate(thesis_parameters(), run={"dt": -1e-3})


def test_a_design_dict_is_typed_and_an_unknown_key_refused():
    assert DesignGains.of({"kp": 925.0, "k_i": 4900.0}) == DesignGains(kp=925.0, k_i=4900.0)
    with pytest.raises(SimulationError, match="design: unknown key.*'ki'.*k_i_bounds"):
        simulate(thesis_parameters(), design={"kp": 925.0, "ki": 1.0})


def test_gains_from_a_design_dict_equal_the_same_gains_given_directly():
    kw = dict(ground_motion=SINE, run=RunOptions(compare_numerical=False))
    a = simulate(thesis_parameters(), design={"kp": 925.0, "k_i": 4900.0}, **kw)
    b = simulate(thesis_parameters(), gains=Gains(kp=925.0, k_i=4900.0), **kw)
    for name, v in a.histories.items():
        assert np.max(np.abs(b.histories[name] - v)) <= SAME, name


def test_pid_gains_and_k_i_reach_the_controller_apart():
    res = simulate(thesis_parameters(), gains=Gains(kp=900.0, k_i=3000.0, pid_ki=2e3,
                                                    pid_kd=5.0),
                   ground_motion=SINE, run=RunOptions(compare_numerical=False))
    c = res.config
    assert (c["kp"], c["k_i"], c["ki"], c["kd"]) == (900.0, 3000.0, 2e3, 5.0)


def test_a_design_result_chains_in_memory_with_a_gain_override():
    p, st = thesis_parameters(), thesis_structure()
    des = hid.design(p, structure=st, dt=1e-3)
    run = hid.simulate(p, design=des, structure=st, gains=hid.Gains(k_i=3000.0),
                       run=hid.RunOptions(duration=1.0))
    # the override wins, the rest is the design's
    assert run.config["k_i"] == 3000.0 and des.recommendation.k_i != 3000.0
    assert run.config["kp"] == des.kp and run.config["scheme"] == des.recommendation.scheme
    assert run.h == 1e-3 and len(run.t) == 1001


def test_the_transfer_path_refuses_the_electromagnetic_options():
    with pytest.raises(SimulationError, match=r"^gains\.kp, noise\.x: option\(s\) of the "
                                              "electromagnetic path"):
        simulate(transfer="ideal", gains={"kp": 1.0}, noise={"x": 1e-6})
    with pytest.raises(SimulationError, match="run.integrator 'newmark'.*rk4 only"):
        simulate(transfer={"system": "ideal"}, run={"integrator": "newmark"})
    with pytest.raises(SimulationError, match="transfer: system is required"):
        simulate(transfer={"pad": 1.0})
    with pytest.raises(SimulationError, match="cannot be combined with transfer"):
        simulate(thesis_parameters(), transfer="ideal")


def test_transfer_options_mirror_simulate_transfer_defaults():
    sig = inspect.signature(simulate_transfer).parameters
    for f in dataclasses.fields(TransferOptions):
        if f.name in ("system", "controller"):
            continue
        assert f.default == sig[f.name].default, f.name
    assert sig["seed"].default == SensorNoise().seed


def test_the_option_classes_are_exported_from_the_root():
    import hid.simulation.options as opts

    for name in ("Gains", "ActuatorOptions", "RunOptions", "SensorNoise", "TransferOptions"):
        assert getattr(hid, name) is getattr(opts, name) and name in hid.__all__
