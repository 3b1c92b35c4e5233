"""The closed-loop launch controller and its closed-loop simulation.

At each push start (zone entry, motor reversal, or rest at ``t = 0``) the
controller (1) refits the bell to the encoder samples seen so far
(:mod:`~bellopt.control.estimator`), (2) finds the estimated bell's target
orbit at the estimated delivered ``T`` (:mod:`~bellopt.orbit.poincare`),
(3) estimates the full state now (bell angle and rate measured, clapper from
the fitted model run), (4) improves the plan of the remaining pushes so the
estimated bell lands on that orbit (:mod:`~bellopt.control.replan`),
lengthening it when the bounds do not allow a landing, and commands the
plan's first amplitude. Once the plan is used up it keeps trimming (pushes
near ``T``) until the predicted miss with ``T`` is within tolerance, then
hands over to ``T``. It sees only encoder data (angle, rate, their times), or,
for a drive without an encoder (``EstimatorSettings.sensor = "zone-switch"``),
only the times its zone switch opens and closes
(:mod:`~bellopt.control.switch_fit`); then the whole state of step (3) comes
from the fitted model run.
"""
from __future__ import annotations

import math
import time
import zlib
from dataclasses import dataclass, field

import numpy as np

from ..classify import classify
from ..orbit.periodic import OrbitNotFound
from ..orbit.poincare import TargetOrbit, poincare_orbit, target_orbit
from ..params import Bell, ParameterError
from ..sim.schedules import PiecewiseConstant
from ..sim.simulator import LEAN, Simulator
from .estimator import EstimatorSettings, estimate, model_run
from .replan import improve_plan
from .staged import nudge_into_zone, run_staged, table
from .switch_fit import estimate_from_switch, switch_times

__all__ = [
    "VERSION",
    "ClosedLoopLaunch",
    "ClosedLoopResult",
    "ControllerMismatch",
    "ControllerSettings",
]

#: Format version of the controller file.
VERSION = 1
_OPTS = LEAN


class ControllerMismatch(ParameterError):
    """The controller was made for another bell or another ``T``."""


@dataclass(frozen=True)
class ControllerSettings:
    """Settings of the landing law.

    Attributes
    ----------
    tol_land : float
        Miss (max-norm, see :func:`~bellopt.control.replan.miss_vector`) counted as landed.
    max_trim : int
        Pushes after the plan at most before handing over to ``T`` anyway.
    max_extra : int
        Pushes a decision may add to the plan when the bounds prevent landing.
    max_iter : int
        Gauss-Newton iterations per decision.
    reg : float
        Pull towards the previous plan (amplitudes in units of ``A_max``).
    n_free : int
        Amplitudes a decision moves (the plan's last ones).
    fit_from : int
        First push at which the bell is refitted.
    budget : float
        Wall time per decision, s: a safety net that bounds the decision time
        on a loaded machine (the fit stops at 60 % of it with its best point,
        no landing iteration or plan-length trial starts after it). Unloaded,
        decisions take well under it and the run is deterministic; each push
        logs ``budget_hit``.
    max_pushes : int
        Pushes at most in one launch; also at most twice the nominal plan's
        pushes plus ``max_trim``.
    trust_cost : float
        A fit ending above this cost (half the sum of squared residuals) is
        not acted on: the model does not explain the samples, so its state
        estimate is not believed either. The push then keeps the plan's
        amplitude (``T`` once the plan is used up) instead of a correction
        computed from a wrong state, which could kick a bell that is already
        on its orbit.
    trim_band : float
        Once the plan is used up, trim pushes stay within ``T (1 +- trim_band)``:
        the bell is then close to its orbit, so a large correction says more
        about the model's error than about the bell.
    """

    tol_land: float = 1e-3
    max_trim: int = 12
    max_extra: int = 2
    max_iter: int = 4
    reg: float = 1e-3
    n_free: int = 8
    fit_from: int = 2
    budget: float = 0.8
    max_pushes: int = 120
    trust_cost: float = 50.0
    trim_band: float = 0.1

    def to_dict(self) -> dict:
        """JSON-ready."""
        return dict(self.__dict__)


