"""Notebook manners (issue 21 item 4): results show themselves in a few lines, an HTML
table and a text report; their dictionaries are strict JSON; parameters are floats with
std, unit and confidence intervals; the command line's unit texts and in-memory arrays
work from Python; the package root shows real signatures and only its public names;
every curve of a fit has its own figure.

Truths: json round trips (``allow_nan=False``), scipy.stats.norm quantiles, the
implementing functions' ``inspect.signature``, an impedance generator written here from
the textbook equivalent circuit, a hand-written MATLAB file.
"""

from __future__ import annotations

import importlib
import inspect
import json
import math
import pickle
import re
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy import io as sio
from scipy import stats

import hid
from hid.data.recording import FRF
from hid.models.params import thesis_parameters
from hid.models.structure import LB_PER_IN, LB_S2_PER_IN, LB_S_PER_IN, chain

#: a repr is "a few lines"
REPR_LINES = 12
#: the woofer of the impedance tests (textbook equivalent circuit, written here)
RE, LE, BL, MMS, FS, QMS = 5.7, 0.35e-3, 7.0, 15e-3, 45.0, 5.0
MASSES = (("free", 0.0), ("m8g", 8e-3), ("m16g", 16e-3))
#: 103.869 cm^2 in m^2, by hand
SD_M2 = 103.869e-4


def impedances(rel=0.003, seed=1):
    """Z = Re + jw Le + Bl^2 / (Rms + jw (Mms + ma) + Kms / jw), free and two masses."""
    rng = np.random.default_rng(seed)
    f = np.geomspace(10, 2000, 200)
    w = 2 * np.pi * f
    kms = MMS * (2 * np.pi * FS) ** 2
    rms = math.sqrt(kms * MMS) / QMS
    out = []
    for name, ma in MASSES:
        z = RE + 1j * w * LE + BL ** 2 / (rms + 1j * w * (MMS + ma) + kms / (1j * w))
        z = z * (1 + rel * (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f)))
                 / math.sqrt(2))
        out.append(FRF(f, z, "current", "voltage", "voltage", name=name,
                       metadata={"added_mass": ma}))
    return out


def _uncertain(name, rel):
    ps = thesis_parameters()
    ps.parameters[name] = replace(ps.parameters[name], std=rel * ps[name])
    return ps


def _no_delays():
    ps = thesis_parameters()
    for n in [n for n in ps.parameters if n.startswith("tau_")]:
        del ps.parameters[n]
    return ps


def _make(kind):
    ps = thesis_parameters()
    if kind == "fit":
        return hid.fit(hid.example_session())
    if kind == "fit-impedance":
        return hid.fit(impedances(), sd="103.869 cm^2")
    if kind == "design":
        return hid.design(ps, 4028.0)
    if kind == "simulation":   # no I-modification: UNSTABLE, and it must say so
        return hid.simulate(ps, design=hid.design(ps, 4028.0), run={"duration": 1.0})
    if kind == "transfer":
        return hid.simulate(transfer="ideal", structure=hid.example_structure(),
                            ground_motion="sine:f=3,a=0.5,T=1")
    if kind == "tracking":
        return hid.simulate(_no_delays(), design={"kp": 1000.0, "scheme": "none",
                                                  "stiffness": 4028.0},
                            reference="sine:a=0.001,f=2,T=1")
    if kind == "simulation-monte-carlo":
        return hid.simulate_monte_carlo(
            _uncertain("m", 0.04), 4, seed=5, scheduler="synchronous", chunk=4,
            structure="hid/datasets/examples/structure.toml", allow_unstable=True,
            gains={"kp": 1840.0, "k_i": 4028.0, "scheme": "ff_if"}, run={"duration": 1.0})
    if kind == "design-monte-carlo":
        return hid.design_monte_carlo(_uncertain("R", 0.05), 50, seed=3, stiffness=4028.0,
                                      scheme="none", kp=1000.0, scheduler="synchronous")
    if kind == "bounds":
        from hid.simulation.sampled_bounds import kp_bounds_table

        st = chain([0.005 * LB_S2_PER_IN] * 3, [6.7 * LB_PER_IN] * 3, [0.1 * LB_S_PER_IN] * 3)
        return kp_bounds_table(ps, st, ("none",), dt=1e-3, delay=0.0)
    if kind == "vrths":
        from hid.simulation.vrths import run_benchmark

        return run_benchmark(1)
    if kind in ("synth", "ingest", "info"):   # the data commands' results
        import tempfile

        from hid.datasets.info import info
        from hid.datasets.ingest import ingest
        from hid.datasets.synth import synth

        d = Path(tempfile.mkdtemp(prefix="hid-notebook-"))
        made = _CACHE.get("synth") or synth(EXAMPLE_PARAMS, d / "s.mcap",
                                            csv_dir=d / "csv")
        if kind == "synth":
            return made
        if kind == "ingest":
            return ingest(made.csv_files[:2], d / "i.mcap")
        return info(made.csv_files[:2])
    if kind == "decay":
        return _cached("fit").decays
    if kind == "params":
        return _cached("fit").params
    raise KeyError(kind)


