"""Wrong-typed arguments to every public function and constructor (issue 25, item 1).

Each argument in turn gets values that are wrong for (nearly) every argument of hid (a
bare object, bytes, a list of text, a dict of objects, NaN, a made-up name); the call
either accepts it (free text: a unit, a label) or raises a :class:`~hid.errors.HidError`
in one line, and nothing else: no TypeError, AttributeError or ValueError from deep
inside. Callbacks and
switches (``progress``, ``on_warning``, ``force``...) take anything truthy and are left
out.
"""

from __future__ import annotations

import inspect
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import hid
from hid.errors import HidError

VRTHS = Path(hid.__file__).resolve().parent / "datasets" / "benchmarks" / "vrths"
#: values that are wrong for every argument hid takes
BAD = [object(), b"x", ["a", "b"], {"x": object()}, math.nan, -math.inf, "no-such-thing"]
#: arguments that take any value (callbacks, switches)
ANYTHING = {"progress", "on_warning", "force", "resample", "strict", "loo", "extended_coil",
            "allow_unstable", "compare_numerical", "fast", "converters", "noise",
            "force_delay", "suspension_in_spring", "creep", "fit_delays", "metadata",
            "problems", "note", "source", "name", "correlation_names", "sensors",
            "provenance", "diagnostics", "identifiability", "correlation", "mapping"}


def _design_function():
    import importlib

    return importlib.import_module("hid.design.design").design


@pytest.fixture(scope="module")
def valid():
    """One valid call of each public callable (the base the bad values replace)."""
    ses = hid.example_session()
    ch = ses.recordings[0].channels[0]
    ps = hid.example_params()
    pfile = str(Path(hid.__file__).parent / "datasets" / "examples" / "example_params.toml")
    return {
        hid.Recording: dict(name="r", fs=1000.0, channels=[ch]),
        hid.Channel: dict(name="c", role="current", data=np.zeros(5), unit="A",
                          original_unit="A"),
        hid.FRF: dict(freq_hz=np.arange(1.0, 5.0), response=np.ones(4), input="current",
                      output="displacement"),
        hid.Parameter: dict(name="m", value=1.0, unit="kg"),
        hid.ParameterSet: dict(actuator="electromagnetic"),
        hid.Structure: dict(M=np.eye(2), C=np.eye(2), K=np.eye(2)),
        hid.Gains: dict(), hid.RunOptions: dict(), hid.ActuatorOptions: dict(),
        hid.SensorNoise: dict(),
        hid.read: dict(path=str(hid.datasets.example_session_path())),
        hid.read_params: dict(path=hid.datasets.example_params_path()),
        hid.read_structure: dict(path=hid.datasets.example_structure_path()),
        hid.read_design: dict(path="design.toml"),
        hid.write_params: dict(ps=ps, path="never-written.toml"),
        hid.report: dict(inputs=[hid.datasets.example_params_path()], output="never.html"),
        hid.integrator_properties: dict(zeta=0.0),
        hid.fit: dict(data=ses, max_nfev=5, n_starts=1),
        hid.design: dict(params=ps, stiffness=4028.0),
        hid.simulate: dict(params=ps, run={"duration": 0.02}),
        hid.EMActuator: dict(m=2.275, c_m=5.0, K_d=6.0, k=210.0, Bl=26.31, L=0.08, R=3.58),
        hid.TransferOptions: dict(system=VRTHS / "transfer_servohydraulic.toml",
                                  controller=VRTHS / "sample_controller.toml"),
        hid.Session: dict(recordings=[]),
        hid.design_monte_carlo: dict(params=_uncertain(ps), n=4, stiffness=4028.0),
        hid.simulate_monte_carlo: dict(params=_uncertain(ps), n=2, run={"duration": 0.02}),
        hid.TestPlan: dict(values={"actuator.params": pfile,
                                   "excitation.duration": 0.02}),
        hid.simulate_plan: dict(plan=hid.TestPlan({"actuator.params": pfile,
                                                   "excitation.duration": 0.02})),
    }


