"""The one loop reproduces the two loops it replaced (issue 20): every history of an
electromagnetic El Centro run (linear, nonlinear specimen, saturated amplifier; compiled
and blocked-LTI kernels), a tracking test, the vRTHS benchmark's case 1 (sample and designed
controller) and a transfer-system run, against fingerprints written by
tests/simulation/loop_golden.py on the commit before the loops were unified.
"""

from __future__ import annotations

import json

import loop_golden as G  # the generator beside this file
import numpy as np
import pytest

#: old and new agree to this, relative to each channel's peak
RTOL_PEAK = 1e-12


@pytest.fixture(scope="module")
def golden():
    return json.loads(G.OUT.read_text())


@pytest.fixture(scope="module")
def today():
    return {**G.em_cases(), **G.vrths_cases()}


CASES = ["em_linear", "em_linear_slow", "em_stiffening", "em_saturated", "em_ki_linear",
         "em_ki_linear_slow", "em_ki_stiffening", "em_ki_saturated", "tracking",
         "tracking_contact", "vrths_sample", "vrths_designed", "transfer_sample"]


@pytest.mark.parametrize("case", CASES)
def test_the_loop_reproduces_the_old_one(golden, today, case):
    old, new = golden[case], G.fingerprint(today[case])
    assert sorted(new) == sorted(old)
    assert len(old) >= 8      # the histories are there, not an empty case
    for name, o in old.items():
        n = new[name]
        assert n["n"] == o["n"], name
        scale = max(o["peak"], 1e-300)
        err = np.nanmax(np.abs(np.asarray(n["values"]) - np.asarray(o["values"])))
        assert err <= RTOL_PEAK * scale or (np.isnan(err) and np.array_equal(
            np.isnan(n["values"]), np.isnan(o["values"]))), (name, err / scale)