_CACHE: dict[str, object] = {}
EXAMPLE_PARAMS = Path(hid.__file__).parent / "datasets" / "examples" / "example_params.toml"
KINDS = ("fit", "fit-impedance", "design", "simulation", "transfer", "tracking",
         "simulation-monte-carlo", "design-monte-carlo", "bounds", "vrths", "decay",
         "params", "synth", "ingest", "info")


def _cached(kind):
    if kind not in _CACHE:
        _CACHE[kind] = _make(kind)
    return _CACHE[kind]


# -- to_dict is strict JSON -------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_to_dict_is_strict_json(kind):
    d = _cached(kind).to_dict()
    text = json.dumps(d, allow_nan=False)       # raises on numpy values, NaN or inf
    assert json.loads(text) == d


def test_the_json_choices_on_numpy_values():
    """numpy bool/int/float/array, NaN, inf and complex, as the module doc says."""
    from hid.simulation.vrths_result import BenchmarkResult

    res = BenchmarkResult(cases=[{"case": 1, "nominal": {
        "stable": np.True_, "J": {"J1": np.float64(np.nan), "J2": np.float32(2.5)},
        "spectral_radius": np.inf, "n": np.int64(3), "pole": np.complex128(1 - 2j),
        "peaks": np.array([1.0, 2.0]), "pair": (1, 2)}}], meta={"seed": np.int32(7)})
    d = res.to_dict(histories=False)
    nom = d["cases"][0]["nominal"]
    assert nom["stable"] is True and type(nom["n"]) is int and d["seed"] == 7
    assert nom["J"] == {"J1": None, "J2": 2.5} and nom["spectral_radius"] is None
    assert nom["pole"] == {"re": 1.0, "im": -2.0}
    assert nom["peaks"] == [1.0, 2.0] and nom["pair"] == [1, 2]
    assert json.loads(json.dumps(d, allow_nan=False)) == d


# -- repr, _repr_html_, report ----------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_repr_is_a_few_lines_without_arrays(kind):
    res = _cached(kind)
    text = repr(res)
    lines = text.splitlines()
    assert lines[0] == f"{type(res).__name__}:"
    assert len(lines) <= REPR_LINES and all(len(x) < 400 for x in lines), text
    assert "array(" not in text and "\n[" not in text
    # no list of more than a handful of numbers
    assert not re.search(r"\[(?:[-\d.e+]+, ){8,}", text), text


@pytest.mark.parametrize("kind", KINDS)
def test_html_table_is_well_formed_and_holds_the_rows(kind):
    res = _cached(kind)
    page = res._repr_html_()
    root = ET.fromstring(f"<div>{page}</div>")         # well-formed markup
    cells = [["".join(td.itertext()) for td in tr] for tr in root.iter("tr")]
    assert cells[0] == ["field", "value"] and len(cells) > 1
    assert root.find("table/caption").findtext("b") == type(res).__name__


