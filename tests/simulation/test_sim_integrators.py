"""Integrators: amplification theory vs closed forms, and the step code vs the theory."""

import numpy as np
import pytest

from hid.simulation.amplification import (
    amplification_matrix,
    principal_root,
    properties,
    root_properties,
    stability_limit,
)
from hid.simulation.integrators import METHODS, Stepper, integrator

EXACT = 1e-12      # closed form vs 3x3 eigenvalues: round-off only
LIMIT_TOL = 1e-6   # bisection of a stability limit
PRONY_TOL = 1e-9   # eigenvalue fitted from the step code's free vibration vs theory
ZC_TOL = 2e-5      # period from interpolated zero crossings over ~60 cycles


def test_caa_is_energy_conserving_with_known_period_elongation():
    W = np.array([0.05, 0.3, 1.0, 3.0])
    p = properties("caa", W)
    np.testing.assert_allclose(p.spectral_radius, 1.0, atol=EXACT)
    np.testing.assert_allclose(p.period_elongation, W / (2 * np.arctan(W / 2)) - 1, atol=EXACT)


def test_central_difference_period_and_limit_two():
    W = np.array([0.1, 0.5, 1.5, 1.99])
    p = properties("cd", W)
    np.testing.assert_allclose(p.period_elongation, W / (2 * np.arcsin(W / 2)) - 1, atol=1e-9)
    assert stability_limit(integrator("cd")) == pytest.approx(2.0, abs=LIMIT_TOL)
    assert properties("cd", [2.05]).spectral_radius[0] > 1.0


def test_linear_acceleration_limit_is_sqrt12():
    assert stability_limit(integrator("la")) == pytest.approx(np.sqrt(12.0), abs=LIMIT_TOL)


@pytest.mark.parametrize("alpha", [-0.05, -0.2, -1 / 3])
def test_hht_high_frequency_spectral_radius(alpha):
    """rho_inf = (1 + alpha)/(1 - alpha) for HHT (at alpha = -1/3 the roots merge and
    converge slowly, hence Omega = 1e8 and 0.1 %)."""
    A = amplification_matrix(integrator("hht", alpha=alpha), 1e8)
    assert np.max(np.abs(np.linalg.eigvals(A))) == pytest.approx((1 + alpha) / (1 - alpha),
                                                                 rel=1e-3)


@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.3])
@pytest.mark.parametrize("W", [0.2, 1.0, 4.0])
def test_chang_has_the_amplification_of_caa(zeta, W):
    """The thesis (A.1.3.5): Chang's explicit method has CAA's amplification matrix."""
    lc = np.sort_complex(np.linalg.eigvals(amplification_matrix(integrator("chang"), W, zeta)))
    la = np.sort_complex(np.linalg.eigvals(amplification_matrix(integrator("caa"), W, zeta)))
    np.testing.assert_allclose(lc[np.abs(lc) > 1e-9], la[np.abs(la) > 1e-9], atol=1e-12)


def test_modified_newmark_stable_interval_eq_a6():
    """Eq A6: sqrt(-rho/alpha) <= Omega <= (1 + sqrt(1 - (1+alpha) rho)) / (1 + alpha)."""
    a, r = 0.05, -0.05
    spec = integrator("modified_newmark", alpha=a, rho=r)
    lo, hi = np.sqrt(-r / a), (1 + np.sqrt(1 - (1 + a) * r)) / (1 + a)
    for W, stable in [(0.9 * lo, False), (1.05 * lo, True), (0.5 * (lo + hi), True),
                      (0.98 * hi, True), (1.02 * hi, False)]:
        rad = np.max(np.abs(np.linalg.eigvals(amplification_matrix(spec, W))))
        assert (rad <= 1 + 1e-12) == stable, (W, rad)


def test_constant_acceleration_has_negative_damping_for_zero_structural_damping():
    p = properties("constant_acceleration", [0.05, 0.5])
    assert np.all(p.numerical_damping < 0) and np.all(p.spectral_radius > 1)


def _free_vibration(name: str, W: float, n: int, zeta: float = 0.0) -> np.ndarray:
    """u_n of an SDOF (m = 1, omega = 1, h = W) run by the hybrid step code, the spring being
    the 'physical' part measured at the command."""
    spec = integrator(name)
    k, h = 1.0, W
    st = Stepper(spec, [[1.0]], [[2 * zeta]], [[0.0]], [1.0], k, h)
    s = st.initial([1.0], [0.0], [0.0], r0=k * 1.0)
    u = np.empty(n)
    for i in range(n):
        u[i] = s.u[0]
        ut = st.predict(s)
        s = st.correct(s, ut, k * ut[0], np.zeros(1))
    return u


@pytest.mark.parametrize("name", sorted(set(METHODS) - {"constant_acceleration"}))
def test_step_code_free_vibration_matches_amplification_theory(name):
    W = 0.3
    u = _free_vibration(name, W, 400)
    # Prony: after the spurious root has died, u_{n+1} = 2 Re(lam) u_n - |lam|^2 u_{n-1}
    y = u[20:]
    X = np.column_stack([y[1:-1], y[:-2]])
    c1, c2 = np.linalg.lstsq(X, y[2:], rcond=None)[0]
    lam = complex(c1 / 2, np.sqrt(max(-c2 - c1 * c1 / 4, 0.0)))
    theory = principal_root(amplification_matrix(integrator(name), W))
    assert abs(lam - theory) < PRONY_TOL
    zb, pe = root_properties(lam, W, 0.0)
    p = properties(name, [W])
    assert zb == pytest.approx(p.numerical_damping[0], abs=1e-7)
    assert pe == pytest.approx(p.period_elongation[0], abs=1e-7)


