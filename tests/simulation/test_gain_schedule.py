"""The eq 7.13 gain schedule in the hybrid loop: a stiffening specimen (section 7.3.2)
on which a constant Kp goes unstable while the scheduled Kp stays stable, checked
independently by the eigenvalues of the delayed hybrid loop linearised at the stiffened
tangent stiffness (written out here, the delay by python-control's Pade approximant)."""

import control
import numpy as np
import pytest

from hid.errors import SimulationError
from hid.models import thesis_actuator, thesis_parameters
from hid.models.structure import LB_PER_IN, LB_S2_PER_IN, LB_S_PER_IN, chain
from hid.simulation.options import Gains
from hid.simulation.schedule import FORGETTING, LoopSchedule
from hid.simulation.simulate import simulate

ACT = thesis_actuator()
V_PER_IN = 0.0254 / 25.0
KP1 = 1.35 / V_PER_IN           # 1.35 V/in: inside Table 7-1's NoFF bounds at k1
X_REF = 1.5e-3                  # the spring doubles its tangent stiffness at 0.75 mm
STIFFENED = 1.7                 # tangent / k1 at which the loop is linearised
TAU = ACT.delays["xs_v"]        # 2 ms: the actuator delay the runs have
PADE_ORDER = 8                  # Pade order of e^{-s tau}: phase error < 1e-6 rad below 100 Hz


def labelled_set():
    return chain([0.005 * LB_S2_PER_IN] * 3, [6.7 * LB_PER_IN] * 3, [0.1 * LB_S_PER_IN] * 3)


def linearised_max_real(kp, k_t):
    """Largest real part of the uncompensated hybrid loop with the physical spring at its
    tangent stiffness k_t (the numerical model still has k1 removed), a delay TAU on the
    coil voltage; the marked spring holds the suspension (actuator k = 0)."""
    st = labelled_set()
    a = ACT
    n, b, k1 = st.n, st.physical_vector(), st.physical_stiffness
    Kn = st.K - k1 * np.outer(b, b)
    Minv = np.linalg.inv(st.M)
    N = 2 * n + 3
    A = np.zeros((N, N))                              # states q, q', x, x', i
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n] = -Minv @ Kn
    A[n:2 * n, n:2 * n] = -Minv @ st.C
    A[n:2 * n, 2 * n] = -Minv @ b * k_t             # F = k_t x fed back
    A[2 * n, 2 * n + 1] = 1.0
    A[2 * n + 1, [2 * n, 2 * n + 1, 2 * n + 2]] = [-k_t / a.m, -a.c / a.m, a.Bl / a.m]
    A[2 * n + 2, [2 * n + 1, 2 * n + 2]] = [-a.Bl / a.L, -a.R / a.L]
    Bu = np.zeros(N)
    Bu[2 * n + 2] = 1.0 / a.L
    U = np.zeros(N)                                   # u = Kp (b q - x)
    U[:n], U[2 * n] = kp * b, -kp
    num, den = control.pade(TAU, PADE_ORDER)
    d = control.tf2ss(control.tf(num, den))
    Ad, Bd, Cd, Dd = (np.asarray(m) for m in (d.A, d.B, d.C, d.D))
    m = Ad.shape[0]
    full = np.zeros((N + m, N + m))
    full[:N, :N] = A + Dd[0, 0] * np.outer(Bu, U)
    full[:N, N:] = np.outer(Bu, Cd[0])
    full[N:, :N] = np.outer(Bd[:, 0], U)
    full[N:, N:] = Ad
    return float(np.max(np.linalg.eigvals(full).real))


def scheduled_kp(k):
    """Eq 7.13 written out: Kp = Kp1 - (R/Bl)(k - k1)."""
    return KP1 - ACT.R / ACT.Bl * (k - labelled_set().physical_stiffness)


