"""Robustness of launches: replay each launch on every sampled plant.

A launch is anything with a ``name`` and a ``realise(plant, torque)`` that
returns the torque schedule the *plant* actually receives (the drive's gain
included); after the schedule's last piece the plant receives
``plant.torque_gain * torque``. :class:`OpenLoopLaunch` is a fixed time table
scaled by the gain; a closed-loop controller realises a different schedule on
each plant. :func:`evaluate_launches` simulates every realised schedule from
rest on its plant (``t_settle`` s), judges it as the launch validation does
(perceived at 2 minutes, settled at the end, transient time by the
classifier) and summarises per launch.

A launch is **robust** when it reaches the target on every plant of the set
and its worst transient over the set is at most :data:`ROBUST_RATIO` times its
nominal one and at most :data:`ROBUST_LIMIT` s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .. import _progress
from .._interrupt import stop_pool
from .._parallel import local_executor
from ..classify import classify
from ..continuation import start_orbit
from ..orbit.periodic import OrbitNotFound
from ..replay import replay
from ..sim.schedules import PiecewiseConstant, Schedule
from ..sim.simulator import simulate
from .existence import target_orbit_on_plant
from .uncertainty import Plant, UncertaintySet, nominal_plant

__all__ = [
    "PERCEIVED_AT",
    "ROBUST_LIMIT",
    "ROBUST_RATIO",
    "Launch",
    "LaunchRobustness",
    "OpenLoopLaunch",
    "RealisedSchedule",
    "RobustnessResult",
    "evaluate_launches",
    "result_from_entry",
    "robust_verdict",
]

#: A robust launch's worst transient is at most this many times its nominal one ...
ROBUST_RATIO = 1.5
#: ... and at most this long, s.
ROBUST_LIMIT = 120.0
#: When the "after 2 minutes" (perceived) judgement is made, s.
PERCEIVED_AT = 120.0


@runtime_checkable
class Launch(Protocol):
    """A way of launching a bell, as the plant experiences it.

    Attributes
    ----------
    name : str
        ``"constant"``, ``"quadratic"``, ``"energy_pumping"``, ``"optimised"``,
        ``"robust_open_loop"``, ``"closed_loop"``, ...
    """

    name: str

    def realise(self, plant: Plant, torque: float) -> Schedule:
        """The torque schedule the plant actually receives (gain included).

        Parameters
        ----------
        plant : Plant
        torque : float
            Nominal (commanded) torque ``T`` after the launch, N m.

        Returns
        -------
        Schedule
            Simulated with ``torque = plant.torque_gain * torque``; after its last
            piece the plant receives ``plant.torque_gain * torque``.
        """
        ...


@dataclass(frozen=True)
class RealisedSchedule(Schedule):
    """A fixed piecewise polynomial ``A(t)`` (N m), then the simulation's ``torque``.

    Attributes
    ----------
    breaks : tuple of float
        ``breaks[0] = 0``; piece ``i`` holds on ``[breaks[i], breaks[i+1])``, s.
        One more break than pieces; after the last break the amplitude is the
        ``torque`` passed to :meth:`pieces`.
    coefs : tuple of (float, float, float)
        ``A(t) = c0 + c1 t + c2 t^2`` per piece (N m, t in s).
    """

    breaks: tuple
    coefs: tuple
    name = "realised"

    def pieces(self, torque, lr):
        """Breakpoints and coefficients (see :meth:`bellopt.sim.schedules.Schedule.pieces`).

        Parameters
        ----------
        torque : float
            Amplitude after the last break, N m.
        lr : float
            Unused (the schedule is already realised), m.

        Returns
        -------
        breaks : ndarray, shape (n+1,)
        coefs : ndarray, shape (n+1, 3)
        """
        return (np.array(self.breaks, float),
                np.vstack([np.array(self.coefs, float).reshape(-1, 3),
                           [[float(torque), 0.0, 0.0]]]))


def _scaled(schedule: Schedule, gain: float, torque: float, lr: float) -> Schedule:
    if isinstance(schedule, PiecewiseConstant):  # stays a table (writable as CSV)
        return PiecewiseConstant(tuple((a, b, gain * amp) for a, b, amp in schedule.rows))
    breaks, coefs = schedule.pieces(torque, lr)
    if len(breaks) == 1:
        return RealisedSchedule((0.0,), ())
    return RealisedSchedule(tuple(float(b) for b in breaks),
                            tuple(tuple(gain * c) for c in coefs[:-1]))


@dataclass(frozen=True)
class OpenLoopLaunch:
    """A fixed commanded schedule; the plant receives it times its torque gain.

    Attributes
    ----------
    name : str
    schedule : Schedule
        The commanded ``A(t)`` (N m), evaluated for the nominal ``T``.
    lr : float or None
        The yoke offset the drive's schedule is programmed for, m (the
        quadratic launch depends on it); None: the plant's own.
    """

    name: str
    schedule: Schedule
    lr: float | None = None

    def realise(self, plant: Plant, torque: float) -> Schedule:
        """The commanded schedule scaled by ``plant.torque_gain``.

        Parameters
        ----------
        plant : Plant
        torque : float
            Nominal torque ``T``, N m.

        Returns
        -------
        Schedule
        """
        lr = plant.lr if self.lr is None else self.lr
        return _scaled(self.schedule, plant.torque_gain, float(torque), lr)


def robust_verdict(nominal: float, worst: float, n_missed: int) -> tuple[bool, str]:
    """The robustness criterion (see the module docstring).

    Parameters
    ----------
    nominal : float
        Transient time on the nominal plant, s (NaN: not reached).
    worst : float
        Worst transient over the set, s (inf when a plant misses the target).
    n_missed : int
        Plants of the set on which the target is not reached.

    Returns
    -------
    robust : bool
    reason : str
        Why (not).
    """
    if not math.isfinite(nominal):
        return False, "the nominal plant does not reach the target"
    if n_missed:
        return False, f"{n_missed} plant(s) do not reach the target"
    if worst > ROBUST_RATIO * nominal:
        return False, (f"worst transient {worst:.4g} s > {ROBUST_RATIO:g} x nominal "
                       f"{nominal:.4g} s")
    if worst > ROBUST_LIMIT:
        return False, f"worst transient {worst:.4g} s > {ROBUST_LIMIT:g} s"
    return True, (f"worst transient {worst:.4g} s <= {ROBUST_RATIO:g} x nominal {nominal:.4g} s "
                  f"and <= {ROBUST_LIMIT:g} s")


@dataclass(frozen=True)
class LaunchRobustness:
    """Summary of one launch over the plants.

    Attributes
    ----------
    launch : str
    nominal, median, p95, worst : float
        Transient times, s: on the nominal plant, and the median, 95th percentile
        (the ``ceil(0.95 n)``-th smallest) and largest over the set; a plant that
        misses the target counts as infinite (NaN nominal: missed).
    on_target_2min_share, on_target_settled_share : float
        Share of the set's plants on the target scheme at 2 minutes (perceived)
        and at the end of the run (settled).
    n_plants, n_missed : int
        Plants in the set; those not settled on the target.
    worst_peak_torque : float
        Largest delivered amplitude over the plants, N m.
    robust : bool
    reason : str
    n_no_target_orbit : int
        Plants of the set on which the target has no stable orbit
        (:func:`~bellopt.robust.existence.target_orbit_on_plant`; 0 when not checked).
    n_target_exists : int
        Plants of the set on which it has one (reached by some launch, or a stable
        continued orbit); -1 when not checked.
    median_target_exists, p95_target_exists, worst_target_exists : float
        As ``median``, ``p95``, ``worst`` over those plants only (NaN when not checked).
    """

    launch: str
    nominal: float
    median: float
    p95: float
    worst: float
    on_target_2min_share: float
    on_target_settled_share: float
    n_plants: int
    n_missed: int
    worst_peak_torque: float
    robust: bool
    reason: str
    n_no_target_orbit: int = 0
    n_target_exists: int = -1
    median_target_exists: float = math.nan
    p95_target_exists: float = math.nan
    worst_target_exists: float = math.nan

    def to_dict(self) -> dict:
        """The summary as a plain dict.

        Returns
        -------
        dict
            The fields; infinite transients stay ``inf`` (JSON writers make them null).
        """
        return dict(self.__dict__)


@dataclass(frozen=True)
class RobustnessResult:
    """What :func:`evaluate_launches` returns.

    Attributes
    ----------
    status : str
        ``"ok"``; ``"incomplete"`` when a replay raised (its row says why).
    message : str
    target : str
    torque : float
        Nominal torque ``T``, N m.
    lr : float
        Nominal yoke offset, m.
    uncertainty : dict
        :meth:`UncertaintySet.to_dict` of the set, with the plant count and seed.
    summaries : tuple of LaunchRobustness
        One per launch, in the order given.
    rows : tuple of dict
        One per (launch, plant), the nominal plant included (``in_set`` False):
        ``launch, plant, in_set, torque_gain, lr, <offsets>, status, transient_time,
        scheme_2min, scheme_settled, on_target_2min, on_target_settled, peak_torque``,
        and ``target_orbit`` when the target's existence was checked. ``status`` is
        ``"ok"``, ``"missed_target"``, ``"no_target_orbit"`` (missed, and the target has
        no stable orbit on this plant), ``"not_periodic"``, ``"error"`` or the
        simulation's status.
    """

    status: str
    message: str
    target: str
    torque: float
    lr: float
    uncertainty: dict
    summaries: tuple
    rows: tuple

    def summary(self, launch: str) -> LaunchRobustness:
        """The summary of the launch named ``launch``.

        Parameters
        ----------
        launch : str

        Returns
        -------
        LaunchRobustness
        """
        for s in self.summaries:
            if s.launch == launch:
                return s
        raise KeyError(launch)

    def to_dict(self) -> dict:
        """Everything as plain Python objects.

        Returns
        -------
        dict
            ``status, message, target, torque, lr, uncertainty, criterion, launches``
            (the summaries) and ``plants`` (every row).
        """
        return {"status": self.status, "message": self.message, "target": self.target,
                "torque": self.torque, "lr": self.lr, "uncertainty": self.uncertainty,
                "criterion": {"ratio_to_nominal": ROBUST_RATIO, "limit_s": ROBUST_LIMIT},
                "launches": [s.to_dict() for s in self.summaries], "plants": list(self.rows)}

    def to_pandas(self):
        """The per-plant rows as a table.

        Returns
        -------
        pandas.DataFrame
            One row per (launch, plant), the nominal plant included.
        """
        import pandas as pd

        return pd.DataFrame(list(self.rows))

    def summary_frame(self):
        """The per-launch summaries as a table.

        Returns
        -------
        pandas.DataFrame
            One row per launch, the fields of :class:`LaunchRobustness`.
        """
        import pandas as pd

        return pd.DataFrame([s.to_dict() for s in self.summaries])


def _replay_one(task):
    """Simulate one (launch, plant) pair; a dict row. Module level so it pickles."""
    launch, plant, torque, target, t_settle, nominal_bell, nominal_lr = task
    row = {"launch": launch.name, "plant": plant.label, "in_set": plant.label != "nominal",
           "torque_gain": plant.torque_gain, "lr": plant.lr}
    row.update({f"d_{k}": v for k, v in plant.offsets(nominal_bell, nominal_lr).items()
                if k not in ("torque_gain", "lr")})
    try:
        sched = launch.realise(plant, torque)
        delivered = plant.torque_gain * torque
        r = replay(plant.bell, lr=plant.lr, torque=delivered, schedule=sched, t_settle=t_settle,
                   t_perceived=PERCEIVED_AT)
    except Exception as exc:  # noqa: BLE001 - a failing plant is a row, never a lost run
        row.update(status="error", message=f"{type(exc).__name__}: {exc}",
                   transient_time=math.nan, scheme_2min=None, scheme_settled=None,
                   on_target_2min=False, on_target_settled=False, peak_torque=math.nan)
        return row
    settled = r.status == "ok" and r.scheme_settled == target
    ttr = float(r.transient_time)
    if r.status != "ok":
        status = r.status
    elif not settled:
        status = "missed_target"
    elif not math.isfinite(ttr):
        status = "not_periodic"
    else:
        status = "ok"
    row.update(status=status, transient_time=ttr if status == "ok" else math.nan,
               scheme_2min=r.scheme_2min, scheme_settled=r.scheme_settled,
               on_target_2min=r.scheme_2min == target, on_target_settled=settled,
               peak_torque=float(sched.peak(delivered, plant.lr)))
    return row


def _stats(t):
    if not len(t):
        return math.nan, math.nan, math.nan
    return (float(np.percentile(t, 50, method="higher")),
            float(np.percentile(t, 95, method="higher")), float(t.max()))


def _summarise(name, rows, exists=None) -> LaunchRobustness:
    nom = [r for r in rows if not r["in_set"]]
    inset = [r for r in rows if r["in_set"]]
    t = np.array([r["transient_time"] if r["status"] == "ok" else math.inf for r in inset])
    nominal = nom[0]["transient_time"] if nom and nom[0]["status"] == "ok" else math.nan
    n_missed = int(np.count_nonzero(~np.isfinite(t)))
    median, p95, worst = _stats(t)
    extra = {}
    if exists is not None:
        keep = np.array([r["plant"] in exists for r in inset], bool)
        m_e, p_e, w_e = _stats(t[keep]) if len(t) else (math.nan,) * 3
        extra = dict(n_no_target_orbit=int(sum(r["status"] == "no_target_orbit" for r in inset)),
                     n_target_exists=int(keep.sum()), median_target_exists=m_e,
                     p95_target_exists=p_e, worst_target_exists=w_e)
    if inset:
        robust, reason = robust_verdict(nominal, worst, n_missed)
    else:  # an empty uncertainty set: nothing was replayed, so nothing is known
        robust, reason = False, "not replayed on any sampled plant (the uncertainty set is empty)"
    if extra.get("n_no_target_orbit"):
        reason += f" ({extra['n_no_target_orbit']} of them: the target has no stable orbit there)"
    peaks = [r["peak_torque"] for r in rows if math.isfinite(r["peak_torque"])]
    def share(k):
        return (float(np.mean([bool(r[k]) for r in inset])) if inset else math.nan)
    return LaunchRobustness(launch=name, nominal=float(nominal), median=median, p95=p95,
                            worst=worst, on_target_2min_share=share("on_target_2min"),
                            on_target_settled_share=share("on_target_settled"),
                            n_plants=len(inset), n_missed=n_missed,
                            worst_peak_torque=float(max(peaks)) if peaks else math.nan,
                            robust=robust, reason=reason, **extra)


def _warm_up():
    """Load the compiled kernel and classifier before forking, so workers inherit them."""
    classify(simulate(t_end=0.01))


def _run(tasks, workers):
    kinds = len({t[0].name for t in tasks})
    with _progress.bar(f"robustness replays ({kinds} launch(es) x {len(tasks) // max(kinds, 1)} "
                       "plants)", total=len(tasks), unit=" runs") as bar:
        return _local_pool_map(_replay_one, tasks, workers, done=lambda: bar.update(1))


def _local_pool_map(func, tasks, workers, done=None):
    """``[func(t) for t in tasks]``, in worker processes when ``workers > 1``.

    ``done()``, if given, is called after each result (in input order).
    """
    out = []
    if workers <= 1 or len(tasks) < 4:
        for t in tasks:
            out.append(func(t))
            if done is not None:
                done()
        return out
    ex = local_executor(workers, warm_up=_warm_up)
    try:
        # map keeps the input order, so the result does not depend on scheduling
        for r in ex.map(func, tasks, chunksize=max(1, len(tasks) // (4 * workers))):
            out.append(r)
            if done is not None:
                done()
    except BaseException:
        stop_pool(ex)  # an interrupt must not wait for the running replays
        raise
    ex.shutdown(wait=True)
    return out


def _existence_one(task):
    plant, start, bell, lr, torque = task
    return target_orbit_on_plant(plant, start=start, bell=bell, lr=lr, torque=torque)


def _check_targets(rows, plants, bell, lr, torque, target, workers=1):
    """Labels of the plants on which the target has a stable orbit; relabels the missed rows
    of the plants on which it has none (``rows`` is changed in place). The plants are
    checked in ``workers`` processes; the verdicts do not depend on it."""

    reached = {r["plant"] for r in rows if r["status"] == "ok"}
    missed = [p for p in plants if p.label not in reached]
    exists = {p.label for p in plants if p.label in reached}
    if not missed:
        return exists
    try:
        start = start_orbit(bell, lr=lr, torque=torque, scheme=target)
    except OrbitNotFound as exc:  # no orbit to continue: unknown, the plants count as existing
        for r in rows:
            r.setdefault("target_orbit", f"not checked: {exc}")
        return exists | {p.label for p in missed}
    tasks = [(p, start, bell, lr, torque) for p in missed]
    with _progress.bar(f"target orbit on {len(missed)} missed plant(s)", total=len(tasks),
                       unit=" plants") as bar:
        got = _local_pool_map(_existence_one, tasks, workers, done=lambda: bar.update(1))
    verdicts = {p.label: v for p, v in zip(missed, got)}
    for r in rows:
        v = verdicts.get(r["plant"])
        r["target_orbit"] = "stable" if v is None else v.status
        if v is not None and not v.exists and r["status"] != "ok":
            r.update(status="no_target_orbit",
                     message=f"target has no stable orbit on this plant ({v.status}: "
                             f"{v.message})")
    return exists | {k for k, v in verdicts.items() if v.exists}


def evaluate_launches(launches, plants, *, torque: float, target: str, bell,
                      lr: float, t_settle: float = 2400.0, workers: int = 2,
                      uncertainty: UncertaintySet | None = None, seed: int | None = None,
                      check_target: bool = True) -> RobustnessResult:
    """Replay every launch on the nominal plant and on every plant of the set.

    Parameters
    ----------
    launches : sequence of Launch
        Distinct names.
    plants : sequence of Plant
        The set (from :func:`~bellopt.robust.uncertainty.sample_plants`).
    torque : float
        Nominal torque ``T``, N m.
    target : str
        The target scheme.
    bell : Bell
        The nominal bell.
    lr : float
        The nominal yoke offset, m.
    t_settle : float
        Length of each run, s (the settled judgement is at its end).
    workers : int
        Worker processes (1: in this process). The rows do not depend on it.
    uncertainty : UncertaintySet, optional
        Recorded in the result.
    seed : int, optional
        Recorded in the result.
    check_target : bool
        On every plant of the set that some launch does not bring onto the target,
        find out whether the target has a stable orbit there at all
        (:func:`~bellopt.robust.existence.target_orbit_on_plant`); where it has
        none, the missed rows get the status ``"no_target_orbit"`` (the plant is
        kept: it still counts as missed) and the summaries' ``*_target_exists``
        figures leave it out.

    Returns
    -------
    RobustnessResult
    """
    plants = tuple(plants)
    if not plants:
        raise ValueError("evaluate_launches needs at least one plant")
    names = [launch.name for launch in launches]
    if len(set(names)) != len(names):
        raise ValueError(f"launch names must be distinct, got {names}")
    lr = float(lr)
    everyone = (nominal_plant(bell, lr),) + plants
    tasks = [(launch, p, float(torque), target, float(t_settle), bell, lr)
             for launch in launches for p in everyone]
    rows = _run(tasks, int(workers))
    exists = _check_targets(rows, plants, bell, lr, float(torque), target, int(workers)) \
        if check_target else None
    summaries = tuple(_summarise(n, [r for r in rows if r["launch"] == n], exists)
                      for n in names)
    errors = sum(r["status"] == "error" for r in rows)
    status = "incomplete" if errors else "ok"
    msg = (f"{len(launches)} launch(es) on {len(plants)} plant(s) + nominal; "
           + ", ".join(f"{s.launch}: {'robust' if s.robust else 'not robust'}" for s in summaries)
           + (f"; {errors} replay(s) raised" if errors else ""))
    unc = (uncertainty.to_dict() if uncertainty is not None else {})
    unc = dict(unc, plants=len(plants), seed=seed)
    return RobustnessResult(status=status, message=msg, target=target, torque=float(torque),
                            lr=lr, uncertainty=unc, summaries=summaries, rows=tuple(rows))


def result_from_entry(entry: dict, *, target: str, torque: float, lr: float) -> RobustnessResult:
    """A one-launch :class:`RobustnessResult` from a report entry (the inverse of
    :func:`bellopt.optimize.validate.robustness_entry`, before JSON).

    Parameters
    ----------
    entry : dict
        The launch's summary fields, ``uncertainty`` and ``plants`` (rows).
    target : str
    torque : float
        N m.
    lr : float
        m.

    Returns
    -------
    RobustnessResult
    """
    names = [f for f in LaunchRobustness.__dataclass_fields__]
    summary = LaunchRobustness(**{k: entry[k] for k in names if k in entry})
    return RobustnessResult(status="ok", message="", target=target, torque=float(torque),
                            lr=float(lr), uncertainty=entry.get("uncertainty", {}),
                            summaries=(summary,), rows=tuple(entry.get("plants", ())))