def _uncertain(ps):
    """The example parameters with a 5 % std on R (a distribution to draw from)."""
    import copy
    from dataclasses import replace

    ps = copy.deepcopy(ps)
    ps.parameters["R"] = replace(ps.parameters["R"], std=0.05 * ps["R"])
    return ps


def _cases():
    names = ["Recording", "Channel", "FRF", "Parameter", "ParameterSet", "Structure", "Gains",
             "RunOptions", "ActuatorOptions", "SensorNoise", "read", "read_params",
             "read_structure", "read_design", "write_params", "report",
             "integrator_properties", "fit", "design", "simulate", "TransferOptions",
             "Session", "design_monte_carlo", "simulate_monte_carlo", "EMActuator",
             "TestPlan", "simulate_plan"]
    for name in names:
        target = getattr(hid, name)
        if name == "design":   # the callable module: its signature is the function's
            target = _design_function()
        sig = inspect.signature(target)
        for arg, par in sig.parameters.items():
            if arg not in ANYTHING and par.kind not in (par.VAR_POSITIONAL, par.VAR_KEYWORD):
                yield name, arg


@pytest.mark.parametrize("name,arg", list(_cases()))
def test_wrong_types_raise_hid_errors_only(valid, tmp_path, monkeypatch, name, arg):
    monkeypatch.chdir(tmp_path)   # nothing a call might write lands in the repository
    target = getattr(hid, name)
    base = valid[target]
    if name == "design":
        target = _design_function()
    for bad in BAD:
        kwargs = {**base, arg: bad}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                target(**kwargs)   # accepted (a unit "no-such-thing" is just text)...
            except HidError as exc:   # ...or refused in one line; nothing else
                assert "\n" not in str(exc), str(exc)


@pytest.mark.parametrize("call,words", [
    (lambda: hid.Recording(name="r", fs="fast", channels=[]), "fs = 'fast'"),
    (lambda: hid.Channel("c", "current", ["a", "b"], "A", "A"), "data = ['a', 'b']"),
    (lambda: hid.report("p.toml", 42), "output = 42"),
    (lambda: hid.Structure(np.eye(2) * 1e-300, np.eye(2), np.eye(2)), "mass"),
    (lambda: hid.Structure(np.eye(2), np.eye(2), np.zeros((2, 2))), "every stiffness is zero"),
    (lambda: hid.demo(42), "out_dir"),
    (lambda: hid.EMActuator(m="x", c_m=5.0, K_d=6.0, k=210.0, Bl=26.31, L=0.08, R=3.58),
     "m = 'x'"),
])
def test_the_issue_repros_name_the_argument(call, words):
    with pytest.raises(HidError, match=words.replace("(", r"\(").replace("[", r"\[")):
        call()


def test_a_channel_of_text_never_reaches_the_fit():
    """The issue's repro: ``Channel(..., data=['a', 'b'])`` then ``fit`` was a ValueError
    from inside; now the constructor refuses it, naming the channel and the argument."""
    with pytest.raises(hid.DataFormatError, match="channel 'x': data"):
        hid.Channel("x", "current", ["a", "b"], "A", "A")


def test_result_types_check_their_fields():
    """The result types (built by hand, or changed with dataclasses.replace) refuse a field
    of the wrong kind in one line naming the class and the field."""
    import dataclasses

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results = [hid.simulate(hid.example_params(), run={"duration": 0.02}),
                   hid.design(hid.example_params(), stiffness=4028.0)]
    for res in results:
        checked = 0
        for f in dataclasses.fields(res):
            ann = str(f.type)
            if not any(k in ann for k in ("float", "bool", "str", "ndarray", "list", "dict")):
                continue
            with pytest.raises(HidError, match=f"{type(res).__name__}: {f.name} = "):
                dataclasses.replace(res, **{f.name: object()})
            checked += 1
        assert checked >= 5, type(res).__name__
