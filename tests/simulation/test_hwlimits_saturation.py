"""The hybrid run saturates where the hardware would: the amplifier's current limit clamps
the coil current and the stroke limit is a stiff end stop (hid.simulation.saturation).

The truth is an independent integration written here: scipy's solve_ivp of the actuator
ODE (m x'' + c x' + K x = Bl i - F_stop(x), L i' = u - R i - Bl x') driven by the coil
voltage the run's controller applied, with the current clamp as a switched system (held
at +-I while the voltage pushes outwards, released when it pulls back: events) and the
stop force beyond the stroke limit."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from hid.models.electromagnetic import thesis_actuator
from hid.models.params import thesis_parameters
from hid.simulation.common import load_structure
from hid.simulation.saturation import STOP_STIFFNESS_RATIO
from hid.simulation.simulate import simulate

RUN = {"duration": 3.0}
GAINS = {"kp": 925.0, "k_i": 4900.0}
ACT = {"delay": 0.0}        # the coil sees u_coil[n+1] over [t_n, t_n+1)
#: the hybrid run's RK4 (clamp and stop inside its substeps) against solve_ivp, as a
#: fraction of each trace's peak
TRACE_RTOL = 1e-3
#: the compiled and the Python tracking step agree to this fraction of the peak
#: (tests/simulation/test_tracking_engine.py)
ENGINES_RTOL = 1e-12


def _oracle(res, I, X, K=None, shift=1):
    """x, i at the samples of ``res`` from solve_ivp of the clamped actuator with stops
    (stiffness K, default the hybrid run's spring; the coil voltage over [t_n, t_n+1)
    is u_coil[n + shift])."""
    a = thesis_actuator()                 # its numbers; the ODE is written here
    m, c, Bl, L, R = a.m, a.c_m + a.K_d, a.Bl, a.L, a.R
    K = load_structure(None).physical_stiffness if K is None else K   # holds the suspension
    ks = STOP_STIFFNESS_RATIO * K

    def stop(x, v):                       # the elastic end stops beyond +-X
        return ks * (x - X) if x > X else (ks * (x + X) if x < -X else 0.0)

    def drive(u, y):
        return (u - R * y[2] - Bl * y[1]) / L

    def rhs(t, y, u, held):
        x, v, i = y
        a = (Bl * i - c * v - K * x - stop(x, v)) / m
        return [v, a, 0.0 if held else drive(u, y)]

    def release(t, y, u, held):           # the voltage no longer pushes outwards
        return np.sign(y[2]) * drive(u, y)

    def up(t, y, u, held):
        return y[2] - I

    def down(t, y, u, held):
        return y[2] + I

    release.terminal, release.direction = True, -1
    up.terminal, up.direction, down.terminal, down.direction = True, 1, True, -1
    h, y, held = res.h, np.zeros(3), False
    out = np.zeros((len(res.t), 3))
    for n in range(len(res.t) - 1):
        u = float(res.histories.u_coil[n + shift])
        t, t1 = n * h, (n + 1) * h
        if held and release(t, y, u, held) <= 0:
            held = False
        elif not held and abs(y[2]) >= I and release(t, y, u, held) > 0:
            held, y[2] = True, np.sign(y[2]) * I
        while t < t1:
            s = solve_ivp(rhs, (t, t1), y, args=(u, held), rtol=1e-10, atol=1e-13,
                          events=[release] if held else [up, down], method="DOP853")
            y, t = s.y[:, -1].copy(), float(s.t[-1])
            if s.status != 1:
                break
            held = not held                     # caught at +-I, or released
            if held:
                y[2] = np.sign(y[2]) * I
        out[n + 1] = y
    return out[:, 0], out[:, 2]


def _peaks(res):
    return float(np.max(np.abs(res.histories.x))), float(np.max(np.abs(res.histories.i)))


def test_current_clamp_and_end_stop_match_an_independent_integration():
    free = simulate(thesis_parameters(), gains=GAINS, run=RUN, actuator=ACT)
    x_peak, i_peak = _peaks(free)
    I, X = 0.5 * i_peak, 0.6 * x_peak
    res = simulate(thesis_parameters(), gains=GAINS, run=RUN, actuator=ACT,
                   limits={"current": I, "stroke": X})
    assert res.config.path == "per-step"
    assert np.max(np.abs(res.histories.i)) <= I * (1 + 1e-12)     # the amplifier holds it
    x_ref, i_ref = _oracle(res, I, X)
    np.testing.assert_allclose(res.histories.i, i_ref, rtol=0, atol=TRACE_RTOL * I)
    np.testing.assert_allclose(res.histories.x, x_ref, rtol=0, atol=TRACE_RTOL * X)
    # the stop holds the stroke: the penetration is the stop's compliance, a small fraction
    assert X < np.max(np.abs(res.histories.x)) < 1.05 * X
    got = {e.quantity: e for e in res.limits_exceeded}
    assert set(got) == {"current", "stroke"}
    assert got["current"].saturated and got["current"].peak == I
    k = int(np.argmax(np.abs(res.histories.i) >= I * (1 - 1e-9)))
    assert got["current"].first_time_s == res.t[k]
    assert got["stroke"].peak == float(np.max(np.abs(res.histories.x)))
    assert got["stroke"].first_time_s == res.t[int(np.argmax(np.abs(res.histories.x) > X))]
    assert sum(w.startswith("LIMIT") for w in res.warnings) == 2
    assert res.loop_spectral_radius == free.loop_spectral_radius     # the unclamped loop's


def test_raised_limits_do_not_saturate_and_equal_the_free_run_exactly():
    free = simulate(thesis_parameters(), gains=GAINS, run=RUN)
    x_peak, i_peak = _peaks(free)
    high = simulate(thesis_parameters(), gains=GAINS, run=RUN,
                    limits={"stroke": 1.1 * x_peak, "current": 1.1 * i_peak})
    assert high.limits_exceeded == [] and not any("LIMIT" in w for w in high.warnings)
    assert high.config.path == free.config.path == "lti-fft"
    for name in ("x", "i", "F", "u_coil"):
        np.testing.assert_array_equal(high.histories[name], free.histories[name])


def test_a_nonlinear_specimen_is_clamped_too():
    opts = {"specimen": "stiffening", "gains": GAINS, "run": {"duration": 2.0}}
    free = simulate(thesis_parameters(), **opts)
    _, i_peak = _peaks(free)
    res = simulate(thesis_parameters(), limits={"current": 0.5 * i_peak}, **opts)
    assert np.max(np.abs(res.histories.i)) <= 0.5 * i_peak * (1 + 1e-12)
    assert [e.quantity for e in res.limits_exceeded] == ["current"]


def test_tracking_end_stop_matches_an_independent_integration():
    from hid.models.electromagnetic import thesis_actuator

    ps = thesis_parameters()
    for name in [n for n in ps.parameters if n.startswith("tau_")]:
        del ps.parameters[name]
    design = {"kp": 1000.0, "scheme": "none", "stiffness": 1e4}
    ref = "square:a=0.001,f=0.5,T=3"
    free = simulate(ps, design=design, reference=ref)
    X = 0.8 * float(np.max(np.abs(free.histories.x)))
    res = simulate(ps, design=design, reference=ref, limits={"stroke": X})
    x_ref, _ = _oracle(res, np.inf, X, K=1e4 + thesis_actuator().k, shift=0)
    np.testing.assert_allclose(res.histories.x, x_ref, rtol=0, atol=TRACE_RTOL * X)
    assert X < np.max(np.abs(res.histories.x)) < 1.05 * X
    assert [e.quantity for e in res.limits_exceeded] == ["stroke"]
    high = simulate(ps, design=design, reference=ref, limits={"stroke": 1.1 * X / 0.8})
    assert high.limits_exceeded == []
    # stops never reached change nothing: the run with them steps in Python, the free one
    # compiled (hid.simulation.tracking_engine), equal to the rounding of the 3x3 sums
    np.testing.assert_allclose(high.histories.x, free.histories.x, rtol=0,
                               atol=ENGINES_RTOL * float(np.max(np.abs(free.histories.x))))