@dataclass
class ClosedLoopResult:
    """A closed-loop launch on one plant.

    Attributes
    ----------
    status : str
        ``"ok"`` (settled on the target), ``"not_reached"`` or ``"failed"``.
    message : str
    label : str
        The plant's label.
    schedule : PiecewiseConstant
        What the plant received (gain times commanded); ``gain * T`` after it.
    commanded : list of (float, float, float)
        The commanded rows, s, s, N m.
    transient_time : float
        s (NaN if the end of the run is not periodic).
    scheme_2min, scheme_settled : str
    pushes : list of dict
        Per push: ``k``, ``t``, ``commanded``, ``received``, ``miss``, ``plan_length``,
        ``decision_time`` (s), ``fit_cost``, ``held`` (a fit above ``trust_cost``, not
        acted on), ``budget_hit`` and the estimates.
    wall_time : float
        s, the whole closed-loop run and its evaluation.
    run : SimulationResult or None
        The plant's simulated run (events and samples), for replays and figures.
    """

    status: str
    message: str
    label: str
    schedule: PiecewiseConstant
    commanded: list
    transient_time: float = math.nan
    scheme_2min: str = ""
    scheme_settled: str = ""
    pushes: list = field(default_factory=list)
    wall_time: float = 0.0
    run: object = None

    @property
    def decision_times(self) -> np.ndarray:
        """Decision time per push, s."""
        return np.array([p["decision_time"] for p in self.pushes])

    def to_dict(self) -> dict:
        """JSON-ready (without the simulation result)."""
        dt = self.decision_times
        return {"status": self.status, "message": self.message, "label": self.label,
                "transient_time": self.transient_time, "scheme_2min": self.scheme_2min,
                "scheme_settled": self.scheme_settled,
                "schedule": [list(r) for r in self.schedule.rows],
                "commanded": [list(r) for r in self.commanded],
                "decision_time_median": float(np.median(dt)) if len(dt) else math.nan,
                "decision_time_max": float(np.max(dt)) if len(dt) else math.nan,
                "pushes": self.pushes, "wall_time": self.wall_time}

    def to_pandas(self):
        """One row per push."""
        import pandas as pd

        return pd.DataFrame(self.pushes)


def _observe(est, torque, rows, meas, alpha, measured: bool = True):
    """State now: the bell as measured (or, not ``measured``, as the fitted model run
    has it), the clapper from the fitted model run."""
    if meas.t <= 0.0:
        return np.zeros(4)
    xm = model_run(est, torque, rows, meas.t).x
    if not measured:
        return nudge_into_zone(xm, est.bell.motor_zone)
    rel = float(np.clip(xm[1] - xm[0], -alpha + 1e-9, alpha - 1e-9))
    x = np.array([meas.phi1, meas.phi1 + rel, meas.w1, meas.w1 + (xm[3] - xm[2])])
    return nudge_into_zone(x, est.bell.motor_zone) if meas.w1 != 0.0 else x


