"""Derivative-free polish of an open-loop time table, judged by simulation.

The multi-scenario NLP of :mod:`bellopt.optimize.robust` works on estimated
transients of a few scenario plants; this final step moves the commanded
amplitudes of the kept time table (its rows' times fixed) to lower the
*simulated* worst transient over the selection plants. The classifier's
transient time is a step function of the amplitudes (it is the time of an
event), so the objective uses a continuous version of it: between the last
event off the final orbit and the next one, interpolated in the logarithm of
the events' distance from the final period (the same distance and tolerance as
:func:`bellopt.classify.transient_time`). A plant that misses the target
counts :data:`MISS_PENALTY` s. The worst over the plants is smoothed by a
log-sum-exp of temperature :data:`SOFTMAX_TEMPERATURE` s and minimised by
Nelder-Mead on the amplitudes scaled to ``[0, 1]`` between the bounds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._periodicity import amplitude_scale, last_period_distances
from ..classify import ClassifierOptions, classify
from ..sim.events import EVENT_CODE
from ..sim.schedules import PiecewiseConstant
from ..sim.simulator import simulate

__all__ = ["MISS_PENALTY", "SOFTMAX_TEMPERATURE", "PolishInfo", "smooth_transient",
           "polish_schedule"]

_IMPACT_KINDS = (EVENT_CODE["impact"], EVENT_CODE["stick"])
#: Transient charged to a plant that misses the target, s.
MISS_PENALTY = 2400.0
#: Temperature of the log-sum-exp that smooths the worst over the plants, s.
SOFTMAX_TEMPERATURE = 2.0


@dataclass(frozen=True)
class PolishInfo:
    """How :func:`polish_schedule` went (its second value).

    Attributes
    ----------
    status : str
        ``"improved"`` (a better table was found) or ``"unchanged"`` (the table is kept).
    message : str
    start_worst, worst : float
        Largest smoothed transient over the plants before and after, s.
    start_objective, objective : float
        The objective (log-sum-exp of the smoothed transients) before and after, s.
    evaluations : int
        Objective evaluations Nelder-Mead used.
    free : int
        Number of amplitudes moved.
    """

    status: str
    message: str
    start_worst: float
    worst: float
    start_objective: float
    objective: float
    evaluations: int
    free: int

    def to_dict(self) -> dict:
        """``start_worst``, ``worst``, ``start_objective``, ``objective``, ``evaluations``,
        ``free`` (the ``polish`` entry of a robust schedule's solves)."""
        return {"start_worst": self.start_worst, "worst": self.worst,
                "start_objective": self.start_objective, "objective": self.objective,
                "evaluations": self.evaluations, "free": self.free}


def smooth_transient(run, target: str) -> float:
    """A continuous version of the run's transient time onto ``target``, s.

    Parameters
    ----------
    run : SimResult
        A simulation from rest, long enough to settle.
    target : str
        The target scheme.

    Returns
    -------
    float
        :data:`MISS_PENALTY` when the run does not settle on ``target``; else the
        time at which the log-distance of the events from the final period,
        interpolated between the last event off it and the next, crosses the
        classifier's transient tolerance.
    """
    c = classify(run)
    if run.status != "ok" or c.scheme != target or not math.isfinite(c.transient_time):
        return MISS_PENALTY
    ev = run.events
    s = np.flatnonzero(np.isin(ev.kind, _IMPACT_KINDS))  # impacts and sticks
    n, N = int(c.impacts_per_period), len(s)
    if n < 1 or N < n + 2:
        return float(c.transient_time)
    t = ev.t[s]
    in_window = s[(t >= c.window[0]) & (t <= c.window[1])]
    scale = amplitude_scale(ev.x_before, in_window, c.bell_amplitude)
    d = last_period_distances(ev.side, ev.x_before, ev.x_after, s, n, True) / (
        ClassifierOptions().transient_tol * scale)
    bad = np.flatnonzero(d > 1.0)
    if len(bad) == 0 or bad[-1] + 1 >= N:
        return float(c.transient_time)
    b = bad[-1]
    t0, t1 = float(t[b]), float(t[b + 1])
    if not math.isfinite(d[b]):
        return t1
    frac = math.log(d[b]) / max(math.log(d[b] / max(d[b + 1], 1e-12)), 1e-12)
    return t0 + (t1 - t0) * min(max(frac, 0.0), 1.0)


def _worst(rows, plants, torque, target, t_settle):
    sched = PiecewiseConstant(tuple(rows))
    out = []
    for p in plants:
        s = PiecewiseConstant(tuple((a, b, p.torque_gain * amp) for a, b, amp in sched.rows))
        run = simulate(p.bell, lr=p.lr, torque=p.torque_gain * torque, t_end=t_settle,
                       launch=s)
        out.append(smooth_transient(run, target))
    return np.array(out)


def _regrid(schedule, bell, lr, torque, periods):
    """The table cut at the nominal run's zone exits within ``periods`` periods either side
    of its end (T after it): rows, and the indices of the rows in that window."""
    rows = list(schedule.rows)
    t_last = rows[-1][1]
    run = simulate(bell, lr=lr, torque=torque, t_end=t_last + 8.0 * periods + 30.0,
                   launch=schedule)
    ex = run.events.select("zone_exit").t
    period = float(np.median(np.diff(ex[-8:]))) * 2.0 if len(ex) > 8 else 4.0
    lo, hi = t_last - periods * period, t_last + periods * period
    cuts = {0.0, hi, *(b for r in rows for b in r[:2]), *(t for t in ex if lo < t < hi)}
    cuts = sorted(c for c in cuts if c <= hi)
    out, free = [], []
    for a, b in zip(cuts[:-1], cuts[1:]):
        if b - a < 1e-9:
            continue
        m = 0.5 * (a + b)
        amp = float(schedule.amplitude(m, torque, lr)) if m < t_last else float(torque)
        if m > lo:
            free.append(len(out))
        out.append((a, b, amp))
    return out, free


def polish_schedule(schedule: PiecewiseConstant, plants, *, bell, lr: float, torque: float,
                    target: str, amin: float, amax: float, periods: float = 2.0,
                    evaluations: int = 120, t_settle: float = 2400.0):
    """Lower the simulated worst transient of ``schedule`` over ``plants`` by moving the
    amplitudes of its last pushes (and of a few more at the end).

    Parameters
    ----------
    schedule : PiecewiseConstant
        Commanded time table (rows ``t_start, t_end, amplitude``, N m).
    plants : sequence of Plant
        The plants it is judged on (each receives its gain times the commanded amplitudes).
    bell : Bell
        Nominal bell (its run cuts the table at the zone exits).
    lr : float
        Nominal yoke offset, m.
    torque : float
        Nominal torque ``T`` after the table, N m.
    target : str
        Target scheme.
    amin, amax : float
        Amplitude bounds, N m.
    periods : float
        The amplitudes within this many periods either side of the table's end are
        free (one per zone pass on the nominal bell; after the end they start at ``T``).
    evaluations : int
        Nelder-Mead's budget of objective evaluations (each replays every plant).
    t_settle : float
        Length of each replay, s.

    Returns
    -------
    schedule : PiecewiseConstant
        The polished table (``schedule`` itself when nothing better was found).
    info : PolishInfo
        ``start_worst``, ``worst`` (smoothed transients over the plants, s), the
        objective before and after (s), ``evaluations``, ``free`` (number of amplitudes moved).
    """
    from scipy.optimize import minimize

    rows, free = _regrid(schedule, bell, lr, torque, periods)
    span = max(amax - amin, 1e-9)

    def table(u):
        r = list(rows)
        for i, x in zip(free, amin + span * np.clip(u, 0.0, 1.0)):
            r[i] = (r[i][0], r[i][1], float(x))
        return r

    def soft_worst(t):
        m = float(t.max())
        return m + SOFTMAX_TEMPERATURE * math.log(np.exp((t - m) / SOFTMAX_TEMPERATURE).sum())

    # The replays of the best point met so far are kept: the result needs them, and
    # replaying every plant again for it would repeat the search's own work.
    best = {}

    def objective(u):
        t = _worst(table(u), plants, torque, target, t_settle)
        f = soft_worst(t)
        if not best or f < best["f"]:
            best.update(f=f, u=np.array(u, float), t=t)
        return f

    u0 = np.clip((np.array([rows[i][2] for i in free]) - amin) / span, 0.0, 1.0)
    f0 = objective(u0)
    start = best["t"]
    step = [np.where(np.arange(len(u0)) == i, -0.1 if u0[i] > 0.5 else 0.1, 0.0)
            for i in range(len(u0))]
    res = minimize(objective, u0, method="Nelder-Mead",
                   options={"maxfev": int(evaluations), "xatol": 1e-3, "fatol": 0.05,
                            "initial_simplex": np.array([u0] + [np.clip(u0 + d, 0, 1)
                                                                for d in step])})
    improved = best["f"] < f0
    info = PolishInfo(status="improved" if improved else "unchanged",
                      message=(f"objective {f0:.4g} s -> {best['f']:.4g} s over {len(free)} "
                               f"amplitude(s)" if improved else
                               f"no better table within {int(res.nfev)} evaluations"),
                      start_worst=float(start.max()), worst=float(best["t"].max()),
                      start_objective=f0, objective=best["f"], evaluations=int(res.nfev),
                      free=len(free))
    if not improved:
        return schedule, info
    return PiecewiseConstant(tuple(table(best["u"]))), info
