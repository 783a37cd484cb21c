"""The typed members of DesignResult against independent computations, and the JSON
and design file they feed (which must keep the old keys and values)."""

import hashlib
import json

import numpy as np
import pytest
from scipy import signal

from hid.design import (
    DesignOptions,
    DiscreteKpMax,
    InputFiles,
    LabUnits,
    LimitCurve,
    MassLimit,
    RootLocus,
    design,
)
from hid.design.feedforward import largest_mass
from hid.design.gain_limits import kp_limits
from hid.design.hydraulic import hydraulic_kp_limits
from hid.io.designfile import design_to_dict, read_design, write_design
from hid.io.paramfile import write_params
from hid.models import closed_loop, thesis_actuator, thesis_parameters
from hid.models.hydraulic import HydraulicActuator
from hid.models.params import ParameterSet
from hid.models.specimens import Specimen
from hid.models.structure import thesis_structure

ACT = thesis_actuator()
PS = thesis_parameters()
K, C, M = 1e4, 5.0, 0.2          # specimen of the main case: N/m, N s/m, kg
DT, DELAY = 1e-3, 2e-3
#: poles from two root finders of the same polynomial, relative to the largest pole
POLE_RTOL = 1e-8
#: a limit is checked at this relative distance below (stable) and above (unstable)
EDGE = 1e-3


@pytest.fixture(scope="module")
def res():
    return design(PS, K, dt=DT, delay=DELAY, specimen_mass=M, specimen_damping=C)


def test_limit_curves_are_the_routh_limits_on_the_grid(res):
    for scheme, lim in res.limits_grid.items():
        assert isinstance(lim, LimitCurve)
        assert lim.stiffness is res.stiffness_grid
        gl = kp_limits(ACT, scheme, res.stiffness_grid, C, M)
        np.testing.assert_array_equal(lim.kp_max, gl.kp_max)
        np.testing.assert_array_equal(lim.kp_min, gl.kp_min)
    # and the limit is where the closed loop's poles cross the imaginary axis
    lim = res.limits_grid["ff_if"]
    for i in (0, 100, 200):
        spec = Specimen(float(lim.stiffness[i]), C, M)
        for factor, stable in ((1 - EDGE, True), (1 + EDGE, False)):
            den = closed_loop(ACT, factor * lim.kp_max[i], "ff_if", spec).den
            assert bool(np.max(np.roots(den).real) < 0) is stable


def _ff_if_poly(kp, k_spec):
    """(m s^2 + c s + k)(L s + R) + (M s^2 + C s + K) L s + Bl^2 s + Bl Kp: the ff_if
    loop, the load-cell feedforward cancelling the specimen force's R term."""
    a = ACT
    p = np.polyadd(np.polymul([a.m, a.c, a.k], [a.L, a.R]), np.polymul([M, C, k_spec],
                                                                       [a.L, 0.0]))
    return np.polyadd(p, [a.Bl ** 2, a.Bl * kp])


def _pid_poly(kp, ki, kd):
    """s [(m_t s^2 + c_t s + k_t)(L s + R) + Bl^2 s] + Bl (Kd s^2 + Kp s + Ki)."""
    a = ACT
    plant = np.polyadd(np.polymul([a.m + M, a.c + C, a.k + K], [a.L, a.R]), [a.Bl ** 2, 0.0])
    return np.polyadd(np.polymul(plant, [1.0, 0.0]), a.Bl * np.array([kd, kp, ki]))


def _same_poles(got, want):
    got = got[np.isfinite(got)]
    assert len(got) == len(want)
    scale = np.max(np.abs(want))
    for w in want:
        assert np.min(np.abs(got - w)) < POLE_RTOL * scale, (w, got)


