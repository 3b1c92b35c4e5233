"""Compare launches: constant ``T``, quadratic, energy pumping, optimised.

Each launch is simulated from rest (``t_settle`` s) and judged by the
classifier; the table gives the transient time, the scheme at 2 minutes and
when settled, the peak torque amplitude and the energy the motor spends
until the transient is over (the integral of ``M_t w1``, from dense samples
at ``SAMPLE_RATE`` Hz). All non-constant launches share the amplitude bound
``A_max`` (the quadratic launch keeps its own formula, which is within it by
the default ``A_max = max(2 T, peak of the quadratic launch)``). With
``robustness`` every launch is also replayed on plants sampled from an
uncertainty set (:func:`bellopt.robust.evaluate_launches`); each row gets
its median, 95th-percentile and worst transient, its on-target shares and
the "robust" verdict.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..classify import DEFAULT_AT
from ..continuation.api import find_orbit
from ..params import heart_of_lodz
from ..robust import OpenLoopLaunch, UncertaintySet, evaluate_launches, nominal_plant, sample_plants
from ..sim.schedules import Constant, QuadraticLaunch
from ..sim.simulator import simulate
from .launch import default_amax, optimize_launch
from .pushes import energy_pumping
from .results import LaunchComparison
from .validate import replay, robustness_entry

__all__ = ["compare_launches", "motor_energy", "LAUNCH_NAMES", "SAMPLE_RATE", "ROBUST_COLUMNS"]

LAUNCH_NAMES = ("constant", "quadratic", "energy_pumping", "optimised")
#: Samples per second for the motor-energy integral.
SAMPLE_RATE = 200.0
#: Row fields from the evaluation over the plants (s, shares, N m, bool).
ROBUST_COLUMNS = ("transient_median", "transient_p95", "transient_worst", "on_target_2min_share",
                  "on_target_settled_share", "worst_peak_torque", "robust")


def motor_energy(bell, *, lr, torque, schedule, t_end: float) -> float:
    """Work done by the motor on the bell from 0 to ``t_end``, J (trapezoid on dense samples).

    The motor torque ``A(t) sgn(w1) cos(7.5 phi1)`` inside the zone is
    reconstructed from the samples (``sgn(w1)`` of the sample).

    Parameters
    ----------
    bell : Bell or None
        Default: the reference bell.
    lr : float
        Yoke offset ``l_r``, m.
    torque : float
        Nominal motor torque ``T``, N m.
    schedule : Schedule
        The launch.
    t_end : float
        End of the integral, s (NaN is returned unless finite and positive).

    Returns
    -------
    float
        J.
    """
    if not (t_end > 0 and math.isfinite(t_end)):
        return math.nan
    r = simulate(bell, lr=lr, torque=torque, t_end=t_end, launch=schedule,
                 sample_rate=SAMPLE_RATE)
    t, x = r.sample_t, r.sample_x
    A = schedule.amplitude(t, torque, lr)
    inside = np.abs(x[:, 0]) <= bell.motor_zone
    power = np.where(inside, A * np.abs(x[:, 2]) * np.cos(bell.motor_wavenumber * x[:, 0]),
                     0.0)
    return float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))


def _row(bell, name, schedule, *, lr, torque, target, t_settle):
    r = replay(bell, lr=lr, torque=torque, schedule=schedule, t_settle=t_settle)
    ttr = r.transient_time
    turns = r.result.events.select("bell_turn", "motor_reverse")
    return {"launch": name, "transient_time": ttr, "scheme_2min": r.scheme_2min,
            "scheme_settled": r.scheme_settled,
            "reaches_target": r.scheme_settled == target,
            "peak_torque": float(schedule.peak(torque, lr)),
            "motor_energy": motor_energy(bell, lr=lr, torque=torque, schedule=schedule,
                                         t_end=ttr) if math.isfinite(ttr) else math.nan,
            "schedule": schedule,
            "turn_t": turns.t, "turn_amplitude": np.abs(turns.x_before[:, 0])}


def compare_launches(bell=None, *, lr: float, torque: float, target: str | None = None,
                     amax: float | None = None, time_limit: float = 60.0,
                     t_settle: float = DEFAULT_AT["settled"], optimised=None,
                     robustness: bool = True, passes: int | None = None, uncertainty=None,
                     plants: int = 64, seed: int = 0, extra_launches=(),
                     workers: int = 2, quadratic=None) -> LaunchComparison:
    """Simulate the four launches and tabulate them.

    Parameters
    ----------
    bell : Bell, optional
    lr, torque : float
        m, N m.
    target : str, optional
        Target scheme (default: the attractor at ``T`` from rest).
    amax : float, optional
        Amplitude bound of the energy-pumping and optimised launches, N m
        (default :func:`~bellopt.optimize.launch.default_amax`).
    time_limit : float
        For the optimiser, s.
    t_settle : float
        Length of each run, s.
    optimised : LaunchResult, optional
        Use this result instead of optimising.
    robustness : bool
        Replay every launch on plants sampled from ``uncertainty``.
    passes : int, optional
        Passed to :func:`~bellopt.optimize.launch.optimize_launch`.
    uncertainty : UncertaintySet, optional
        Default: the default set of :class:`bellopt.robust.UncertaintySet`.
    plants, seed : int
        Number of sampled plants and their seed.
    extra_launches : sequence of Launch
        More launches to compare (e.g. ``robust_open_loop``, ``closed_loop``); their
        nominal row is the schedule they realise on the nominal plant.
    workers : int
        Processes for the replays over the plants.
    quadratic : QuadraticLaunch, optional
        The quadratic launch (default: :meth:`~bellopt.sim.QuadraticLaunch.for_bell`).

    Returns
    -------
    LaunchComparison
        With ``robustness`` each row also has :data:`ROBUST_COLUMNS`, and the
        optimised launch's validation holds its evaluation on the plants.
    """

    bell = heart_of_lodz() if bell is None else bell
    uset = UncertaintySet() if uncertainty is None else uncertainty
    if robustness:
        uset.check(bell, lr)
    amax = default_amax(torque, lr, bell) if amax is None else float(amax)
    orbit = find_orbit(bell, lr=lr, torque=torque, target=target)
    target = orbit.scheme
    pump, _ = energy_pumping(bell, lr=lr, torque=torque, amax=amax, orbit=orbit)
    kw = dict(lr=lr, torque=torque, target=target, t_settle=t_settle)
    quad = quadratic or QuadraticLaunch.for_bell(bell)
    rows = [_row(bell, "constant", Constant(), **kw), _row(bell, "quadratic", quad, **kw),
            _row(bell, "energy_pumping", pump, **kw)]
    if optimised is None:
        optimised = optimize_launch(bell, lr=lr, torque=torque, target=target, amax=amax,
                                    time_limit=time_limit, robustness=False, passes=passes)
    if optimised.ok:
        rows.append(_row(bell, "optimised", optimised.schedule, **dict(kw, lr=optimised.lr)))
    else:
        rows.append({"launch": "optimised", "transient_time": math.nan, "scheme_2min": None,
                     "scheme_settled": None, "reaches_target": False, "peak_torque": math.nan,
                     "motor_energy": math.nan, "schedule": None, "turn_t": np.zeros(0),
                     "turn_amplitude": np.zeros(0), "note": optimised.message})
    extra = list(extra_launches)
    for launch in extra:
        rows.append(_row(bell, launch.name, launch.realise(nominal_plant(bell, lr), torque), **kw))
    ev = None
    if robustness:
        launches = [OpenLoopLaunch(r["launch"], r["schedule"], lr=lr if r["launch"] != "optimised"
                                   else optimised.lr)
                    for r in rows[:4] if r["schedule"] is not None] + extra
        ev = _evaluate(launches, rows, bell, uset, lr=lr, torque=torque,
                       target=target, t_settle=t_settle, plants=plants, seed=seed,
                       workers=workers)
        if optimised.ok:

            optimised = replace(optimised, validation=optimised.validation.with_robustness(
                robustness_entry(ev, "optimised")))
    t = {r["launch"]: r["transient_time"] for r in rows}
    bound = optimised.bound.time if optimised.bound is not None else math.nan
    ratios = {"optimised_over_quadratic": t["optimised"] / t["quadratic"],
              "optimised_over_energy_pumping": t["optimised"] / t["energy_pumping"],
              "optimised_over_bound": t["optimised"] / bound if bound and bound > 0 else math.nan}
    return LaunchComparison(lr=lr, torque=torque, target=target, amax=amax, rows=tuple(rows),
                            optimisation=optimised, ratios=ratios, bound=optimised.bound,
                            robustness=ev)


def _evaluate(launches, rows, bell, uset, *, lr, torque, target, t_settle, plants,
              seed, workers):
    """Replay the launches over the plants; fill the rows' robustness columns."""

    ev = evaluate_launches(launches, sample_plants(uset, bell, lr, n=plants, seed=seed),
                           torque=torque, target=target, bell=bell, lr=lr, t_settle=t_settle,
                           uncertainty=uset, seed=seed, workers=workers)
    names = {s.launch for s in ev.summaries}
    for r in rows:
        if r["launch"] not in names:
            r.update(dict.fromkeys(ROBUST_COLUMNS, math.nan), robust=False)
            continue
        s = ev.summary(r["launch"])
        r.update(transient_median=s.median, transient_p95=s.p95, transient_worst=s.worst,
                 on_target_2min_share=s.on_target_2min_share,
                 on_target_settled_share=s.on_target_settled_share,
                 worst_peak_torque=s.worst_peak_torque, robust=s.robust)
    return ev
