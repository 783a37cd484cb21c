"""Hybrid-loop bounds: eigenvalue predictions checked by time simulation of the hybrid
equations written out independently here (scipy solve_ivp), plus the thesis's check that
its K_I = 4900 N/m lies inside the I-modification bounds (section 7.5.3)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hid.design.gain_limits import kp_limits
from hid.design.hybrid import hybrid_bounds, kp_bounds, max_real
from hid.models import thesis_actuator
from hid.models.control import coil_voltage, feedforward_stiffness
from hid.models.specimens import Specimen
from hid.models.structure import LB_PER_IN, LB_S2_PER_IN, LB_S_PER_IN, chain, thesis_structure

ACT = thesis_actuator()
RATE_REL = 0.35    # envelope growth rate vs the largest real part: modes beat, so coarse
EDGE = 0.15        # relative distance from a bound for the simulated points


def simulated_rate(structure, kp, scheme, k_i, sigma):
    """Growth rate (1/s) of the simulated response envelope, long enough for e^{6}."""
    t_end = min(300.0, max(8.0, 6.0 / abs(sigma)))
    ratio = simulate(structure, kp, scheme, k_i, t_end)
    return np.log(ratio) / (0.9 * t_end - 0.1 * t_end)


def check(structure, kp, scheme, k_i, stable):
    sigma = max_real(ACT, structure, kp, scheme, k_i)
    assert (sigma < 0) is stable
    rate = simulated_rate(structure, kp, scheme, k_i, sigma)
    assert rate == pytest.approx(sigma, rel=RATE_REL), (kp, k_i, sigma, rate)


def simulate(structure, kp, scheme, k_i, t_end):
    """The hybrid test as plain ODEs (not using hid.models.hybrid_loop)."""
    M, Cn, Kn = structure.numerical()
    b = structure.physical_vector()
    k_ph, c_ph = structure.physical_stiffness, structure.physical_damping
    n = structure.n
    a = ACT
    k_ff = feedforward_stiffness(a, Specimen(K=k_ph, C=c_ph))

    def rhs(t, z):
        q, qd, x, v, i = z[:n], z[n:2 * n], z[2 * n], z[2 * n + 1], z[2 * n + 2]
        r = b @ q
        force = k_ph * x + c_ph * v
        u = coil_voltage(scheme, kp, r, x, force, k_ff, a.R, a.Bl)
        qdd = np.linalg.solve(M, -Kn @ q - Cn @ qd - b * (force + k_i * (r - x)))
        vd = (a.Bl * i - a.c * v - a.k * x - force) / a.m
        di = (u - a.Bl * v - a.R * i) / a.L
        return np.r_[qd, qdd, v, vd, di]

    z0 = np.zeros(2 * n + 3)
    z0[n] = 0.01  # initial velocity of the first mass
    sol = solve_ivp(rhs, (0, t_end), z0, method="LSODA", rtol=1e-8, atol=1e-12,
                    t_eval=np.linspace(0, t_end, 4001))
    y = np.abs(sol.y[:n])
    return np.max(y[:, -800:]) / np.max(y[:, :800])   # windows centred at 0.1 and 0.9


@pytest.fixture(scope="module")
def exp3():
    st = thesis_structure()
    kp = 0.8 * float(kp_limits(ACT, "ff_if", 0.0).kp_max)   # designed for free motion
    return st, kp, hybrid_bounds(ACT, st, kp, "ff_if", 0.0)


def test_thesis_k_i_4900_is_inside_the_bounds(exp3):
    _, _, hb = exp3
    lo, hi = hb.ki_bounds
    assert lo < 4900.0 < hi
    assert hb.ki_max_real[0] > 0   # I-modification is needed (thesis Fig 7.10)


def test_k_i_bounds_by_time_simulation(exp3):
    st, kp, hb = exp3
    lo, hi = hb.ki_bounds
    for k_i, stable in ((lo * (1 - EDGE), False), (0.5 * (lo + hi), True),
                        (hi * (1 + EDGE), False)):
        check(st, kp, "ff_if", k_i, stable)


def test_kp_bounds_negative_damping_by_time_simulation():
    """Table 7-1 structure (m 0.005 lb s^2/in, k 6.7 lb/in, c 0.1 lb s/in): Kp too low
    lets the actuator lag pump energy in; too high destabilises the coupled loop."""
    st = chain([0.005 * LB_S2_PER_IN] * 3, [6.7 * LB_PER_IN] * 3, [0.1 * LB_S_PER_IN] * 3)
    iv, _, _ = kp_bounds(ACT, st, "none")
    assert len(iv) == 1
    lo, hi = iv[0]
    assert 0 < lo < hi
    for kp, stable in ((lo * (1 - EDGE), False), (0.5 * (lo + hi), True),
                       (hi * (1 + EDGE), False)):
        check(st, kp, "none", 0.0, stable)
