"""The joint fit with the current amplifier in its current-mode paths (issue 23 item 3).

Independent generator: the current-mode paths (xs_c, is_c) come from the state space of
the actuator inside a PI current loop written here, ``u = K_a (e + w_i q)``,
``e = G_c s - i``, ``q' = e``, states [x, x', i, q]::

    m x'' = -k x - c_m x' + Bl i,    L i' = u - R i - Bl x',   K_a = 2 pi f_ic L - R;

the voltage-mode impedances (no current amplifier in them) come from the test helpers'
state space. The fit that resolves the amplifier from is_c recovers c_m and G_c; the
ideal-amplifier fit of the same displacement data is biased.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from hid.data.recording import FRF, Session
from hid.identification.fit import fit
from hid.models.electromagnetic import thesis_actuator

sys.path.insert(0, str(Path(__file__).parent))
from fit_helpers import noisy_frf  # noqa: E402

ACT = thesis_actuator()
F_IC, F_IA = 60.0, 3.0
#: c_m and G_c recovered within these relative errors (0.5 % line noise) ...
C_M_REL, G_C_REL = 0.02, 0.005
#: ... where the ideal-amplifier fit is off by more than this (relative)
C_M_BIAS = 0.15


def pi_paths(f):
    """(x/s, i/s) of the actuator in the PI current loop, no delay."""
    m, c, k, Bl, L, R, Gc = ACT.m, ACT.c_m, ACT.k, ACT.Bl, ACT.L, ACT.R, ACT.G_c
    Ka, wi = 2 * np.pi * F_IC * L - R, 2 * np.pi * F_IA
    A = np.array([[0, 1, 0, 0], [-k / m, -c / m, Bl / m, 0],
                  [0, -Bl / L, -(R + Ka) / L, Ka * wi / L], [0, 0, -1.0, 0]])
    B = np.array([0, 0, Ka * Gc / L, Gc])
    out = np.array([np.linalg.solve(2j * np.pi * fk * np.eye(4) - A, B) for fk in f])
    return out[:, 0], out[:, 2]


def table(f, h, path, rel, rng):
    sd = rel * np.abs(h)
    noise = sd * (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f))) / np.sqrt(2)
    roles = {"x": "displacement", "i": "current"}
    return FRF(f, h + noise, "stimulus", roles[path[0]], "current", variance=sd ** 2,
               name=path)


def session(with_monitor):
    rng = np.random.default_rng(11)
    f = np.geomspace(0.3, 300.0, 150)
    x, i = pi_paths(f)
    fz = np.geomspace(1.0, 500.0, 80)
    frfs = [table(f, x, "xs_c", 0.005, rng),
            noisy_frf(ACT, "ui_v", fz, 0.005, rng, name="z0"),
            noisy_frf(ACT, "ui_v", fz, 0.005, rng, added_mass=0.5, name="z1")]
    if with_monitor:
        frfs.append(table(f, i, "is_c", 0.005, rng))
    return Session(frfs=frfs)


@pytest.fixture(scope="module")
def fits():
    return {w: fit(session(w), n_starts=1, fit_delays=False) for w in (True, False)}


def test_fit_with_the_amplifier_recovers_c_m_and_g_c(fits):
    ps = fits[True].params
    assert ps.diagnostics["amplifier_in_fit"].startswith("PI current loop")
    assert ps["f_ic"] == pytest.approx(F_IC, rel=0.01)
    assert ps["f_ia"] == pytest.approx(F_IA, rel=0.05)
    assert ps["c_m"] == pytest.approx(ACT.c_m, rel=C_M_REL)
    assert ps["G_c"] == pytest.approx(ACT.G_c, rel=G_C_REL)
    assert abs(ps["c_m"] - ACT.c_m) < 4 * ps["c_m"].std     # the std carries the loop's
    assert not any("ideal amplifier" in str(p) for p in fits[True].problems)
    assert 0.7 < ps.diagnostics["reduced_chi2"] < 1.3        # the noise is what is left


def test_ideal_amplifier_fit_of_the_same_displacement_data_is_biased(fits):
    """Without the monitor the fit keeps the ideal amplifier, and c_m takes up the
    loop's electrical damping: the bias, shown beside the fit that contains the loop."""
    ideal, amp = fits[False].params, fits[True].params
    assert ideal.diagnostics["amplifier_in_fit"] == "ideal current amplifier"
    bias = ideal["c_m"] / ACT.c_m - 1
    print(f"c_m: truth {ACT.c_m:.4g}, with the PI amplifier {amp['c_m']:.4g}, "
          f"ideal amplifier {ideal['c_m']:.4g} N s/m ({100 * bias:+.1f} %)")
    assert abs(bias) > C_M_BIAS
    assert abs(ideal["c_m"] - ACT.c_m) > 10 * abs(amp["c_m"] - ACT.c_m)


def test_a_known_amplifier_is_held_in_the_fit():
    res = fit(session(False), known={"f_ic": F_IC, "f_ia": F_IA}, n_starts=1,
              fit_delays=False)
    ps = res.params
    assert ps.parameters["f_ic"].status == "known" and ps["f_ia"] == pytest.approx(F_IA)
    assert ps.diagnostics["amplifier_in_fit"] == (
        f"PI current loop, f_ic = {F_IC:.4g} Hz, f_ia = {F_IA:.4g} Hz")
    assert ps["c_m"] == pytest.approx(ACT.c_m, rel=C_M_REL)


def test_a_parameter_files_amplifier_is_held_without_a_monitor():
    """The displacement data of the PI session and a parameter file that carries the
    amplifier (estimated earlier): the fit's current-mode paths contain it, c_m comes out
    right, and the summary says it was held."""
    from dataclasses import replace

    from hid.identification.amp_words import amplifier_line
    from hid.models.params import thesis_parameters

    ps_in = thesis_parameters()            # an earlier fit's file: nothing held ...
    ps_in.parameters = {n: replace(p, status="estimated")
                        for n, p in ps_in.parameters.items() if not n.startswith("tau_")}
    ps_in.set("f_ic", F_IC, std=0.1, status="estimated")     # ... and its amplifier
    ps_in.set("f_ia", F_IA, std=0.01, status="estimated")
    ps = fit(session(False), params_in=ps_in, n_starts=1, fit_delays=False).params
    assert ps.diagnostics["amplifier_in_fit"].startswith("PI current loop")
    assert ps["c_m"] == pytest.approx(ACT.c_m, rel=C_M_REL)
    assert amplifier_line(ps).endswith("(held)")
