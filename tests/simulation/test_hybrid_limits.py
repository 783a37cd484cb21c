"""Hardware limits in the hybrid run: the voltage limit saturates the coil, the current limit
clamps the current and the stroke limit is an end stop (tests/simulation/
test_hwlimits_saturation.py checks those traces); each is listed with LIMIT when the run
reaches it, and not when the limit is raised."""

from __future__ import annotations

import numpy as np
import pytest

from hid.models.params import thesis_parameters
from hid.simulation.simulate import simulate

RUN = {"duration": 3.0}
GAINS = {"kp": 925.0, "k_i": 4900.0}


def test_stroke_and_current_limits_listed_then_not_when_raised():
    free = simulate(thesis_parameters(), gains=GAINS, run=RUN)
    x_peak, i_peak = (float(np.max(np.abs(free.histories.x))),
                      float(np.max(np.abs(free.histories.i))))
    low = simulate(thesis_parameters(), gains=GAINS, run=RUN,
                   limits={"stroke": 0.5 * x_peak, "current": 0.5 * i_peak})
    got = {e.quantity: e for e in low.limits_exceeded}
    assert set(got) == {"stroke", "current"}
    assert 0.5 * x_peak < got["stroke"].peak < 0.55 * x_peak     # held by the end stop
    assert got["current"].saturated and got["current"].peak == 0.5 * i_peak
    k = int(np.argmax(np.abs(low.histories.x) > 0.5 * x_peak))
    assert got["stroke"].first_time_s == pytest.approx(low.t[k])
    assert sum(w.startswith("LIMIT") for w in low.warnings) == 2
    assert [e["quantity"] for e in low.summary()["limits_exceeded"]] == ["current", "stroke"]
    high = simulate(thesis_parameters(), gains=GAINS, run=RUN,
                    limits={"stroke": 2 * x_peak, "current": 2 * i_peak})
    assert high.limits_exceeded == [] and not any("LIMIT" in w for w in high.warnings)
    np.testing.assert_array_equal(high.histories.x, free.histories.x)


def test_voltage_limit_saturates_the_coil():
    ps = thesis_parameters()
    ps.limits = {"voltage": 0.05}                       # as from the file's [limits]
    res = simulate(ps, gains=GAINS, run=RUN)
    assert res.config.u_max == 0.05
    assert np.max(np.abs(res.histories.u_coil)) <= 0.05 + 1e-15
    (e,) = res.limits_exceeded
    assert e.quantity == "voltage" and e.saturated and "held at its limit" in e.message()
