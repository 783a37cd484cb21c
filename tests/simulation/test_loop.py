"""The one loop (issue 20): its description, assembly and one stability analysis.

The histories of the old and new paths are compared in test_loop_golden.py; here the
stability analysis is checked against independent computations written in the test: an
actuator loop built from the section 3.4 state space with scipy's ZOH and an integer delay
line, and the frequency-domain delay margin (Nyquist crossing) of the vRTHS loop.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from hid.models.electromagnetic import EMActuator
from hid.models.loop_blocks import LoopDescription, StateSpace, Transfer
from hid.models.nonlinear import LinearSpecimen
from hid.models.params import thesis_parameters
from hid.simulation import vrths as V
from hid.simulation.controller import ControllerSpec
from hid.simulation.loop import assemble, critical_delay, linear_map, loop_radius
from hid.simulation.loop_builders import (
    hybrid_description,
    tracking_description,
    vrths_description,
)
from hid.simulation.rths_stability import loop_delay_margin

H = 1e-3
K_SPRING, KP = 1e4, 1000.0
#: a gain the thesis actuator takes without delay, unstable for 2 to 10 samples of it and
#: stable again at 11 (the oracle's radii): the first crossing lies between 1 and 2 samples
KP_DELAY = 1400.0


def test_linear_map_reads_a_linear_step_exactly():
    rng = np.random.default_rng(3)
    A, B = rng.normal(size=(5, 5)), rng.normal(size=(5, 2))
    A2, B2 = linear_map(lambda z, w: A @ z + B @ w, 5, 2)
    np.testing.assert_allclose(A2, A, rtol=0, atol=1e-15)
    np.testing.assert_allclose(B2, B, rtol=0, atol=1e-15)


def test_the_actuator_loop_matrix_is_the_linear_map_of_its_step():
    from hid.simulation.controller import actuator_loop_matrix

    loop = assemble(_tracking(0.0023))
    d, g = loop.dact.d, KP * -1.0 / loop.dact.G_v     # scheme none: u = kp (0 - x)

    def step(z, _w):
        q, line = z[:3], z[3:]
        full = np.r_[g * q[0], line]
        return np.r_[loop.dact.Phi @ q + loop.dact.G0 * full[d] + loop.dact.G1 * full[d + 1],
                     full[:d + 1]]

    T = actuator_loop_matrix(loop.dact, "none", KP, 0.0, loop.R, loop.Bl, K_SPRING)
    np.testing.assert_allclose(T, linear_map(step, 3 + d + 1, 1)[0], rtol=1e-14, atol=1e-14)


def _oracle_radius(act: EMActuator, kp: float, d: int) -> float:
    """P loop u = -kp x (coil volts) around the voice coil and a spring (states x, x', i;
    section 3.4), ZOH by scipy, the command d whole samples late."""
    m, c, k, Bl, L, R = act.m, act.c, act.k + K_SPRING, act.Bl, act.L, act.R
    A = np.array([[0, 1, 0], [-k / m, -c / m, Bl / m], [0, -Bl / L, -R / L]])
    Ad, Bd, *_ = signal.cont2discrete((A, np.array([[0], [0], [1 / L]]), np.eye(3),
                                       np.zeros((3, 1))), H, method="zoh")
    n = 3 + d
    T = np.zeros((n, n))
    T[:3, :3] = Ad
    ctrl = np.zeros(n)
    ctrl[0] = -kp                              # u_n = -kp x_n
    if d == 0:
        T[:3] += np.outer(Bd[:, 0], ctrl)
    else:
        T[:3, n - 1] = Bd[:, 0]                # u_(n-d) is the oldest in the line
        T[3] = ctrl
        for j in range(1, d):
            T[3 + j, 3 + j - 1] = 1.0
    return float(np.max(np.abs(np.linalg.eigvals(T))))


def _tracking(delay: float = 0.0, kp: float = KP) -> LoopDescription:
    act = EMActuator.from_params(thesis_parameters())
    return tracking_description(act, LinearSpecimen(K=K_SPRING),
                                ControllerSpec("none", kp), H, delay)


def test_tracking_radius_matches_an_independent_sampled_loop():
    desc = _tracking()
    act = desc.transfer.actuator
    for d in (0, 1, 3):
        ours = loop_radius(_tracking(d * H))
        assert ours == pytest.approx(_oracle_radius(act, KP, d), rel=1e-9), d


def test_critical_delay_lies_between_the_oracles_whole_samples():
    desc = _tracking(kp=KP_DELAY)
    act = desc.transfer.actuator
    tau = critical_delay(desc)
    d_unstable = next(d for d in range(1, 2000) if _oracle_radius(act, KP_DELAY, d) >= 1.0)
    assert d_unstable == 2
    assert (d_unstable - 1) * H <= tau <= d_unstable * H
    assert critical_delay(_tracking()) == float("inf")   # KP: stable with any delay <= 1 s
    assert loop_radius(desc.with_delay(tau - 1e-7)) < 1.0 < loop_radius(
        desc.with_delay(tau + 1e-7))


def test_vrths_critical_delay_agrees_with_the_delay_margin():
    """Eigenvalues (fractional delay by interpolation) against the Nyquist crossing of the
    loop gain (a pure delay): within one sample."""
    defn = V.load_definition()
    model = V.CaseModel.build(defn, 1)
    desc = vrths_description(model, V.read_controller(V.SAMPLE_CONTROLLER), defn,
                             V.Realism(converters=False, noise=False))
    margin = loop_delay_margin(assemble(desc))
    tau = critical_delay(desc)
    assert np.isfinite(margin) and margin > 0
    assert abs(tau - margin) < model.h, (tau, margin)


def test_the_three_builders_fill_in_one_description():
    from hid.models.structure import Structure
    from hid.simulation.common import load_structure
    from hid.simulation.hybrid import HybridLoop
    from hid.simulation.integrators import integrator

    st: Structure = load_structure(None)
    act = EMActuator.from_params(thesis_parameters())
    spec = LinearSpecimen(K=st.physical_stiffness)
    hyb = hybrid_description(act, st, spec, ControllerSpec("ff_if", 500.0, k_i=100.0),
                             integrator("caa"), H)
    assert hyb.role == "hybrid" and hyb.feedback.k_i == 100.0
    assert isinstance(assemble(hyb), HybridLoop)
    assert _tracking().role == "tracking"
    defn = V.load_definition()
    vr = vrths_description(V.CaseModel.build(defn, 1), V.read_controller(V.SAMPLE_CONTROLLER),
                           defn, V.Realism())
    assert vr.role == "hybrid" and vr.controller.designed and vr.lab.converters
    assert vr.feedback.delay_samples == 1.0


def test_a_tracking_test_needs_the_electromagnetic_actuator():
    from hid.errors import SimulationError

    plant = StateSpace.make(np.array([[-1.0]]), [1.0], [[1.0], [0.0]], [0.0, 0.0])
    with pytest.raises(SimulationError, match="tracking"):
        assemble(LoopDescription(H, Transfer("state_space", plant=plant)))
    with pytest.raises(SimulationError, match="transfer kind"):
        Transfer("magic")


#: the linear fast path and the modal per-sample loop are two roundings of one recurrence
#: (blocked matrix products against complex first-order modes): 1.2e-12 of the peak was
#: measured over the whole 41 s record
LINEAR_PATH_RTOL = 5e-12


def test_the_vrths_loop_without_converters_runs_on_the_linear_fast_path():
    from hid.simulation.rths_linear import run_linear, run_transfer
    from hid.simulation.transfer_engine import run_loop

    defn = V.load_definition()
    model = V.CaseModel.build(defn, 1)
    ag, _ = V.prepare_ground_motion(None, 0.4, model.h, 5.0)
    ag = ag[:4096 * 12]
    p = V._prepare(model, V.read_controller(V.SAMPLE_CONTROLLER), ag, defn,
                   V.Realism(converters=False), 0)
    old = run_loop(p.setup, p.x_ag[:, 0], p.noise_x, p.noise_f)
    new = run_linear(p.setup, p.x_ag[:, 0], p.noise_x, p.noise_f)
    assert new is not None and new.stopped_at == old.stopped_at == len(ag)
    for name in ("xm_meas", "fe_meas", "fe_in", "target", "command"):
        a, b = getattr(old, name), getattr(new, name)
        assert np.max(np.abs(a - b)) <= LINEAR_PATH_RTOL * np.max(np.abs(a)), name
    with_conv = V._prepare(model, V.read_controller(V.SAMPLE_CONTROLLER), ag, defn,
                           V.Realism(), 0)
    assert run_linear(with_conv.setup, with_conv.x_ag[:, 0]) is None   # converters: per step
    res = run_transfer(with_conv.setup, with_conv.x_ag[:, 0], with_conv.noise_x,
                       with_conv.noise_f)
    ref = run_loop(with_conv.setup, with_conv.x_ag[:, 0], with_conv.noise_x, with_conv.noise_f)
    np.testing.assert_array_equal(res.xm_meas, ref.xm_meas)
