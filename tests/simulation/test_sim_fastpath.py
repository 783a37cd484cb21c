"""The compiled LTI path equals the per-step loop; the block kernel equals a plain recurrence."""

import numpy as np
import pytest

from hid.models.electromagnetic import thesis_actuator
from hid.models.nonlinear import LinearSpecimen, StiffeningSpring
from hid.models.params import thesis_parameters
from hid.models.structure import thesis_structure
from hid.simulation.controller import ControllerSpec
from hid.simulation.hybrid import run_lti
from hid.simulation.integrators import integrator
from hid.simulation.options import ActuatorOptions, Gains, SensorNoise
from hid.simulation.simulate import build_loop, simulate

ROUNDOFF = 1e-9   # block products vs sequential products, relative to each channel's peak
RK4_REL = 1e-6    # RK4 with 10 substeps of 0.1 ms vs the exact exponential


def _recurrence(A, B, z0, W):
    Z = np.empty((len(W) + 1, len(z0)))
    Z[0] = z = z0
    for i, w in enumerate(W):
        z = A @ z + B @ w
        Z[i + 1] = z
    return Z


@pytest.mark.parametrize("N", [1, 63, 64, 1000, 20000])
def test_block_kernel_equals_recurrence(N):
    rng = np.random.default_rng(3)
    n = 9
    A = rng.normal(size=(n, n))
    A *= 0.97 / np.max(np.abs(np.linalg.eigvals(A)))
    A[:, 7:] = 0.0                      # two pure output registers
    B = rng.normal(size=(n, 2))
    W = rng.normal(size=(N, 2))
    z0 = rng.normal(size=n)
    Z, k = run_lti(A, B, z0, W, np.inf, np.arange(n))
    ref = _recurrence(A, B, z0, W)
    assert k is None
    np.testing.assert_allclose(Z, ref, atol=ROUNDOFF * np.max(np.abs(ref)))


def test_block_kernel_reports_divergence_where_the_recurrence_does():
    A = np.array([[1.01, 0.1], [0.0, 0.5]])
    B = np.array([[1.0], [0.0]])
    W = np.ones((5000, 1))
    ref = _recurrence(A, B, np.zeros(2), W)
    first = int(np.nonzero(np.abs(ref[:, 0]) > 1e3)[0][0])
    Z, k = run_lti(A, B, np.zeros(2), W, 1e3, np.array([0]))
    assert k == first and len(Z) == first + 1


@pytest.mark.parametrize("opts", [
    dict(gains=Gains(kp=900.0, k_i=4900.0)),
    dict(gains=Gains(kp=900.0, k_i=4900.0), actuator=ActuatorOptions(extrapolation=3),
         run=dict(integrator="hht")),
    dict(gains=Gains(kp=900.0, k_i=3000.0, scheme="ff_x", pid_ki=2e3, pid_kd=5.0),
         noise=SensorNoise(x=1e-5, F=0.05)),
    dict(gains=Gains(kp=900.0, k_i=0.0, scheme="none"), run=dict(integrator="chang")),
])
def test_fast_path_equals_step_loop(opts):
    run = dict(compare_numerical=False, divergence_limit=1e3, **opts.get("run", {}))
    kw = dict(ground_motion="sine:f=1.5,a=0.5,T=4",
              **{k: v for k, v in opts.items() if k != "run"})
    fast = simulate(thesis_parameters(), run=run, **kw)
    slow = simulate(thesis_parameters(), run={**run, "fast": False}, **kw)
    assert fast.config["path"] == "lti-fft" and slow.config["path"] == "per-step"
    for name, v in slow.histories.items():
        np.testing.assert_allclose(fast.histories[name], v, atol=ROUNDOFF * max(
            np.max(np.abs(v)), 1e-30), err_msg=name)


def test_nonlinear_path_matches_exact_linear_path_when_nonlinearity_vanishes():
    """A stiffening spring with a huge x_ref is linear: RK4 loop vs exact discretisation."""
    act, st = thesis_actuator(), thesis_structure()
    k = st.physical_stiffness
    ctrl = ControllerSpec("ff_if", 900.0, k_ff=act.k + k, k_i=4900.0)
    ag = 0.5 * np.sin(2 * np.pi * 1.5 * np.arange(3001) * 1e-3)
    out = {}
    for name, spec in (("lin", LinearSpecimen(K=k)), ("nl", StiffeningSpring(k, x_ref=1e12))):
        loop = build_loop(act, st, spec, ctrl, integrator("caa"), 1e-3)
        Z, kdiv = loop.run_loop(ag, loop.inputs(ag), np.inf, np.array([0]))
        assert kdiv is None
        out[name] = Z[:, loop.lay.keep()]
    assert np.max(np.abs(out["nl"] - out["lin"]), axis=0) @ np.ones(out["lin"].shape[1]) < \
        RK4_REL * np.sum(np.max(np.abs(out["lin"]), axis=0))
