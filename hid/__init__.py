"""hid: from actuator recordings to a safe, accurate hybrid test.

Ingest recordings, fit the physical actuator parameters with uncertainties, design
controller gains and feedforward, rehearse the hybrid test in simulation and report::

    import hid

    session = hid.read("session.mcap")                      # or any of hid.io.formats
    fit = hid.fit(session)                                  # FitResult; fit.write("p.toml")
    st = hid.example_structure()                            # or hid.read_structure(path)
    des = hid.design(fit, structure=st, dt=1e-3)            # DesignResult
    run = hid.simulate(fit, design=des, structure=st)       # SimulationResult
    run = hid.simulate_plan(hid.TestPlan.read("rehearsal.toml"))   # a test plan (hid.plan/1)
    run.plot(); hid.report([fit, des, run], "report.html")

The verbs and result types are imported on first use, so ``import hid`` (and
``hid --help``) stays light; ``hid.design`` is both the subpackage and, called, the
:func:`hid.design.design.design` function.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from hid import result as _result  # light (errors only): the results' figure plug below
from hid.errors import (
    ConvergenceError,
    DataFormatError,
    DesignError,
    HidError,
    IdentifiabilityError,
    MissingChannelError,
    OutputExistsError,
    SchemaError,
    SimulationError,
    UnitError,
)
from hid.version import __version__


def _views() -> Any:
    """The module that draws results (their ``figures()`` and ``plot()``).

    The container is the one place that may name every floor: :mod:`hid.result` sits
    below the stages and the report package above them, so the results reach their
    figures through this plug (:func:`hid.result.plug_views`) rather than an import
    that would climb the layers (pyproject.toml ``[tool.importlinter]``).
    """
    from hid.reports import results

    return results


_result.plug_views(_views)

#: public name -> (module, attribute): imported on first access (PEP 562)
_LAZY: dict[str, tuple[str, str]] = {
    # verbs
    "read": ("hid.io.readers", "read"),
    "fit": ("hid.identification.fit", "fit"),
    "simulate": ("hid.simulation.simulate", "simulate"),
    "design_monte_carlo": ("hid.design.monte_carlo", "design_monte_carlo"),
    "simulate_monte_carlo": ("hid.simulation.monte_carlo", "simulate_monte_carlo"),
    "simulate_plan": ("hid.simulation.testplan", "simulate_plan"),
    "TestPlan": ("hid.simulation.testplan", "TestPlan"),
    # the options of simulate
    "Gains": ("hid.simulation.options", "Gains"),
    "ActuatorOptions": ("hid.simulation.options", "ActuatorOptions"),
    "RunOptions": ("hid.simulation.options", "RunOptions"),
    "SensorNoise": ("hid.simulation.options", "SensorNoise"),
    "TransferOptions": ("hid.simulation.options", "TransferOptions"),
    "report": ("hid.reports.report", "report"),
    "demo": ("hid.pipeline", "demo"),
    "integrator_properties": ("hid.simulation.amplification", "integrator_properties"),
    # files
    "read_params": ("hid.io.paramfile", "read_params"),
    "write_params": ("hid.io.paramfile", "write_params"),
    "read_structure": ("hid.io.structfile", "read_structure"),
    "read_design": ("hid.io.designfile", "read_design"),
    # results and data types
    "FitResult": ("hid.identification.fit", "FitResult"),
    "DesignResult": ("hid.design.design", "DesignResult"),
    "SimulationResult": ("hid.simulation.common", "SimulationResult"),
    "TransferResult": ("hid.simulation.simulate_transfer", "TransferResult"),
    "Histories": ("hid.simulation.histories", "Histories"),
    "DemoResult": ("hid.pipeline", "DemoResult"),
    "ParameterSet": ("hid.models.params", "ParameterSet"),
    "Parameter": ("hid.models.params", "Parameter"),
    "ParameterValue": ("hid.value", "ParameterValue"),
    "Session": ("hid.data.recording", "Session"),
    "Recording": ("hid.data.recording", "Recording"),
    "Channel": ("hid.data.recording", "Channel"),
    "FRF": ("hid.data.recording", "FRF"),
    "Structure": ("hid.models.structure", "Structure"),
    "EMActuator": ("hid.models.electromagnetic", "EMActuator"),
    # bundled examples
    "example_session": ("hid.datasets", "example_session"),
    "example_params": ("hid.datasets", "example_params"),
    "example_structure": ("hid.datasets", "example_structure"),
    "el_centro": ("hid.datasets", "el_centro"),
}
#: subpackages reachable as attributes (``hid.design`` is also callable)
_SUBPACKAGES = ("cli", "datasets", "design", "identification", "io", "models", "reports",
                "simulation")

if TYPE_CHECKING:  # for type checkers and IDEs; nothing is imported at run time
    from hid import design
    from hid.data.recording import FRF, Channel, Recording, Session
    from hid.datasets import el_centro, example_params, example_session, example_structure
    from hid.design.design import DesignResult
    from hid.design.monte_carlo import design_monte_carlo
    from hid.identification.fit import FitResult, fit
    from hid.io.designfile import read_design
    from hid.io.paramfile import read_params, write_params
    from hid.io.readers import read
    from hid.io.structfile import read_structure
    from hid.models.electromagnetic import EMActuator
    from hid.models.params import Parameter, ParameterSet
    from hid.models.structure import Structure
    from hid.pipeline import DemoResult, demo
    from hid.reports.report import report
    from hid.simulation.amplification import integrator_properties
    from hid.simulation.common import SimulationResult
    from hid.simulation.histories import Histories
    from hid.simulation.monte_carlo import simulate_monte_carlo
    from hid.simulation.options import (
        ActuatorOptions,
        Gains,
        RunOptions,
        SensorNoise,
        TransferOptions,
    )
    from hid.simulation.simulate import simulate
    from hid.simulation.simulate_transfer import TransferResult
    from hid.simulation.testplan import TestPlan, simulate_plan
    from hid.value import ParameterValue

__all__ = [
    "__version__", "HidError", "DataFormatError", "UnitError", "MissingChannelError",
    "SchemaError", "ConvergenceError", "IdentifiabilityError", "DesignError",
    "SimulationError", "OutputExistsError",
    "read", "fit", "design", "simulate", "report", "demo", "integrator_properties",
    "design_monte_carlo", "simulate_monte_carlo", "simulate_plan", "TestPlan",
    "Gains", "ActuatorOptions", "RunOptions", "SensorNoise", "TransferOptions",
    "read_params", "write_params", "read_structure", "read_design",
    "FitResult", "DesignResult", "SimulationResult", "TransferResult",
    "Histories", "DemoResult", "ParameterSet", "ParameterValue",
    "Parameter", "Session", "Recording", "Channel", "FRF", "Structure", "EMActuator",
    "example_session", "example_params", "example_structure", "el_centro",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    if name in _SUBPACKAGES:
        return importlib.import_module(f"hid.{name}")
    raise AttributeError(f"module 'hid' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The public API only (``__all__`` and the subpackages), not the module's helpers."""
    return sorted(set(__all__) | set(_SUBPACKAGES))
