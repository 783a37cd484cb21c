"""The current amplifier's finite bandwidth: an inner current loop around the coil.

In current mode (thesis section 5.1.2) the amplifier imposes the coil current ``G_c s``.
A real one does it with a voltage stage closing a current loop on its current monitor,
``u = K(s) (g s - i)``, around the coil and the moving mechanics::

    Z_e(s) i = u - Bl x',    (m s^2 + c_m s + k + S) x = Bl i - ...

Two loop laws are modelled, both with the DC gain ``i/s -> G_c``:

- **P loop**, ``K = K_a`` and the command scaled ``g = G_c (K_a + R) / K_a``;
- **PI loop**, ``K = K_a (1 + w_i / s)``, ``w_i = 2 pi f_ia`` (the integrator corner; what
  commercial current amplifiers use, for no DC current error) and ``g = G_c``.

``K_a = 2 pi f_ic L - R`` in both (``f_ic`` > R / (2 pi L)): ``f_ic`` (Hz) is the P part's
bandwidth with the coil blocked (``i/s = G_c / (1 + s/w_c)``, ``w_c = (K_a + R) / L``
for the plain coil); ``f_ia = 0`` is the P loop. The ideal amplifier is ``f_ic`` infinite
(``i/s = G_c`` at every frequency, hid's model without ``f_ic``). With the actuator's
current-mode input impedance ``Z_in = Z_e + Bl^2 s / (m s^2 + c_m s + k)``,
``beta = 1 / (K_a + R) = 1 / (2 pi f_ic L)`` and ``dz = Z_in - R``, the current monitor
over the stimulus (path ``is_c``) is ``i/s = g K / (K + Z_in)``::

    P:   i/s = G_c / (1 + beta dz)
    PI:  i/s = G_c (1 - beta R) (s + w_i) / (s + w_i (1 - beta R) + beta s dz)

and every stimulus path in current mode is ``Bl s^p / (m s^2 + c_m s + k) * i/s``
(:func:`current_mode_response`); the paths over the current monitor (``xi_c``) do not
contain the amplifier.

**Peak or notch at the current-mode resonance (Fig 5.7).** The thesis (section 5.2.1.3)
reads the current monitor as *peaking* at the current-mode eigenfrequency: "the amplifier
has to compensate for the resulting high back EMF by providing a higher current". Which
it shows depends on the loop law. The moving coil's motional impedance
``Bl^2 s / (m s^2 + c_m s + k)`` is an inductance ``Bl^2 / k`` well below the resonance,
a resistance ``Bl^2 / c_m`` at it and a capacitance above it. The P loop has no reactance
of its own: at the resonance the added resistance lowers the current, a **notch** of depth
``1 + beta Bl^2 / c_m``, and above it the first-order roll-off. The PI loop's integrator
is a capacitive reactance ``-j K_a w_i / w`` in series with that load: just below the
resonance the motional inductance cancels part of it and the loop's error shrinks, so the
current **peaks** (thesis actuator, f_ic = 200 Hz, f_ia = 20 Hz: ``|i/s| / G_c`` = 1.05
at 1.36 Hz against fn = 1.53 Hz), then dips at the resonance itself. The thesis's figure
is not in the extracted text; the fit (:mod:`hid.identification.amp_bandwidth`) chooses
the law the data support, or the ideal amplifier when they resolve none.

A displacement loop in current mode, ``s = Kp_c (r - x)`` (Kp_c in stimulus units per m),
has the characteristic polynomial (Z_e = N/D, Z_m = m s^2 + c_m s + k + S)::

    P:   (K_a D + N) Z_m + Bl^2 s D                 + Kp_c Bl G_c (K_a + R) D
    PI:  K_a (s + w_i) D Z_m + s N Z_m + Bl^2 s^2 D + Kp_c Bl G_c K_a (s + w_i) D

(:func:`loop_polynomials`, :func:`hid.models.current_loop.current_loop_polys`); with the
ideal amplifier ``Z_m + Kp_c Bl G_c``, stable for every Kp_c without delay: the finite
bandwidth is what bounds the gain.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from hid.models.coil import coil_impedance
from hid.models.polynomial import padd, pmul, trim

_OUT_POWER = {"x": 0, "v": 1, "a": 2}


class Actuator(Protocol):
    """What this module reads of an :class:`~hid.models.electromagnetic.EMActuator`
    (which imports this module, so it is not imported here)."""

    m: float
    c_m: float
    k: float
    L: float
    R: float
    Bl: float
    G_c: float
    f_ic: float | None
    f_ia: float | None

    def coil_impedance(self, freq_hz: np.ndarray) -> np.ndarray: ...

    def mech_impedance(self, freq_hz: np.ndarray, mode: str = ...) -> np.ndarray: ...

    def mech_poly(self, mode: str = ...) -> np.ndarray: ...


def is_ideal(f_ic: float | None) -> bool:
    """True for no finite bandwidth (None or infinite)."""
    return f_ic is None or not np.isfinite(f_ic)


def amplifier_of(act: Actuator, f_ic: float | None = None,
                 f_ia: float | None = None) -> tuple[float | None, float]:
    """``(f_ic, f_ia)``: the given ones, else the actuator's own; ``f_ia`` 0 (P loop)
    when neither gives one. An ideal ``f_ic`` (None or inf) comes back as None."""
    fic = act.f_ic if f_ic is None else f_ic
    fia = act.f_ia if f_ia is None else f_ia
    return (None if is_ideal(fic) else float(fic)), float(fia or 0.0)


def describe(f_ic: float | None, f_ia: float | None = None) -> str:
    """The amplifier model in words: ``"PI current loop, f_ic = 200 Hz, f_ia = 20 Hz"``,
    ``"P current loop, f_ic = ..."`` or ``"ideal current amplifier"``."""
    if is_ideal(f_ic):
        return "ideal current amplifier"
    if f_ia:
        return f"PI current loop, f_ic = {f_ic:.4g} Hz, f_ia = {f_ia:.4g} Hz"
    return f"P current loop, f_ic = {f_ic:.4g} Hz"


def loop_gain(act: Actuator, f_ic: float) -> float:
    """The inner loop's proportional gain K_a = 2 pi f_ic L - R (V/A) of bandwidth f_ic."""
    return 2 * np.pi * float(f_ic) * act.L - act.R


