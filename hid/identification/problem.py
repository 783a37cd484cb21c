"""The data of a joint fit and the physics that predicts it, in one parameterisation.

A fit sees *items*: measured FRFs (each with per-line standard deviations and an
optional added mass) and free-decay results (decay rate and damped frequency with their
standard errors). Every item is predicted by :mod:`hid.models` from the same physical
parameters. Positive physical parameters are fitted as natural logarithms (scale-free,
never negative); delays ``tau_<path>`` are fitted in milliseconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hid.datasets.recording import FRF
from hid.models.electromagnetic import EMActuator, decay_of_mechanics
from hid.models.hydraulic import HydraulicActuator

EM_NAMES = ("m", "c_m", "K_d", "k", "Bl", "L", "R", "G_c", "G_v")
EXTENDED_NAMES = ("L2", "R2")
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

    @property
    def path(self) -> str:
        return self.frf.path

    @property
    def delay_name(self) -> str | None:
        return None if self.path in NO_DELAY else DELAY_PREFIX + self.path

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
    extended: bool = False

    @property
    def physical(self) -> tuple[str, ...]:
        if self.actuator == "hydraulic":
            return HYD_NAMES
        return EM_NAMES + (EXTENDED_NAMES if self.extended else ())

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
        return np.array([to_theta(n, v[n]) for n in self.free])

    def with_theta(self, theta: np.ndarray) -> dict[str, float]:
        v = dict(self.values)
        for n, t in zip(self.free, theta, strict=True):
            v[n] = from_theta(n, t)
        return v

    # -- predictions -----------------------------------------------------------------
    def predict(self, values: dict[str, float], item: FRFItem) -> np.ndarray:
        tau = values.get(item.delay_name, 0.0) if item.delay_name else 0.0
        return predict_path(self.actuator, values, item.path, item.frf.freq_hz,
                            item.added_mass, tau)

    def predict_decay(self, values: dict[str, float], item: DecayItem) -> tuple[float, float]:
        """(a, w_d) of the current-off decay: the poles of m s^2 + c_m s + k."""
        return decay_of_mechanics(values["m"] + item.added_mass, values["c_m"], values["k"])


def is_delay(name: str) -> bool:
    return name.startswith(DELAY_PREFIX)


def to_theta(name: str, value: float) -> float:
    return value / DELAY_SCALE if is_delay(name) else float(np.log(value))


def from_theta(name: str, theta: float) -> float:
    return theta * DELAY_SCALE if is_delay(name) else float(np.exp(theta))


def em_actuator(values: dict[str, float], added_mass: float = 0.0) -> EMActuator:
    """An :class:`EMActuator` from a value dict (delays are applied by the caller)."""
    return EMActuator(values["m"] + added_mass, values["c_m"], values["K_d"], values["k"],
                      values["Bl"], values["L"], values["R"], values["G_c"], values["G_v"],
                      values.get("L2"), values.get("R2"))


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
