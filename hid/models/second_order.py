"""A generic second-order plant: a mass–spring–damper driven through an input gain.

``m x'' + c x' + k x = g u`` with ``u`` a force or a voltage (any rig that is not an
electrodynamic actuator with a coil hid models: a shaker table driven open loop, an
electronic circuit such as the Silverbox benchmark, a pendulum). Without the mass on its
own the data fix three numbers, which are the parameters here:

- ``fn = sqrt(k/m) / 2 pi`` (Hz), the undamped natural frequency;
- ``zeta = c / (2 sqrt(k m))``, the damping ratio;
- ``gain = g / k``, the static gain (displacement per unit input at DC).

The transfer function is ``x/u = gain wn^2 / (s^2 + 2 zeta wn s + wn^2)``; a velocity or
acceleration output multiplies it by ``s`` or ``s^2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.errors import SchemaError

#: measured output -> power of s applied to the displacement response
OUTPUT_POWER = {"displacement": 0, "velocity": 1, "acceleration": 2}
#: the parameters, their units (per unit of the input) and meanings
PARAMETERS = {"fn": ("Hz", "undamped natural frequency sqrt(k/m)/2pi"),
              "zeta": ("1", "damping ratio c/(2 sqrt(k m))"),
              "gain": ("m/unit", "static gain g/k: displacement per unit input at DC")}


@dataclass(frozen=True)
class SecondOrderPlant:
    """``x/u = gain wn^2 / (s^2 + 2 zeta wn s + wn^2)``, ``wn = 2 pi fn``.

    Parameters
    ----------
    fn : float
        Undamped natural frequency, Hz (> 0).
    zeta : float
        Damping ratio (> 0; under 1 for a decay that rings).
    gain : float
        Static gain, output displacement per unit input (m/N or m/V); its sign is the
        polarity of the sensor.
    output : str, default "displacement"
        What is measured: ``"displacement"``, ``"velocity"`` or ``"acceleration"``.
    """

    fn: float
    zeta: float
    gain: float
    output: str = "displacement"

    def __post_init__(self) -> None:
        if self.output not in OUTPUT_POWER:
            raise SchemaError(f"output = {self.output!r}: use displacement, velocity or "
                              "acceleration")
        for name in ("fn", "zeta"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and 0 < v < np.inf):
                raise SchemaError(f"{name} = {v!r}: must be a finite number > 0")
        if not (isinstance(self.gain, int | float) and np.isfinite(self.gain)):
            raise SchemaError(f"gain = {self.gain!r}: must be a finite number")

    @property
    def wn(self) -> float:
        """Undamped natural frequency, rad/s."""
        return 2 * np.pi * self.fn

    def tf(self) -> tuple[np.ndarray, np.ndarray]:
        """``(num, den)`` in descending powers of s (output over input)."""
        wn = self.wn
        num = np.zeros(OUTPUT_POWER[self.output] + 1)
        num[0] = self.gain * wn ** 2
        return num, np.array([1.0, 2 * self.zeta * wn, wn ** 2])

    def frf(self, freq_hz: np.ndarray) -> np.ndarray:
        """Complex response at ``freq_hz`` (Hz)."""
        s = 2j * np.pi * np.asarray(freq_hz, dtype=float)
        wn = self.wn
        h = self.gain * wn ** 2 / (s ** 2 + 2 * self.zeta * wn * s + wn ** 2)
        return h * s ** OUTPUT_POWER[self.output]

    def poles(self) -> np.ndarray:
        """The two poles, rad/s."""
        return np.roots(self.tf()[1])

    def foh(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """``(num_z, den_z)`` sampled at step ``h`` with a first-order hold (the input
        linear between samples), in closed form from the poles (no matrix exponential:
        ``H_foh(z) = (z-1)^2 / (h z) Z{H(s)/s^2}``, Franklin, Powell & Workman 1998)."""
        p1, p2 = self.poles().astype(complex)
        if abs(p1 - p2) < 1e-9 * abs(p1):   # critically damped: the general routine
            from scipy import signal

            num, den, _ = signal.cont2discrete(self.tf(), h, method="foh")
            return np.squeeze(num), np.asarray(den, dtype=float)
        n, power = self.gain * self.wn ** 2, OUTPUT_POWER[self.output]
        # H(s)/s^2 = A/s^2 + B/s + C1/(s-p1) + C2/(s-p2)
        a = n / (p1 * p2) if power == 0 else 0.0
        b = {0: n * (p1 + p2) / (p1 * p2) ** 2, 1: n / (p1 * p2), 2: 0.0}[power]
        c1 = n * p1 ** power / (p1 ** 2 * (p1 - p2))
        c2 = n * p2 ** power / (p2 ** 2 * (p2 - p1))
        q1, q2 = np.exp(p1 * h), np.exp(p2 * h)
        den = np.poly([q1, q2])
        zm1 = np.array([1.0, -1.0])
        num = np.polyadd(np.polymul(np.polyadd([a], b * zm1 / h), den),
                         np.polymul(np.polymul(zm1, zm1) / h,
                                    np.polyadd(c1 * np.array([1.0, -q2]),
                                               c2 * np.array([1.0, -q1]))))
        # the z^3 coefficient is B + C1 + C2 = 0 (H/s^2 has relative degree >= 2): drop it
        return np.real(num[-3:]), np.real(den)

    def simulate(self, u: np.ndarray, fs: float, hold: str = "foh") -> np.ndarray:
        """The output for input samples ``u`` at ``fs`` Hz, from rest: ``hold="foh"`` takes
        the input as linear between samples (a recorded smooth signal), ``"zoh"`` as held
        (a DAC's output)."""
        from scipy import signal

        from hid.models.sampling import discretise_tf

        if hold == "foh":
            num, den = self.foh(1.0 / fs)
        elif hold == "zoh":
            num, den = discretise_tf(*self.tf(), 1.0 / fs, method="zoh")
        else:
            raise SchemaError(f"hold = {hold!r}: use 'foh' or 'zoh'")
        return signal.lfilter(num, den, np.asarray(u, dtype=float))
