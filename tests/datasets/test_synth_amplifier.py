"""Synthetic current-mode recordings contain the parameter set's current amplifier
(issue 23 item 3): their multisine line ratios against the PI inner loop's state space
written here, ``u = K_a (e + w_i q)``, ``e = G_c s - i``, ``q' = e``, states
[x, x', i, q], with the path delays of the parameter set."""

import numpy as np

from hid.datasets.synth import Run, SynthPlan, synthesize
from hid.models.params import thesis_parameters

#: exact periodic steady state vs the state space: round-off only
EXACT_REL = 1e-9
F_IC, F_IA, TAU_IS, TAU_XS = 150.0, 10.0, 1.3e-3, 2.0e-3


def pi_paths(ps, f):
    m, c, k, Bl, L, R, Gc = (float(ps[n]) for n in ("m", "c_m", "k", "Bl", "L", "R", "G_c"))
    Ka, wi = 2 * np.pi * F_IC * L - R, 2 * np.pi * F_IA
    A = np.array([[0, 1, 0, 0], [-k / m, -c / m, Bl / m, 0],
                  [0, -Bl / L, -(R + Ka) / L, Ka * wi / L], [0, 0, -1.0, 0]])
    B = np.array([0, 0, Ka * Gc / L, Gc])
    z = np.array([np.linalg.solve(2j * np.pi * fk * np.eye(4) - A, B) for fk in f])
    w = 2 * np.pi * f
    return z[:, 0] * np.exp(-1j * w * TAU_XS), z[:, 2] * np.exp(-1j * w * TAU_IS)


def _ratio(rec, out):
    per = int(round(rec.metadata["period_s"] * rec.fs))
    lines = np.round(np.array(rec.metadata["lines_hz"]) * per / rec.fs).astype(int)
    Y = np.fft.rfft(rec[out][-per:])[lines]
    S = np.fft.rfft(rec["stimulus"][-per:])[lines]
    return np.array(rec.metadata["lines_hz"]), Y / S


def test_current_mode_multisine_contains_the_pi_amplifier():
    ps = thesis_parameters()
    for letter in "cv":
        ps.set(f"tau_is_{letter}", TAU_IS, status="known")
        ps.set(f"tau_xs_{letter}", TAU_XS, status="known")
    ps.set("tau_xi_v", TAU_XS - TAU_IS, status="known")
    ps.set("f_ic", F_IC, status="known")
    ps.set("f_ia", F_IA, status="known")
    plan = SynthPlan(1000.0, [Run("ms", "current", "multisine", period=2.0, n_periods=3,
                                  f_hi=60.0)], [], noise=None)
    rec = synthesize(ps, plan).recordings[0]
    f, xs = _ratio(rec, "displacement")
    _, is_ = _ratio(rec, "current")
    want_x, want_i = pi_paths(ps, f)
    np.testing.assert_allclose(xs, want_x, rtol=EXACT_REL)
    np.testing.assert_allclose(is_, want_i, rtol=EXACT_REL)
    # not the ideal amplifier's flat G_c: the loop shows (peak, dip, roll-off) by > 5 %
    assert np.max(np.abs(np.abs(is_) / float(ps["G_c"]) - 1)) > 0.05
