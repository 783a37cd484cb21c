"""Frequency-domain views of the loop: closed-loop FRF, impedance, deformation, root loci.

All from :func:`hid.models.control.closed_loop` (``x = (N_r r - N_f F_ext)/D``):

* closed-loop FRF ``H = N_r/D`` (x/r), its phase lag and tracking error ``|1 - H|``;
* compliance ``N_f/D`` (x per external force, eq 4.1/C4) and impedance ``D/N_f``
  (eq 4.2, C6 without feedforward; C10 with ff_x/ff_if, lowered by ``R k/(R + L s)``);
* deformation per unit interface force with the specimen force as the input (Fig 6.10):
  ``Z/(P + Bl Kp)`` uncompensated, ``L s/(P + Bl Kp)`` with FF_if (eq 6.13); their ratio
  ``|L s/(R + L s)|`` is independent of Kp (Fig 6.11);
* root loci: closed-loop poles versus Kp, Ki, Kd or specimen stiffness.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.models.coil import coil_impedance
from hid.models.control import SCHEMES, closed_loop
from hid.models.electromagnetic import EMActuator
from hid.models.loop import delayed_frf
from hid.models.specimens import Specimen, spring


@dataclass(frozen=True)
class SchemeFRF:
    """Closed-loop responses of one scheme on a frequency grid (Hz); ``h_cl_delay`` and
    ``loop_gain`` are x/r and the open loop with the loop delay ``delay`` (s)."""

    freq_hz: np.ndarray
    h_cl: np.ndarray           # x/r, complex
    compliance: np.ndarray     # x/F_ext, m/N, complex
    impedance: np.ndarray      # F_ext/x, N/m, complex
    delay: float = 0.0
    h_cl_delay: np.ndarray | None = None   # x/r with the delay (the design's closed loop)
    loop_gain: np.ndarray | None = None    # the open loop with the delay

    @staticmethod
    def json_of(frf: SchemeFRF | None) -> dict | None:
        """``{"frequency_hz", "magnitude", "phase_deg", "delay_s", "open_loop"}`` of the
        delayed closed loop x/r (phase unwrapped), the JSON ``closed_loop_frf``; None
        for None."""
        if frf is None or frf.h_cl_delay is None:
            return None

        def bode(h):
            return {"magnitude": np.abs(h).tolist(),
                    "phase_deg": np.degrees(np.unwrap(np.angle(h))).tolist()}

        return {"frequency_hz": frf.freq_hz.tolist(), **bode(frf.h_cl_delay),
                "delay_s": frf.delay, "open_loop": bode(frf.loop_gain)}

    @property
    def phase_lag_deg(self) -> np.ndarray:
        return -np.degrees(np.unwrap(np.angle(self.h_cl)))

    @property
    def tracking_error(self) -> np.ndarray:
        return np.abs(1.0 - self.h_cl)


def scheme_frf(act: EMActuator, kp: float, scheme: str, spec: Specimen, freq_hz: np.ndarray,
               error_factor: float = 1.0, delay: float = 0.0) -> SchemeFRF:
    """Closed-loop FRF, compliance and impedance of ``scheme`` at ``freq_hz``, and x/r
    and the loop gain with the loop ``delay`` (s; :func:`hid.models.loop.delayed_frf`)."""
    cl = closed_loop(act, kp, scheme, spec, error_factor)
    s = 2j * np.pi * np.asarray(freq_hz, dtype=float)
    d = np.polyval(cl.den, s)
    nf = np.polyval(cl.num_f, s)
    h_delay, loop = delayed_frf(act, kp, scheme, spec, freq_hz, delay, error_factor)
    return SchemeFRF(np.asarray(freq_hz, float), np.polyval(cl.num_r, s) / d, nf / d, d / nf,
                     float(delay), h_delay, loop)


def all_scheme_frfs(act: EMActuator, kp: dict[str, float], K: float, freq_hz: np.ndarray,
                    error_factor: float = 1.0) -> dict[str, SchemeFRF]:
    """FRFs of every scheme at its own Kp (``kp[scheme]``) for a spring K."""
    return {s: scheme_frf(act, kp[s], s, spring(K), freq_hz, error_factor)
            for s in SCHEMES if s in kp and np.isfinite(kp[s])}


@dataclass(frozen=True)
class Deformation:
    """Actuator deformation per unit interface force (Figs 6.10, 6.11), m/N."""

    freq_hz: np.ndarray
    uncompensated: np.ndarray
    ff_if: np.ndarray

    @property
    def ratio(self) -> np.ndarray:
        """|compensated / uncompensated| = |L s / (R + L s)|, independent of Kp."""
        return np.abs(self.ff_if) / np.abs(self.uncompensated)


def deformation_per_force(act: EMActuator, kp: float, freq_hz: np.ndarray) -> Deformation:
    """x/F with the interface force as an input (free actuator), without and with FF_if."""
    f = np.asarray(freq_hz, dtype=float)
    s = 2j * np.pi * f
    none = closed_loop(act, kp, "none")
    ffif = closed_loop(act, kp, "ff_if")
    return Deformation(f, np.polyval(none.num_f, s) / np.polyval(none.den, s),
                       np.polyval(ffif.num_f, s) / np.polyval(ffif.den, s))


def coil_extra_states(act: EMActuator) -> int:
    """The closed loop's poles beyond [x, x', i]: the lossy coil's branch states."""
    return len(coil_impedance(act).polys()[0]) - 2


def _sorted_poles(den: np.ndarray, n: int) -> np.ndarray:
    r = np.roots(den)
    r = np.r_[r, np.full(n - len(r), np.nan + 0j)]
    return r[np.lexsort((r.imag, r.real))]


def root_locus(act: EMActuator, scheme: str, spec: Specimen, values: np.ndarray,
               vary: str = "kp", kp: float = 0.0, ki: float = 0.0, kd: float = 0.0,
               error_factor: float = 1.0) -> np.ndarray:
    """Closed-loop poles (rows: values; columns: poles sorted by real part).

    ``vary`` is "kp", "ki", "kd" (the others fixed at ``kp``, ``ki``, ``kd``) or
    "stiffness" (specimen K replaced by each value, mass and damping kept).
    """
    rows = []
    n = (4 if (ki or kd or vary in ("ki", "kd")) else 3) + coil_extra_states(act)
    for v in np.asarray(values, dtype=float):
        g = {"kp": kp, "ki": ki, "kd": kd}
        sp = spec
        if vary == "stiffness":
            sp = Specimen(K=float(v), C=spec.C, M=spec.M)
        else:
            g[vary] = float(v)
        cl = closed_loop(act, g["kp"], scheme, sp, error_factor, ki=g["ki"], kd=g["kd"])
        rows.append(_sorted_poles(cl.den, n))
    return np.array(rows)
