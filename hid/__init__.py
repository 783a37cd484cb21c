"""hid: from actuator recordings to a safe, accurate hybrid test.

Ingest recordings, fit the physical actuator parameters with uncertainties, design
controller gains and feedforward, rehearse the hybrid test in simulation and report.
"""

__version__ = "0.1.0"

from hid.errors import (  # noqa: E402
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

__all__ = [
    "__version__",
    "HidError",
    "DataFormatError",
    "UnitError",
    "MissingChannelError",
    "SchemaError",
    "ConvergenceError",
    "IdentifiabilityError",
    "DesignError",
    "SimulationError",
    "OutputExistsError",
]