@pytest.mark.parametrize("kind", ["fit", "fit-impedance"])
def test_fit_shows_each_parameter_with_its_std_and_unit(kind):
    """repr, table and report show value ± std unit; the numbers are the parameter's to
    the std's second significant digit."""
    fit = _cached(kind)
    report = fit.report()
    page = fit._repr_html_()
    shown = dict(re.findall(r"^  (\w+) = (.+)$", repr(fit), re.M))
    assert "Bl" in shown
    for name, p in fit.params.parameters.items():
        if p.std is None or p.status != "estimated":
            continue
        line = re.search(rf"^    {re.escape(name)}\s+(\S+) ± (\S+) (.+)$", report, re.M)
        assert line, f"{name} not in the report"
        value, std, unit = float(line[1]), float(line[2]), line[3]
        assert unit == p.unit
        assert abs(value - p.value) <= 0.06 * p.std + 1e-12 * abs(p.value), name
        assert abs(std - p.std) <= 0.06 * p.std, name
        assert f"{line[1]} ± {line[2]} {unit}" in page
        if name in shown:
            assert shown[name] == f"{line[1]} ± {line[2]} {unit}"


def test_unstable_results_say_so_first():
    run = _cached("simulation")
    assert not run.stable
    assert repr(run).splitlines()[1].startswith("  ! UNSTABLE")
    assert "UNSTABLE" in run._repr_html_().split("<table>")[0]
    assert "! UNSTABLE" in run.report().splitlines()[1]


def test_report_sections_cover_the_dictionary():
    des = _cached("design")
    text = des.report()
    d = des.to_dict()
    for key, v in d.items():
        if isinstance(v, dict) and v:
            assert f"[[{key}]]" in text, key
    assert re.search(r"^    kp\s+[\d.]+ V/m$", text, re.M)


# -- parameters are values with std, unit, ci -------------------------------------------
def test_a_parameter_is_a_float_with_std_unit_and_ci():
    fit = _cached("fit")
    bl = fit.params["Bl"]
    p = fit.params.parameters["Bl"]
    assert isinstance(bl, float) and bl == p.value and bl.value == p.value
    assert bl.std == p.std and bl.unit == "N/A" and bl.name == "Bl"
    for level in (0.5, 0.9, 0.95, 0.99):
        z = stats.norm.ppf(0.5 + level / 2)
        lo, hi = bl.ci(level)
        assert lo == pytest.approx(p.value - z * p.std, rel=1e-12)
        assert hi == pytest.approx(p.value + z * p.std, rel=1e-12)
    assert p.ci(0.95) == bl.ci(0.95)
    assert fit.params.get("Bl").ci() == bl.ci()


def test_existing_float_uses_keep_working():
    fit = _cached("fit")
    bl, m = fit.params["Bl"], fit.params["m"]
    x, y = fit.params.parameters["Bl"].value, fit.params.parameters["m"].value
    assert bl * 2 == x * 2 and type(bl * 2) is float and bl / m == x / y
    assert np.asarray([bl, m]).dtype == np.float64 and math.sqrt(bl) == math.sqrt(x)
    assert f"{bl}" == repr(x) and str(bl) == str(x) and f"{bl:.3g}" == f"{x:.3g}"
    assert json.dumps({"Bl": bl}) == json.dumps({"Bl": x})
    back = pickle.loads(pickle.dumps(bl))
    assert back == bl and back.std == bl.std and back.unit == bl.unit


def test_thiele_small_values_have_ci_too():
    ts = _cached("fit-impedance").thiele_small
    z = stats.norm.ppf(0.975)
    for name in ("fs", "Qts", "Vas"):
        p = ts[name]
        assert p.ci(0.95) == pytest.approx((p.value - z * p.std, p.value + z * p.std),
                                           rel=1e-12)


def test_ci_without_std_and_bad_level():
    v = hid.ParameterValue(3.0, None, "ohm", "R", "known")
    assert v.ci() is None and repr(v) == "R = 3 ohm (known)"
    with pytest.raises(hid.HidError, match="^level = 1.5"):
        hid.ParameterValue(1.0, 0.1).ci(1.5)


