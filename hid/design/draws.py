"""Parameter draws from a fit's uncertainty: the multivariate normal of the estimates.

The covariance comes from the parameter file: a stored ``[covariance]`` matrix (its
``names`` label rows and columns) when there is one, else each parameter's ``std`` with
the ``[correlation]`` matrix (parameters missing from it are uncorrelated). Parameters
without a std (or with std = 0) stay at their value. A draw that leaves a parameter's
physical range (a mass, an inductance <= 0; a damping or delay < 0) is *invalid*: it is
counted and left out, never clipped into range.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from hid.errors import DesignError, Fix
from hid.models.params import DELAY_PREFIX, ParameterSet, parameter_table


@dataclass(frozen=True)
class ParameterDistribution:
    """The normal distribution of the drawn parameters.

    Parameters
    ----------
    names : tuple of str
        The parameters drawn (the others keep their values).
    mean : numpy.ndarray
        Their values (the point estimates), SI.
    cov : numpy.ndarray
        Their covariance matrix, SI squared.
    source : str
        Where the covariance came from: ``"covariance"`` or ``"std + correlation"``.
    """

    names: tuple[str, ...]
    mean: np.ndarray
    cov: np.ndarray
    source: str

    @property
    def std(self) -> np.ndarray:
        return np.sqrt(np.diag(self.cov))

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` draws, one row each (columns in the order of ``names``)."""
        # eigen-decomposition: also valid for a semi-definite (rank-deficient) covariance
        w, v = np.linalg.eigh(self.cov)
        root = v * np.sqrt(np.clip(w, 0.0, None))
        return self.mean + rng.standard_normal((n, len(self.names))) @ root.T

    def valid(self, rows: np.ndarray, actuator: str) -> np.ndarray:
        """Which rows keep every parameter in its physical range."""
        table = parameter_table(actuator)
        ok = np.ones(len(rows), bool)
        for j, name in enumerate(self.names):
            positive = False if name.startswith(DELAY_PREFIX) else table[name][2]
            ok &= rows[:, j] > 0 if positive else rows[:, j] >= 0
        return ok & np.all(np.isfinite(rows), axis=1)


def with_values(ps: ParameterSet, names, row) -> ParameterSet:
    """A copy of ``ps`` with ``names`` set to the values of ``row``."""
    params = dict(ps.parameters)
    for name, value in zip(names, row, strict=True):
        params[name] = replace(params[name], value=float(value))
    return replace(ps, parameters=params)


def distribution(ps: ParameterSet) -> ParameterDistribution:
    """The distribution of ``ps``'s estimates (see the module docstring).

    Parameters
    ----------
    ps : ParameterSet
        The fitted parameters with their std, correlation or covariance.

    Returns
    -------
    ParameterDistribution
        The drawn parameters, their means and covariance.
    """
    if ps.covariance is not None:
        names = list(ps.covariance_names)
        cov = np.asarray(ps.covariance, float)
        extra = [n for n, p in ps.parameters.items() if n not in names and p.std]
        if extra:   # stds outside the stored matrix: independent of it
            names += extra
            stds = np.array([ps.parameters[n].std for n in extra])
            cov = np.block([[cov, np.zeros((len(cov), len(extra)))],
                            [np.zeros((len(extra), len(cov))), np.diag(stds ** 2)]])
        source = "covariance"
    else:
        names = [n for n, p in ps.parameters.items() if p.std]
        std = np.array([ps.parameters[n].std for n in names])
        corr = np.eye(len(names))
        if ps.correlation is not None:
            idx = {n: i for i, n in enumerate(ps.correlation_names)}
            for a, na in enumerate(names):
                for b, nb in enumerate(names):
                    if na in idx and nb in idx:
                        corr[a, b] = ps.correlation[idx[na], idx[nb]]
        cov = corr * np.outer(std, std)
        source = "std + correlation"
    if not names:
        raise DesignError("no parameter has an uncertainty to draw from: the parameter file "
                          "gives no std (and no [covariance]); use the parameter file "
                          "of a fit, or add std = ... to the parameters you doubt",
                          fix=Fix("monte_carlo", text="or leave out"))
    w = np.linalg.eigvalsh(cov)
    if np.min(w) < -1e-9 * max(np.max(np.abs(w)), 1e-300):
        raise DesignError(f"the covariance of {', '.join(names)} is not positive "
                          f"semi-definite (eigenvalue {np.min(w):.3g}); check the "
                          "parameter file's [correlation] or [covariance]")
    order = list(ps.parameters)   # one canonical order: the parameter file's
    idx = sorted(range(len(names)), key=lambda i: order.index(names[i]))
    names, cov = [names[i] for i in idx], cov[np.ix_(idx, idx)]
    mean = np.array([ps.parameters[n].value for n in names])
    return ParameterDistribution(tuple(names), mean, cov, source)
