"""The actuator's blocked electrical impedance Z_e(s): the one coil every loop takes.

Every coil model of :mod:`hid.models.electromagnetic` is ``Z_e(s) = R + L s + Z_b(s)``
with a loss branch ``Z_b``:

- plain coil: ``Z_b = 0``;
- **L2R2**: ``Z_b = R2 L2 s / (R2 + L2 s)`` (rational: exact);
- **LK** / **L2R2K**: ``Z_b = L2 s || K_e sqrt(s) [|| R2]``;
- **semi-inductance**: ``Z_b = K_s sqrt(s)``.

A loop (Routh limits, delay margin, sampled limits, hybrid bounds, closed-loop FRF) needs a
rational ``Z_e = N(s) / D(s)`` and a state-space realisation of the branch. For the
rational coils both are exact. For a ``sqrt(s)`` term, ``sqrt(s)`` is replaced by
Oustaloup's recursive approximation over the loop's band ``[w_b, w_h]``
(:data:`BAND_HZ`, :data:`ORDER`)::

    sqrt(s) ~ w_h^(1/2) prod_{k=-N..N} (s + w'_k) / (s + w_k),
    w'_k = w_b (w_h/w_b)^((k + N + 1/4) / (2N + 1)),  w_k = w_b (w_h/w_b)^((k + N + 3/4) / (2N + 1))

(poles and zeros interlaced on a log scale, real and stable). Its error against the exact
``sqrt(jw)`` over the inner band :data:`ERROR_BAND_HZ` is at most :data:`SQRT_ERROR`
(relative, complex) — :func:`sqrt_error` computes it, and :attr:`CoilImpedance.error`
gives the error of the whole ``Z_e`` (smaller, as R + L s is exact).

Z_e is in ohm, s in rad/s. :func:`coil_impedance` is the entry point; the simulation side
may use :meth:`CoilImpedance.branch_state_space` for the coil's extra states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.models.polynomial import padd, pmul, trim

#: band (Hz) of the Oustaloup approximation of sqrt(s)
BAND_HZ = (1e-3, 1e5)
#: N of the approximation: 2N + 1 pole-zero pairs
ORDER = 5
#: band (Hz) over which the approximation's error is stated (the loops' band)
ERROR_BAND_HZ = (0.1, 1e3)
#: the largest relative error |approx - sqrt(jw)| / |sqrt(jw)| over ERROR_BAND_HZ
#: (checked by tests/design/test_coil_impedance.py against :func:`sqrt_error`)
SQRT_ERROR = 0.01


def oustaloup_sqrt(band_hz: tuple[float, float] = BAND_HZ, order: int = ORDER
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) polynomials in s (highest power first) of Oustaloup's sqrt(s)."""
    wb, wh = (2 * np.pi * f for f in band_hz)
    k = np.arange(-order, order + 1)
    span = 2 * order + 1
    zeros = wb * (wh / wb) ** ((k + order + 0.25) / span)
    poles = wb * (wh / wb) ** ((k + order + 0.75) / span)
    return np.sqrt(wh) * np.poly(-zeros), np.poly(-poles)


def sqrt_error(band_hz: tuple[float, float] = ERROR_BAND_HZ, n: int = 2000) -> float:
    """The largest relative error of :func:`oustaloup_sqrt` against sqrt(jw) over
    ``band_hz``."""
    num, den = oustaloup_sqrt()
    s = 2j * np.pi * np.logspace(np.log10(band_hz[0]), np.log10(band_hz[1]), n)
    exact = np.sqrt(s)
    return float(np.max(np.abs(np.polyval(num, s) / np.polyval(den, s) - exact)
                        / np.abs(exact)))