# -- the command line's units and in-memory arrays from Python --------------------------
def test_fit_takes_the_cone_area_as_the_cli_writes_it():
    text = _cached("fit-impedance")
    number = hid.fit(impedances(), sd=SD_M2)
    vas_t, vas_n = text.thiele_small["Vas"], number.thiele_small["Vas"]
    assert vas_t.value == pytest.approx(vas_n.value, rel=1e-12)
    assert text.params["Bl"] == pytest.approx(number.params["Bl"], rel=1e-12)


def test_fit_arguments_with_units():
    from hid.identification.fit_args import check_fit_args

    known, sd, mapping = check_fit_args(
        {"m": "8.017 g", "tau_xs_v": "2 ms", "R": "3.58"}, None, None, None, None, 3, 400,
        "1 in^2", ["x=displacement:mm", "fs=1000"])
    assert known == {"m": pytest.approx(8.017e-3), "tau_xs_v": pytest.approx(2e-3),
                     "R": 3.58}
    assert sd == pytest.approx(0.0254 ** 2, rel=1e-12)
    assert mapping == {"channels": {"x": ("displacement", "mm")}, "fs": 1000.0}
    with pytest.raises(hid.SchemaError, match=r"^sd = '3 furlong': unit 'furlong'"):
        hid.fit(["no-such-file.csv"], sd="3 furlong")
    with pytest.raises(hid.SchemaError, match=r"^known\['R'\] = '3 ohm'"):
        hid.fit(["no-such-file.csv"], known={"R": "3 ohm"})


@pytest.fixture()
def mat_file(tmp_path):
    p = tmp_path / "rig.mat"
    t = np.arange(2000) / 1000.0
    sio.savemat(p, {"t": t, "x": 3.0 * np.sin(2 * np.pi * 5 * t),
                    "u": np.cos(2 * np.pi * 5 * t)})
    return p


def test_read_mat_takes_the_cli_map_texts(mat_file):
    a = hid.read(mat_file, mapping=["x=displacement:mm", "u=stimulus:V", "time=t"])
    b = hid.read(mat_file, mapping={"channels": {"x": ("displacement", "mm"),
                                                 "u": "stimulus:V"}, "time": "t"})
    raw = sio.loadmat(mat_file)
    for s in (a, b):
        rec = s.recordings[0]
        assert rec.fs == pytest.approx(1000.0)
        x = next(c for c in rec.channels if c.name == "x")
        np.testing.assert_allclose(x.data, raw["x"].ravel() * 1e-3, rtol=1e-12)


@pytest.mark.parametrize("mapping", [[1, 2], 42, 3.5, {"channels": 3},
                                     {"channels": {"x": 5}}, {"channels": {"x": ("a",)}}])
def test_read_mat_wrong_mapping_is_one_line_naming_it(mat_file, mapping):
    with pytest.raises(hid.HidError) as info:
        hid.read(mat_file, mapping=mapping)
    msg = str(info.value)
    assert msg.startswith("mapping") and "\n" not in msg


def test_ground_motion_as_an_array_with_its_step():
    ps = thesis_parameters()
    des = hid.design(ps, 4028.0)
    gm = hid.el_centro()
    kw = dict(design=des, run={"duration": 2.0})
    ref = hid.simulate(ps, ground_motion=gm, **kw)
    arr = hid.simulate(ps, ground_motion=(gm.accel, gm.dt), **kw)
    in_g = hid.simulate(ps, ground_motion=(gm.accel / 9.80665, gm.dt, "g"), **kw)
    table = hid.simulate(ps, ground_motion=np.column_stack([gm.time, gm.accel]), **kw)
    for res in (arr, in_g, table):
        np.testing.assert_allclose(res.histories["x"], ref.histories["x"], rtol=1e-9,
                                   atol=1e-15)
    for bad in (gm.accel, (gm.accel, -1.0), (gm.accel, 0.02, "furlong"), object()):
        with pytest.raises(hid.HidError) as info:
            hid.simulate(ps, ground_motion=bad, **kw)
        assert str(info.value).startswith("ground_motion")


