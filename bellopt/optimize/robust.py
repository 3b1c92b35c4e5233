"""The robust open-loop schedule: one time table for every plant of a scenario set.

For drives without an encoder. Multi-scenario NLP with shared amplitudes:
the scenarios are plants of the uncertainty set (the corners of its most
influential keys, plus the nominal plant); each has its own multiple-shooting
chain (its own parameters, its own phase sequence, its delivered amplitudes
``gain_s * A_j``), all chains share the commanded amplitudes ``A_j``. After
the launch the motor runs at ``T`` and each plant converges to *its own*
orbit with its slowest Floquet multiplier ``rho_s``, so the NLP minimises the
worst (epigraph) estimated transient over the scenarios::

    t_s = launch_s + P_s log(sqrt(|e_s|^2 + tol^2) / tol) / log(1 / rho_s),

with ``e_s`` the miss at the launch's last zone exit from plant ``s``'s own
orbit (relative to the orbit's state scale), propagated ``K_PERIODS`` periods
by the linearised Poincaré map and rescaled by ``rho_s^-K_PERIODS`` (so that
fast-decaying directions weigh nothing) and ``tol`` the classifier's
transient tolerance. The launch's pass count is searched (the nominal
optimum's and :data:`EXTRA_PASSES` more); every candidate, the nominal
optimum and the energy-pumping launch (``A_max`` until the orbit's energy,
then ``T``) too, is replayed by the simulator on :data:`SELECTION_PLANTS`
plants of the set (its corners and a Sobol sample seeded apart from the
evaluation's) and the one with the fewest misses and then the smallest
simulated *worst* transient there (over the plants some candidate reaches) is
kept. Last, its amplitudes around the end of the launch are polished by
Nelder-Mead on the simulated worst over those plants
(:func:`~bellopt.robust.polish.polish_schedule`); the polished table is kept
when it is better there. The result is validated on the evaluation plants like
any optimised launch.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ..classify import ClassifierOptions, classify
from ..continuation.api import find_orbit
from ..orbit.periodic import OrbitNotFound, flow_jacobian, orbit_from_run, saltation
from ..orbit.phases import phase_guard, phase_rhs, phases_from_events
from ..orbit.transcription import MultipleShooting
from ..params import heart_of_lodz
from ..robust.evaluate import OpenLoopLaunch, _summarise, evaluate_launches
from ..robust.polish import polish_schedule
from ..robust.uncertainty import UncertaintySet, nominal_plant, sample_plants
from ..sim.events import CONTACT_KINDS
from ..sim.simulator import simulate
from .launch import default_amax, launch_peak_loads, optimize_launch
from .nlp import NLPBuilder, add_phase_chain, solve_ipopt
from .pushes import energy_pumping, push_amplitudes, schedule_from_pushes
from .results import RobustSearch, SolverStats
from .validate import validate_schedule

__all__ = ["EXTRA_PASSES", "K_PERIODS", "SCENARIOS", "optimize_robust_launch"]

#: Pass counts tried beyond the nominal optimum's.
EXTRA_PASSES = (0, 2)
#: Periods of the linearised Poincaré map applied to each scenario's miss.
K_PERIODS = 6
#: Scenario plants besides the nominal one: the corners of the two most influential keys
#: (the eight corners of three keys were measured no better, at twice the solve time).
SCENARIOS = 4
#: Objective evaluations of the final polish (:func:`~bellopt.robust.polish.polish_schedule`).
POLISH_EVALUATIONS = 160
#: Plants on which the candidates are judged and the polish is done, by simulation: the
#: corners of the set's three most influential keys and a Sobol sample (seeded apart from
#: the evaluation's). 24 rather than 16: with 16 the reference bell's polished table was
#: 1.6 s slower on the evaluation plants than on these, and the polish overfits less on more.
SELECTION_PLANTS = 24
#: Transcription of the multi-scenario NLP (coarser than the nominal optimiser's: several
#: chains share one solve; the candidates are judged by simulation anyway).
TRANSCRIPTION = {"node_dt": 0.5, "substeps": 10}


def _on_guard(ph, x, p, amp):
    """Projection of a perturbation at fixed time onto the guard ending ``ph`` (the
    perturbation of the event's state, which is what the classifier compares)."""

    xs = ca.SX.sym("x", 4)
    f = np.asarray(ca.Function("f", [xs], [phase_rhs(ph, xs, p, amp)])(x)).ravel()
    gh = np.asarray(ca.Function("g", [xs], [ca.jacobian(phase_guard(ph, xs, p, amp), xs)])(x)
                    ).ravel()
    return np.eye(4) - np.outer(f, gh) / float(gh @ f)


def _sensitivity(orbit, side, p):
    """Linear maps of a miss at the orbit's zone exit on edge ``side``: the Poincaré map
    there ``PM`` (4, 4), its slowest multiplier's modulus ``rho``, and the maps to the
    state before each impact of the following period (stacked, (4 m, 4)), all projected
    onto the events' guards (a pure time shift is no miss for the classifier)."""

    n = len(orbit.phases)
    i = next(k for k, ph in enumerate(orbit.phases) if ph.end == "zone_exit" and ph.end_side == side)
    order = [(i + 1 + k) % n for k in range(n)]
    p = np.asarray(p, float)
    M, E = np.eye(4), []
    for k, idx in enumerate(order):
        ph = orbit.phases[idx]
        x_end, J = flow_jacobian(ph, orbit.states[idx], orbit.durations[idx], p, orbit.torque)
        if ph.end in CONTACT_KINDS:
            E.append(_on_guard(ph, x_end, p, orbit.torque) @ J @ M)
        S, _ = saltation(ph, orbit.phases[order[(k + 1) % n]], x_end, p, orbit.torque)
        M = S @ J @ M
    last = orbit.phases[order[-1]]
    x_last = orbit.states[order[0]]
    PM = _on_guard(last, x_last, p, orbit.torque) @ M
    rho = float(np.max(np.abs(np.linalg.eigvals(PM))))
    E = np.vstack(E) if E else PM
    return PM, min(max(rho, 1e-3), 0.999), E


@dataclass(frozen=True)
class _Scenario:
    """A scenario plant of the NLP: its orbit of the target, the nominal schedule as it
    realises it, and the nominal schedule's run on it."""

    plant: object  # Plant
    orbit: object  # PeriodicOrbit
    schedule: object  # PiecewiseConstant
    run: object  # SimulationResult


def _scenario(plant, torque, target, nominal_sched, lr_nom):
    """The :class:`_Scenario` of ``plant``, or a reason string."""
    sched = OpenLoopLaunch("nominal", nominal_sched, lr=lr_nom).realise(plant, torque)
    T = plant.torque_gain * torque
    run = simulate(plant.bell, lr=plant.lr, torque=T, t_end=2400.0, launch=sched)
    try:
        if run.ok and classify(run).scheme == target:  # the target where the launch leads
            orbit = orbit_from_run(run, scheme=target)
        else:
            orbit = find_orbit(plant.bell, lr=plant.lr, torque=T, target=target)
    except OrbitNotFound as exc:
        return f"{plant.label}: no {target} orbit ({exc})"
    return _Scenario(plant, orbit, sched, run)


def _phases(plant, sched, torque, n_pass, t_end):
    run = simulate(plant.bell, lr=plant.lr, torque=plant.torque_gain * torque, t_end=t_end,
                   launch=sched)
    ph = phases_from_events(run.events, n_passes=n_pass)
    return ph if sum(p.end == "zone_exit" for p in ph) == n_pass else None


def _solve(scen, n_pass, amp_guess, amin, amax, torque, t_end, tr, time_limit):
    """The multi-scenario NLP for ``n_pass`` passes; (schedule, info) or (None, info)."""
    chains = []
    for sc in scen:
        ph = _phases(sc.plant, sc.schedule, torque, n_pass, t_end)
        if ph is None:
            return None, {"passes": n_pass, "status": f"{sc.plant.label}: fewer passes"}
        chains.append(ph)
    n_push = {max(p.push for p in ph) + 1 for ph in chains}
    if len(n_push) != 1:
        return None, {"passes": n_pass, "status": "scenarios differ in the number of pushes"}
    n_push = n_push.pop()
    guess = np.full(n_push, float(torque))
    guess[:len(amp_guess)] = amp_guess[:n_push]
    b = NLPBuilder(alpha=min(sc.plant.bell.alpha for sc in scen))
    lb = np.full(n_push, amin / amax)
    lb[0] = max(lb[0], 0.01)  # the first push starts the bell in +phi1 (sgn(0) = +1)
    a = b.var("a", n_push, lb, 1.0, np.clip(guess / amax, lb, 1.0))
    z = b.var("z", 1, 0.0, math.inf, 0.0)
    est, nominal_chain = [], None
    for s, (sc, ph) in enumerate(zip(scen, chains)):
        ch, entry = _add_scenario(b, tr, sc, ph, a, z, guess, amax, n_pass, name=f"s{s}_")
        est.append(entry)
        if sc.plant.label == "nominal":
            nominal_chain = (ph, ch)
    b.objective = z
    b.finalize()
    sol = solve_ipopt(b, time_limit=time_limit)
    info = {k: getattr(sol, k) for k in ("status", "iterations", "wall_time", "n_variables",
                                         "n_constraints", "g_violation")}
    info.update(passes=n_pass, estimated_worst=float(sol.f),
                scenarios=[{"plant": lab, "slowest_multiplier": r, "period": P,
                            "calibration_offset": c} for lab, r, P, c in est])
    if not sol.success:
        return None, info
    w = ca.vertcat(*b.w)
    ph, ch = nominal_chain
    out = ca.Function("out", [w], [a * amax, ca.vertcat(*ch.durations)])
    A, d = (np.asarray(v).ravel() for v in out(sol.w))
    A = np.clip(A, amin, amax)
    t0 = np.concatenate([[0.0], np.cumsum(d)[:-1]])
    return schedule_from_pushes(ph, t0, d, A), info


def _add_scenario(b, tr, sc, ph, a, z, guess, amax, n_pass, *, name):
    """One scenario's phase chain in the NLP ``b`` and its bound ``z >= its estimated
    transient``; returns ``(chain, (label, slowest multiplier, period, calibration offset))``."""
    plant, orbit, run = sc.plant, sc.orbit, sc.run
    n_push = len(guess)
    g = plant.torque_gain
    p_num = plant.bell.vector(plant.lr)
    amps = [g * amax * a[j] for j in range(n_push)]
    ch = add_phase_chain(b, tr, ph, ca.DM.zeros(4), ca.DM(p_num), amps, p_guess=p_num,
                         amp_guess=g * guess, name=name)
    side = ph[-1].end_side
    cand = [orbit, orbit.mirrored()] if not orbit.symmetric else [orbit]
    o = min(cand, key=lambda c: np.max(np.abs(np.asarray(ph[-1].x1) - c.zone_exits[side])))
    PM, rho, E = _sensitivity(o, side, p_num)
    # the classifier's scale: bell amplitude or largest angular speed at the events
    scale = float(max(np.max(np.abs(o.states[:, 0])), np.max(np.abs(o.states[:, 2:]))))
    Mk = E @ np.linalg.matrix_power(PM, K_PERIODS) / rho ** K_PERIODS
    e = ca.mtimes(ca.DM(Mk), (ch.end_before - ca.DM(o.zone_exits[side])) / scale)
    tol = ClassifierOptions().transient_tol

    def estimate(launch, e):
        return launch + o.period * 0.5 * ca.log((ca.sumsqr(e) + tol ** 2) / tol ** 2) / (
            math.log(1.0 / rho))

    # Calibration: the estimate's error for the nominal optimum, measured by simulation.
    ex = run.events.select("zone_exit")
    e0 = Mk @ (ex.x_before[n_pass - 1] - o.zone_exits[side]) / scale
    offset = float(classify(run).transient_time) - float(estimate(ex.t[n_pass - 1], e0))
    offset = offset if math.isfinite(offset) else 0.0
    b.constrain(z - estimate(sum(ch.durations), e) - offset, 0.0, math.inf)
    return ch, (plant.label, rho, o.period, offset)


def _judge(cands, sel, torque, target, bell, lr, uset, seed):
    """The candidates replayed on the selection plants; the worst over the plants that some
    candidate reaches (a plant no candidate reaches does not decide between them)."""
    ev = evaluate_launches([OpenLoopLaunch(k, v, lr=lr) for k, v in cands.items()],
                           sel, torque=torque, target=target, bell=bell, lr=lr,
                           uncertainty=uset, seed=seed + 1, check_target=False)
    reached = {r["plant"] for r in ev.rows if r["status"] == "ok"}
    rows = tuple(r for r in ev.rows if r["plant"] in reached or not r["in_set"])
    summaries = tuple(_summarise(s.launch, [r for r in rows if r["launch"] == s.launch])
                      for s in ev.summaries)
    return replace(ev, summaries=summaries, rows=rows)


@dataclass(frozen=True)
class _Polished:
    """The polished table, the polish's report and the table's evaluation on the plants."""

    name: str
    schedule: object  # PiecewiseConstant
    info: object  # PolishInfo
    evaluation: object  # RobustnessResult


def _polish(sched, ev, sel, bell, lr, torque, target, amin, amax, evaluations):
    """The kept candidate polished on the selection plants it can reach (and the nominal
    one), or None."""
    reached = {r["plant"] for r in ev.rows if r["status"] == "ok"}
    plants = (nominal_plant(bell, lr),) + tuple(p for p in sel if p.label in reached)
    worst = max(s.worst for s in ev.summaries if math.isfinite(s.worst)) if any(
        math.isfinite(s.worst) for s in ev.summaries) else 600.0
    new, info = polish_schedule(sched, plants, bell=bell, lr=lr, torque=torque, target=target,
                                amin=amin, amax=amax, evaluations=evaluations,
                                t_settle=min(2400.0, max(400.0, 2.0 * worst + 200.0)))
    if new is sched:
        return None
    name = "polished"
    ev_p = evaluate_launches([OpenLoopLaunch(name, new, lr=lr)], plants[1:], torque=torque,
                             target=target, bell=bell, lr=lr, check_target=False)
    return _Polished(name, new, info, ev_p)


def optimize_robust_launch(bell=None, *, lr: float, torque: float, target: str | None = None,
                           amax: float | None = None, amin: float = 0.0, braking: bool = False,
                           time_limit: float = 60.0, passes: int | None = None,
                           robustness: bool = True, uncertainty: UncertaintySet | None = None,
                           plants: int = 64, seed: int = 0, scenarios: int = SCENARIOS,
                           solve_limit: float = 90.0, nominal=None,
                           selection: int = SELECTION_PLANTS,
                           polish_evaluations: int = POLISH_EVALUATIONS):
    """One open-loop schedule with the smallest worst-case transient over a scenario set.

    Parameters
    ----------
    bell : Bell, optional
        Nominal bell; default the reference bell.
    lr, torque : float
        Nominal yoke offset (m) and torque ``T`` (N m).
    target : str, optional
        Target scheme (default: the attractor at ``T``).
    amax, amin : float, optional
        Amplitude bounds, N m (as :func:`~bellopt.optimize.launch.optimize_launch`).
    braking : bool
        Allow negative amplitudes.
    time_limit : float
        For the nominal optimisation (the starting point), s.
    passes : int, optional
        Pass count of the nominal optimisation (default: searched).
    robustness : bool
        Validate the result on ``plants`` plants of ``uncertainty`` (seed ``seed``).
    uncertainty : UncertaintySet, optional
        Default: the default set.
    plants, seed : int
        Evaluation plants and their seed (the scenarios use ``seed + 1``).
    scenarios : int
        Scenario plants besides the nominal one (the first ones are corners).
    solve_limit : float
        CPU-time cap of each multi-scenario IPOPT solve, s.
    nominal : LaunchResult, optional
        The nominal optimum of the same problem, when already computed (e.g. by
        :func:`~bellopt.optimize.compare.compare_launches`'s caller); default: optimised here.
    selection : int
        Plants on which the candidates are judged and the polish is done (the set's
        corners first, then Sobol points seeded ``seed + 1``).
    polish_evaluations : int
        Objective evaluations of the final polish.

    Returns
    -------
    LaunchResult
        As :func:`~bellopt.optimize.launch.optimize_launch`; ``settings.extra["robust"]``
        (a :class:`~bellopt.optimize.results.RobustSearch`) holds the scenarios, the
        candidates (simulated worst transient over the scenarios) and which one was kept.
    """
    start = time.perf_counter()
    bell = heart_of_lodz() if bell is None else bell
    uset = UncertaintySet() if uncertainty is None else uncertainty
    uset.check(bell, lr)
    amax = default_amax(torque, lr, bell) if amax is None else float(amax)
    nom = nominal if nominal is not None else optimize_launch(
        bell, lr=lr, torque=torque, target=target, amax=amax, amin=amin, braking=braking,
        time_limit=time_limit, passes=passes, robustness=False)
    if not nom.ok:
        return replace(nom, message=f"robust schedule: the nominal optimisation failed: "
                                    f"{nom.message}")
    search = _Search(bell=bell, lr=lr, torque=torque, target=nom.target,
                           amin=nom.settings.amin, amax=amax, uset=uset, seed=seed, nom=nom)
    _scenarios(search, scenarios)
    _candidates(search, solve_limit)
    _select(search, selection)
    _polish_kept(search, polish_evaluations)
    return _result(search, robustness, plants, start)


@dataclass
class _Search:
    """The robust search of :func:`optimize_robust_launch`: the problem and the nominal
    optimum it starts from (fixed), and what its steps add: the scenarios, the candidate
    tables and the solve log, the selection plants, the candidates' evaluation there and
    the kept candidate's summary."""

    bell: object  # Bell
    lr: float
    torque: float
    target: str
    amin: float
    amax: float
    uset: UncertaintySet
    seed: int
    nom: object  # LaunchResult
    scen: list = field(default_factory=list)  # of _Scenario
    dropped: list = field(default_factory=list)  # why a scenario plant was left out
    cands: dict = field(default_factory=dict)  # {name: schedule}
    log: list = field(default_factory=list)  # the solver report's "robust" entries
    sel: tuple = ()  # the selection plants
    ev: object = None  # RobustnessResult of the candidates on them
    best: object = None  # LaunchRobustness of the kept candidate


def _scenarios(search: _Search, scenarios: int) -> None:
    """The scenario plants (nominal first) whose target orbits are found."""
    uset = search.uset
    # as many of the most influential keys' corners as the scenario count holds
    n_keys = max(1, min(len(uset.corners()), int(math.log2(max(scenarios, 2)))))
    s_set = replace(uset, corner_keys=uset.corners()[:n_keys])
    for plant in (nominal_plant(search.bell, search.lr),) + sample_plants(
            s_set, search.bell, search.lr, n=scenarios, seed=search.seed + 1):
        got = _scenario(plant, search.torque, search.target, search.nom.schedule, search.lr)
        (search.dropped if isinstance(got, str) else search.scen).append(got)


def _candidates(search: _Search, solve_limit: float) -> None:
    """The candidate tables: the nominal optimum, energy pumping, and the multi-scenario
    optimum of each pass count tried."""
    bell, lr, torque, nom = search.bell, search.lr, search.torque, search.nom
    run = simulate(bell, lr=lr, torque=torque, t_end=nom.objective + 2.0, launch=nom.schedule)
    ph_nom = phases_from_events(run.events, n_passes=nom.passes)
    amp_guess = push_amplitudes(ph_nom, nom.schedule, torque, lr)
    half = nom.orbit.period / 2.0
    pump, _ = energy_pumping(bell, lr=lr, torque=torque, amax=search.amax,
                             orbit=find_orbit(bell, lr=lr, torque=torque, target=search.target))
    search.cands.update(nominal_optimum=nom.schedule, energy_pumping=pump)
    tr = MultipleShooting(**TRANSCRIPTION)
    for extra in EXTRA_PASSES:
        n = nom.passes + extra
        sched, info = _solve(search.scen, n, amp_guess, search.amin, search.amax, torque,
                             nom.objective + (extra + 3) * half * 1.3, tr, solve_limit)
        search.log.append(info)
        if sched is not None:
            search.cands[f"robust_{n}_passes"] = sched


def _select(search: _Search, selection: int) -> None:
    """Replay the candidates on the selection plants; keep the one with the fewest misses,
    then the smallest worst transient."""
    search.sel = sample_plants(search.uset, search.bell, search.lr, n=selection,
                               seed=search.seed + 1)
    search.ev = _judge(search.cands, search.sel, search.torque, search.target, search.bell,
                       search.lr, search.uset, search.seed)
    search.best = min(search.ev.summaries, key=lambda s: (s.n_missed, s.worst, s.p95, s.nominal))


def _polish_kept(search: _Search, evaluations: int) -> None:
    """Polish the kept candidate; the polished table becomes a candidate, kept if better."""
    best = search.best
    polished = _polish(search.cands[best.launch], search.ev, search.sel, search.bell, search.lr,
                       search.torque, search.target, search.amin, search.amax, evaluations)
    if polished is None:
        return
    s_p = polished.evaluation.summary(polished.name)
    search.log.append({"polish": best.launch, **polished.info.to_dict()})
    search.cands[polished.name] = polished.schedule
    search.ev = replace(search.ev, summaries=search.ev.summaries + (s_p,))
    if (s_p.n_missed, s_p.worst, s_p.p95) < (best.n_missed, best.worst, best.p95):
        search.best = s_p


def _result(search: _Search, robustness: bool, plants: int, start: float):
    """The kept table validated on the evaluation plants, as a :class:`LaunchResult`."""
    bell, lr, torque, target, nom = search.bell, search.lr, search.torque, search.target, search.nom
    best, ev = search.best, search.ev
    table = [{"candidate": s.launch, "selection_worst": s.worst, "selection_p95": s.p95,
              "nominal": s.nominal, "missed": s.n_missed} for s in ev.summaries]
    sched = search.cands[best.launch]
    val = validate_schedule(bell, lr=lr, torque=torque, schedule=sched, target=target,
                            robustness=robustness, uncertainty=search.uset, plants=plants,
                            seed=search.seed)
    settings = replace(nom.settings, extra={"robust": RobustSearch(
        status="ok", message=f"kept {best.launch} of {len(table)} candidate(s)",
        objective="worst-case transient over the scenarios",
        scenarios=tuple(sc.plant.label for sc in search.scen),
        dropped_scenarios=tuple(search.dropped),
        selection_plants=tuple(p.label for p in search.sel),
        solves=tuple(search.log), candidates=tuple(table), kept=best.launch,
        k_periods=K_PERIODS)})
    # zone exits while the kept time table runs (energy pumping has no pass count of its own)
    kept_run = simulate(bell, lr=lr, torque=torque, t_end=sched.rows[-1][1], launch=sched)
    kept_n = len(kept_run.events.select("zone_exit"))
    return type(nom)(status="ok" if val.passed else "failed_validation",
                     message=(f"robust open-loop launch ({best.launch}): simulated worst "
                              f"transient over {len(search.sel)} selection plants "
                              f"{best.worst:.4g} s (nominal optimum: "
                              f"{ev.summary('nominal_optimum').worst:.4g} s)"
                              if val.passed else "the robust schedule failed validation: "
                              + "; ".join(val.reasons)),
                     schedule=sched if val.passed else None, objective=math.nan,
                     transient_time=val.transient_time, lr=lr, torque=torque, target=target,
                     passes=kept_n, amplitudes=np.array([r[2] for r in sched.rows]),
                     validation=val,
                     solver=SolverStats(extra={"nominal": nom.solver.to_dict(),
                                               "robust": search.log}),
                     orbit=nom.orbit, bound=nom.bound, settings=settings,
                     launch_loads=launch_peak_loads(bell, lr=lr, torque=torque, schedule=sched,
                                                    t_end=sched.rows[-1][1]),
                     wall_time=time.perf_counter() - start)
