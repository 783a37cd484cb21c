"""Hybrid simulation: rehearse a hybrid test in software (thesis chapters 2, 7, appendix A).

``simulate(params, ...) -> SimulationResult`` runs the whole loop, its options grouped in
:class:`Gains`, :class:`ActuatorOptions`, :class:`RunOptions`, :class:`SensorNoise` and
:class:`TransferOptions`; ``integrator_properties`` gives the amplification-matrix data
behind ``hid integrators``. With a ``reference`` it runs a tracking test instead
(:func:`simulate_tracking`, a :class:`TrackingResult`); :func:`check_plan` checks a
planned tracking test against the hardware limits; ``simulate_monte_carlo`` rehearses
the run over draws of the fit's uncertainty; :func:`simulate_plan` runs a test plan
(:class:`TestPlan`, a ``hid.plan/1`` file), as ``hid simulate PLAN.toml`` does.
"""

from hid.simulation.amplification import Properties, integrator_properties, stability_limit
from hid.simulation.common import SimulationResult
from hid.simulation.histories import Histories
from hid.simulation.integrators import METHODS, Stepper, integrator
from hid.simulation.monte_carlo import SimulationMonteCarlo, simulate_monte_carlo
from hid.simulation.options import (
    ActuatorOptions,
    Gains,
    RunOptions,
    SensorNoise,
    TransferOptions,
)
from hid.simulation.plan import PlanCheck, check_plan
from hid.simulation.reference import Reference
from hid.simulation.runconfig import RunConfig, TransferRunConfig
from hid.simulation.simulate import simulate
from hid.simulation.simulate_transfer import TransferResult
from hid.simulation.testplan import TestPlan, simulate_plan
from hid.simulation.tracking import simulate_tracking
from hid.simulation.tracking_result import TrackingResult

__all__ = ["simulate", "simulate_monte_carlo", "SimulationMonteCarlo", "SimulationResult",
           "TransferResult", "Histories", "RunConfig",
           "TransferRunConfig",
           "Gains", "ActuatorOptions", "RunOptions", "SensorNoise", "TransferOptions",
           "integrator_properties", "Properties", "stability_limit", "integrator", "Stepper",
           "METHODS", "simulate_tracking", "TrackingResult", "Reference", "check_plan",
           "PlanCheck", "TestPlan", "simulate_plan"]
