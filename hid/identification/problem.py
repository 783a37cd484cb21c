"""The data of a joint fit and the physics that predicts it, in one parameterisation.

A fit sees *items*: measured FRFs (each with per-line standard deviations and an
optional added mass) and free-decay results (decay rate and damped frequency with their
standard errors). Every item is predicted by :mod:`hid.models` from the same physical
parameters. Positive physical parameters are fitted as natural logarithms (scale-free,
never negative); delays ``tau_<path>`` are fitted in milliseconds. When no measurement
can split the voltage-mode damping, the fit varies ``c = c_m + K_d`` (:data:`DAMPING`),
scaling both with their split held; the coil model (:data:`COIL_NAMES`) and the LOG
creep add their own parameters.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid.data.recording import FRF
from hid.errors import DesignError
from hid.models.electromagnetic import EMActuator, decay_of_mechanics
from hid.models.hydraulic import HydraulicActuator

EM_NAMES = ("m", "c_m", "K_d", "k", "Bl", "L", "R", "G_c", "G_v")
EXTENDED_NAMES = ("L2", "R2")
#: coil model -> its extra parameters (see :mod:`hid.models.electromagnetic`)
COIL_NAMES = {"L": (), "L2R2": EXTENDED_NAMES, "LK": ("L2", "K_e"),
              "L2R2K": EXTENDED_NAMES + ("K_e",), "semi": ("K_s",)}
LOSSY_NAMES = ("L2", "R2", "K_s", "K_e", "creep")
#: the voltage-mode damping c = c_m + K_d, fitted instead of the two when the data hold
#: no current-mode measurement and no decay (they see only the sum)
DAMPING = "c"
HYD_NAMES = ("K_act", "p", "zeta_a", "omega_a")
DELAY_PREFIX = "tau_"
#: delays are fitted in ms so that their steps are O(1) like the log-parameters
DELAY_SCALE = 1e-3
#: paths without a delay parameter (an analyser measures voltage and current together)
NO_DELAY = ("ui_v",)


@dataclass
class FRFItem:
    """One measured FRF in the fit, restricted to the fit band."""

    frf: FRF
    sigma: np.ndarray          # std of the real and of the imaginary part of each line
    weight_source: str         # 'variance', 'coherence' or 'relative'
    added_mass: float = 0.0    # kg on the moving part during this measurement
    scale: float = 1.0         # noise scale re-estimated when weights are only relative
    fit_delay: bool = True     # False: a table without a time base, delay not asked for

    @property
    def path(self) -> str:
        return self.frf.path

    @property
    def delay_name(self) -> str | None:
        return None if self.path in NO_DELAY or not self.fit_delay else DELAY_PREFIX + self.path

    @property
    def label(self) -> str:
        return self.frf.name or self.path


@dataclass
class DecayItem:
    """A free decay's decay rate a (1/s) and damped frequency w_d (rad/s) with std."""

    a: float
    wd: float
    std_a: float
    std_wd: float
    added_mass: float = 0.0
    label: str = "decay"


@dataclass
class Problem:
    """Which parameters exist, which are free, and the items to explain."""

    actuator: str
    items: list[FRFItem]
    decays: list[DecayItem]
    values: dict[str, float]            # every model parameter (SI), free or fixed
    free: list[str] = field(default_factory=list)
    coil: str = "L"                     # a key of COIL_NAMES
    creep: bool = False
    amp: tuple[str, ...] = ()           # the current amplifier's f_ic (, f_ia) in the fit
    amp_fit: Any = None                 # its own fit to the monitor (amp_bandwidth)

    @property
    def extended(self) -> bool:
        return self.coil in ("L2R2", "LK", "L2R2K")

    @property
    def physical(self) -> tuple[str, ...]:
        if self.actuator == "hydraulic":
            return HYD_NAMES
        return EM_NAMES + COIL_NAMES[self.coil] + (("creep",) if self.creep else ()) + self.amp

    def delay_names(self) -> list[str]:
        out: list[str] = []
        for it in self.items:
            if it.delay_name and it.delay_name not in out:
                out.append(it.delay_name)
        return out

    def all_names(self) -> list[str]:
        return list(self.physical) + self.delay_names()

    # -- parameterisation ------------------------------------------------------------
    def theta(self, values: dict[str, float] | None = None) -> np.ndarray:
        v = values or self.values
        return np.array([to_theta(n, total_damping(v) if n == DAMPING else v[n])
                         for n in self.free])

    def with_theta(self, theta: np.ndarray) -> dict[str, float]:
        v = dict(self.values)
        for n, t in zip(self.free, theta, strict=True):
            v[n] = from_theta(n, t)
        if DAMPING in self.free:  # c scales c_m and K_d together; their split stays put
            c0 = total_damping(self.values)
            share = self.values["c_m"] / c0 if c0 > 0 else 1.0
            v["c_m"], v["K_d"] = share * v[DAMPING], (1.0 - share) * v[DAMPING]
        return v

    # -- predictions -----------------------------------------------------------------
    def predict(self, values: dict[str, float], item: FRFItem) -> np.ndarray:
        tau = values.get(item.delay_name, 0.0) if item.delay_name else 0.0
        try:
            return predict_path(self.actuator, values, item.path, item.frf.freq_hz,
                                item.added_mass, tau)
        except (OverflowError, DesignError):  # a trial step far outside the physical range
            return np.full(item.frf.freq_hz.shape, np.nan, dtype=complex)

    def predict_decay(self, values: dict[str, float], item: DecayItem) -> tuple[float, float]:
        """(a, w_d) of the current-off decay: the poles of m s^2 + c_m s + k."""
        return decay_of_mechanics(values["m"] + item.added_mass, values["c_m"], values["k"])


def total_damping(values: dict[str, float]) -> float:
    """c = c_m + K_d, the damping every voltage-mode measurement sees."""
    return values["c_m"] + values["K_d"]


def is_delay(name: str) -> bool:
    return name.startswith(DELAY_PREFIX)


def to_theta(name: str, value: float) -> float:
    return value / DELAY_SCALE if is_delay(name) else float(np.log(value))


#: |log-parameter| beyond which exp() would overflow; an unbounded step is clipped there
_THETA_MAX = 700.0


def from_theta(name: str, theta: float) -> float:
    if is_delay(name):
        return theta * DELAY_SCALE
    return float(np.exp(np.clip(theta, -_THETA_MAX, _THETA_MAX)))


def em_actuator(values: dict[str, float], added_mass: float = 0.0) -> EMActuator:
    """An :class:`EMActuator` from a value dict (delays are applied by the caller)."""
    return EMActuator(values["m"] + added_mass, values["c_m"], values["K_d"], values["k"],
                      values["Bl"], values["L"], values["R"], values["G_c"], values["G_v"],
                      values.get("L2"), values.get("R2"), {}, values.get("K_s"),
                      values.get("creep"), values.get("K_e"), values.get("f_ic"),
                      values.get("f_ia"))


def predict_path(actuator: str, values: dict[str, float], path: str, freq_hz: np.ndarray,
                 added_mass: float = 0.0, tau: float = 0.0) -> np.ndarray:
    """Model response of ``path`` at ``freq_hz`` with a pure delay ``tau``."""
    if actuator == "hydraulic":
        h = HydraulicActuator(values["K_act"], values["p"], values["zeta_a"],
                              values["omega_a"]).response_ux(freq_hz)
    else:
        h = em_actuator(values, added_mass).response(path, freq_hz, delay=False)
    if tau:
        h = h * np.exp(-2j * np.pi * np.asarray(freq_hz) * tau)
    return h