class _Policy:
    """The controller's memory during one launch (estimate, orbit, plan)."""

    def __init__(self, ctl: ClosedLoopLaunch, rng=None):
        self.ctl = ctl
        self.rng = rng
        self.jitter = np.zeros(0)
        self.z = np.zeros(len(ctl.estimator.parameters))
        self.plan = list(ctl.plan)
        self.orbit = ctl.nominal_orbit()
        self.trims = 0
        self.log = []
        self.deadline = math.inf
        self.last_est = None
        self.last_fit = None

    def __call__(self, k, meas, rows):
        start = time.perf_counter()
        c, s = self.ctl, self.ctl.settings
        rows = [(a, min(b, meas.t), amp) for a, b, amp in rows]
        self.deadline = start + s.budget
        if k >= min(s.max_pushes, 2 * len(c.plan) + s.max_trim):
            self._record(k, meas, None, np.nan, 0, self.last_est, start)
            return None
        if c.estimator.sensor == "zone-switch":
            est = self._switch_estimate(k, meas, rows, start)
            if est.info is not None and est.cost <= s.trust_cost:
                self.last_fit = est
        elif k >= s.fit_from:
            est = estimate(c.bell, lr=c.lr, torque=c.torque, settings=c.estimator, rows=rows,
                           sample_t=meas.sample_t, sample_phi1=meas.sample_phi1,
                           sample_w1=meas.sample_w1, z0=self.z, prev=self.last_fit,
                           impact_t=meas.impact_t,
                           restart=time.perf_counter() < start + 0.4 * s.budget,
                           deadline=start + 0.6 * s.budget)
            if est.info is not None and est.cost <= s.trust_cost:
                self.last_fit = est
        else:
            est = estimate(c.bell, lr=c.lr, torque=c.torque, settings=c.estimator, rows=rows,
                           sample_t=meas.sample_t[:0], sample_phi1=meas.sample_phi1[:0],
                           sample_w1=meas.sample_w1[:0], z0=self.z)
        if est.cost > s.trust_cost:
            amp = self.plan[k] if k < len(self.plan) else c.torque
            # in the trim phase held pushes do not extend the plan: its length stays 0
            self._record(k, meas, amp, np.nan, max(len(self.plan) - k, 0), est, start,
                         held=True)
            return amp
        try:
            orbit = target_orbit(est.bell, lr=est.lr, torque=est.gain * c.torque,
                                 guess=self.orbit.exits, target=c.target,
                                 symmetric=self.orbit.symmetric)
            self.z, self.orbit = est.z, orbit
        except (OrbitNotFound, ParameterError):
            orbit = self.orbit  # keep the last estimate whose orbit was found
        x0 = _observe(est, c.torque, rows, meas, c.bell.alpha,
                      measured=c.estimator.sensor == "encoder")
        amp, miss, n_plan = self._plan(k, est, x0, orbit)
        self.last_est = est
        self._record(k, meas, amp, miss, n_plan, est, start)
        return amp

    def _switch_estimate(self, k, meas, rows, start):
        """The fit to the switch times so far, each with its own timing noise drawn once."""
        c, s = self.ctl, self.ctl.settings
        t, kind = switch_times(meas.events)
        if len(t) > len(self.jitter):
            sig = c.estimator.switch_noise
            more = self.rng.normal(0.0, sig, len(t) - len(self.jitter)) if sig > 0 and \
                self.rng is not None else np.zeros(len(t) - len(self.jitter))
            self.jitter = np.r_[self.jitter, more]
        seen = t + self.jitter[:len(t)]
        order = np.argsort(seen, kind="stable")
        n = len(t) if k >= s.fit_from else 0
        return estimate_from_switch(c.bell, lr=c.lr, torque=c.torque, settings=c.estimator,
                                    rows=rows, switch_t=seen[order][:n],
                                    switch_kind=kind[order][:n], z0=self.z,
                                    restart=time.perf_counter() < start + 0.4 * s.budget,
                                    deadline=start + 0.6 * s.budget)

    def _record(self, k, meas, amp, miss, n_plan, est, start, held=False):
        now = time.perf_counter()
        self.log.append({"k": k, "t": meas.t, "commanded": amp, "miss": miss,
                         "plan_length": n_plan, "estimates": dict(est.values),
                         "fit_cost": est.cost, "decision_time": now - start,
                         "budget_hit": bool(now > self.deadline or est.out_of_time),
                         "held": held})

    def _improve(self, est, x0, plan, orbit, band=None):
        c, s = self.ctl, self.ctl.settings
        amin, amax = c.amin, c.amax
        if band is not None:
            amin, amax = max(amin, (1 - band) * c.torque), min(amax, (1 + band) * c.torque)
        return improve_plan(est, c.torque, x0, plan, orbit, amin=amin, amax=amax,
                            reg=s.reg, max_iter=s.max_iter, tol=0.5 * s.tol_land,
                            n_free=s.n_free, deadline=self.deadline)

    def _plan(self, k, est, x0, orbit):
        c, s = self.ctl, self.ctl.settings
        rest = self.plan[k:]
        band = s.trim_band if self.trims else None  # the whole trim phase stays in the band
        if not rest:
            _, miss, _ = improve_plan(est, c.torque, x0, [c.torque], orbit, amin=c.amin,
                                      amax=c.amax, max_iter=0)
            if miss <= s.tol_land or self.trims >= s.max_trim:
                return None, miss, 0
            self.trims += 1
            rest, band = [c.torque], s.trim_band
        best = self._improve(est, x0, rest, orbit, band)
        extra = 0
        while best[1] > s.tol_land and extra < s.max_extra and time.perf_counter() < self.deadline:
            extra += 1
            longer = self._improve(est, x0, list(best[0]) + [best[0][-1]], orbit, band)
            if longer[1] < best[1]:
                best = longer
        if best[1] <= s.tol_land and 2 <= len(best[0]) <= 4 and best[0][-1] < c.torque \
                and time.perf_counter() < self.deadline:
            shorter = self._improve(est, x0, list(best[0][:-1]), orbit, band)
            if shorter[1] <= s.tol_land:
                best = shorter
        a = best[0]
        self.plan = self.plan[:k] + [float(v) for v in a]
        return float(a[0]), float(best[1]), len(a)


