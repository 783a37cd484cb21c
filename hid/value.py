"""A parameter's value as a number that also knows its uncertainty and unit.

``fit.params["Bl"]`` is a :class:`ParameterValue`: a ``float`` (every existing use, the
arithmetic, numpy, ``json.dumps``, ``f"{x:.3g}"``, keeps working) with ``.value``,
``.std``, ``.unit`` and ``.ci(level)``, as lmfit's ``Parameter`` and the ``uncertainties``
package's ``ufloat`` offer. Arithmetic gives plain floats (no propagation of the
uncertainty: the fit's covariance, not independent errors, describes it).

A leaf module: the standard library only.
"""

from __future__ import annotations

import math
from statistics import NormalDist

from hid.errors import HidError


class ParameterValue(float):
    """A float with the standard deviation, unit, name and status of a fitted parameter.

    Parameters
    ----------
    value : float
        The value (SI).
    std : float, optional
        Its standard deviation, same unit; None when not estimated.
    unit : str, default ""
        The SI unit, e.g. ``"N/A"``.
    name : str, default ""
        The parameter's name, e.g. ``"Bl"``.
    status : str, default ""
        ``estimated``, ``known``, ``assumed`` or ``unidentifiable`` (see
        :data:`hid.models.params.STATUSES`).
    """

    std: float | None
    unit: str
    name: str
    status: str

    def __new__(cls, value: float, std: float | None = None, unit: str = "", name: str = "",
                status: str = "") -> ParameterValue:
        self = super().__new__(cls, value)
        self.std = None if std is None else float(std)
        self.unit, self.name, self.status = str(unit), str(name), str(status)
        return self

    def __init__(self, value: float, std: float | None = None, unit: str = "",
                 name: str = "", status: str = "") -> None:
        """Everything is set by ``__new__`` (a float is immutable)."""

    @property
    def value(self) -> float:
        """The value as a plain float."""
        return float(self)

    def ci(self, level: float = 0.95) -> tuple[float, float] | None:
        """The two-sided normal confidence interval ``value -/+ z std`` at ``level``.

        Parameters
        ----------
        level : float, default 0.95
            The confidence level, 0 < level < 1 (z is the standard normal quantile of
            ``(1 + level) / 2``: 1.96 for 0.95).

        Returns
        -------
        tuple of float or None
            (low, high); None when the parameter has no standard deviation.
        """
        if isinstance(level, bool) or not isinstance(level, int | float) \
                or not 0 < level < 1:
            raise HidError(f"level = {level!r} must be a number between 0 and 1 (e.g. 0.95)")
        if self.std is None or not math.isfinite(self.std):
            return None
        z = NormalDist().inv_cdf(0.5 + level / 2)
        return (float(self) - z * self.std, float(self) + z * self.std)

    def __repr__(self) -> str:
        head = f"{self.name} = " if self.name else ""
        tail = f" ({self.status})" if self.status and self.status != "estimated" else ""
        return head + format_value(float(self), self.std, self.unit) + tail

    __str__ = float.__repr__   # print(), str() and f"{x}" show the number as before

    def __reduce__(self):
        return (type(self), (float(self), self.std, self.unit, self.name, self.status))


def format_value(value: float, std: float | None = None, unit: str = "") -> str:
    """``"26.312 ± 0.0030 N/A"``: the value to the std's second significant digit.

    Parameters
    ----------
    value : float
        The value.
    std : float, optional
        Its standard deviation; None (or not finite, or 0) shows the value to 6
        significant digits alone.
    unit : str, default ""
        Appended after a space ("1" for dimensionless is left out).

    Returns
    -------
    str
        The text.
    """
    u = f" {unit}" if unit and unit != "1" else ""
    if not isinstance(value, int | float) or isinstance(value, bool):
        return f"{value}{u}"
    if std is None or not math.isfinite(std) or std <= 0 or not math.isfinite(value):
        return f"{value:.6g}{u}"
    digits = max(0, 1 - math.floor(math.log10(std)))
    if abs(value) >= 1e6 or (value != 0 and abs(value) < 1e-3) or digits > 8:
        return f"{value:.6g} ± {std:.2g}{u}"
    return f"{value:.{digits}f} ± {std:.{digits}f}{u}"
