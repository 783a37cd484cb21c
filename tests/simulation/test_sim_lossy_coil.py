"""The simulated actuator takes the fitted coil Z_e(s) (issue 20 item 6): a lossy coil's
loss branch is a state of every run, checked against a state-space model written here.

Independent truth: the L2R2 coil as its circuit, states [x, x', i, i2] with i2 the current
in the L2 branch (R2 carries i - i2)::

    m x'' + c x' + k x = Bl i - F,   L i' + R i + R2 (i - i2) + Bl x' = G_v s,
    L2 i2' = R2 (i - i2)

discretised by scipy.linalg.expm of the augmented matrix (the zero-order hold), the loop
written out step by step; a nonlinear specimen by solve_ivp (Radau) over each held step.
"""

from dataclasses import replace

import numpy as np
import pytest
from scipy import linalg
from scipy.integrate import solve_ivp

from hid.models.coil_state import simulation_notes, voltage_state_space
from hid.models.electromagnetic import thesis_actuator
from hid.models.nonlinear import LinearSpecimen, StiffeningSpring
from hid.models.params import thesis_parameters
from hid.simulation import ActuatorOptions, Gains, RunOptions, simulate, simulate_tracking
from hid.simulation.actuator import discretize

#: two exact discretisations of one linear loop: round-off only (relative to the peak)
EXACT = 1e-9
#: ETDRK4 (10 sub-steps) against Radau at rtol 1e-10, relative to the peak
ETD_TOL = 1e-6
#: the lossy coil must move the response by more than this many tolerances
REAL_CHANGE = 1e3
#: the Oustaloup coils' frequency response against the exact Z_e(jw) over 0.1-100 Hz
OUSTALOUP_REL = 1e-2

L2, R2 = 0.03, 8.0      # a lossy coil: pole R2/L2 = 267 rad/s, inside the loop's band
KP, K_SPEC, DT, TAU = 1000.0, 1e4, 1e-3, 2e-3


def lossy_params(**extra):
    ps = thesis_parameters()
    for name, value in {"L2": L2, "R2": R2, **extra}.items():
        ps.set(name, value)
    return ps


def circuit(act, K=0.0, C=0.0):
    """(A, B_s, B_F) of the L2R2 actuator written from its circuit (module doc)."""
    m, c, k, Bl, L, R = act.m, act.c + C, act.k + K, act.Bl, act.L, act.R
    A = np.array([[0, 1, 0, 0], [-k / m, -c / m, Bl / m, 0],
                  [0, -Bl / L, -(R + R2) / L, R2 / L], [0, 0, R2 / L2, -R2 / L2]])
    return A, np.array([0, 0, act.G_v / L, 0.0]), np.array([0, -1 / m, 0, 0.0])


def expm_zoh(A, b, h):
    M = np.zeros((5, 5))
    M[:4, :4], M[:4, 4] = A * h, b * h
    E = linalg.expm(M)
    return E[:4, :4], E[:4, 4]


def ss_freqresp(A, B, C, D, f):
    """C (jw I - A)^-1 B + D at each frequency (direct solve, no polynomial form)."""
    n = A.shape[0]
    return np.array([(C @ np.linalg.solve(2j * np.pi * fk * np.eye(n) - A, B) + D).item()
                     for fk in f])


def test_state_space_is_the_circuit_and_the_frequency_domain_model():
    act = replace(thesis_actuator(), L2=L2, R2=R2)
    A, B, C, D = voltage_state_space(act)
    Ac, bs, _ = circuit(act)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)),
                               np.sort_complex(np.linalg.eigvals(Ac)), rtol=1e-10)
    f = np.geomspace(0.1, 1e3, 50)
    for path, row in (("xs_v", 0), ("is_v", 3)):
        h = ss_freqresp(A, B[:, :1], C[row:row + 1], D[row:row + 1, :1], f)
        np.testing.assert_allclose(h, act.response(path, f, delay=False), rtol=1e-9)


