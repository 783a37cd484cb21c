"""hid.design: gain limits, feedforward, delay robustness and hybrid-loop bounds.

Entry points: :func:`hid.design.design.design` (``hid design``), the design file
(:mod:`hid.io.designfile`), and the building blocks in the submodules. The package
itself is callable, so ``hid.design(params, ...)`` is :func:`hid.design.design.design`.
"""

import sys
import types

from hid.design.design import DesignResult, SchemeDesign, design
from hid.design.monte_carlo import DesignMonteCarlo, design_monte_carlo
from hid.design.result_types import (
    DesignOptions,
    DiscreteKpMax,
    InputFiles,
    LabUnits,
    LimitCurve,
    MassLimit,
    RootLocus,
)
from hid.io.designfile import DesignFile, check_params_match, read_design, write_design

__all__ = ["design", "design_monte_carlo", "DesignMonteCarlo", "DesignResult",
           "SchemeDesign", "LimitCurve", "RootLocus", "MassLimit",
           "DiscreteKpMax", "LabUnits", "DesignOptions", "InputFiles", "DesignFile",
           "read_design", "write_design", "check_params_match"]


class _CallablePackage(types.ModuleType):
    """``hid.design(...)`` calls :func:`hid.design.design.design` (the package stays a
    package: ``hid.design.gain_limits`` and ``from hid.design import design`` work)."""

    def __call__(self, *args, **kwargs) -> DesignResult:
        return design(*args, **kwargs)

    __call__.__doc__ = design.__doc__


def _as_the_function(module: types.ModuleType) -> None:
    """The callable package shows the function's signature (``inspect.signature``,
    IPython's ``hid.design?``) and docstring, the package's own text after it."""
    import inspect

    module.__class__ = _CallablePackage
    module.__signature__ = inspect.signature(design)
    module.__doc__ = (inspect.cleandoc(design.__doc__) + "\n\nNotes\n-----\n"
                      + inspect.cleandoc(module.__doc__ or ""))


_as_the_function(sys.modules[__name__])
