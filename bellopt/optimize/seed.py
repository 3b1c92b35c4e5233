"""A first guess for a launch onto a scheme that coexists with the one reached from rest.

The optimiser's usual guess is the energy-pumping launch: ``A_max`` until
the bell has the target orbit's energy at a zone exit, then ``T``; the
pass-count search starts at that exit. Where the target coexists with the
scheme reached from rest (e.g. ``falling_2`` and ``falling_1`` at ``l_r = 0``,
``T = 190 N m``), the bell is far from the target orbit there (the clapper's
motion is not the target's), so the NLPs started from it are infeasible at
first and the search spends its budget on them.

:func:`coexisting_seed` finds a guess that reaches the target: the same
pumping, then a constant amplitude ``A_1``, ``T`` or the nearest to it (in
steps of ``step``) for which the run settles in the target. With ``A_1`` the bell
converges onto the target orbit *at* ``A_1``, which the continuation joins to
the target orbit at ``T`` (the one :func:`~bellopt.continuation.find_orbit`
found by continuation); the guess's pass count is the first zone exit where the
run is within ``near`` of the target orbit at ``T`` (max-norm of the state at
the exit against the orbit's exit state on that side). The search over the
pass count then starts there instead of at the energy-pumping count.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..classify import classify
from ..sim.schedules import PiecewiseConstant
from ..sim.simulator import simulate

__all__ = ["LaunchSeed", "coexisting_seed"]


@dataclass(frozen=True)
class LaunchSeed:
    """A guess run that reaches the target.

    Attributes
    ----------
    schedule : PiecewiseConstant
        ``A_max`` until ``t_switch``, then ``hold`` (N m) for the rest of the run.
    run : SimulationResult
        Its simulation from rest.
    passes : int
        Zone exits up to the first one within ``near`` of the target orbit at ``T``
        (or the closest).
    hold : float
        The amplitude after the pumping, N m.
    distance : float
        Max-norm distance of that exit's state from the orbit's, rad and rad/s.
    note : str
        What was done, for the solver log.
    """

    schedule: PiecewiseConstant
    run: object
    passes: int
    hold: float
    distance: float
    note: str


def coexisting_seed(bell, *, lr: float, torque: float, orbit, amax: float, t_switch: float,
                    search: float = 60.0, step: float = 5.0, t_run: float = 240.0,
                    t_settle: float = 2400.0, max_passes: int = 60,
                    near: float = 0.03) -> LaunchSeed | None:
    """A guess that reaches ``orbit``'s scheme when energy pumping then ``T`` does not.

    Parameters
    ----------
    bell : Bell
    lr : float
        Yoke offset, m.
    torque : float
        ``T``, N m.
    orbit : PeriodicOrbit
        The target orbit at ``T`` (its scheme and zone-exit states are used).
    amax : float
        Pumping amplitude, N m.
    t_switch : float
        End of the pumping (the energy-pumping launch's switch), s.
    search, step : float
        Amplitudes ``T +- k step`` after the pumping are tried, nearest first, up to
        ``search`` away, N m.
    t_run : float
        Length of each guess run, s (judged perceived at its end).
    t_settle : float
        Length of the constant-drive run from rest that decides whether the target
        coexists with the attractor from rest, s.
    max_passes : int
        The guess ends at most this many zone exits after the pumping.
    near : float
        The guess ends at the first zone exit this close to the orbit's (max-norm, rad
        and rad/s), or else at the closest one.

    Returns
    -------
    LaunchSeed or None
        None when the constant drive from rest already reaches the scheme (no seed
        needed) or no tried amplitude does.
    """
    target = orbit.scheme
    rest = simulate(bell, lr=lr, torque=torque, t_end=t_settle)
    if rest.status == "ok" and classify(rest).scheme == target:
        return None  # the target is reached from rest: the usual guess fits
    n = math.floor(search / step + 1e-9)
    for d in [0.0] + [s * k * step for k in range(1, n + 1) for s in (1, -1)]:
        hold = torque + d
        if hold <= 0 or hold > amax:
            continue
        sched = PiecewiseConstant(((0.0, t_switch + 0.1, float(amax)),
                                   (t_switch + 0.1, t_run + 10.0, float(hold))))
        run = simulate(bell, lr=lr, torque=torque, t_end=t_run, launch=sched)
        if run.status != "ok" or classify(run, judge="perceived").scheme != target:
            continue
        ex = run.events.select("zone_exit")
        dist = np.array([np.max(np.abs(ex.x_before[i] - orbit.zone_exits[int(ex.side[i])]))
                         if int(ex.side[i]) in orbit.zone_exits else math.inf
                         for i in range(len(ex))])
        dist[ex.t <= t_switch] = math.inf
        after = np.flatnonzero(ex.t > t_switch)
        if len(after) > max_passes:
            dist[after[max_passes]:] = math.inf
        if not np.isfinite(dist).any():
            continue
        close = np.flatnonzero(dist <= near)
        i = int(close[0]) if len(close) else int(np.argmin(dist))
        return LaunchSeed(schedule=sched, run=run, passes=i + 1, hold=float(hold),
                          distance=float(dist[i]),
                          note=f"pumping to {t_switch:.4g} s, then {hold:g} N m (reaches "
                               f"{target}); near the orbit at T at zone exit {i + 1} "
                               f"(distance {dist[i]:.3g})")
    return None