def test_root_loci_are_the_closed_loop_roots(res):
    for name, locus in res.root_loci.items():
        assert isinstance(locus, RootLocus) and isinstance(locus, tuple)
        values, poles = locus                      # unpacking as before
        assert values is locus.values and poles is locus.poles
        assert poles.shape[0] == len(values), name
    kp = res.kp
    for i in (5, 30, 60):
        v, p = res.root_loci["kp"].values[i], res.root_loci["kp"].poles[i]
        _same_poles(p, np.roots(_ff_if_poly(v, K)))
        v, p = res.root_loci["stiffness"].values[i], res.root_loci["stiffness"].poles[i]
        _same_poles(p, np.roots(_ff_if_poly(kp, v)))
        v, p = res.root_loci["ki"].values[i], res.root_loci["ki"].poles[i]
        _same_poles(p, np.roots(_pid_poly(kp, v, 0.0)))
        v, p = res.root_loci["kd"].values[i], res.root_loci["kd"].poles[i]
        _same_poles(p, np.roots(_pid_poly(kp, 0.0, v)))


def test_mass_limit_is_the_largest_stable_mass(res):
    ml = res.mass_limit
    assert isinstance(ml, MassLimit)
    assert ml.at_kp0 == largest_mass(ACT, 0.0, K, C)
    assert ml.at_design_kp == largest_mass(ACT, res.kp, K, C)
    for factor, stable in ((1 - EDGE, True), (1 + EDGE, False)):  # eigenvalues decide
        den = closed_loop(ACT, res.kp, "ff_if", Specimen(K, C, factor * ml.at_design_kp)).den
        assert bool(np.max(np.roots(den).real) < 0) is stable
    # eq 6.20 for a free specimen: M < (mR + cL)(kL + cR + Bl^2) / (L k R) - m
    free = design(PS, 0.0, scheme="ff_if").mass_limit
    a = ACT
    eq_6_20 = (a.m * a.R + a.c * a.L) * (a.k * a.L + a.c * a.R + a.Bl ** 2) / (
        a.L * a.k * a.R) - a.m
    assert free.at_kp0 == pytest.approx(eq_6_20, rel=1e-12)
    assert ml.to_dict() == {"ff_if_at_kp": ml.at_design_kp,
                            "ff_if_at_kp0_eq_6_20": ml.at_kp0}


def _sampled_radius(kp, method, delay_steps):
    """max |z| of the sampled uncompensated loop u = -Kp x (scipy's discretisation)."""
    a = ACT
    den = np.polyadd(np.polymul([a.m + M, a.c + C, a.k + K], [a.L, a.R]), [a.Bl ** 2, 0.0])
    num, dz, _ = signal.cont2discrete(([a.Bl], den), DT,
                                      method="zoh" if method == "zoh" else "bilinear")
    nz = np.trim_zeros(np.ravel(num), "f")
    char = np.polyadd(np.polymul(dz, [1.0] + [0.0] * delay_steps), kp * nz)
    return np.max(np.abs(np.roots(char)))


def test_sampled_limits_are_where_the_sampled_loop_turns_unstable(res):
    lim = res.schemes["none"].kp_max_discrete
    assert isinstance(lim, DiscreteKpMax)
    names = ["zoh", "zoh_delay", "tustin", "tustin_delay"]
    assert [n for n, _ in lim.items()] == names
    for name in names:
        value = getattr(lim, name)
        assert lim.get(name) == value == lim.to_dict()[name]
        method, steps = name.split("_")[0], int(name.endswith("_delay"))
        assert _sampled_radius((1 - EDGE) * value, method, steps) < 1, name
        assert _sampled_radius((1 + EDGE) * value, method, steps) > 1, name
    assert lim.get("foh", "absent") == "absent"
    s = res.summary()["schemes"]["none"]
    assert s["kp_max_discrete"] == lim.zoh and s["kp_max_discrete_all"] == dict(lim.items())


def test_lab_units_follow_the_sensor_calibration(res):
    lab = res.lab
    assert isinstance(lab, LabUnits)
    sens = PS.sensors["displacement"]
    assert lab.per_si == pytest.approx(sens["m_per_unit"] / PS["G_v"], rel=1e-15)
    assert lab.unit == f"V/{sens['unit']}"
    assert res.to_lab(1000.0) == pytest.approx(1000.0 * lab.per_si, rel=1e-15)
    out = res.summary()["lab_units"]
    assert {k: out[k] for k in ("unit", "per_si", "note")} == {
        "unit": lab.unit, "per_si": lab.per_si, "note": lab.note}
    assert out["kp"] == pytest.approx(res.kp * lab.per_si, rel=1e-15)


