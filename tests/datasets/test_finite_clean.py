"""One sanitiser (hid.data.finite.clean), one policy per format: each policy against the
output the format's reader expects, written out by hand here."""

import json
import math
import tomllib

import numpy as np
import pytest
import tomli_w

from hid.data.finite import NONFINITE, clean

NAN, INF = float("nan"), float("inf")
#: one value of every kind the writers meet: numpy scalars and arrays, None, non-finite
#: numbers at the top, inside tables and inside arrays, non-string keys, tuples
VALUE = {"a": np.float64(1.5), "b": None, "c": NAN, "d": [1, None, -INF],
         "e": {"x": np.int64(3), 2: (np.bool_(True), INF)}, "f": np.array([0.5, NAN])}


def test_text_policy_parameter_files():
    """NaN/inf become "nan"/"inf"/"-inf" text; None goes (TOML has no null)."""
    got = clean(VALUE, "text")
    assert got == {"a": 1.5, "c": "nan", "d": [1, "-inf"],
                   "e": {"x": 3, "2": [True, "inf"]}, "f": [0.5, "nan"]}
    assert tomllib.loads(tomli_w.dumps(got)) == got           # TOML can hold it


def test_drop_policy_design_files():
    """A None or non-finite table entry is dropped; inside an array a number stays."""
    got = clean(VALUE, "drop")
    assert set(got) == {"a", "d", "e", "f"} and got["a"] == 1.5
    assert got["d"][:2] == [1, None] and got["d"][2] == -INF
    assert got["e"] == {"x": 3, "2": [True, INF]}
    assert got["f"][0] == 0.5 and math.isnan(got["f"][1])


def test_null_policy_json_results():
    got = clean(VALUE, "null")
    assert got == {"a": 1.5, "b": None, "c": None, "d": [1, None, None],
                   "e": {"x": 3, "2": [True, None]}, "f": [0.5, None]}
    assert "NaN" not in json.dumps(got) and "Infinity" not in json.dumps(got)


def test_keep_policy_metadata():
    """Numbers kept (JSON NaN), numpy to Python, other objects as text with other='str'."""
    got = clean({**VALUE, "g": complex(1, 2)}, "keep", other="str")
    assert got["b"] is None and math.isnan(got["c"]) and got["d"][2] == -INF
    assert type(got["a"]) is float and type(got["e"]["x"]) is int and got["g"] == "(1+2j)"
    assert clean({"g": complex(1, 2)}, "keep") == {"g": complex(1, 2)}


def test_an_unknown_policy_is_refused():
    assert NONFINITE == ("text", "drop", "null", "keep")
    with pytest.raises(ValueError, match="nonfinite='zero'"):
        clean(1.0, "zero")