def test_the_stiffened_loop_is_unstable_at_constant_kp_and_stable_scheduled():
    k1 = labelled_set().physical_stiffness
    assert linearised_max_real(KP1, k1) < 0                     # fine at the design point
    k = STIFFENED * k1
    assert linearised_max_real(KP1, k) > 0                      # constant Kp: unstable
    assert linearised_max_real(scheduled_kp(k), k) < 0          # eq 7.13: stable


def run(schedule):
    return simulate(thesis_parameters(), structure=labelled_set(),
                    ground_motion="sine:f=1,a=0.5,T=6",
                    gains={"scheme": "none", "kp": KP1, "k_i": 0.0,
                           "gain_schedule": schedule},
                    specimen="stiffening", specimen_options={"x_ref": X_REF},
                    run={"compare_numerical": False, "divergence_limit": 0.05})


@pytest.fixture(scope="module")
def runs():
    return {s: run(s) for s in (None, "law", "online")}


def test_constant_kp_diverges_and_both_schedules_stay_stable(runs):
    assert not runs[None].stable and runs[None].message.startswith("UNSTABLE")
    for s in ("law", "online"):
        r = runs[s]
        assert r.stable, (s, r.message)
        peak = float(np.max(np.abs(r.histories.x)))
        assert 1 + 2 * peak / X_REF > STIFFENED        # the run did stiffen that far
        assert r.config.gain_schedule == s and r.summary()["config"]["gain_schedule"] == s
    assert "gain_schedule" not in runs[None].summary()["config"]


def test_law_schedule_sets_kp_by_eq_7_13_every_step(runs):
    """u_coil[n] = Kp(x_meas[n-1]) (r_sent[n] - x_meas[n-1]) (uncompensated)."""
    H = runs["law"].histories
    k1 = labelled_set().physical_stiffness
    xm = H.x_meas[:-1]
    k_t = k1 * (1 + 2 * np.abs(xm) / X_REF)
    expect = scheduled_kp(k_t) * (H.r_sent[1:] - xm)
    np.testing.assert_allclose(H.u_coil[1:], expect, rtol=1e-9, atol=1e-12)


def test_online_estimate_converges_to_a_spring_it_was_not_told():
    s = LoopSchedule("online", KP1, 1000.0, ACT.R, ACT.Bl)
    state = s.initial_state()
    t = np.arange(2000) * 1e-3
    x = 1e-3 * np.sin(2 * np.pi * t)
    for xi in x:
        k, state = s.stiffness(state, xi, 2500.0 * xi)
    assert k == pytest.approx(2500.0, rel=1e-6)
    assert 0 < FORGETTING < 1


def test_bad_schedule_is_a_named_error():
    with pytest.raises(SimulationError, match="gain_schedule"):
        Gains(gain_schedule="sometimes")
    with pytest.raises(SimulationError, match="online"):
        simulate(thesis_parameters(), structure=labelled_set(), ground_motion="sine:f=1,"
                 "a=0.5,T=1", gains={"kp": KP1, "gain_schedule": "law"},
                 specimen="friction", run={"compare_numerical": False,
                                           "divergence_limit": 0.05})


def test_cli_gain_schedule(tmp_path):
    import json

    from typer.testing import CliRunner

    from hid.cli.main import app
    from hid.io.paramfile import write_params

    p = tmp_path / "params.toml"
    write_params(thesis_parameters(), p)
    args = ["simulate", str(p), "--kp", f"{KP1}", "--set", "controller.k_i=0",
            "--set", "controller.scheme=none",
            "--ground-motion", "sine:f=1,a=0.5,T=1", "-o", str(tmp_path / "r.mcap"), "--json"]
    r = CliRunner().invoke(app, [*args, "--set", "controller.gain_schedule=online"])
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["config"]["gain_schedule"] == "online"
    bad = CliRunner().invoke(app, [*args, "--set", "controller.gain_schedule=maybe", "--force"])
    assert bad.exit_code == 2 and "--set controller.gain_schedule" in bad.stderr
    assert "Traceback" not in bad.stdout + bad.stderr