def test_options_and_inputs_keep_their_file_tables(tmp_path):
    p = tmp_path / "p.toml"
    write_params(PS, p)
    r = design(p, K, stiffness_range=(5e3, 2e4), scheme="ff_x", dt=DT, delay=DELAY,
               stiffness_error=5.0, specimen_mass=M)
    assert isinstance(r.options, DesignOptions) and isinstance(r.inputs, InputFiles)
    want_options = {"stiffness": K, "stiffness_range": [5e3, 2e4], "scheme": "ff_x",
                    "kp": None, "kp_fraction": 0.8, "dt": DT, "delay": DELAY,
                    "stiffness_error": 5.0, "stiffness_estimate": None, "specimen_mass": M,
                    "specimen_damping": 0.0, "partition": None,
                    "stiffness_from_structure": False}
    assert r.options.to_dict() == want_options
    assert list(r.options.to_dict()) == list(want_options)     # the file's key order
    sha = hashlib.sha256(p.read_bytes()).hexdigest()
    assert r.inputs.to_dict() == {"params": str(p), "params_sha256": sha}
    assert InputFiles().to_dict() == {}
    s = json.loads(json.dumps(r.summary()))
    assert s["inputs"] == {"params": str(p), "params_sha256": sha}
    assert s["mass_limit"] == {"ff_if_at_kp": r.mass_limit.at_design_kp,
                               "ff_if_at_kp0_eq_6_20": r.mass_limit.at_kp0}
    # the design file holds the same tables and reads back unchanged
    doc = design_to_dict(r)
    df = read_design(write_design(r, tmp_path / "d.toml"))
    assert df.options == {k: v for k, v in want_options.items() if v is not None}
    assert df.inputs == doc["inputs"] == {"params": str(p), "params_sha256": sha}
    assert df.limits == doc["limits"] and df.controller == doc["controller"]
    assert df.recommendation == doc["recommendation"]


def test_structure_design_records_the_structure_and_partition():
    st = thesis_structure()
    r = design(PS, None, structure=st, stiffness_error=5.0)
    assert r.options.stiffness_from_structure is True
    assert r.options.stiffness == st.physical_stiffness
    assert r.options.partition == st.partition() == r.summary()["hybrid"]["partition"]
    assert r.inputs == InputFiles()          # the structure was given in memory
    assert r.summary()["hybrid"]["inputs"] is None


def test_hydraulic_design_has_typed_curves_and_no_options(tmp_path):
    hyd = ParameterSet("hydraulic")
    for name, v in (("K_act", 2e9), ("p", 100.0), ("zeta_a", 0.1), ("omega_a", 150.0)):
        hyd.set(name, v)
    r = design(hyd, 30.0, scheme="none")
    lim = r.limits_grid["none"]
    g = hydraulic_kp_limits(HydraulicActuator(K_act=2e9, p=100.0, zeta_a=0.1, omega_a=150.0),
                            r.stiffness_grid)
    np.testing.assert_array_equal(lim.kp_max, g.kp_max)
    np.testing.assert_array_equal(lim.kp_min, g.kp_min)
    assert r.mass_limit is None and r.options is None and r.lab is None
    assert r.summary()["mass_limit"] == {} and design_to_dict(r)["options"] == {}


def test_a_design_result_still_plots(res):
    import matplotlib

    matplotlib.use("Agg")
    figs = res.figures()
    assert "root-locus" in figs and "gain-limits" in figs
    fig = res.plot("root-locus")
    offsets = fig.axes[0].collections[0].get_offsets()
    poles = res.root_loci["kp"].poles
    ok = np.isfinite(poles)
    np.testing.assert_allclose(offsets[:, 0], poles.real[ok], rtol=0, atol=0)
    ax = res.plot("gain-limits").axes[0]
    line = next(ln for ln in ax.get_lines() if ln.get_label() == "FF_if Kp_max")
    np.testing.assert_array_equal(line.get_ydata(), res.limits_grid["ff_if"].kp_max)