@pytest.mark.parametrize("name", ["caa", "cd", "hht", "chang"])
def test_measured_period_from_zero_crossings(name):
    """The numerical period counted from zero crossings equals T (1 + period elongation)."""
    W, n = 0.25, 1600
    u = _free_vibration(name, W, n)
    i = np.nonzero((u[:-1] > 0) & (u[1:] <= 0))[0]
    tz = i + u[i] / (u[i] - u[i + 1])          # linearly interpolated crossings (steps)
    T_meas = (tz[-1] - tz[0]) / (len(tz) - 1) * W
    pe = properties(name, [W]).period_elongation[0]
    assert T_meas / (2 * np.pi) - 1 == pytest.approx(pe, abs=ZC_TOL)


@pytest.mark.parametrize("W, diverges", [(1.95, False), (2.05, True)])
def test_central_difference_in_the_hybrid_loop_diverges_past_omega_two(W, diverges):
    from hid.models.params import thesis_parameters
    from hid.models.structure import chain
    from hid.simulation.simulate import simulate

    h = 1e-3
    k = (W / h) ** 2                                   # m = 1 kg, omega = W / h
    res = simulate(thesis_parameters(), structure=chain([1.0], [k]), actuator={"kind": "ideal"},
                   run={"integrator": "cd", "dt": h}, ground_motion="sine:f=5,a=1,T=2")
    assert res.stable is not diverges
    assert (res.diverged_at is not None) is diverges
    assert any("unstable at Omega" in w for w in res.warnings) is diverges


def test_alpha_and_rho_only_where_the_method_has_them():
    from hid.errors import SimulationError

    for name in ("caa", "la", "cd", "os", "chang"):
        with pytest.raises(SimulationError, match=f"{name} takes no alpha"):
            integrator(name, alpha=-0.1)
    with pytest.raises(SimulationError, match="hht takes no rho"):
        integrator("hht", rho=0.5)
    assert integrator("hht", alpha=-0.2).alpha == -0.2


# -- RK4, the transfer-system path's integrator ------------------------------------------

RK4_SERIES_TOL = 0.02   # leading terms of the small-Omega series, relative, at Omega = 0.1


def test_rk4_radius_and_limit_match_the_closed_form():
    """|P(i W)|^2 = 1 - W^6/72 + W^8/576 for the undamped SDOF, so RK4 is stable up to
    W = 2 sqrt(2); written here from the Taylor polynomial, apart from hid's matrix code."""
    W = np.array([0.05, 0.5, 1.0, 2.0, 2.8])
    p = properties("rk4", W)
    np.testing.assert_allclose(p.spectral_radius, np.sqrt(1 - W**6 / 72 + W**8 / 576),
                               rtol=EXACT)
    assert p.limit == pytest.approx(2 * np.sqrt(2), abs=LIMIT_TOL)
    assert properties("rk4", [2.9]).spectral_radius[0] > 1.0


def test_rk4_small_step_damping_and_period_series():
    """zeta_bar ~ W^5/144 and period elongation ~ W^4/120 as W -> 0 (ln|P| ~ -W^6/144,
    arg P ~ W - W^5/120)."""
    W = 0.1
    p = properties("rk4", [W])
    assert p.numerical_damping[0] == pytest.approx(W**5 / 144, rel=RK4_SERIES_TOL)
    assert p.period_elongation[0] == pytest.approx(W**4 / 120, rel=RK4_SERIES_TOL)


@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_rk4_matrix_is_one_step_of_the_transfer_paths_rk4(zeta):
    """The amplification matrix equals one step of hid.simulation.rk4.rk4_step (the code
    the transfer-system path runs) on the SDOF, column by column."""
    from hid.simulation.amplification import rk4_amplification
    from hid.simulation.rk4 import rk4_step

    W = 0.7
    def f(t, z):   # z = [u, v h] with h = 1
        return np.array([z[1], -W * W * z[0] - 2 * zeta * W * z[1]])
    cols = [rk4_step(f, 0.0, e, 1.0) for e in np.eye(2)]
    np.testing.assert_allclose(rk4_amplification(W, zeta), np.column_stack(cols), atol=EXACT)


def test_hid_integrators_lists_rk4():
    import json

    from typer.testing import CliRunner

    from hid.cli.main import app

    res = CliRunner().invoke(app, ["integrators", "--names", "rk4,caa", "--json"])
    assert res.exit_code == 0, res.output
    got = json.loads(res.stdout)["integrators"]
    assert got["rk4"]["stability_limit"] == pytest.approx(2 * np.sqrt(2), abs=LIMIT_TOL)
    assert got["caa"]["stability_limit"] is None
    bad = CliRunner().invoke(app, ["integrators", "--names", "rk5"])
    assert bad.exit_code == 2 and "rk5" in bad.stderr
