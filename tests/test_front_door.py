"""The package root: ``import hid`` offers the verbs and result types, lazily, and the
stages' results plot themselves and go into a report straight from memory."""

import subprocess
import sys
from pathlib import Path

import pytest

import hid

VERBS = ("read", "fit", "design", "simulate", "report", "demo")
TYPES = ("FitResult", "DesignResult", "SimulationResult", "ParameterSet", "Session",
         "Recording", "FRF", "Structure")


def test_import_hid_does_not_import_the_numerical_stack():
    code = ("import sys, hid\n"
            "print(','.join(m for m in ('numpy', 'scipy', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == ""


@pytest.mark.parametrize("name", VERBS + TYPES)
def test_root_names_are_the_library_objects(name):
    import importlib

    module, attr = hid._LAZY.get(name, ("hid.design.design", "design"))
    assert name in hid.__all__ and name in dir(hid)
    obj = getattr(hid, name)
    if name == "design":  # the subpackage, called, is the design function
        assert callable(obj) and obj.design is importlib.import_module(module).design
    else:
        assert obj is getattr(importlib.import_module(module), attr)


def test_unknown_root_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'fitt'"):
        hid.fitt  # noqa: B018


def test_design_called_from_the_root_equals_the_function(params):
    a = hid.design(params, 4028.0)
    b = hid.design.design(params, 4028.0)
    assert a.kp == b.kp and a.kp > 0


@pytest.fixture(scope="module")
def chain():
    """fit -> design -> simulate of the bundled example, all in memory."""
    fit = hid.fit(hid.example_session())
    st = hid.example_structure()
    des = hid.design(fit, structure=st, dt=1e-3, stiffness_error=5)
    run = hid.simulate(fit, design=des, structure=st, run=hid.RunOptions(duration=2.0))
    return fit, des, run


def test_the_stages_chain_in_memory_as_through_files(chain, tmp_path):
    """fit -> design -> simulate from the objects gives what the files give."""
    fit, des, run = chain
    p = fit.write(tmp_path / "p.toml")
    st = hid.example_structure()
    des_f = hid.design(p, structure=st, dt=1e-3, stiffness_error=5)
    assert des_f.kp == pytest.approx(des.kp, rel=1e-9)
    run_f = hid.simulate(p, design=des_f, structure=st, run={"duration": 2.0})
    assert run.stable and run_f.stable
    assert run_f.summary()["tracking"] == pytest.approx(run.summary()["tracking"], rel=1e-9)


def test_a_wrong_params_object_names_the_argument():
    with pytest.raises(hid.HidError, match="params: a int is not a parameter set"):
        hid.design(42, 4028.0)


def test_results_plot_the_report_figures(chain):
    from matplotlib.figure import Figure

    for res in chain:
        figs = res.figures()
        assert figs and all(isinstance(f, Figure) for f in figs.values())
        name = list(figs)[-1]
        fig = res.plot(name)
        # the figure drawn has data in it (an axes with at least one line or collection)
        assert any(ax.lines or ax.collections for ax in fig.axes), name
    with pytest.raises(hid.HidError, match="which: 'nope' is not a figure"):
        chain[0].plot("nope")


def _same(plain, raw) -> bool:
    """``plain`` is ``raw`` in JSON: numpy as Python, NaN/inf as None, tuples as lists."""
    import math

    import numpy as np

    if isinstance(raw, dict):
        return isinstance(plain, dict) and plain.keys() == {str(k) for k in raw} and all(
            _same(plain[str(k)], v) for k, v in raw.items())
    if isinstance(raw, list | tuple | np.ndarray):
        return isinstance(plain, list) and len(plain) == len(raw) and all(
            _same(p, r) for p, r in zip(plain, raw, strict=True))
    if isinstance(raw, float | np.floating) and not math.isfinite(raw):
        return plain is None
    return plain == raw and type(plain) in (bool, int, float, str, type(None))


def test_to_dict_is_the_summary_in_json(chain):
    """The summary, every value as strict JSON has it (the documented choices)."""
    import json

    for res in chain:
        d = res.to_dict()
        assert _same(d, res.summary())
        assert json.loads(json.dumps(d, allow_nan=False)) == d


def test_report_from_results_in_memory(chain, tmp_path):
    out = hid.report(list(chain), tmp_path / "r.html")
    html = out.read_text()
    for title in ("Identification", "Controller design", "Hybrid simulation"):
        assert f">{title}<" in html or title in html
    # every figure of every result is in the page
    n_figs = sum(len(r.figures()) for r in chain)
    assert html.count("<img") >= n_figs
    # the fitted values in the page are the fit's own, and the design's Kp is there
    from hid.reports.format import fmt

    for name in ("m", "k", "Bl"):
        assert f"<td>{fmt(chain[0].params.get(name))}</td>" in html.replace(' class="r"', ""), name
    assert fmt(chain[1].kp) in html


def test_all_lists_every_lazy_name():
    assert set(hid._LAZY) | {"design"} <= set(hid.__all__)


def _transfer(*args, **kw):
    from hid.simulation.simulate_transfer import simulate_transfer

    return simulate_transfer(*args, **kw)


_SERVO = str(Path(hid.__file__).parent / "datasets/benchmarks/vrths/transfer_servohydraulic.toml")


@pytest.mark.parametrize("call, argument", [
    (lambda p: hid.simulate(p, structure=42), "structure"),
    (lambda p: hid.simulate(p, specimen=42), "specimen"),
    (lambda p: hid.design(p, stiffness="a"), "stiffness"),
    (lambda p: hid.design(p, stiffness=1000.0, kp=True), "kp"),
    (lambda p: hid.design(p, structure=42), "structure"),
    (lambda p: hid.read(42), "path"),
    (lambda p: hid.report([42], "r.html"), "inputs"),
    (lambda p: _transfer(42), "transfer_system"),
    (lambda p: _transfer("ideal", scale="a"), "scale"),
    (lambda p: _transfer("ideal", seed=-1), "seed"),
    (lambda p: _transfer(_SERVO, 5), "controller"),
])
def test_a_wrong_type_is_a_hid_error_naming_the_argument(call, argument, tmp_path,
                                                         monkeypatch):
    """From a notebook, an argument of the wrong type is a one-line HidError that names
    the argument, not a TypeError or AttributeError from deep inside."""
    params = hid.example_params()
    monkeypatch.chdir(tmp_path)   # report() would write r.html here (it must not)
    with pytest.raises(hid.HidError) as info:
        call(params)
    assert str(info.value).startswith(argument)
    assert not (tmp_path / "r.html").exists()