def test_tracking_reference_as_an_array():
    """The sine spec and its samples written here (r = a sin 2 pi f t) give the same run."""
    ps, des = _no_delays(), {"kp": 1000.0, "scheme": "none", "stiffness": 4028.0}
    ref = hid.simulate(ps, design=des, reference="sine:a=0.001,f=2,T=1")
    t = np.arange(1001) * 1e-3
    arr = hid.simulate(ps, design=des, reference=(0.001 * np.sin(2 * np.pi * 2 * t), 1e-3))
    mm = hid.simulate(ps, design=des, reference=(np.sin(2 * np.pi * 2 * t), 1e-3, "mm"))
    for res in (arr, mm):
        np.testing.assert_allclose(res.histories["x"], ref.histories["x"], rtol=1e-12,
                                   atol=1e-18)
    with pytest.raises(hid.HidError, match="^reference: an array of 5 samples needs"):
        hid.simulate(ps, design=des, reference=np.zeros(5))


def test_vrths_ground_motion_as_an_array():
    from hid.simulation.vrths import run_benchmark

    gm = hid.el_centro()
    ref = run_benchmark(1).to_dict(histories=False)["cases"][0]["nominal"]["J"]
    arr = run_benchmark(1, ground_motion=(gm.accel, gm.dt))
    assert arr.to_dict(histories=False)["cases"][0]["nominal"]["J"] == ref


# -- the package root -------------------------------------------------------------------
def _implementation(name):
    if name == "design":
        return importlib.import_module("hid.design.design").design
    module, attr = hid._LAZY[name]
    return getattr(importlib.import_module(module), attr)


CALLABLES = [n for n in hid.__all__ if n in hid._LAZY or n == "design"]


@pytest.mark.parametrize("name", CALLABLES)
def test_root_names_have_the_real_signature_and_docstring(name):
    obj, impl = getattr(hid, name), _implementation(name)
    if inspect.isclass(impl):
        assert obj is impl
        return
    assert inspect.signature(obj) == inspect.signature(impl)
    doc = inspect.getdoc(obj)
    assert doc.startswith(inspect.getdoc(impl)) and doc != inspect.getdoc(hid)


def test_dir_lists_only_the_public_api():
    names = dir(hid)
    assert names == sorted(set(hid.__all__) | set(hid._SUBPACKAGES))
    for private in ("importlib", "TYPE_CHECKING", "annotations", "Any", "_LAZY"):
        assert private not in names
    assert all(hasattr(hid, n) for n in names)


def test_design_is_still_a_package_and_callable():
    assert hid.design.gain_limits.__name__ == "hid.design.gain_limits"
    ps = thesis_parameters()
    assert hid.design(ps, 4028.0).kp == hid.design.design(ps, 4028.0).kp


# -- figure names -----------------------------------------------------------------------
def test_every_impedance_curve_has_its_own_figure():
    fit = _cached("fit-impedance")
    figs = fit.figures()
    names = [n for n in figs if n.startswith("frf-ui_v")]
    assert names == [f"frf-ui_v-{tag}" for tag, _ in MASSES]
    # each figure draws its own curve: the measured |Z| peaks at that mass's resonance,
    # fs = sqrt(Kms / (Mms + ma)) / 2 pi (the lines are 2.7 % apart, the shifts 25 %)
    kms = MMS * (2 * np.pi * FS) ** 2
    for n, (_, ma) in zip(names, MASSES, strict=True):
        meas = next(line for line in figs[n].axes[0].lines if line.get_label() == "measured")
        f_peak = meas.get_xdata()[np.argmax(meas.get_ydata())]
        assert f_peak == pytest.approx(math.sqrt(kms / (MMS + ma)) / (2 * np.pi), rel=0.03)
    assert fit.plot("frf-ui_v-m8g").axes
    with pytest.raises(hid.HidError, match=r"which: 'frf-ui_v' is 3 figures.*frf-ui_v-free"):
        fit.plot("frf-ui_v")