def beta(act: Actuator, f_ic: float | None) -> float:
    """``1 / (K_a + R) = 1 / (2 pi f_ic L)`` (1/ohm); 0 for the ideal amplifier."""
    return 0.0 if is_ideal(f_ic) else 1.0 / (2 * np.pi * float(f_ic) * act.L)


def monitor_shape(dz, s, b: float, w_i: float, R: float) -> np.ndarray:
    """``(i/s) / G_c`` from ``dz = Z_in - R`` at ``s`` (rad/s) for ``beta = b`` (1/ohm)
    and the integrator corner ``w_i`` (rad/s; 0 for the P loop): the module doc's two
    forms, 1 for ``b = 0``."""
    dz, s = np.asarray(dz, complex), np.asarray(s, complex)
    if not w_i:
        return 1.0 / (1.0 + b * dz)
    a = 1.0 - b * R
    return a * (s + w_i) / (s + w_i * a + b * s * dz)


def input_impedance(act: Actuator, freq_hz) -> np.ndarray:
    """Z_in(jw) = Z_e + Bl^2 s / (m s^2 + c_m s + k(w)): the current-mode coil's load."""
    f = np.asarray(freq_hz, dtype=float)
    s = 2j * np.pi * f
    return act.coil_impedance(f) + act.Bl ** 2 * s / act.mech_impedance(f, "current")


def current_monitor(act: Actuator, freq_hz, f_ic: float | None = None,
                    b: float | None = None, f_ia: float | None = None) -> np.ndarray:
    """The current monitor over the stimulus in current mode, i/s (A per stimulus unit),
    without the path's delay; ``b`` gives beta directly (else from ``f_ic``); ``f_ic``
    and ``f_ia`` default to the actuator's (ideal and P without them; ``inf`` forces
    the ideal amplifier)."""
    fic, fia = amplifier_of(act, f_ic, f_ia)
    bb = beta(act, fic) if b is None else float(b)
    f = np.asarray(freq_hz, dtype=float)
    dz = input_impedance(act, f) - act.R
    return act.G_c * monitor_shape(dz, 2j * np.pi * f, bb, 2 * np.pi * fia, act.R)


