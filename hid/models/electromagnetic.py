"""The electromagnetic (voice-coil) actuator of thesis section 3.4.

Equations (SI)::

    m x'' + c x' + k x = Bl i - F           (coil and moving parts)
    u - Bl x' = L di/dt + R i               (coil circuit; u = G_v * stimulus)

In **voltage** mode the amplifier imposes the coil voltage ``u = G_v s`` and the damping
is ``c = c_m + K_d`` (mechanical plus eddy-current). In **current** mode it imposes the
coil current ``i = G_c s``: back EMF and inductance drop out and the damping is ``c_m``.
In **current-off** mode the coil is open: a free decay with ``m, c_m, k``.

Path names are ``<output><input>_<mode>`` with x displacement, v velocity,
a acceleration, i coil current, s stimulus, u coil voltage, and mode c/v/o (see
:func:`hid.data.recording.path_name`). Each path may carry its own pure delay
``tau_<path>`` from the parameter set.

The coil is ``R + L s`` or one of three lossy-inductance models of a real voice coil,
whose eddy currents in the pole piece make the resistance rise and the inductance fall
with frequency:

- **L2R2** (``L2``, ``R2``; the extended coil model): ``R + L s + (R2 L2 s)/(R2 + L2 s)``;
- **L2R2K** (``L2``, ``R2``, ``K_e``; the parallel lossy inductance of commercial analysers):
  ``R + L s + (L2 s || R2 || K_e sqrt(s))``, and **LK** without ``R2``:
  ``R + L s + (L2 s || K_e sqrt(s))``; the parallel branch vanishes as ``L2 s`` at low
  frequency, so the impedance tends to ``R`` with no added resistance below the
  eddy-current range, and follows ``K_e sqrt(s)`` where that is the smallest branch;
- **semi-inductance** (``K_s``; Vanderkooy's eddy-current limit, the ``K sqrt(jw)`` term of
  Wright's and Leach's models): ``R + L s + K_s sqrt(s)``; its real part grows as
  ``K_s sqrt(w/2)``, the inductance it adds falls as ``K_s / sqrt(2 w)`` (it adds
  resistance at every frequency, 0.1-0.5 ohm at a woofer's resonance).

Every coil model tends to ``R`` at DC: ``R`` is the coil's DC resistance, Re.

The suspension may creep (``creep`` = lambda, the LOG model of Knudsen and Jensen): the
compliance rises at low frequency as ``1/k(w) = (1/k) (1 - lambda log10(j w / w_ref))``
with ``w_ref`` = 2 pi :data:`CREEP_REF_HZ`, so ``k`` is the stiffness at ``w_ref``. Lossy
coils and creep are not rational in s: their responses are evaluated directly in the
frequency domain (:meth:`EMActuator.response`); :meth:`EMActuator.tf` and the state space
exist for the rational models only.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from hid.arguments import is_real, shown
from hid.errors import DesignError
from hid.models.params import ParameterSet
from hid.models.polynomial import freqresp, padd, pmul, trim

#: every path the model predicts
PATHS = ("xs_c", "vs_c", "as_c", "is_c", "xi_c", "vi_c", "ai_c",
         "xs_v", "vs_v", "as_v", "is_v", "xi_v", "vi_v", "ai_v", "ui_v")

_OUT_POWER = {"x": 0, "v": 1, "a": 2}
#: reference frequency of the LOG creep model (Hz): k is the stiffness there
CREEP_REF_HZ = 1.0


#: the optional parameters of EMActuator (None: not in the model)
_OPTIONAL = ("L2", "R2", "K_s", "creep", "K_e", "f_ic", "f_ia")


@dataclass(frozen=True)
class EMActuator:
    """Physical parameters of an electromagnetic actuator (SI), plus per-path delays.

    Parameters
    ----------
    m : float
        Moving mass, kg.
    c_m : float
        Mechanical damping (the damping in current mode), N s/m.
    K_d : float
        Eddy-current damping, N s/m; the voltage-mode damping is ``c_m + K_d``.
    k : float
        Suspension stiffness, N/m (with creep: the stiffness at 1 Hz).
    Bl : float
        Force constant, N/A (equal to the back-EMF constant, V s/m).
    L : float
        Coil inductance, H.
    R : float
        Coil resistance, ohm.
    G_c : float, default 1.0
        Current-mode amplifier gain, A per stimulus unit.
    G_v : float, default 1.0
        Voltage-mode amplifier gain, V per stimulus V.
    L2, R2 : float, optional
        Parallel inductance (H) and resistance (ohm) of the extended (L2R2) coil model;
        None for the plain ``R + L s`` coil.
    delays : dict of str to float, optional
        Pure delay of each path, s, keyed by path name (e.g. ``"xs_v"``); a path not
        listed has none.
    K_s : float, optional
        Semi-inductance, ohm s^0.5 (coil ``R + L s + K_s sqrt(s)``); None for none.
    creep : float, optional
        Suspension creep lambda of the LOG model (dimensionless); None for none.
    K_e : float, optional
        Semi-inductance in parallel with ``L2`` (and ``R2`` if given: the L2R2K coil; else
        the LK coil), ohm s^0.5; None for none.
    f_ic, f_ia : float, optional
        The current amplifier's inner loop (:mod:`hid.models.current_amp`): its bandwidth
        with the coil blocked and its integrator corner, Hz; ``f_ic`` None for the ideal
        amplifier, ``f_ia`` None or 0 for a P loop. The current-mode stimulus paths
        contain it.
    """

    m: float
    c_m: float
    K_d: float
    k: float
    Bl: float
    L: float
    R: float
    G_c: float = 1.0
    G_v: float = 1.0
    L2: float | None = None
    R2: float | None = None
    delays: dict[str, float] = field(default_factory=dict)
    K_s: float | None = None
    creep: float | None = None
    K_e: float | None = None
    f_ic: float | None = None
    f_ia: float | None = None

    def __post_init__(self) -> None:
        """Every parameter a finite real number (the optional ones may be None), every
        delay too; else a one-line DesignError naming it."""
        for name in ("m", "c_m", "K_d", "k", "Bl", "L", "R", "G_c", "G_v", "L2", "R2",
                     "K_s", "creep", "K_e", "f_ia"):
            value = getattr(self, name)
            if value is None and name in _OPTIONAL:
                continue
            if not is_real(value) or not np.isfinite(value):
                raise DesignError(f"EMActuator: {name} = {shown(value)} must be a finite "
                                  "number (SI)")
        if not isinstance(self.delays, dict) or not all(
                isinstance(k, str) and is_real(v) and np.isfinite(v)
                for k, v in self.delays.items()):
            raise DesignError(f"EMActuator: delays = {shown(self.delays)} must map path "
                              "names to finite delays in seconds (for example {'xs_v': 0.002})")
        self._check_amplifier()

    def _check_amplifier(self) -> None:
        """f_ic None, inf or above R / (2 pi L) (a positive loop gain); f_ia >= 0."""
        if self.f_ia is not None and self.f_ia < 0:
            raise DesignError(f"EMActuator: f_ia = {shown(self.f_ia)} Hz must be >= 0 (0 for "
                              "a P current loop)")
        f = self.f_ic
        if f is None or (is_real(f) and f == np.inf):
            return
        lo = self.R / (2 * np.pi * self.L) if self.L > 0 else np.inf
        if not is_real(f) or not np.isfinite(f) or not f > lo:
            raise DesignError(f"EMActuator: f_ic = {shown(f)} Hz must exceed R / (2 pi L) = "
                              f"{lo:.4g} Hz (the current loop's gain K_a = 2 pi f_ic L - R "
                              "> 0), or be left out for an ideal amplifier")

    @property
    def finite_amplifier(self) -> bool:
        """True when the current amplifier has a finite bandwidth ``f_ic``."""
        return self.f_ic is not None and bool(np.isfinite(self.f_ic))

    @classmethod
    def from_params(cls, ps: ParameterSet) -> EMActuator:
        """Build from a parameter set; a missing required parameter is a DesignError."""
        if ps.actuator != "electromagnetic":
            raise DesignError(f"parameter set is for a {ps.actuator} actuator, not electromagnetic")
        need = ("m", "c_m", "K_d", "k", "Bl", "L", "R")
        missing = [n for n in need if n not in ps]
        if missing:
            raise DesignError(f"parameter set lacks {', '.join(missing)}")
        return cls(ps["m"], ps["c_m"], ps["K_d"], ps["k"], ps["Bl"], ps["L"], ps["R"],
                   ps.get("G_c", 1.0), ps.get("G_v", 1.0), ps.get("L2"), ps.get("R2"),
                   dict(ps.delays), ps.get("K_s"), ps.get("creep"), ps.get("K_e"),
                   ps.get("f_ic"), ps.get("f_ia"))

    @property
    def c(self) -> float:
        """Total damping in voltage mode, c_m + K_d."""
        return self.c_m + self.K_d

    def damping(self, mode: str) -> float:
        return self.c if mode == "voltage" else self.c_m

    def with_specimen(self, K: float = 0.0, C: float = 0.0, M: float = 0.0) -> EMActuator:
        """The actuator with a rigidly attached linear specimen (stiffness, damping, mass).

        Specimen damping is added to the mechanical damping, so it counts in every mode.
        """
        return replace(self, m=self.m + M, c_m=self.c_m + C, k=self.k + K)

    def delay(self, path: str) -> float:
        return float(self.delays.get(path, 0.0))

    @property
    def rational(self) -> bool:
        """False with a semi-inductance or creep (no polynomial transfer function)."""
        return not self.K_s and not self.creep and not self.K_e

    # -- direct frequency-domain evaluation -------------------------------------------
    def coil_impedance(self, freq_hz: np.ndarray) -> np.ndarray:
        """Blocked electrical impedance Z_e(jw) of the coil (every coil model)."""
        s = 2j * np.pi * np.asarray(freq_hz, dtype=float)
        z = self.R + self.L * s
        if self.L2 is not None and self.K_e:
            with np.errstate(divide="ignore", invalid="ignore"):
                y = 1.0 / (self.L2 * s) + 1.0 / (self.K_e * np.sqrt(s))
                if self.R2 is not None:
                    y = y + 1.0 / self.R2
                z = z + np.where(s == 0, 0.0, 1.0 / y)
        elif self.L2 is not None and self.R2 is not None:
            z = z + self.R2 * self.L2 * s / (self.R2 + self.L2 * s)
        if self.K_s:
            z = z + self.K_s * np.sqrt(s)
        return z

    def stiffness(self, freq_hz: np.ndarray) -> np.ndarray:
        """Complex suspension stiffness k(w); k itself without creep."""
        f = np.asarray(freq_hz, dtype=float)
        if not self.creep:
            return np.full(f.shape, self.k, dtype=complex)
        return self.k / (1.0 - self.creep * np.log10(1j * f / CREEP_REF_HZ))

    def mech_impedance(self, freq_hz: np.ndarray, mode: str = "voltage") -> np.ndarray:
        """m s^2 + c s + k(w): force over displacement, with the damping of ``mode``."""
        s = 2j * np.pi * np.asarray(freq_hz, dtype=float)
        return self.m * s ** 2 + self.damping(mode) * s + self.stiffness(freq_hz)

    def _direct(self, path: str, freq_hz: np.ndarray) -> np.ndarray:
        """The transfer function of :meth:`tf`, evaluated directly at jw (any coil)."""
        out, inp, mode = path[0], path[1], path[3]
        s = 2j * np.pi * np.asarray(freq_hz, dtype=float)
        pw = s ** _OUT_POWER.get(out, 0)
        if mode == "c" and inp == "s" and self.finite_amplifier:
            from hid.models.current_amp import current_mode_response

            return current_mode_response(self, path, freq_hz)
        if mode == "c":
            if out == "i":
                return np.full(s.shape, self.G_c, dtype=complex)
            return self.Bl * (self.G_c if inp == "s" else 1.0) * pw / self.mech_impedance(
                freq_hz, "current")
        mech = self.mech_impedance(freq_hz, "voltage")
        ze = self.coil_impedance(freq_hz)
        if path == "ui_v":
            return ze + self.Bl ** 2 * s / mech
        if inp == "i":
            return self.Bl * pw / mech
        char = ze * mech + self.Bl ** 2 * s
        if out == "i":
            return self.G_v * mech / char
        return self.G_v * self.Bl * pw / char

    # -- polynomials ------------------------------------------------------------
    def mech_poly(self, mode: str = "voltage") -> np.ndarray:
        """m s^2 + c s + k with the damping of ``mode``."""
        return np.array([self.m, self.damping(mode), self.k])

    def coil_poly(self) -> tuple[np.ndarray, np.ndarray]:
        """Coil impedance Z_e(s) as (numerator, denominator)."""
        zl = np.array([self.L, self.R])
        if self.L2 is None or self.R2 is None:
            return zl, np.array([1.0])
        den = np.array([self.L2, self.R2])
        return padd(pmul(zl, den), np.array([self.R2 * self.L2, 0.0])), den

    def plant_poly(self, load: np.ndarray | None = None, plain_coil: bool = False) -> np.ndarray:
        """Voltage-mode plant polynomial ``Z_num (m s^2 + c s + k + S) + Bl^2 s Z_den``.

        ``x P = Bl Z_den u - Z_num F_ext`` with the specimen ``S`` (``load``, a polynomial
        in s; none by default) rigidly attached: the one place the plant's characteristic
        polynomial is written. ``plain_coil`` uses ``Z = R + L s`` whatever the coil model
        (the loop models of :mod:`hid.models.control` and :mod:`hid.models.loop`).
        """
        zn, zd = (np.array([self.L, self.R]), np.array([1.0])) if plain_coil \
            else self.coil_poly()
        mech = self.mech_poly("voltage") if load is None \
            else padd(self.mech_poly("voltage"), load)
        return trim(padd(pmul(zn, mech), pmul(np.array([self.Bl ** 2, 0.0]), zd)))

    def char_poly(self) -> np.ndarray:
        """Voltage-mode open-loop denominator Z_num M + Bl^2 s Z_den (:meth:`plant_poly`).

        For the plain coil this is eq 3.20's
        ``mL s^3 + (mR + cL) s^2 + (kL + cR + Bl^2) s + kR``.
        """
        return self.plant_poly()

    def tf(self, path: str) -> tuple[np.ndarray, np.ndarray]:
        """(num, den) of a path without its delay; see the module doc for names."""
        if not self.rational:
            raise DesignError("tf: a semi-inductance or creep has no rational transfer "
                              "function; use response()")
        if path not in PATHS:
            raise DesignError(f"unknown path '{path}'; known: {', '.join(PATHS)}")
        out, inp, mode = path[0], path[1], path[3]
        if mode == "c" and inp == "s" and self.finite_amplifier:
            from hid.models.current_amp import current_mode_tf

            return current_mode_tf(self, path)
        if mode == "c":
            mech = self.mech_poly("current")
            if out == "i":  # current monitor over stimulus: the amplifier gain
                return np.array([self.G_c]), np.array([1.0])
            gain = self.Bl * (self.G_c if inp == "s" else 1.0)
            return np.r_[gain, np.zeros(_OUT_POWER[out])], mech
        mech = self.mech_poly("voltage")
        zn, zd = self.coil_poly()
        den = self.char_poly()
        if path == "ui_v":  # electrical impedance, coil voltage over current
            return den, trim(pmul(mech, zd))
        if inp == "i":
            return np.r_[self.Bl, np.zeros(_OUT_POWER[out])], mech
        if out == "i":
            return trim(self.G_v * pmul(mech, zd)), den
        num = self.G_v * self.Bl * pmul(zd, np.r_[1.0, np.zeros(_OUT_POWER[out])])
        return trim(num), den

    def response(self, path: str, freq_hz: np.ndarray, delay: bool = True) -> np.ndarray:
        """Complex frequency response of ``path`` at ``freq_hz``, with its delay by default."""
        if not self.rational:
            if path not in PATHS:
                raise DesignError(f"unknown path '{path}'; known: {', '.join(PATHS)}")
            h = self._direct(path, freq_hz)
            tau = self.delay(path) if delay else 0.0
            return h * np.exp(-2j * np.pi * np.asarray(freq_hz, float) * tau) if tau else h
        num, den = self.tf(path)
        return freqresp(num, den, 2 * np.pi * np.asarray(freq_hz, dtype=float),
                        self.delay(path) if delay else 0.0)

    def frf(self, path: str, freq_hz: np.ndarray, delay: bool = True):
        """The model's prediction as an :class:`~hid.data.recording.FRF`."""
        from hid.data.recording import FRF

        roles = {"x": "displacement", "v": "velocity", "a": "acceleration", "i": "current",
                 "s": "stimulus", "u": "voltage"}
        modes = {"c": "current", "v": "voltage", "o": "current-off"}
        return FRF(np.asarray(freq_hz, float), self.response(path, freq_hz, delay),
                   roles[path[1]], roles[path[0]], modes[path[3]], name=f"model {path}")

    # -- state space --------------------------------------------------------------
    def state_space(self, mode: str = "voltage") -> tuple[np.ndarray, ...]:
        """Continuous (A, B, C, D) with inputs [stimulus, interface force F].

        voltage mode: states [x, x', i]; current and current-off: states [x, x']
        (current-off ignores the stimulus); current mode with a finite amplifier:
        the states of :func:`hid.models.current_amp.current_mode_state_space` (plain coil).
        Outputs: [x, x', x'', i].
        """
        m, k, Bl = self.m, self.k, self.Bl
        if mode == "voltage":
            if self.L2 is not None or not self.rational:
                raise DesignError("state_space: lossy coil models and creep are "
                                  "frequency-domain only")
            c, L, R = self.c, self.L, self.R
            A = np.array([[0, 1, 0], [-k / m, -c / m, Bl / m], [0, -Bl / L, -R / L]])
            B = np.array([[0, 0], [0, -1 / m], [self.G_v / L, 0]])
            C = np.vstack([np.eye(3)[:2], A[1], np.eye(3)[2]])
            D = np.array([[0, 0], [0, 0], B[1], [0, 0]])
            return A, B, C, D
        if mode not in ("current", "current-off"):
            raise DesignError(f"mode '{mode}' is not voltage, current or current-off")
        if mode == "current" and self.finite_amplifier:
            if not self.rational:
                raise DesignError("state_space: a semi-inductance or creep is "
                                  "frequency-domain only")
            from hid.models.current_amp import current_mode_state_space

            return current_mode_state_space(self)
        gc = self.G_c if mode == "current" else 0.0
        c = self.c_m
        A = np.array([[0, 1], [-k / m, -c / m]])
        B = np.array([[0, 0], [Bl * gc / m, -1 / m]])
        C = np.vstack([np.eye(2), A[1], [0, 0]])
        D = np.array([[0, 0], [0, 0], B[1], [gc, 0]])
        return A, B, C, D

    def poles(self, mode: str = "voltage") -> np.ndarray:
        return np.linalg.eigvals(self.state_space(mode)[0])


