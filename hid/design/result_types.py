"""The typed members of :class:`hid.design.design.DesignResult` (limit curves, root loci,
mass limit, sampled-loop limits, lab units, the design's options and input files).

Each replaces a string-keyed dict; where the dict went to JSON (``summary()``) or into the
design file, ``to_dict()`` gives exactly the old dict (same keys, order and values), so
``hid design --json`` and ``hid.design/1`` files are unchanged. SI throughout; gains in
coil volts per metre (eq 3.21).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import asdict, dataclass
from typing import Any, NamedTuple

import numpy as np

__all__ = ["LimitCurve", "RootLocus", "MassLimit", "DiscreteKpMax", "LabUnits",
           "DesignOptions", "InputFiles"]


@dataclass(frozen=True)
class LimitCurve:
    """One scheme's continuous-loop Kp limits against specimen stiffness (Routh).

    Parameters
    ----------
    stiffness : numpy.ndarray
        The specimen stiffness grid K, N/m.
    kp_max : numpy.ndarray
        Kp_max at each stiffness, V/m (NaN where no Kp is stable).
    kp_min : numpy.ndarray
        Kp_min at each stiffness, V/m (NaN where no lower limit exists).
    """

    stiffness: np.ndarray
    kp_max: np.ndarray
    kp_min: np.ndarray


class RootLocus(NamedTuple):
    """Closed-loop poles against one varied gain or stiffness.

    A tuple, so ``values, poles = result.root_loci["kp"]`` works.

    Attributes
    ----------
    values : numpy.ndarray
        The varied quantity (Kp in V/m, K in N/m, Ki, Kd), one per row of ``poles``.
    poles : numpy.ndarray
        Complex poles, 1/s: one row per value, sorted by real part.
    """

    values: np.ndarray
    poles: np.ndarray


@dataclass(frozen=True)
class MassLimit:
    """The largest specimen mass the ff_if loop stays stable with (section 6.8), kg.

    Routh's ``a2 a1 > a3 a0`` for the ff_if cubic with ``a3 = (m + M) L`` gives::

        M < a2 a1 / (L (k R + Bl Kp)) - m,
        a2 = m R + (c + C) L,   a1 = (k + K) L + c R + Bl^2

    (:func:`hid.design.gain_limits.largest_mass`); with Kp -> 0 and C = K = 0 this is
    eq 6.20. Infinite when ``k R + Bl Kp <= 0``.

    Parameters
    ----------
    at_design_kp : float
        The largest mass at the design Kp, kg.
    at_kp0 : float
        The largest mass as Kp tends to 0 (eq 6.20 for a free specimen), kg.
    """

    at_design_kp: float
    at_kp0: float

    def to_dict(self) -> dict[str, float]:
        """The JSON and design-file form (keys ``ff_if_at_kp``, ``ff_if_at_kp0_eq_6_20``).

        Returns
        -------
        dict of str to float
            The two limits, kg, under their file keys.
        """
        return {"ff_if_at_kp": self.at_design_kp, "ff_if_at_kp0_eq_6_20": self.at_kp0}


@dataclass(frozen=True)
class DiscreteKpMax:
    """Sampled-loop Kp_max at the controller step, per discretisation, V/m (None: none).

    (:class:`hid.design.discrete.DiscreteLimits` is the full result of one
    discretisation; this holds the four Kp_max a design reports.)

    Parameters
    ----------
    zoh : float or None
        Zero-order hold.
    zoh_delay : float or None
        Zero-order hold with a one-step computation delay.
    tustin : float or None
        Tustin (bilinear) discretisation.
    tustin_delay : float or None
        Tustin with a one-step computation delay.
    """

    zoh: float | None
    zoh_delay: float | None
    tustin: float | None
    tustin_delay: float | None

    def get(self, name: str, default: Any = None) -> float | None:
        """The limit of discretisation ``name`` (``zoh``, ``zoh_delay``, ...).

        Parameters
        ----------
        name : str
            The discretisation, a field name.
        default : object, optional
            Returned when ``name`` is not a discretisation.

        Returns
        -------
        float or None
            The limit, V/m.
        """
        return self.to_dict().get(name, default)

    def items(self) -> Iterator[tuple[str, float | None]]:
        """(name, limit) pairs in the order zoh, zoh_delay, tustin, tustin_delay.

        Returns
        -------
        iterator of (str, float or None)
            Each discretisation with its limit, V/m.
        """
        return iter(self.to_dict().items())

    def to_dict(self) -> dict[str, float | None]:
        """The JSON form (``kp_max_discrete_all``).

        Returns
        -------
        dict of str to float or None
            The limits by discretisation, V/m.
        """
        return asdict(self)


@dataclass(frozen=True)
class LabUnits:
    """The controller's lab gain unit: volts per sensor unit of displacement error.

    Parameters
    ----------
    unit : str
        The lab unit, e.g. ``"V/in"``.
    per_si : float
        Lab units per coil V/m: ``Kp_lab = Kp * per_si`` (= m_per_unit / G_v).
    note : str
        How the unit follows from the sensor calibration, for the report.
    """

    unit: str
    per_si: float
    note: str

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (``unit``, ``per_si``, ``note``).

        Returns
        -------
        dict
            The three fields by name.
        """
        return asdict(self)


