"""Validation of a launch schedule by the event-driven simulator.

Every optimised schedule is replayed from rest: the transient time is the
classifier's (:func:`bellopt.classify.transient_time` on a run of
``t_settle`` seconds), the scheme is judged at 2 minutes (perceived) and at
the end of the run (settled); both must be the target. The robustness check
replays the same time table on plants sampled from an uncertainty set
(:mod:`bellopt.robust`: the default set, 64 plants) and applies the stated
"robust" criterion of :mod:`bellopt.robust.evaluate`.
"""
from __future__ import annotations

import math

from ..classify import DEFAULT_AT
from ..replay import replay
from ..robust import OpenLoopLaunch, UncertaintySet, evaluate_launches, sample_plants
from .results import RobustnessEntry, Validation

__all__ = ["replay", "validate_schedule"]


def validate_schedule(bell, *, lr, torque, schedule, target: str, robustness: bool = True,
                      t_settle: float = DEFAULT_AT["settled"], uncertainty=None,
                      plants: int = 64, seed: int = 0) -> Validation:
    """Replay ``schedule`` and judge it against ``target``.

    Parameters
    ----------
    bell : Bell
    lr, torque : float
        m, N m.
    schedule : Schedule
    target : str
    robustness : bool
        Replay on the plants of ``uncertainty`` too.
    t_settle : float
        Length of each run, s.
    uncertainty : UncertaintySet, optional
        Default :class:`bellopt.robust.UncertaintySet` (the default set).
    plants, seed : int
        Number of sampled plants and their seed.

    Returns
    -------
    Validation
        ``robustness`` holds the launch's
        :class:`~bellopt.robust.evaluate.LaunchRobustness` as a dict, with the
        ``uncertainty`` and the per-plant rows ``plants``.
    """
    r = replay(bell, lr=lr, torque=torque, schedule=schedule, t_settle=t_settle)
    reasons = []
    if r.status != "ok":
        reasons.append(f"the replay stopped early ({r.status})")
    if r.scheme_settled != target:
        reasons.append(f"the replay settles in {r.scheme_settled}, not {target}")
    if r.scheme_2min != target:
        reasons.append(f"at 2 minutes the replay is perceived as {r.scheme_2min}, not {target}")
    if not math.isfinite(r.transient_time):
        reasons.append("no transient time: the end of the replay is not periodic")
    out = Validation(passed=not reasons, transient_time=r.transient_time,
                     scheme_2min=r.scheme_2min, scheme_settled=r.scheme_settled,
                     reasons=tuple(reasons))
    if robustness:

        uset = UncertaintySet() if uncertainty is None else uncertainty
        ev = evaluate_launches([OpenLoopLaunch("optimised", schedule, lr=lr)],
                               sample_plants(uset, bell, lr, n=plants, seed=seed),
                               torque=torque, target=target, bell=bell, lr=lr,
                               t_settle=t_settle, uncertainty=uset, seed=seed)
        out = out.with_robustness(robustness_entry(ev, "optimised"))
    return out


def robustness_entry(ev, launch: str) -> RobustnessEntry:
    """One launch of a :class:`~bellopt.robust.evaluate.RobustnessResult` for a report.

    Parameters
    ----------
    ev : RobustnessResult
    launch : str
        The launch's name.

    Returns
    -------
    RobustnessEntry
        The launch's summary, ``uncertainty``, ``criterion`` and its per-plant rows ``plants``.
    """
    d = ev.to_dict()
    s = ev.summary(launch)
    return RobustnessEntry(status=ev.status,
                           message=f"{launch}: {'robust' if s.robust else 'not robust'} "
                                   f"({s.reason})",
                           summary=s, uncertainty=d["uncertainty"], criterion=d["criterion"],
                           plants=tuple(r for r in d["plants"] if r["launch"] == launch))