@pytest.mark.parametrize("coil", [{"K_s": 0.05}, {"L2": L2, "K_e": 1.5},
                                  {"L2": L2, "R2": R2, "K_e": 1.5}])
def test_oustaloup_coils_follow_the_exact_impedance(coil):
    act = replace(thesis_actuator(), **coil)
    A, B, C, D = voltage_state_space(act)
    f = np.geomspace(0.1, 100, 40)
    h = ss_freqresp(A, B[:, :1], C[3:4], D[3:4, :1], f)
    exact = act.response("is_v", f, delay=False)
    assert np.max(np.abs(h - exact) / np.abs(exact)) < OUSTALOUP_REL
    assert np.all(np.linalg.eigvals(A).real < 0)


def _tracking(ps, specimen):
    return simulate_tracking(ps, reference_spec="square:a=0.001,f=0.25,T=4",
                             gains=Gains(scheme="none", kp=KP),
                             actuator=ActuatorOptions(delay=TAU), run=RunOptions(dt=DT),
                             specimen=specimen)


def _loop_by_hand(act, r, step):
    """u_n = Kp (r_n - x_n), applied TAU later, held; ``step(q, s)`` the plant over h."""
    d = int(round(TAU / DT))
    q, xs, us = np.zeros(4), [], []
    for n in range(len(r)):
        xs.append(q[0])
        us.append(KP * (r[n] - q[0]))
        if n + 1 < len(r):
            q = step(q, (us[n - d] if n >= d else 0.0) / act.G_v)
    return np.array(xs)


def test_tracking_with_a_lossy_coil_is_the_circuit_loop_and_differs_from_the_plain_coil():
    ps = lossy_params()
    res = _tracking(ps, LinearSpecimen(K=K_SPEC))
    act = replace(thesis_actuator(), L2=L2, R2=R2)
    A, bs, _ = circuit(act, K=K_SPEC)
    Phi, gam = expm_zoh(A, bs, DT)
    x_ref = _loop_by_hand(act, res.histories.r, lambda q, s: Phi @ q + gam * s)
    x = res.histories.x
    peak = np.max(np.abs(x_ref))
    assert np.max(np.abs(x - x_ref)) < EXACT * peak
    plain = _tracking(thesis_parameters(), LinearSpecimen(K=K_SPEC)).histories.x
    assert np.max(np.abs(plain - x)) > REAL_CHANGE * EXACT * peak
    assert any("L2R2 coil is simulated" in w for w in res.warnings)


def test_nonlinear_specimen_with_a_lossy_coil_matches_radau():
    ps = lossy_params()
    spec = StiffeningSpring(k1=K_SPEC, x_ref=1e-3)
    res = _tracking(ps, spec)
    act = replace(thesis_actuator(), L2=L2, R2=R2)
    A, bs, bF = circuit(act)

    def step(q, s):
        def rhs(_, y):
            return A @ y + bs * s + bF * spec.force(y[0], y[1], 0.0)
        return solve_ivp(rhs, (0, DT), q, method="Radau", rtol=1e-10, atol=1e-14).y[:, -1]

    n = 600
    x_ref = _loop_by_hand(act, res.histories.r[:n], step)
    assert np.max(np.abs(res.histories.x[:n] - x_ref)) < ETD_TOL * np.max(np.abs(x_ref))


def test_stiff_oustaloup_branch_is_stable_on_the_nonlinear_path():
    """The semi-inductance's branch poles reach 2 pi 1e5 rad/s: the nonlinear path (ETDRK4)
    with a linear force law agrees with the exact ZOH step."""
    act = replace(thesis_actuator(), K_s=0.05)
    d = discretize(act, DT, 0.0, K=K_SPEC)
    free = discretize(act, DT, 0.0)
    assert max(abs(np.linalg.eigvals(d.A))) > 1e5
    q_lin = q_nl = np.zeros(d.n)
    for s in np.sin(np.arange(300) * 0.05):
        q_lin = d.step_linear(q_lin, s, s)
        q_nl = free.step_nonlinear(q_nl, s, s, lambda x, v: K_SPEC * x)
    assert np.max(np.abs(q_nl - q_lin)) < ETD_TOL * np.max(np.abs(q_lin))


