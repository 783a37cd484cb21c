"""design() and fit() take their options as typed groups or as the flat keywords; both
give the same result, and an error names the argument as the user wrote it."""

import json

import pytest

from hid.design.design import design
from hid.design.options import DesignGains, DesignLoop, DesignSpecimen
from hid.errors import DesignError, SchemaError
from hid.identification.fit import fit
from hid.identification.fit_options import FitReading, FitSolver
from hid.models.params import thesis_parameters


def _json(res):
    return json.dumps(res.summary(), sort_keys=True, default=str)


def test_groups_and_flat_keywords_give_the_same_design():
    ps = thesis_parameters()
    flat = design(ps, 4028.0, scheme="ff_if", kp_fraction=0.7, dt=1e-3, specimen_mass=0.2,
                  stiffness_error=5.0)
    grouped = design(ps, specimen=DesignSpecimen(stiffness=4028.0, mass=0.2,
                                                 stiffness_error=5.0),
                     gains={"scheme": "ff_if", "kp_fraction": 0.7}, loop=DesignLoop(dt=1e-3))
    assert _json(flat) == _json(grouped)


@pytest.mark.parametrize("kwargs, message", [
    ({"gains": DesignGains(kp=-1.0)}, "gains.kp = -1.0 V/m must be > 0"),
    ({"specimen": {"stiffness": 1e3, "mass": -2.0}}, "specimen.mass = -2.0 kg"),
    ({"loop": {"dt": 0.0}}, "loop.dt = 0.0 s is not positive"),
    ({"gains": {"kq": 1.0}}, "gains: unknown key(s) 'kq'"),
    ({"gains": {"scheme": "ffx"}}, "gains.scheme = 'ffx' is unknown"),
    ({"loop": 3}, "loop: a int is not a DesignLoop"),
])
def test_design_errors_name_the_group_field(kwargs, message):
    kwargs.setdefault("specimen", DesignSpecimen(stiffness=1e3))
    with pytest.raises(DesignError) as err:
        design(thesis_parameters(), **kwargs)
    assert message in str(err.value), str(err.value)


def test_a_group_and_its_flat_keyword_together_are_refused():
    with pytest.raises(DesignError, match=r"give kp either flat or in gains \(gains.kp\)"):
        design(thesis_parameters(), 1e3, kp=100.0, gains=DesignGains(kp=200.0))
    with pytest.raises(SchemaError, match=r"give band either flat or in reading"):
        fit([], band=(1.0, 10.0), reading=FitReading(band=(1.0, 20.0)))


@pytest.mark.parametrize("kwargs, message", [
    ({"solver": FitSolver(n_starts=0)}, "solver.n_starts = 0 must be a whole number"),
    ({"reading": {"band": (5.0, 1.0)}}, "reading.band = (5.0, 1.0) must be (LO, HI)"),
    ({"model": {"coil": "LR3"}}, "model.coil='LR3': use auto"),
    ({"model": {"actuator": "pneumatic"}}, "model.actuator = 'pneumatic'"),
])
def test_fit_errors_name_the_group_field(kwargs, message):
    with pytest.raises(SchemaError) as err:
        fit([], **kwargs)
    assert message in str(err.value), str(err.value)