@dataclass(frozen=True)
class ClosedLoopLaunch:
    """A closed-loop launch controller for one nominal bell, ``l_r`` and ``T``.

    Attributes
    ----------
    bell : Bell
        Nominal bell.
    lr : float
        Nominal yoke offset, m.
    torque : float
        ``T``, N m (commanded after the launch).
    target : str
        Target ringing scheme.
    amin, amax : float
        Bounds of every commanded amplitude, N m.
    plan : tuple of float
        Nominal commanded amplitude per push (the open-loop optimum's), N m.
    orbit_exits : tuple
        ``((side, (phi1, phi2, w1, w2)), ...)``: the nominal orbit's zone exits.
    symmetric : bool
        The target orbit is its own mirror image.
    estimator : EstimatorSettings
    settings : ControllerSettings
    """

    bell: Bell
    lr: float
    torque: float
    target: str
    amin: float
    amax: float
    plan: tuple
    orbit_exits: tuple
    symmetric: bool
    estimator: EstimatorSettings = field(default_factory=EstimatorSettings)
    settings: ControllerSettings = field(default_factory=ControllerSettings)

    @property
    def name(self) -> str:
        """The launch kind: ``"closed_loop"`` (encoder) or ``"switch_closed_loop"``."""
        return "switch_closed_loop" if self.estimator.sensor == "zone-switch" else "closed_loop"

    def nominal_orbit(self) -> TargetOrbit:
        """The nominal target orbit (Newton-refined from the stored exits)."""
        guess = {int(s): np.array(x, float) for s, x in self.orbit_exits}
        return poincare_orbit(self.bell, lr=self.lr, torque=self.torque, guess=guess,
                              symmetric=self.symmetric)

    def check(self, plant, torque: float) -> None:
        """Refuse a plant or ``T`` the controller was not made for.

        Parameters
        ----------
        plant : Plant
            Needs ``.bell``, ``.lr``, ``.torque_gain``.
        torque : float
            Commanded ``T``, N m.

        Raises
        ------
        ControllerMismatch
        """
        if not math.isclose(float(torque), self.torque, rel_tol=1e-9):
            raise ControllerMismatch(f"the controller was made for T = {self.torque:g} N m, "
                                     f"not T = {float(torque):g} N m")
        learnt = dict(zip(self.estimator.parameters, self.estimator.prior))
        for f in self.bell.__dataclass_fields__:
            if f == "name":
                continue
            nom, got = getattr(self.bell, f), getattr(plant.bell, f)
            if f in learnt:
                lim = self.estimator.bound * learnt[f] * abs(nom)
                if abs(got - nom) > lim:
                    raise ControllerMismatch(
                        f"bell {f} = {got:g} is beyond what the controller can learn "
                        f"({nom:g} +- {lim:g})")
            elif not math.isclose(got, nom, rel_tol=1e-6, abs_tol=1e-12):
                raise ControllerMismatch(
                    f"the controller was made for bell {f} = {nom:g}, not {got:g} (it learns "
                    f"only {', '.join(self.estimator.parameters)})")
        for name, nom, got in (("lr", self.lr, plant.lr), ("torque_gain", 1.0, plant.torque_gain)):
            if name in learnt:
                lim = self.estimator.bound * learnt[name] * (1.0 if name == "lr" else nom)
                if abs(got - nom) > lim:
                    raise ControllerMismatch(f"{name} = {got:g} is beyond what the controller "
                                             f"can learn ({nom:g} +- {lim:g})")
            elif not math.isclose(got, nom, rel_tol=1e-9, abs_tol=1e-12):
                raise ControllerMismatch(f"the controller was made for {name} = {nom:g}, "
                                         f"not {got:g}")

    def _launch(self, plant, torque, t_sample_end=900.0):
        self.check(plant, torque)
        g = float(plant.torque_gain)
        rate = self.estimator.sample_rate
        sim = Simulator(plant.bell, lr=plant.lr, torque=g * self.torque,
                        sample_t=np.arange(int(t_sample_end * rate) + 1) / rate)
        # the switch's timing noise is drawn per plant, the same on every replay of it
        rng = np.random.default_rng(zlib.crc32(str(getattr(plant, "label", "")).encode()))
        policy = _Policy(self, rng)
        hear = self.estimator.audible_speed if self.estimator.sigma_impact > 0 else None
        run = run_staged(sim, policy, gain=g, max_pushes=self.settings.max_pushes,
                         audible_speed=hear)
        return sim, run, policy

    def realise(self, plant, torque) -> PiecewiseConstant:
        """Run the controller on ``plant`` and return what the plant received.

        Parameters
        ----------
        plant : Plant
            ``.bell``, ``.lr`` (m), ``.torque_gain``, ``.label``.
        torque : float
            Commanded ``T``, N m (must be the controller's).

        Returns
        -------
        PiecewiseConstant
            Gain times the commanded amplitudes; after the last row the plant
            receives ``plant.torque_gain * torque``.
        """
        _, run, _ = self._launch(plant, torque)
        return table(run.rows, float(plant.torque_gain))

    def run(self, plant, *, torque: float | None = None, t_end: float = 2400.0,
            t_perceived: float = 120.0) -> ClosedLoopResult:
        """Closed-loop launch on ``plant`` from rest, then judged like any launch.

        Parameters
        ----------
        plant : Plant
        torque : float, optional
            Commanded ``T``, N m (default the controller's).
        t_end : float
            Length of the run judged settled, s.
        t_perceived : float
            Time of the perceived judgement, s.

        Returns
        -------
        ClosedLoopResult
        """
        start = time.perf_counter()
        torque = self.torque if torque is None else torque
        sim, run, policy = self._launch(plant, torque)
        g = float(plant.torque_gain)
        sched = table(run.rows, g)
        sim.set_schedule(sched)
        pushes = []
        for e, _row in zip(policy.log, run.rows + [None]):
            e = dict(e)
            e["received"] = None if e["commanded"] is None else g * e["commanded"]
            pushes.append(e)
        res = _judge(sim, t_end, t_perceived)
        reached = (res[0] == "ok" and res[2] == self.target and res[3] == self.target
                   and math.isfinite(res[1]))
        status = "ok" if reached else ("failed" if res[0] != "ok" else "not_reached")
        msg = (f"{len(run.rows)} pushes; transient {res[1]:.4g} s onto {res[3]}" if reached else
               f"target {self.target} not reached: run {res[0]}, 2 min {res[2]}, settled "
               f"{res[3]} (launch {run.status})")
        return ClosedLoopResult(status=status, message=msg, label=getattr(plant, "label", ""),
                                schedule=sched, commanded=list(run.rows), transient_time=res[1],
                                scheme_2min=res[2], scheme_settled=res[3], pushes=pushes,
                                wall_time=time.perf_counter() - start, run=res[4])


def _judge(sim, t_end, t_perceived):
    if sim.t < t_perceived:
        sim.advance(t_perceived)
    c2 = classify(sim.result(), judge="perceived")
    sim.advance(t_end)
    r = sim.result()
    c = classify(r)
    return r.status, c.transient_time, c2.scheme, c.scheme, r
