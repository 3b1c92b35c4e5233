"""Making a controller from a nominal open-loop launch."""
from __future__ import annotations

import numpy as np

from ..classify import classify
from ..orbit.periodic import OrbitNotFound
from ..orbit.poincare import poincare_orbit
from ..params import ParameterError
from ..sim.simulator import simulate
from .controller import ClosedLoopLaunch, ControllerSettings
from .estimator import EstimatorSettings
from .staged import PUSH_STARTS

__all__ = ["controller_from_schedule", "push_plan"]


def push_plan(bell, *, lr: float, torque: float, schedule) -> tuple:
    """Commanded amplitude per push of an open-loop ``schedule`` on ``bell`` (N m).

    Pushes are counted as the controller counts them (rest, zone entries, motor
    reversals); each takes the schedule's amplitude in its middle. Only pushes
    starting before the schedule's last row ends belong to the plan.

    Parameters
    ----------
    bell : Bell
    lr : float
        Yoke offset, m.
    torque : float
        ``T``, N m.
    schedule : PiecewiseConstant
        The open-loop launch.
    """
    t_last = schedule.rows[-1][1] if schedule.rows else 0.0
    run = simulate(bell, lr=lr, torque=torque, t_end=t_last + 10.0, launch=schedule)
    ev = run.events
    starts = np.concatenate([[0.0], ev.select(*PUSH_STARTS).t])
    ends = ev.select("zone_exit", "motor_reverse").t
    plan = []
    for t0 in starts:
        if t0 >= t_last:
            break
        after = ends[ends > t0 + 1e-9]
        t1 = float(after[0]) if len(after) else t0 + 0.1
        plan.append(float(schedule.amplitude(0.5 * (t0 + t1), torque, lr)))
    return tuple(plan)


def controller_from_schedule(bell, *, lr: float, torque: float, target: str, schedule,
                             amin: float, amax: float, estimator: EstimatorSettings | None = None,
                             settings: ControllerSettings | None = None) -> ClosedLoopLaunch:
    """A :class:`ClosedLoopLaunch` that starts from the open-loop ``schedule``'s pushes.

    Parameters
    ----------
    bell : Bell
    lr : float
        m.
    torque : float
        ``T``, N m.
    target : str
        Target scheme; the schedule's replay must settle in it.
    schedule : PiecewiseConstant
        The nominal optimum (e.g. ``bellopt optimize``'s ``schedule.csv``).
    amin, amax : float
        Amplitude bounds, N m.
    estimator : EstimatorSettings, optional
    settings : ControllerSettings, optional

    Raises
    ------
    ParameterError
        If the replay does not settle in ``target`` or its orbit is not found.
    """
    run = simulate(bell, lr=lr, torque=torque, t_end=600.0, launch=schedule)
    c = classify(run)
    if c.scheme != target:
        raise ParameterError(f"the nominal launch settles in {c.scheme}, not {target}")
    ex = run.events.select("zone_exit")
    guess = {int(ex.side[i]): ex.x_before[i].copy() for i in (-2, -1)}
    try:
        orbit = poincare_orbit(bell, lr=lr, torque=torque, guess=guess)
    except OrbitNotFound as exc:
        raise ParameterError(f"target orbit: {exc}") from None
    plan = push_plan(bell, lr=lr, torque=torque, schedule=schedule)
    if not all(amin - 1e-9 <= a <= amax + 1e-9 for a in plan):
        raise ParameterError(f"the nominal launch leaves the bounds [{amin:g}, {amax:g}] N m")
    plan = tuple(float(np.clip(a, amin, amax)) for a in plan)
    return ClosedLoopLaunch(
        bell=bell, lr=float(lr), torque=float(torque), target=target, amin=float(amin),
        amax=float(amax), plan=plan,
        orbit_exits=tuple((int(s), tuple(float(v) for v in x)) for s, x in orbit.exits.items()),
        symmetric=orbit.symmetric, estimator=estimator or EstimatorSettings(),
        settings=settings or ControllerSettings())
