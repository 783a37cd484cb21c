"""The grouped options of :func:`hid.identification.fit.fit`.

Beside its flat keywords, ``fit`` takes three frozen option objects, each one idea: the
:class:`FitModel` (which actuator, coil, creep and delays are fitted), the
:class:`FitSolver` (starts, evaluations, strictness, leave-one-out) and the
:class:`FitReading` (band, added masses, a MATLAB mapping, the FRF estimation)::

    fit("session.mcap", model=FitModel(coil="L2R2"), solver={"n_starts": 5},
        reading=FitReading(band=(0.5, 40.0)))

Each group is also accepted as a dict of its fields; a group and a flat keyword of the
same group together are refused. A value of the wrong type or range is a
:class:`~hid.errors.SchemaError` naming the argument (``solver.n_starts``, ``reading.band``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hid.errors import SchemaError
from hid.option_groups import resolve_groups


@dataclass(frozen=True)
class FitModel:
    """The model fitted.

    Parameters
    ----------
    actuator : str, optional
        ``"electromagnetic"`` or ``"hydraulic"``; None takes the input parameter set's.
    coil : str, default "auto"
        ``"auto"``, ``"L"``, ``"L2R2"``, ``"LK"``, ``"L2R2K"`` or ``"semi"``.
    extended_coil : bool, default False
        The L2R2 coil (the same as ``coil="L2R2"``).
    creep : bool, optional
        Fit the LOG creep model; None lets the information criterion decide.
    fit_delays : bool, optional
        A pure delay per path: None for FRFs estimated from recordings only.
    """

    actuator: str | None = None
    coil: str = "auto"
    extended_coil: bool = False
    creep: bool | None = None
    fit_delays: bool | None = None


@dataclass(frozen=True)
class FitSolver:
    """How the least squares is run.

    Parameters
    ----------
    n_starts : int, default 3
        Starting points of the multi-start least squares.
    max_nfev : int, default 400
        Cap on function evaluations per run.
    strict : bool, default False
        Raise if any parameter is not determined.
    loo : bool, default False
        Leave-one-out validation of each FRF.
    """

    n_starts: int = 3
    max_nfev: int = 400
    strict: bool = False
    loo: bool = False


@dataclass(frozen=True)
class FitReading:
    """How the data are read and prepared.

    Parameters
    ----------
    band : tuple of float, optional
        (lo, hi) fitted band, Hz (also the decays' band-pass); None for all lines.
    added_mass : dict of str to float, optional
        Added mass by file or FRF/recording name, kg.
    mapping : dict, optional
        Roles and units of a MATLAB file's variables.
    estimation : dict, optional
        Options of the FRF estimation from recordings.
    """

    band: tuple[float, float] | None = None
    added_mass: dict[str, float] | None = None
    mapping: Any = None
    estimation: dict[str, Any] | None = None


#: flat keyword of :func:`~hid.identification.fit.fit` -> (group argument, field)
FLAT = {"actuator": ("model", "actuator"), "coil": ("model", "coil"),
        "extended_coil": ("model", "extended_coil"), "creep": ("model", "creep"),
        "fit_delays": ("model", "fit_delays"), "n_starts": ("solver", "n_starts"),
        "max_nfev": ("solver", "max_nfev"), "strict": ("solver", "strict"),
        "loo": ("solver", "loo"), "band": ("reading", "band"),
        "added_mass": ("reading", "added_mass"), "mapping": ("reading", "mapping"),
        "estimation": ("reading", "estimation")}
#: group argument -> its option class
GROUPS = {"model": FitModel, "solver": FitSolver, "reading": FitReading}


def resolve(flat: dict[str, Any], groups: dict[str, Any]) -> tuple[dict[str, Any],
                                                                   dict[str, str]]:
    """The flat values the fit runs on, and the argument each came from
    (:func:`hid.option_groups.resolve_groups`)."""
    return resolve_groups(flat, groups, GROUPS, FLAT, SchemaError)