@dataclass(frozen=True)
class CoilImpedance:
    """Z_e(s) = R + L s + N_b(s)/D_b(s) of one actuator (ohm; s in rad/s).

    Parameters
    ----------
    R, L : float
        DC resistance (ohm) and series inductance (H).
    branch_num, branch_den : numpy.ndarray
        The loss branch Z_b = N_b/D_b (highest power first); ``[0]``/``[1]`` for none.
    exact : bool
        True when Z_b is exact (plain, L2R2); False when a sqrt(s) is approximated.
    model : str
        ``plain``, ``L2R2``, ``LK``, ``L2R2K`` or ``semi``.
    """

    R: float
    L: float
    branch_num: np.ndarray
    branch_den: np.ndarray
    exact: bool
    model: str

    @property
    def plain(self) -> bool:
        """True for R + L s (no loss branch): every loop keeps its three states."""
        return self.model == "plain"

    def polys(self) -> tuple[np.ndarray, np.ndarray]:
        """(N, D) with Z_e = N / D: ``(L s + R) D_b + N_b`` over ``D_b``."""
        zl = np.array([self.L, self.R])
        if self.plain:
            return zl, np.array([1.0])
        return trim(padd(pmul(zl, self.branch_den), self.branch_num)), self.branch_den

    def __call__(self, s) -> np.ndarray:
        """The rational Z_e at complex ``s`` (rad/s)."""
        n, d = self.polys()
        s = np.asarray(s, dtype=complex)
        return np.polyval(n, s) / np.polyval(d, s)

    def branch_state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """(A_b, B_b, C_b, D_b) of the loss branch driven by the coil current:
        ``z' = A_b z + B_b i``, branch voltage ``v_b = C_b z + D_b i``; empty for the plain
        coil.

        Modal form: every coil's branch is a passive RL network (or Oustaloup's
        interlaced real poles), so its poles are real, negative and distinct, and
        ``Z_b = D_b + sum_k r_k / (s - p_k)`` gives ``A_b = diag(p_k)``, ``B_b = 1``,
        ``C_b = r_k`` (well conditioned although the poles span decades).
        """
        if self.plain:
            return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), 0.0
        from scipy.signal import residue

        r, p, k = residue(self.branch_num, self.branch_den)
        if np.any(np.abs(p.imag) > 1e-9 * np.abs(p)) or np.any(p.real >= 0):
            raise ValueError(f"coil branch {self.model}: poles {p} are not real and stable")
        A = np.diag(p.real)
        B = np.ones((len(p), 1))
        C = r.real[None, :]
        return A, B, C, float(k[0]) if len(k) else 0.0


def coil_impedance(act) -> CoilImpedance:
    """The electrical impedance Z_e(s) of an :class:`~hid.models.electromagnetic.EMActuator`.

    Parameters
    ----------
    act : EMActuator
        The actuator: its R, L and coil model (L2, R2, K_e, K_s).

    Returns
    -------
    CoilImpedance
        Exact for the plain and L2R2 coils; with the Oustaloup sqrt(s) over
        :data:`BAND_HZ` for LK, L2R2K and the semi-inductance.
    """
    zero, one = np.array([0.0]), np.array([1.0])
    num, den, model = zero, one, "plain"
    if act.L2 is not None and act.K_e:
        on, od = oustaloup_sqrt()
        ls = np.array([act.L2, 0.0])
        ke = act.K_e * on                          # K_e sqrt(s) ~ ke / od
        if act.R2 is not None:                     # Z_b = 1 / (1/(L2 s) + od/ke + 1/R2)
            num = act.R2 * pmul(ls, ke)
            den = padd(act.R2 * ke, act.R2 * pmul(ls, od), pmul(ls, ke))
            model = "L2R2K"
        else:                                      # Z_b = 1 / (1/(L2 s) + od/ke)
            num, den, model = pmul(ls, ke), padd(ke, pmul(ls, od)), "LK"
    elif act.L2 is not None and act.R2 is not None:
        num, den, model = np.array([act.R2 * act.L2, 0.0]), np.array([act.L2, act.R2]), "L2R2"
    if act.K_s:
        on, od = oustaloup_sqrt()
        num, den = padd(pmul(num, od), act.K_s * pmul(on, den)), pmul(den, od)
        model = "semi" if model == "plain" else model + "+semi"
    return CoilImpedance(float(act.R), float(act.L), trim(num), trim(den),
                         model in ("plain", "L2R2"), model)
