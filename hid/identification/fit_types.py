"""Typed parts of a :class:`~hid.identification.fit.FitResult` (as lmfit's ``ModelResult``).

Each record is a frozen dataclass with attributes (``result.convergence.reduced_chi2``,
``result.thiele_small["Bl"].std``) and a ``to_dict()`` that gives the plain dictionary
the parameter file (``[diagnostics]``, ``[provenance]``) and ``hid fit --json`` hold, key
for key and in the same order: a field that is None is left out, as it always was.
``from_dict()`` reads such a dictionary back (the report reads a parameter file's
diagnostics through it); values are taken as they are, not converted.

A leaf module: it imports nothing of hid.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from typing import Any


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


class _Record:
    """``to_dict`` (fields in order, None left out, tuples as lists) and ``from_dict``."""

    def to_dict(self) -> dict[str, Any]:
        """The record as the plain dictionary the files and JSON hold.

        Returns
        -------
        dict
            Field name -> value, in field order; fields that are None are left out and
            tuples become lists.
        """
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)
                if getattr(self, f.name) is not None}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]):
        """The record of a dictionary written by :meth:`to_dict` (unknown keys ignored).

        Parameters
        ----------
        d : Mapping
            The dictionary; a key left out takes the field's default.

        Returns
        -------
        _Record
            The record, of the class it is called on.
        """
        names = {f.name for f in fields(cls)}
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()
                      if k in names})


@dataclass(frozen=True, kw_only=True)
class FitInput(_Record):
    """One input file of a fit, as the parameter file's provenance records it.

    Only files are listed: data passed in memory (a Session, Recording or FRF) has no
    path and no digest, and is not an entry.

    Parameters
    ----------
    path : str
        The file as it was given.
    sha256 : str
        SHA-256 of the file's bytes (hex), to tell later whether it changed.
    """

    path: str
    sha256: str


@dataclass(frozen=True, kw_only=True)
class FitMethod(_Record):
    """How a fit was made, in words.

    Parameters
    ----------
    estimator : str
        The estimator (e.g. weighted nonlinear least squares).
    stages : tuple of str, optional
        The stages of the solver in order; None for a one-stage estimator.
    jacobian : str, optional
        How the Jacobian is computed; None if no Jacobian is used.
    uncertainty : str, optional
        How the standard errors are computed; None if not stated.
    """

    estimator: str
    stages: tuple[str, ...] | None = None
    jacobian: str | None = None
    uncertainty: str | None = None


@dataclass(frozen=True, kw_only=True)
class Convergence(_Record):
    """The solver's report on one fit (lmfit's success, message, nfev, chisqr, redchi).

    Parameters
    ----------
    success : bool
        Whether the solver converged (a fit that did not raises instead).
    status : int, optional
        The solver's termination status (scipy ``least_squares``); None without a solver.
    message : str
        The solver's termination message, or what was fitted instead.
    nfev : int
        Function evaluations of the final stage.
    chi2 : float, optional
        Sum of the squared weighted residuals at the optimum; None without a solver.
    dof : int
        Degrees of freedom: weighted residuals minus free parameters.
    reduced_chi2 : float
        ``chi2 / dof``: about 1 when the model explains the data to the noise level; NaN
        when nothing was fitted jointly.
    start_costs : tuple of float, optional
        Stage-1 cost (half the chi2 of the log-ratio residual) of each start; None
        without a solver.
    """

    success: bool
    status: int | None = None
    message: str
    nfev: int
    chi2: float | None = None
    dof: int
    reduced_chi2: float
    start_costs: tuple[float, ...] | None = None


@dataclass(frozen=True, kw_only=True)
class Combination(_Record):
    """A combination of parameters the data determine though its parts are not (k/m).

    Parameters
    ----------
    name : str
        The combination, e.g. ``"k/m"`` or ``"Bl^2/m"``.
    parameters : tuple of str, optional
        The parameters it combines (joint fit); None for what decays determine.
    value : float
        Its value, SI.
    std : float
        Its standard error, SI.
    unit : str, optional
        Its unit (decays); None when not stated.
    spread : float, optional
        Scatter between the decays it was averaged over (NaN for one); None for the
        joint fit.
    n : int, optional
        Number of decays averaged; None for the joint fit.
    """

    name: str
    parameters: tuple[str, ...] | None = None
    value: float
    std: float
    unit: str | None = None
    spread: float | None = None
    n: int | None = None


@dataclass(frozen=True, kw_only=True)
class ModelCandidate(_Record):
    """One coil/creep model the fit compared, by the Bayesian information criterion.

    Parameters
    ----------
    model : str
        The model in words (e.g. ``"pure inductance R + L s"``).
    coil : str
        The coil model: ``"L"``, ``"L2R2"``, ``"LK"``, ``"L2R2K"`` or ``"semi"``.
    creep : bool
        Whether the LOG creep model was fitted.
    rejected : str, optional
        Why the model could not be fitted; None if it was.
    bic : float, optional
        Its Bayesian information criterion; None if rejected.
    n_free : int, optional
        Its number of free parameters; None if rejected.
    reduced_chi2 : float, optional
        Its reduced chi-square; None if rejected.
    note : str, optional
        Why no further model was tried; None if none.
    selected : bool, default False
        The model kept (the lowest BIC).
    close : bool, default False
        Not kept, but within the BIC margin of the kept one: the data hardly tell them
        apart (its spread is in the standard errors).
    """

    model: str
    coil: str
    creep: bool
    rejected: str | None = None
    bic: float | None = None
    n_free: int | None = None
    reduced_chi2: float | None = None
    note: str | None = None
    selected: bool = False
    close: bool = False


@dataclass(frozen=True, kw_only=True)
class ThieleSmallParameter:
    """One Thiele–Small parameter with its standard error.

    Parameters
    ----------
    name : str
        The parameter, e.g. ``"Bl"``, ``"fs"``, ``"Qts"``.
    value : float
        Its value, in ``unit``.
    std : float, optional
        Its standard error; None when not estimated.
    unit : str
        Its unit (``"T m"``, ``"Hz"``, ``"1"``, ...).
    definition : str, optional
        How it is computed (the standard definition, in words); None if not stated.
    """

    name: str
    value: float
    std: float | None = None
    unit: str
    definition: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """``{value, std, unit}`` and the definition if stated (std None kept: JSON shows
        it as null).

        Returns
        -------
        dict
            The entry as the fit's summary holds it.
        """
        out = {"value": self.value, "std": self.std, "unit": self.unit}
        if self.definition is not None:
            out["definition"] = self.definition
        return out

    def ci(self, level: float = 0.95) -> tuple[float, float] | None:
        """Normal confidence interval at ``level``, as a fitted parameter's
        (:meth:`hid.value.ParameterValue.ci`).

        Parameters
        ----------
        level : float, default 0.95
            The confidence level, 0 < level < 1.

        Returns
        -------
        tuple of float or None
            (low, high) in ``unit``; None without a standard error.
        """
        from hid.value import ParameterValue

        return ParameterValue(self.value, self.std, self.unit, self.name).ci(level)


#: the keys of a Thiele–Small dictionary that are not parameters
TS_EXTRA_KEYS = ("notes", "model", "classic", "disagreements", "uncertainty")


@dataclass(frozen=True)
class ThieleSmall(Mapping[str, ThieleSmallParameter]):
    """The Thiele–Small parameters of a fit: a mapping name -> entry, and notes.

    ``ts["Bl"].value``, ``"Vas" in ts``, ``for name in ts`` go over the parameters in
    the order they were computed; ``ts.notes`` says what is missing and why.

    Parameters
    ----------
    parameters : dict of str to ThieleSmallParameter
        The parameters by name, in order.
    notes : tuple of str, optional
        What is missing and why (e.g. Vas without the cone area).
    model : str, optional
        The coil/creep model the parameters come from, in words; None if not stated.
    classic : dict, optional
        The second opinion: the classical (IEC 60268-5 / Small) reading of the same
        curves (:func:`hid.identification.ts_classic.second_opinion`); None without it.
    disagreements : tuple of dict, optional
        Quantities where the model and the classical reading differ beyond their spread
        (:func:`hid.identification.ts_classic.disagreements`), each with a message.
    uncertainty : dict, optional
        How the standard errors were obtained and what limits them
        (:mod:`hid.identification.honest_errors`); None if not assessed.
    """

    parameters: dict[str, ThieleSmallParameter]
    notes: tuple[str, ...] = field(default=())
    model: str | None = None
    classic: dict[str, Any] | None = None
    disagreements: tuple[dict[str, Any], ...] = field(default=())
    uncertainty: dict[str, Any] | None = None

    def __getitem__(self, name: str) -> ThieleSmallParameter:
        return self.parameters[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self.parameters)

    def __len__(self) -> int:
        return len(self.parameters)

    def to_dict(self) -> dict[str, Any]:
        """``{name: {value, std, unit}, ..., "notes": [...]}``, as the summary holds it,
        with ``model``, ``classic``, ``disagreements`` and ``uncertainty`` when present.

        Returns
        -------
        dict
            The parameters in order, then ``notes`` and the rest.
        """
        out: dict[str, Any] = {**{n: p.to_dict() for n, p in self.parameters.items()},
                               "notes": list(self.notes)}
        if self.model is not None:
            out["model"] = self.model
        if self.classic is not None:
            out["classic"] = self.classic
        if self.disagreements:
            out["disagreements"] = list(self.disagreements)
        if self.uncertainty is not None:
            out["uncertainty"] = self.uncertainty
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ThieleSmall:
        """The Thiele–Small record of a dictionary written by :meth:`to_dict`.

        Parameters
        ----------
        d : Mapping
            ``{name: {value, std, unit}, "notes": [...]}``; a missing std (TOML has no
            null) is None.

        Returns
        -------
        ThieleSmall
            The record.
        """
        params = {n: ThieleSmallParameter(name=n, value=q["value"], std=q.get("std"),
                                          unit=q["unit"], definition=q.get("definition"))
                  for n, q in d.items() if n not in TS_EXTRA_KEYS}
        return cls(params, tuple(d.get("notes", ())), d.get("model"), d.get("classic"),
                   tuple(d.get("disagreements", ())), d.get("uncertainty"))
