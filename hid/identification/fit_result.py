"""The result of :func:`hid.identification.fit.fit`: :class:`FitResult`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid.data.recording import FRF
from hid.identification.decay import DecayAnalysis
from hid.identification.fit_types import (
    Combination,
    Convergence,
    FitInput,
    FitMethod,
    ModelCandidate,
    ThieleSmall,
)
from hid.identification.frf_estimation import FRFEstimate
from hid.identification.identifiability import (
    Identifiability,
)
from hid.identification.validation import FRFFit
from hid.models.params import (
    ParameterSet,
)
from hid.result import Result


@dataclass
class FitResult(Result):
    """Everything a fit produced; ``params`` is what goes into the parameter file.

    Parameters
    ----------
    inputs : list of FitInput
        The input files fitted (path, sha256); data passed in memory are not listed.
    method : FitMethod
        How the fit was made: estimator, stages, Jacobian, uncertainty (text).
    convergence : Convergence
        The solver's report: success, status, message, nfev, chi2, dof, reduced_chi2,
        start_costs.
    params : ParameterSet
        The fitted parameters (SI) with standard deviations, correlation, diagnostics.
    frfs : list of FRFFit
        Each fitted FRF with the model's prediction and residuals.
    decays : DecayAnalysis
        The free-decay analysis (f_d, f_n, zeta of each decay).
    estimates : list of FRFEstimate
        The FRFs estimated from time recordings, with their coherence and blocks.
    identifiability : Identifiability
        Which parameters the data determine, which not, and what would fix them.
    problems : list of str, optional
        Warnings about the data and the fit.
    combinations : list of Combination, optional
        Identifiable parameter combinations (e.g. k/m) with value and std.
    all_frfs : list of FRF, optional
        Every FRF gathered, fitted or not.
    models : list of ModelCandidate, optional
        The candidate coil/creep models compared (BIC, reduced chi2, or why rejected).
    thiele_small : ThieleSmall, optional
        Thiele-Small parameters by name (value, std, unit) and notes; None without a
        coil impedance.
    """

    inputs: list[FitInput]
    method: FitMethod
    convergence: Convergence
    params: ParameterSet
    frfs: list[FRFFit]
    decays: DecayAnalysis
    estimates: list[FRFEstimate]
    identifiability: Identifiability
    problems: list[str] = field(default_factory=list)
    combinations: list[Combination] = field(default_factory=list)
    all_frfs: list[FRF] = field(default_factory=list)
    models: list[ModelCandidate] = field(default_factory=list)
    thiele_small: ThieleSmall | None = None

    def interval95(self, name: str) -> tuple[float, float] | None:
        return self.params.parameters[name].interval95()

    def summary(self) -> dict[str, Any]:
        """JSON-safe: parameters, correlation, identifiability, diagnostics."""
        ps = self.params
        out = {
            "parameters": {n: {"value": p.value, "unit": p.unit, "std": p.std,
                               "status": p.status} for n, p in ps.parameters.items()},
            "correlation": {"names": list(ps.correlation_names),
                            "matrix": None if ps.correlation is None
                            else np.asarray(ps.correlation).tolist()},
            "identifiability": ps.identifiability,
            "diagnostics": ps.diagnostics,
        }
        if self.thiele_small is not None:
            out["thiele_small"] = self.thiele_small.to_dict()
        return out

    def write(self, path: str | os.PathLike, force: bool = False):
        """Write the parameter file (hid.params/1) atomically; never over an input file
        of the fit, even with ``force``."""
        from hid.io.fileio import check_not_input
        from hid.io.paramfile import write_params

        check_not_input(path, [i.path for i in self.inputs])
        return write_params(self.params, path, force)
