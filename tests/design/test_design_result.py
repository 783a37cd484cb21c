"""design(): the result object, lab units, recommendation rules and the design file."""

import numpy as np
import pytest

from hid.design.design import design
from hid.design.gain_limits import kp_limits
from hid.design.hybrid import max_real
from hid.design.recommend import WELL_KNOWN_PERCENT
from hid.errors import SchemaError
from hid.io.designfile import design_from_dict, design_to_dict, read_design, write_design
from hid.models import closed_loop, thesis_actuator, thesis_parameters
from hid.models.specimens import spring
from hid.models.structure import thesis_structure

ACT = thesis_actuator()
PS = thesis_parameters()


def test_summary_limits_match_closed_forms_and_lab_units():
    r = design(PS, 5670.0, dt=1e-3, delay=2e-3)
    s = r.summary()
    for scheme, d in s["schemes"].items():
        assert d["kp_max"] == pytest.approx(float(kp_limits(ACT, scheme, 5670.0).kp_max))
        lab = s["lab_units"]["schemes"][scheme]["kp_max"]
        assert lab == pytest.approx(d["kp_max"] * 0.0254 / 25.0, rel=1e-12)
        assert d["kp_max_discrete"] < d["kp_max"]
    assert s["lab_units"]["unit"] == "V/in" and "in/V" in s["lab_units"]["note"]


def test_arrays_for_the_report_are_consistent():
    r = design(PS, 1e4, stiffness_range=(0.0, 1e5), dt=1e-3, delay=2e-3)
    g = r.stiffness_grid
    assert g[0] == 0.0 and g[-1] == 1e5
    np.testing.assert_allclose(r.limits_grid["ff_x"].kp_max,
                               kp_limits(ACT, "ff_x", g).kp_max, rtol=1e-15)
    assert len(r.delay_margin_grid["none"]) == len(r.delay_margin_stiffness)
    assert r.discrete_grid["none"].shape == r.discrete_stiffness.shape
    vals, poles = r.root_loci["kp"]
    assert poles.shape == (len(vals), 3)
    i = 20
    np.testing.assert_allclose(np.sort_complex(poles[i]), np.sort_complex(
        np.roots(closed_loop(ACT, vals[i], "ff_if", spring(1e4)).den)), rtol=1e-9)
    rs = r.schemes["none"].robust
    assert rs.thesis_curve.shape == rs.omega.shape
    assert r.schedule is not None and np.ptp(r.schedule.dc_impedance) < 1e-6 * np.max(
        r.schedule.dc_impedance)


def test_kp_designed_for_lowest_stiffness_is_safe_over_the_range():
    r = design(PS, 2e4, stiffness_range=(5e3, 1e5), scheme="ff_if")
    lim = r.schemes["ff_if"].limits
    assert lim["continuous"] == pytest.approx(float(kp_limits(ACT, "ff_if", 5e3).kp_max))
    assert r.kp == pytest.approx(0.8 * min(lim.values()))   # the delay limit may bind
    for k in np.linspace(5e3, 1e5, 20):
        assert np.max(np.roots(closed_loop(ACT, r.kp, "ff_if", spring(k)).den).real) < 0


def test_stiffness_error_widens_ff_x_limits():
    r = design(PS, 1e4, scheme="ff_x", stiffness_error=10.0)
    d = r.schemes["ff_x"]
    assert d.kp_min_robust == pytest.approx(0.1 * (ACT.k + 1e4) * ACT.R / ACT.Bl, rel=1e-12)
    assert d.kp_max_robust == pytest.approx(
        float(kp_limits(ACT, "ff_x", 1e4, error_factor=0.9).kp_max), rel=1e-12)
    assert d.kp_min_robust < d.kp < d.kp_max_robust


def test_recommendation_applies_imod_only_when_stiffness_known_well():
    st = thesis_structure()
    well = design(PS, st.physical_stiffness, structure=st, stiffness_error=5.0)
    assert well.recommendation.k_i == pytest.approx(st.physical_stiffness)
    assert max_real(ACT, st, well.kp, "ff_if", well.recommendation.k_i) < 0
    for true in (0.95, 1.05):  # stays stable at both ends of the error band
        assert max_real(ACT, st, well.kp, "ff_if", well.recommendation.k_i,
                        true_stiffness=true * st.physical_stiffness) < 0
    assert well.summary()["hybrid"]["stable_at_design"] is True
    poor = design(PS, st.physical_stiffness, structure=st,
                  stiffness_error=2 * WELL_KNOWN_PERCENT)
    # unstable without I-modification: K_I at the estimate, with its assumption stated
    assert max_real(ACT, st, poor.kp, "ff_if", 0.0) > 0
    rec = poor.recommendation
    assert rec.k_i == pytest.approx(st.physical_stiffness)
    lo, hi = rec.valid_stiffness
    assert lo < st.physical_stiffness < hi and f"{hi:.4g}" in rec.assumption
    for k_true, stable in ((lo * 1.02, True), (hi * 0.98, True), (hi * 1.1, False)):
        assert (max_real(ACT, st, poor.kp, "ff_if", rec.k_i, true_stiffness=k_true) < 0) \
            is stable
    assert poor.summary()["hybrid"]["stable_at_design"] is True


def test_design_file_round_trip(tmp_path):
    from hid.io.paramfile import write_params

    p = tmp_path / "p.toml"
    write_params(PS, p)
    r = design(p, 1e4, dt=1e-3, scheme="ff_x")
    out = write_design(r, tmp_path / "d.toml")
    df = read_design(out)
    assert df.scheme == "ff_x" and df.kp == pytest.approx(r.kp)
    assert df.ff_gain == pytest.approx((ACT.k + 1e4) * ACT.R / ACT.Bl)
    assert df.controller["k_ff"] == pytest.approx(ACT.k + 1e4)
    assert df.dt == 1e-3 and df.limits["ff_x"]["kp_max"] == pytest.approx(
        r.schemes["ff_x"].kp_max)
    assert df.inputs["params_sha256"]


@pytest.mark.parametrize("mutate,match", [
    (lambda d: d.update(schema="hid.design/0"), "schema"),
    (lambda d: d["controller"].pop("kp"), "lacks kp"),
    (lambda d: d["controller"].update(scheme="pid"), "controller.scheme"),
    (lambda d: d["controller"].update(kp=-1.0), "kp > 0"),
    (lambda d: d.update(extra=1), "unknown key"),
])
def test_bad_design_files(mutate, match):
    doc = design_to_dict(design(PS, 1e3, scheme="none"))
    mutate(doc)
    with pytest.raises(SchemaError, match=match):
        design_from_dict(doc)
