"""A realistic voice-coil transducer for the impedance tests, independent of hid's models.

Written from the textbook equivalent circuit, not from :mod:`hid.models` or
:mod:`hid.datasets.synth`: a 6.5-inch woofer (Re 5.7 ohm, Bl 7 T m, Mms 15 g, fs ~45 Hz)
whose voice coil is lossy (a semi-inductance ``K sqrt(jw)`` in series with Le, or an L2R2
network), whose suspension creeps (LOG model, referred to its own free-air resonance),
measured as a stepped sine: log-spaced lines 10 Hz - 20 kHz, complex Gaussian noise of a
stated relative level, free air and with two added masses; optionally the cone velocity
per coil current (laser vibrometer) on the same lines.

Truth values are what a loudspeaker engineer reads (:meth:`Woofer.standard`): Re (the DC
resistance), Bl, Mms, and at the resonance (mechanical reactance zero) the total
mechanical resistance Rms (creep loss included), Cms = 1 / Re k and the Q's. ``Qms`` the
field is the viscous part only (w_s Mms / Rms_viscous).
"""

from dataclasses import dataclass

import numpy as np

from hid.data.recording import FRF

#: the added masses of the woofer session (kg), as in the issue's measurement
ADDED_MASSES = (0.0, 8.017e-3, 16.048e-3)


@dataclass(frozen=True)
class Woofer:
    Re: float = 5.7          # ohm, DC resistance
    Bl: float = 7.0          # T m
    Mms: float = 15.0e-3     # kg
    fs: float = 45.0         # Hz, free-air resonance without creep
    Qms: float = 5.0
    coil: str = "semi"       # 'semi' (Le + K sqrt(jw)), 'l2r2' or 'pure'
    Le: float = 0.35e-3      # H, the series (loss-free) inductance
    K: float = 0.015         # ohm / sqrt(rad/s): semi-inductance
    L2: float = 0.4e-3       # H  (L2R2)
    R2: float = 4.0          # ohm (L2R2)
    creep: float = 0.05      # LOG-model lambda, referred to fs; 0: none

    @property
    def Kms(self) -> float:
        return self.Mms * (2 * np.pi * self.fs) ** 2

    @property
    def Rms(self) -> float:
        return np.sqrt(self.Kms * self.Mms) / self.Qms

    def blocked(self, f):
        """Blocked (motionless) electrical impedance of the coil."""
        jw = 2j * np.pi * np.asarray(f, float)
        z = self.Re + jw * self.Le
        if self.coil == "semi":
            z = z + self.K * np.sqrt(jw)
        elif self.coil == "l2r2":
            z = z + 1.0 / (1.0 / self.R2 + 1.0 / (jw * self.L2))
        return z

    def compliance(self, f):
        """1/k(w): Knudsen's LOG creep, Cms (1 - lambda log10(j f / fs))."""
        return (1.0 / self.Kms) * (1 - self.creep * np.log10(1j * np.asarray(f, float)
                                                              / self.fs))

    def mech_admittance(self, f, added=0.0):
        """Velocity per force: 1 / (j w M + Rms + 1/(j w C(w)))."""
        jw = 2j * np.pi * np.asarray(f, float)
        return 1.0 / (jw * (self.Mms + added) + self.Rms + 1.0 / (jw * self.compliance(f)))

    def impedance(self, f, added=0.0):
        """Voltage over current: blocked impedance plus the motional (Bl^2 Y_m)."""
        return self.blocked(f) + self.Bl ** 2 * self.mech_admittance(f, added)

    def velocity_per_current(self, f, added=0.0):
        return self.Bl * self.mech_admittance(f, added)

    def standard(self) -> dict:
        """The standard (Small / IEC 60268-5) small-signal parameters of this driver,
        from its own circuit: f_s where the mechanical reactance vanishes,
        (2 pi f_s)^2 Mms = Re k(f_s); Rms the total mechanical resistance there (the
        creep's loss Im k / w included); Cms = 1 / Re k(f_s)."""
        from scipy.optimize import brentq

        def k(f):
            return 1.0 / self.compliance(np.array([f]))[0]

        fs = brentq(lambda f: (2 * np.pi * f) ** 2 * self.Mms - k(f).real, self.fs / 3,
                    self.fs * 3, xtol=1e-12)
        ws = 2 * np.pi * fs
        rms = self.Rms + k(fs).imag / ws
        qms, qes = ws * self.Mms / rms, ws * self.Mms * self.Re / self.Bl ** 2
        return {"fs": fs, "Rms": rms, "Cms": 1.0 / k(fs).real, "Qms": qms, "Qes": qes,
                "Qts": qms * qes / (qms + qes), "Re": self.Re, "Bl": self.Bl,
                "Mms": self.Mms}


def lines(n=386, lo=10.0, hi=20000.0):
    return np.geomspace(lo, hi, n)


def _noisy(h, rel, rng):
    e = rng.standard_normal(len(h)) + 1j * rng.standard_normal(len(h))
    return h + rel * np.abs(h) * e / np.sqrt(2)


def impedance_frfs(w: Woofer, rng, rel=0.01, masses=ADDED_MASSES, f=None):
    """One impedance FRF (path ui_v) per added mass, no variance (a ZMA carries none)."""
    f = lines() if f is None else f
    out = []
    for mass in masses:
        z = _noisy(w.impedance(f, mass), rel, rng)
        name = "free" if mass == 0 else f"mass{round(mass * 1e3)}g"
        out.append(FRF(f, z, "current", "voltage", "voltage", name=name,
                       metadata={"added_mass": mass}))
    return out


def velocity_frf(w: Woofer, rng, rel=0.01, f=None, name="laser"):
    """Cone velocity per coil current in voltage mode (path vi_v), free air."""
    f = lines() if f is None else f
    return FRF(f, _noisy(w.velocity_per_current(f), rel, rng), "current", "velocity",
               "voltage", name=name)


def write_zma(path, f, z):
    """ZMA text as a measurement program writes it (frequency, |Z|, phase deg)."""
    rows = [f"{a:.6g} {abs(b):.6g} {np.degrees(np.angle(b)):.5g}"
            for a, b in zip(f, z, strict=True)]
    path.write_text("* impedance, stepped sine\n" + "\n".join(rows) + "\n")
    return path


def write_velocity_csv(path, frf, unit="m/s/A"):
    rows = [f"{a:.8g},{b.real:.8g},{b.imag:.8g}" for a, b in
            zip(frf.freq_hz, frf.response, strict=True)]
    path.write_text("# input: current\n# output: velocity\n# mode: voltage\n"
                    f"frequency [Hz],real [{unit}],imag [{unit}]\n" + "\n".join(rows) + "\n")
    return path