def _floats(v) -> list[float] | None:
    return None if v is None else [float(x) for x in v]


@dataclass(frozen=True)
class DesignOptions:
    """The arguments :func:`hid.design.design.design` was called with (as resolved).

    The ``[options]`` table of the design file (:meth:`to_dict`); SI.

    Parameters
    ----------
    stiffness : float
        The specimen stiffness K, N/m.
    stiffness_range : tuple of float or None
        (lo, hi) of the specimen stiffness, N/m.
    scheme : str
        The requested scheme (``none``, ``ff_r``, ``ff_x``, ``ff_if`` or ``all``).
    kp : float or None
        The given Kp, V/m; None when chosen as a fraction of the binding limit.
    kp_fraction : float
        The fraction of the binding Kp limit.
    dt : float or None
        The controller step, s.
    delay : float or None
        The loop delay used (given or from the parameter file), s.
    stiffness_error : float or None
        The feedforward stiffness uncertainty, percent.
    stiffness_estimate : float or None
        The stiffness the feedforward assumes, N/m.
    specimen_mass : float
        Specimen mass, kg.
    specimen_damping : float
        Specimen damping, N s/m.
    partition : str or None
        How the structure is split into physical and numerical parts; None without one.
    stiffness_from_structure : bool
        Whether the stiffness is the structure's marked spring.
    """

    stiffness: float
    stiffness_range: tuple[float, float] | None
    scheme: str
    kp: float | None
    kp_fraction: float
    dt: float | None
    delay: float | None
    stiffness_error: float | None
    stiffness_estimate: float | None
    specimen_mass: float
    specimen_damping: float
    partition: str | None
    stiffness_from_structure: bool

    def to_dict(self) -> dict[str, Any]:
        """The ``[options]`` table (``stiffness_range`` as a list of floats).

        Returns
        -------
        dict
            Every option by name, in the signature's order.
        """
        return {**asdict(self), "stiffness_range": _floats(self.stiffness_range)}


@dataclass(frozen=True)
class InputFiles:
    """The files a design was made from, with their sha256 (None: given in memory).

    Parameters
    ----------
    params : str or None
        The parameter file as given.
    params_sha256 : str or None
        Its sha256.
    structure : str or None
        The structure file as given.
    structure_sha256 : str or None
        Its sha256 (None when the file does not exist).
    """

    params: str | None = None
    params_sha256: str | None = None
    structure: str | None = None
    structure_sha256: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """The ``[inputs]`` table: only the files that were given.

        Returns
        -------
        dict
            ``params``/``params_sha256`` and ``structure``/``structure_sha256`` pairs.
        """
        out: dict[str, Any] = {}
        if self.params is not None:
            out.update(params=self.params, params_sha256=self.params_sha256)
        if self.structure is not None:
            out.update(structure=self.structure, structure_sha256=self.structure_sha256)
        return out