def current_mode_response(act: Actuator, path: str, freq_hz) -> np.ndarray:
    """A current-mode path over the stimulus (``xs_c``, ``vs_c``, ``as_c``, ``is_c``)
    with the actuator's amplifier, without the path's delay, for every coil model."""
    f = np.asarray(freq_hz, dtype=float)
    mon = current_monitor(act, f)
    if path[0] == "i":
        return mon
    s = 2j * np.pi * f
    return act.Bl * s ** _OUT_POWER[path[0]] * mon / act.mech_impedance(f, "current")


def loop_polynomials(act: Actuator, f_ic: float | None = None, spec_poly=None,
                     f_ia: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(plant, fb1)`` of the current-mode P loop ``plant + Kp_c fb1`` (module doc),
    highest power first; ``spec_poly`` the specimen's ``M s^2 + C s + K`` (none by
    default). :func:`hid.models.current_loop.current_loop_polys` is the loop's entry."""
    fic, fia = amplifier_of(act, f_ic, f_ia)
    zm = act.mech_poly("current") if spec_poly is None \
        else padd(act.mech_poly("current"), spec_poly)
    if fic is None:
        return trim(zm), np.array([act.Bl * act.G_c])
    n, d = coil_impedance(act).polys()
    ka = loop_gain(act, fic)
    bl2 = np.array([act.Bl ** 2, 0.0])
    if not fia:
        plant = padd(pmul(padd(ka * d, n), zm), pmul(bl2, d))
        q = (ka + act.R) * d
    else:
        q = pmul(ka * np.array([1.0, 2 * np.pi * fia]), d)      # K_a (s + w_i) D
        plant = padd(pmul(padd(q, pmul([1.0, 0.0], n)), zm), pmul(pmul(bl2, [1.0, 0.0]), d))
    return trim(plant), trim(act.Bl * act.G_c * q)


def current_mode_state_space(act: Actuator) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of the actuator in current mode inside its finite amplifier, in
    :meth:`~hid.models.electromagnetic.EMActuator.state_space`'s convention: inputs
    [stimulus, interface force F], outputs [x, x', x'', i]; states [x, x', i, q, z] with
    ``q`` the integral of the current error ``g s - i`` (PI loop only) and ``z`` the
    rational coil's loss-branch states (:meth:`hid.models.coil.CoilImpedance.branch_state_space`:
    ``v_b = C_b z + D_b i``, none for the plain coil)."""
    fic, fia = amplifier_of(act)
    m, c, k, Bl, L, R = act.m, act.c_m, act.k, act.Bl, act.L, act.R
    ka, wi = loop_gain(act, fic), 2 * np.pi * fia
    g = act.G_c if fia else act.G_c * (ka + R) / ka
    Ab, Bb, Cb, Db = coil_impedance(act).branch_state_space()
    nb = len(Ab)
    n = (4 if fia else 3) + nb
    A, B = np.zeros((n, n)), np.zeros((n, 2))
    A[0, 1] = 1.0
    A[1, :3] = [-k / m, -c / m, Bl / m]
    A[2, :3] = [0.0, -Bl / L, -(R + Db + ka) / L]
    B[1, 1], B[2, 0] = -1 / m, ka * g / L
    if fia:
        A[2, 3], A[3, 2], B[3, 0] = ka * wi / L, -1.0, g
    if nb:
        A[2, n - nb:] = -np.ravel(Cb) / L
        A[n - nb:, 2] = np.ravel(Bb)
        A[n - nb:, n - nb:] = Ab
    C = np.vstack([np.eye(n)[:2], A[1], np.eye(n)[2]])
    D = np.array([[0, 0], [0, 0], B[1], [0, 0]])
    return A, B, C, D


def current_mode_tf(act: Actuator, path: str) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) of a current-mode stimulus path with the actuator's finite amplifier
    (rational coils): ``den`` is the loop's plant, ``x/s = fb1 / plant`` and
    ``i/s = fb1 Z_m / (Bl plant)``."""
    plant, fb1 = loop_polynomials(act)
    if path[0] == "i":
        return trim(pmul(fb1, act.mech_poly("current")) / act.Bl), plant
    return trim(np.r_[fb1, np.zeros(_OUT_POWER[path[0]])]), plant


__all__ = ["current_monitor", "current_mode_response", "current_mode_tf",
           "current_mode_state_space",
           "loop_polynomials", "Actuator", "input_impedance", "loop_gain", "beta", "is_ideal",
           "amplifier_of", "describe", "monitor_shape"]
