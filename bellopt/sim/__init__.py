"""The simulator core: the model's equations and the event-driven integrator.

* :mod:`.model` -- the CasADi model, the one place the equations are written;
* :mod:`._codegen` turns it into :mod:`._generated` (numba functions), which the
  compiled integrator :mod:`._kernel` (DOP853 with event location,
  coefficients in :mod:`._dop853`) runs;
* :mod:`.events` -- the discrete transitions and the event log;
* :mod:`.schedules` -- motor amplitude schedules (launches);
* :mod:`.simulator` -- :func:`simulate` and the staged :class:`Simulator`;
* :mod:`.plot` -- figures of a run (the only module here that imports matplotlib).
"""
from .events import EVENT_KINDS, EventLog
from .model import MOTOR_ZONE, build_model
from .schedules import Constant, PiecewiseConstant, QuadraticLaunch, Schedule, as_schedule
from .simulator import SimulationOptions, SimulationResult, Simulator, simulate

__all__ = ["EVENT_KINDS", "EventLog", "MOTOR_ZONE", "build_model", "Constant", "PiecewiseConstant",
           "QuadraticLaunch", "Schedule", "as_schedule", "SimulationOptions", "SimulationResult",
           "Simulator", "simulate"]