def decay_of_mechanics(m: float, c: float, k: float) -> tuple[float, float]:
    """(decay rate a, damped frequency w_d) of the roots ``-a +- j w_d`` of m s^2 + c s + k.

    ``a = c / 2m`` and ``w_d = sqrt(k/m - a^2)``. Overdamped (real roots ``-a +- b``), the
    second value is ``-b``: negative, so a fit can pass continuously through critical
    damping. :func:`mechanics_from_poles` is the inverse.
    """
    a = c / (2.0 * m)
    w2 = k / m - a * a
    return a, float(np.sqrt(w2)) if w2 > 0 else -float(np.sqrt(-w2))


def mechanics_from_poles(m: float, decay_rate: float, omega_n: float) -> tuple[float, float]:
    """(c, k) of ``m s^2 + c s + k`` whose roots are ``-decay_rate +- j w_d``.

    With ``|s| = omega_n``: ``c = 2 m decay_rate`` and ``k = m omega_n^2``; a current-off
    decay gives (c_m, k), a current-mode resonance the same, a voltage-mode one (c, k).
    """
    return 2.0 * m * decay_rate, m * omega_n ** 2


def thesis_actuator() -> EMActuator:
    """The actuator of thesis chapter 5 (c_m 5, c 11 N s/m) with its ~2 ms delays.

    Returns
    -------
    EMActuator
        Built from :func:`hid.models.params.thesis_parameters`.
    """
    from hid.models.params import thesis_parameters

    return EMActuator.from_params(thesis_parameters())
