"""Ideal actuator: the hybrid result is the numerical solution; checked against independent
solvers (a plain Newmark loop, scipy.signal.lsim, OpenSees) and reference El Centro peaks."""

import numpy as np
import opensees_oracle  # test helper beside this file: OpenSees in a subprocess
import pytest
from scipy import signal

from hid.models.params import thesis_parameters
from hid.models.structure import chain, thesis_structure
from hid.simulation.excitation import ground_motion, on_grid
from hid.simulation.options import RunOptions
from hid.simulation.simulate import simulate

ROUNDOFF = 1e-10     # same algorithm, different code: round-off relative to the peak
LSIM_RMS = 2e-3      # CAA at dt = 2.5e-4 vs the exact solution: Omega_3 = 0.015, phase drift
ELCENTRO_REL = 2e-4  # CAA at dt = 2 ms vs the exact recurrence: table rounding (4 digits) + 5e-5


def _newmark_caa(M, C, K, r, ag, h):
    """Textbook implicit CAA on the whole structure (independent of hid.simulation)."""
    n = M.shape[0]
    u, v = np.zeros(n), np.zeros(n)
    a = np.linalg.solve(M, -M @ r * ag[0])
    Keff = K + 2 / h * C + 4 / h**2 * M
    out = np.empty((len(ag), n))
    out[0] = u
    for i in range(1, len(ag)):
        p = -M @ r * ag[i] + M @ (4 / h**2 * u + 4 / h * v + a) + C @ (2 / h * u + v)
        u1 = np.linalg.solve(Keff, p)
        v1 = 2 / h * (u1 - u) - v
        a = 4 / h**2 * (u1 - u) - 4 / h * v - a
        u, v = u1, v1
        out[i] = u
    return out


def test_ideal_hybrid_equals_plain_newmark_on_the_whole_structure():
    st = thesis_structure()
    res = simulate(thesis_parameters(), actuator={"kind": "ideal"}, run={"duration": 8.0})
    ag, _ = on_grid(ground_motion("elcentro"), 1e-3, 8.0)
    ref = _newmark_caa(st.M, st.C, st.K, st.r, ag, 1e-3)
    u = res.histories["u"]
    assert np.max(np.abs(u - ref)) < ROUNDOFF * np.max(np.abs(ref))
    np.testing.assert_array_equal(res.histories["x"], res.histories["r"])  # applied = command
    assert res.summary()["tracking"]["peak_error"] == 0.0


def test_numerical_solution_agrees_with_lsim():
    st = thesis_structure()
    h, T = 2.5e-4, 10.0
    res = simulate(thesis_parameters(), actuator={"kind": "ideal"}, run={"dt": h, "duration": T})
    ag, _ = on_grid(ground_motion("elcentro"), h, T)
    n = st.n
    Mi = np.linalg.inv(st.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ st.K, -Mi @ st.C]])
    B = np.r_[np.zeros(n), -st.r][:, None]
    sys = signal.StateSpace(A, B, np.c_[np.eye(n), np.zeros((n, n))], np.zeros((n, 1)))
    _, y, _ = signal.lsim(sys, ag, np.arange(len(ag)) * h)
    u = res.histories["u"]
    for j in range(n):
        err = np.sqrt(np.mean((u[:, j] - y[:, j]) ** 2)) / np.sqrt(np.mean(y[:, j] ** 2))
        assert err < LSIM_RMS


def test_numerical_solution_agrees_with_opensees(tmp_path):
    reason = opensees_oracle.available()
    if reason:
        pytest.skip(f"openseespy not usable: {reason}")
    st = thesis_structure()
    h, T = 1e-3, 6.0
    res = simulate(thesis_parameters(), actuator={"kind": "ideal"}, run={"dt": h, "duration": T})
    ag, _ = on_grid(ground_motion("elcentro"), h, T)
    n = st.n
    k = [-st.K[i, i - 1] if i > 0 else st.K[0, 0] + st.K[0, 1] for i in range(n)]
    c = [-st.C[i, i - 1] if i > 0 else st.C[0, 0] + st.C[0, 1] for i in range(n)]
    ref = opensees_oracle.run_chain(np.diag(st.M), np.array(k), np.array(c), ag, h, tmp_path)
    u = res.histories["u"]
    assert np.max(np.abs(u - ref)) < 1e-8 * np.max(np.abs(ref))


@pytest.mark.parametrize("Tn, peak", [(0.5, 0.06794), (1.0, 0.15159), (2.0, 0.18967)])
def test_el_centro_sdof_peaks_match_reference(Tn, peak):
    """/work/shared/data/elcentro_1940_ns.md: zeta 2 %, g = 9.81 (the record uses 9.80665).

    The table's peaks are maxima over the record's own 0.02 s samples (the exact
    recurrence is evaluated there), so the simulated response is compared at those times.
    """
    m = 1.0
    k = m * (2 * np.pi / Tn) ** 2
    c = 2 * 0.02 * np.sqrt(k * m)
    st = chain([m], [k], [c], physical_spring=1)
    res = simulate(thesis_parameters(), structure=st, actuator={"kind": "ideal"},
                   run=RunOptions(dt=2e-3, scale=9.81 / 9.80665, compare_numerical=False,
                                  divergence_limit=10.0))
    at_record_steps = res.histories["u"][::10, 0]  # dt 2 ms, record step 20 ms
    assert np.max(np.abs(at_record_steps)) == pytest.approx(peak, rel=ELCENTRO_REL)


@pytest.mark.parametrize("spring", [2, 3])
def test_physical_spring_between_two_masses(spring):
    """The specimen is the deformation u_j - u_{j-1}: ideal hybrid = plain Newmark still."""
    m, k, c = 3.5, 4000.0, 17.5
    st = chain([m] * 3, [k] * 3, [c] * 3, physical_spring=spring)
    res = simulate(thesis_parameters(), structure=st, actuator={"kind": "ideal"},
                   run={"duration": 5.0})
    ag, _ = on_grid(ground_motion("elcentro"), 1e-3, 5.0)
    ref = _newmark_caa(st.M, st.C, st.K, st.r, ag, 1e-3)
    assert np.max(np.abs(res.histories["u"] - ref)) < ROUNDOFF * np.max(np.abs(ref))
    d = ref[:, spring - 1] - ref[:, spring - 2]
    assert np.max(np.abs(res.histories["F"] - k * res.histories["x"])) < 1e-9
    assert np.max(np.abs(res.histories["x"] - d)) < 1e-3 * np.max(np.abs(d))
