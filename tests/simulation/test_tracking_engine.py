"""The tracking test on the one loop's engine (issue 20) against the per-step loop it
replaced, frozen here: ``old_run_tracking`` is hid.simulation.tracking.run_tracking of
8ed7eb8, verbatim but for its comments and its amplifier call (``_Amplifier.apply`` of
8ed7eb8, copied as ``old_amp``).

Each case runs ``simulate`` with ``reference`` (the whole tracking setup); the engine call is
wrapped so that the same loop, amplifier, command, noise and limit also go through the
frozen loop, and through the new Python step (``fast=False``). Every history must equal the
old one to TOL of its peak and the divergence index exactly. TOL = 1e-12: the compiled
step sums the actuator's 3x3 step and the acceleration left to right where numpy's
``Phi @ q`` may not, a rounding of 1e-16 per step; measured over these 1001-sample runs
(the diverging ones too: the error grows with the run, relative to it) the compiled step
is within 3.3e-15 of the peak and the Python step equal bit for bit, so TOL leaves
two decades and more for other dt and durations, while a lost block moves the histories
by far more (dropping the current clamp: 2.5 times a history's peak, the last test).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hid.models.hysteresis import n_state
from hid.models.params import thesis_parameters
from hid.simulation import tracking_engine
from hid.simulation.simulate import simulate

#: every history within this fraction of its peak of the old loop's (module doc)
TOL = 1e-12
KP, K = 1000.0, 1e4
DESIGN = {"kp": KP, "scheme": "none", "stiffness": K}
SQUARE = "square:a=0.001,f=2,T=1"
#: the engine (the tests wrap it)
ENGINE = tracking_engine.run_tracking


def old_amp(amp, u: float, v: float) -> float:
    """8ed7eb8's _Amplifier.apply."""
    if amp.iR < math.inf:
        emf = amp.Bl * v
        u = min(max(u, emf - amp.iR), emf + amp.iR)
    return min(max(u, -amp.u_max), amp.u_max)


def old_run_tracking(dact, spec_obj, ctrl, r, amp, R, Bl, noise_x=None, noise_F=None,
                     limit=math.inf, dff=None):
    """8ed7eb8's per-step tracking loop (the frozen reference)."""
    N, h, d, G_v = len(r), dact.h, dact.d, dact.G_v
    out = {k: np.zeros(N) for k in ("x", "v", "a", "i", "F", "x_meas", "F_meas", "u_coil",
                                    "u_demand", "i_demand")}
    linear = spec_obj.linear() is not None
    mem = n_state(spec_obj)
    state = spec_obj.initial_state() if mem else None
    q = np.zeros(dact.n)
    line = [0.0] * (d + 2)
    e_int = e_prev = 0.0
    w = None if dff is None else np.zeros(dff.n)
    for n in range(N):
        x, v, i = float(q[0]), float(q[1]), float(q[2])
        a = dact.accel(q) if linear else 0.0
        spec = spec_obj.at(state) if mem else spec_obj
        F = spec.force(x, v, a)
        xm = x + (noise_x[n] if noise_x is not None else 0.0)
        Fm = F + (noise_F[n] if noise_F is not None else 0.0)
        u, e_int, e_prev = ctrl.coil(float(r[n]), xm, Fm, e_int, e_prev, h, R, Bl)
        if dff is not None:
            u, w = dff.apply(u, w, Fm, None)
        line = [u, *line[:-1]]
        u_new, u_old = old_amp(amp, line[d], v), old_amp(amp, line[d + 1], v)
        for key, val in (("x", x), ("v", v), ("a", a), ("i", i), ("F", F), ("x_meas", xm),
                         ("F_meas", Fm), ("u_coil", u_new), ("u_demand", line[d]),
                         ("i_demand", (line[d] - Bl * v) / R)):
            out[key][n] = val
        if not abs(x) <= limit:
            return {k: val[:n + 1] for k, val in out.items()}, n
        if n + 1 < N and amp.stop is not None:
            q = amp.stop.step(dact, q, u_old / G_v, u_new / G_v, linear, spec.force)
        elif n + 1 < N:
            q = (dact.step_linear(q, u_old / G_v, u_new / G_v) if linear else
                 dact.step_nonlinear(q, u_old / G_v, u_new / G_v, spec.force))
        if mem and n + 1 < N:
            state = spec_obj.advance(state, x, float(q[0]), h)
    return out, None


def lossy():
    ps = thesis_parameters()
    ps.set("L2", 0.03)
    ps.set("R2", 8.0)
    return ps


