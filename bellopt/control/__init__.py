"""Closed-loop launches: a controller that learns the bell from an encoder while it launches.

Entry points: :func:`controller_from_schedule` (make one from a nominal
open-loop launch), :meth:`ClosedLoopLaunch.run` (a closed-loop launch on a
plant, judged like any launch), :meth:`ClosedLoopLaunch.realise` (the table
the plant received), :func:`save_controller` / :func:`load_controller`.
"""

from .build import controller_from_schedule, push_plan
from .controller import (
    VERSION,
    ClosedLoopLaunch,
    ClosedLoopResult,
    ControllerMismatch,
    ControllerSettings,
)
from .estimator import Estimate, EstimatorSettings, estimate
from .io import (
    controller_from_dict,
    controller_to_dict,
    load_controller,
    save_controller,
)

__all__ = [
    "VERSION",
    "ClosedLoopLaunch",
    "ClosedLoopResult",
    "ControllerMismatch",
    "ControllerSettings",
    "Estimate",
    "EstimatorSettings",
    "controller_from_dict",
    "controller_from_schedule",
    "controller_to_dict",
    "estimate",
    "load_controller",
    "push_plan",
    "save_controller",
]