def _hybrid(ps, fast=None):
    return simulate(ps, actuator=ActuatorOptions(delay=TAU),
                    run=RunOptions(dt=DT, duration=3.0, fast=fast), gains=Gains(kp=KP))


def test_hybrid_rehearsal_runs_the_lossy_coil_and_replays_through_the_circuit():
    """The rehearsal's applied displacement is the circuit driven by its recorded coil
    voltage (the spring of the default structure holds the suspension: k = 0 + K)."""
    ps = lossy_params()
    res = _hybrid(ps)
    H = res.histories
    act = replace(thesis_actuator(), L2=L2, R2=R2, k=0.0)
    A, bs, _ = circuit(act, K=res.config.specimen_initial_stiffness)
    Phi, gam = expm_zoh(A, bs, DT)
    d, q, x_ref = int(round(TAU / DT)), np.zeros(4), [0.0]
    for n in range(len(H.x) - 1):
        k = n + 1 - d
        q = Phi @ q + gam * (H.u_coil[k] / act.G_v if k >= 1 else 0.0)
        x_ref.append(q[0])
    peak = np.max(np.abs(H.x))
    assert np.max(np.abs(H.x - np.array(x_ref))) < EXACT * peak
    per_step = _hybrid(ps, fast=False).histories.x      # the Python per-step path
    np.testing.assert_allclose(per_step, H.x, atol=EXACT * peak, rtol=0)
    plain = _hybrid(thesis_parameters()).histories.x
    n = min(len(plain), len(H.x))
    assert np.max(np.abs(plain[:n] - H.x[:n])) > REAL_CHANGE * EXACT * peak


def test_creep_is_said_not_simulated():
    notes = simulation_notes(replace(thesis_actuator(), creep=0.05))
    assert len(notes) == 1 and "NOT simulated" in notes[0] and "LOG" in notes[0]
    assert simulation_notes(thesis_actuator()) == []
    said = []          # what the CLI prints: the warnings as they arise
    res = simulate_tracking(lossy_params(creep=0.05), reference_spec="square:a=0.001,f=1,T=1",
                            gains=Gains(scheme="none", kp=KP), specimen=LinearSpecimen(K=K_SPEC),
                            on_warning=said.append)
    assert any("creep" in w and "NOT simulated" in w and "210" in w for w in said)
    assert any("L2R2 coil is simulated" in w for w in said)
    assert set(said) <= set(res.warnings)


@pytest.mark.parametrize("tau_steps", [0.3, 2.7])
def test_fractional_delay_of_the_lossy_coil_matches_a_fine_grid_lsim(tau_steps):
    """The split-interval update with the branch state: scipy.signal.lsim of the circuit on
    a 0.1 h grid with the held stimulus shifted by tau."""
    from scipy import signal

    act = replace(thesis_actuator(), L2=L2, R2=R2)
    h, sub = DT, 10
    d = discretize(act, h, delay=tau_steps * h)
    s = np.random.default_rng(3).normal(size=60)
    q, hist, xs = np.zeros(d.n), np.zeros(d.d + 2), [0.0]
    for sn in s:
        hist = np.r_[sn, hist[:-1]]
        q = d.step_linear(q, hist[d.d + 1], hist[d.d])
        xs.append(q[0])
    A, bs, _ = circuit(act)
    tf = np.arange(len(s) * sub + 1) * h / sub
    u = np.r_[np.zeros(int(round(tau_steps * sub))), np.repeat(s, sub), 0.0][:len(tf)]
    sys = signal.StateSpace(A, bs[:, None], np.eye(4)[:1], np.zeros((1, 1)))
    _, y, _ = signal.lsim(sys, u, tf, interp=False)
    np.testing.assert_allclose(xs, y[::sub], atol=1e3 * EXACT * np.max(np.abs(y)))