#: name -> (simulate's keywords, the compiled step takes it)
CASES = {
    "linear": (dict(), True),
    "stiffening": (dict(specimen="stiffening"), True),
    "contact": (dict(specimen="contact"), True),
    "friction": (dict(specimen="friction"), True),
    "bouc_wen": (dict(specimen="bouc_wen"), False),
    "lossy_coil": (dict(params=lossy()), False),
    "end_stops": (dict(limits={"stroke": 4e-4}), False),
    "fractional_delay": (dict(actuator={"delay": 2.5e-3}), True),
    "fractional_delay_stiffening": (dict(actuator={"delay": 2.5e-3}, specimen="stiffening"),
                                    True),
    "current_limit": (dict(limits={"current": 0.1}), True),
    "voltage_limit": (dict(limits={"voltage": 0.3}), True),
    "controller_u_max": (dict(actuator={"u_max": 0.4}), True),
    "voltage_and_current_stiffening": (dict(limits={"voltage": 0.5, "current": 0.15},
                                            specimen="stiffening"), True),
    "dynamic_ff": (dict(design={**DESIGN, "scheme": "ff_if"},
                        gains={"dynamic_ff": "2@40"}), False),
    "noise": (dict(noise={"x": 2e-6, "F": 0.5, "seed": 3}), True),
    "pid": (dict(gains={"kp": 800.0, "pid_ki": 2e4, "pid_kd": 2.0}), True),
    "ff_r": (dict(design={**DESIGN, "scheme": "ff_r"}), True),
    "ff_x": (dict(design={**DESIGN, "scheme": "ff_x"}), True),
    "ff_if": (dict(design={**DESIGN, "scheme": "ff_if"}), True),
    "ff_if_noise_friction": (dict(design={**DESIGN, "scheme": "ff_if"}, specimen="friction",
                                  noise={"x": 1e-6, "F": 0.2, "seed": 5}), True),
    "unstable": (dict(design={**DESIGN, "kp": 6000.0}, allow_unstable=True), True),
    "unstable_python": (dict(design={**DESIGN, "kp": 6000.0}, allow_unstable=True,
                             specimen="bouc_wen"), False),
}


def run_case(kw, monkeypatch):
    """simulate's tracking run of ``kw``, its engine calls recorded with the frozen loop's
    and the Python step's answers: [(new, python, old, compiled?, arguments)]."""
    calls, engine = [], ENGINE

    def wrapped(loop, amp, r, nx=None, nF=None, limit=math.inf, dff=None, fast=None):
        new = engine(loop, amp, r, nx, nF, limit, dff)
        py = engine(loop, amp, r, nx, nF, limit, dff, fast=False)
        old = old_run_tracking(loop.dact, loop.specimen, loop.ctrl, r, amp, loop.R, loop.Bl,
                               nx, nF, limit, dff)
        step = tracking_engine.TrackingStep(loop, amp, dff)
        calls.append((new, py, old, tracking_engine.supported(step),
                      (loop, amp, r, nx, nF, limit)))
        return new

    monkeypatch.setattr(tracking_engine, "run_tracking", wrapped)
    kw = dict(kw)
    params = kw.pop("params", thesis_parameters())
    res = simulate(params, design=kw.pop("design", DESIGN), reference=SQUARE, **kw)
    return res, calls


def assert_same(got, want):
    (H, k), (H0, k0) = got, want
    assert k == k0
    for key, ref in H0.items():
        assert H[key].shape == ref.shape, key
        peak = max(float(np.max(np.abs(ref), initial=0.0)), 1e-300)
        err = float(np.max(np.abs(H[key] - ref), initial=0.0))
        assert err <= TOL * peak, f"{key}: {err:.3g} of peak {peak:.3g}"


@pytest.mark.parametrize("name", list(CASES))
def test_the_engine_runs_the_old_loop(name, monkeypatch):
    kw, compiled = CASES[name]
    res, calls = run_case(kw, monkeypatch)
    assert calls and calls[0][3] == compiled   # (a second call: the run without the dff)
    for new, py, old, _, _ in calls:
        assert_same(new, old)
        assert_same(py, old)
    if name.startswith("unstable"):
        assert calls[0][2][1] is not None and not res.stable
        assert "UNSTABLE" in res.message


def test_the_cases_reach_their_limits(monkeypatch):
    """The limit cases do clamp (else they test nothing): the coil voltage differs from
    the demand, and the end stops hold x within the stroke's reach."""
    for name, lim in (("current_limit", "current"), ("voltage_limit", "voltage")):
        res, calls = run_case(CASES[name][0], monkeypatch)
        H = calls[0][2][0]
        assert np.max(np.abs(H["u_coil"] - H["u_demand"])) > 0.1, name
        assert lim in [e.quantity for e in res.limits_exceeded]
    res, calls = run_case(CASES["end_stops"][0], monkeypatch)
    free, _ = run_case({}, monkeypatch)
    assert np.max(np.abs(calls[0][2][0]["x"])) < np.max(np.abs(free.histories.x))


def test_dropping_the_current_clamp_is_caught(monkeypatch):
    """The comparison fails when the new path (compiled and Python) loses the clamp."""
    _, calls = run_case(CASES["current_limit"][0], monkeypatch)
    (loop, amp, r, nx, nF, limit), old = calls[0][4], calls[0][2]
    amp.iR = math.inf
    for fast in (None, False):
        got = ENGINE(loop, amp, r, nx, nF, limit, fast=fast)
        with pytest.raises(AssertionError):
            assert_same(got, old)
