"""fit()'s arguments of the wrong type or range are one-line SchemaErrors naming the
argument before any data is read; the command line names the flag."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

import hid
from hid.cli.main import app
from hid.datasets import example_session_path
from hid.errors import SchemaError
from hid.identification.fit_args import check_fit_args

GOOD = dict(known=None, band=None, added_mass=None, params_in=None, actuator=None,
            n_starts=3, max_nfev=400, sd=None, mapping=None)


@pytest.mark.parametrize("argument, value", [
    ("known", "m=2.275"), ("added_mass", 3), ("mapping", 5), ("band", "1:100"),
    ("band", (5.0, 1.0)), ("band", (1.0, np.inf)), ("band", (1.0,)), ("params_in", 42),
    ("actuator", "pneumatic"), ("n_starts", 0), ("n_starts", 2.5), ("max_nfev", True),
    ("sd", -1.0), ("sd", 0.0), ("sd", "a"), ("sd", np.nan),
])
def test_wrong_argument_is_named(argument, value):
    with pytest.raises(SchemaError) as info:
        check_fit_args(**{**GOOD, argument: value})
    assert str(info.value).startswith(argument)


def test_good_arguments_pass():
    check_fit_args(**{**GOOD, "band": (np.float64(0.0), 100), "sd": np.float64(0.0133),
                      "known": {"m": 2.275}, "actuator": "hydraulic", "n_starts": 1})


def test_fit_refuses_before_reading_data():
    with pytest.raises(SchemaError, match="^sd = -1.0"):
        hid.fit(["no-such-file.csv"], sd=-1.0)   # the argument first, not the missing file


def test_command_line_names_the_flag(tmp_path):
    res = CliRunner().invoke(app, ["fit", str(example_session_path()), "-o",
                                   str(tmp_path / "p.toml"), "--sd", "-1"])
    assert res.exit_code == 2
    assert res.stderr.startswith("error: --sd = -1.0 must be")
    assert not (tmp_path / "p.toml").exists()
