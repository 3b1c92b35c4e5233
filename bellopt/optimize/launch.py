"""The launch optimiser: shortest torque schedule from rest onto the target orbit.

Problem (per fixed phase sequence): minimise the launch time ``sum(d_i)``
over the phase durations ``d_i``, the shooting-node states and one torque
amplitude per push ``A_min <= A_j <= A_max``, subject to the dynamics of
each phase, the guard equality at each phase end, the guards not crossed at
the nodes, the reset maps, rest at ``t = 0`` and, at the launch's last zone
exit, the state of the target orbit at that zone exit (after which the
motor runs at ``T`` and the bell stays on the orbit). With ``free_lr`` the
yoke offset is a decision variable and the orbit's periodicity conditions
are part of the NLP.

Outer search: the phase sequences come from the energy-pumping launch
(``A_max`` until the target energy, then ``T``) cut after ``N`` zone exits,
optionally ending with 1-3 periods of the target orbit's own phase
sequence; ``N`` is searched upwards from the pumping launch's count to the
first solution, then downwards while solutions are found. A solution is replayed by the simulator; if the
replay's events differ from the NLP's (a guard crossed between nodes), the
replay's sequence is the next guess. The accepted schedule is validated
(:mod:`bellopt.optimize.validate`).

Most of a search's solves have no solution (too few passes to land on the
orbit), and IPOPT takes 25-190 iterations to say so where a solvable count
converges in 11-16. The search therefore first tries the two guesses that
solved every benchmark problem (pumping alone, or ending with one orbit
period: :data:`SEARCH_TAILS`) with at most :data:`SEARCH_MAX_ITER` iterations
per solve; only if that finds nothing does it search again with every guess
of :data:`GUESS_TAILS` and IPOPT's full iteration limit.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ..continuation.api import find_orbit
from ..loads import loads
from ..orbit.periodic import PeriodicOrbit
from ..orbit.phases import append_orbit, phases_from_events
from ..orbit.transcription import MultipleShooting
from ..params import Bell, ParameterError, heart_of_lodz
from ..robust import UncertaintySet
from ..sim.events import CONTACT_KINDS
from ..sim.schedules import PiecewiseConstant, QuadraticLaunch
from ..sim.simulator import simulate
from .bounds import launch_time_bound
from .nlp import IPOPT_HINTS, NLPBuilder, add_phase_chain, solve_ipopt
from .pushes import energy_pumping, push_amplitudes, schedule_from_pushes
from .results import LaunchBound, LaunchSettings, SolverStats, Validation
from .seed import coexisting_seed
from .validate import validate_schedule

__all__ = ["optimize_launch", "LaunchResult", "LaunchNLPSolution", "default_amax",
           "solve_launch_nlp", "launch_peak_loads", "LAUNCH_LOAD_KEYS"]

#: The launch-load keys of a launch's report (:attr:`LaunchResult.launch_load_figures`).
LAUNCH_LOAD_KEYS = ("launch_peak_horizontal_kN", "launch_peak_vertical_kN",
                    "launch_min_vertical_kN", "launch_horizontal_factor")

#: Largest distance (max-norm, rad and rad/s) between the replay's state at the
#: launch's last zone exit and the target orbit's for the replay to count as
#: following the NLP.
REPLAY_TOL = 1e-3
#: Guess variants tried per pass count: the energy-pumping launch alone (0), or
#: ending with this many periods of the target orbit's own phase sequence.
GUESS_TAILS = (0, 1, 2, 3)
#: Step of the upward search over the number of passes. One: on a flying clapper
#: (``l_r`` -0.96 m, ``T`` 575 N m) the 18-22 pass solutions replay 0.006-0.06 off
#: the orbit, and a search in steps of two from 16 never met the 17 passes that land
#: (it ran out of its 60 s at 22; in steps of one it finds them in 4 solves, 11 s).
SEARCH_STEP = 1
#: Where the quick search starts, above the energy-pumping launch's pass count: on the
#: eleven launches of the shipped results that count itself never solved and the fewest
#: passes were 1, 2 or 4 above it. The thorough search, if needed, starts at the count;
#: so does the quick one from a coexisting-scheme seed (which ends near the orbit).
SEARCH_START = 1
#: CPU-time cap of one IPOPT solve inside the search, s.
SOLVE_LIMIT = 15.0
#: Guess variants of the first, quick search (the two that solved every benchmark problem).
SEARCH_TAILS = (0, 1)
#: IPOPT iterations per solve in the quick search: about twice the most a solvable count
#: took on the benchmark problems (11-16), well below what proving infeasibility takes.
SEARCH_MAX_ITER = 30
#: IPOPT's iteration limit everywhere else.
MAX_ITER = 200


def default_amax(torque: float, lr: float, bell=None) -> float:
    """``max(2 T, peak of the quadratic launch)``, N m (the benchmark's bound).

    Parameters
    ----------
    torque : float
        Nominal motor torque ``T``, N m.
    lr : float
        Yoke offset ``l_r``, m.
    bell : Bell, optional
        The bell the quadratic launch is derived for (None: the reference bell).

    Returns
    -------
    float
    """
    return max(2.0 * float(torque), QuadraticLaunch.for_bell(bell).peak(torque, lr))


@dataclass(frozen=True)
class LaunchResult:
    """Outcome of :func:`optimize_launch`.

    Attributes
    ----------
    status : str
        ``"ok"`` (validated), ``"failed_validation"``, ``"solver_failed"``,
        ``"unreachable"``.
    message : str
    schedule : PiecewiseConstant or None
        The amplitude time table (amplitude ``T`` after the last row); None
        unless ``status == "ok"``.
    objective : float
        The NLP's launch time (rest to the target orbit), s.
    transient_time : float
        Validated transient time of the replay (classifier), s.
    lr : float
        Yoke offset used (optimised if ``free_lr``), m.
    torque : float
        Nominal motor torque ``T`` after the launch, N m.
    target : str
        The target ringing scheme.
    passes : int
        Zone exits of the launch.
    amplitudes : ndarray
        Amplitude per push, N m.
    validation : Validation or None
        The replay's verdict (None if no schedule was found).
    solver : SolverStats
        IPOPT status and statistics of the accepted solve; ``attempts`` lists all.
    orbit : PeriodicOrbit or None
        The target orbit.
    bound : LaunchBound or None
        :func:`~bellopt.optimize.bounds.launch_time_bound`; ``ratio`` = transient
        time / bound.
    settings : LaunchSettings or None
    wall_time : float
        s.
    launch_loads : dict
        Peak bearing loads of the optimised launch from rest over ``[0, objective]``
        (a robust open-loop launch: over its time table) by :func:`launch_peak_loads`:
        ``peak_horizontal``, ``peak_vertical``, ``min_vertical``, ``weight``, N; empty
        if no schedule was found.
    """

    status: str
    message: str
    schedule: PiecewiseConstant | None = None
    objective: float = math.nan
    transient_time: float = math.nan
    lr: float = math.nan
    torque: float = math.nan
    target: str = ""
    passes: int = 0
    amplitudes: np.ndarray = field(default_factory=lambda: np.zeros(0))
    validation: Validation | None = None
    solver: SolverStats = field(default_factory=SolverStats)
    orbit: PeriodicOrbit | None = None
    bound: LaunchBound | None = None
    settings: LaunchSettings | None = None
    wall_time: float = 0.0
    launch_loads: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True if the launch was found and passed its validation."""
        return self.status == "ok"

    def to_pandas(self):
        """The launch's pushes, one row each: ``t_start``, ``t_end`` (s), ``amplitude`` (N m).

        Returns
        -------
        pandas.DataFrame
            No rows if no schedule was found.
        """
        import pandas as pd

        return pd.DataFrame(list(self.schedule.rows) if self.schedule else [],
                            columns=["t_start", "t_end", "amplitude"])

    @property
    def launch_load_figures(self) -> dict:
        """The launch's peak loads as reported: ``launch_peak_horizontal_kN``,
        ``launch_peak_vertical_kN``, ``launch_min_vertical_kN`` (kN) and
        ``launch_horizontal_factor`` (peak ``|H|`` / weight); NaN without a launch."""
        ld = self.launch_loads
        if not ld:
            return dict.fromkeys(LAUNCH_LOAD_KEYS, math.nan)
        return {"launch_peak_horizontal_kN": ld["peak_horizontal"] / 1e3,
                "launch_peak_vertical_kN": ld["peak_vertical"] / 1e3,
                "launch_min_vertical_kN": ld["min_vertical"] / 1e3,
                "launch_horizontal_factor": ld["peak_horizontal"] / ld["weight"]}

    def to_dict(self) -> dict:
        """JSON-ready dict of every field (the schedule as its rows); ``report.json``.

        The launch loads are given as :attr:`launch_load_figures` (kN and a factor of
        the weight).
        """
        return {"status": self.status, "message": self.message, "objective": self.objective,
                "transient_time": self.transient_time, "lr": self.lr, "torque": self.torque,
                "target": self.target, "passes": self.passes,
                "amplitudes": [float(a) for a in self.amplitudes],
                "schedule": [list(r) for r in self.schedule.rows] if self.schedule else None,
                "validation": {} if self.validation is None else self.validation.to_dict(),
                "solver": self.solver.to_dict(),
                "orbit": {} if self.orbit is None else self.orbit.to_dict(),
                "bound": {} if self.bound is None else self.bound.to_dict(),
                "settings": {} if self.settings is None else self.settings.to_dict(),
                "wall_time": self.wall_time, **self.launch_load_figures}


def _pick_mirror(orbit, guess, n_pump):
    """The orbit or its mirror image, whichever the guess's late passes resemble
    (an asymmetric scheme has two mirror-image orbits; either is the target)."""
    if orbit.symmetric:
        return orbit
    ph = phases_from_events(guess.events, n_passes=n_pump + 12)
    seen = []
    for i, p in enumerate(ph):
        if p.end == "zone_exit" and i > len(ph) // 2:
            nxt = []
            for q in ph[i + 1:]:
                if q.end == "zone_exit":
                    seen.append((p.end_side, tuple(nxt)))
                    break
                if q.end in CONTACT_KINDS:
                    nxt.append(q.end_side)
    mirror = orbit.mirrored()
    score = [sum(o.impacts_after_exit(e) == sig for e, sig in seen) for o in (orbit, mirror)]
    return mirror if score[1] > score[0] else orbit


def _signature(phases):
    return [(ph.end, ph.end_side, ph.mode) for ph in phases]


@dataclass(frozen=True)
class LaunchNLPSolution:
    """What :func:`solve_launch_nlp` returns: IPOPT's outcome and the launch it found.

    Attributes
    ----------
    status : str
        IPOPT's return status.
    message : str
        Empty when IPOPT succeeded, else a hint (:data:`~bellopt.optimize.nlp.IPOPT_HINTS`).
    success : bool
        IPOPT reports success.
    w : ndarray, shape (n_variables,)
        The NLP's variables at the end of the solve.
    f : float
        The NLP's objective there (the launch time), s.
    iterations, n_variables, n_constraints : int
    wall_time : float
        s.
    g_violation : float
        Largest constraint violation.
    durations : ndarray, shape (n_phases,)
        Phase durations of the launch, s.
    amplitudes : ndarray, shape (n_pushes,)
        Push amplitudes, N m.
    lr : float
        Yoke offset, m (the optimised one when ``l_r`` was free).
    objective : float
        Launch time, the sum of the durations, s.
    """

    status: str
    message: str
    success: bool
    w: np.ndarray = field(repr=False)
    f: float
    iterations: int
    wall_time: float
    n_variables: int
    n_constraints: int
    g_violation: float
    durations: np.ndarray = field(repr=False)
    amplitudes: np.ndarray = field(repr=False)
    lr: float
    objective: float

    def to_dict(self) -> dict:
        """The :func:`~bellopt.optimize.nlp.solve_ipopt` statistics (``w``, ``f``, ``status``,
        ``success``, ``iterations``, ``wall_time``, ``n_variables``, ``n_constraints``,
        ``g_violation``) and ``durations``, ``amplitudes``, ``lr``, ``objective``."""
        return {"w": self.w, "f": self.f, "status": self.status, "success": self.success,
                "iterations": self.iterations, "wall_time": self.wall_time,
                "n_variables": self.n_variables, "n_constraints": self.n_constraints,
                "g_violation": self.g_violation, "durations": self.durations,
                "amplitudes": self.amplitudes, "lr": self.lr, "objective": self.objective}


def solve_launch_nlp(bell: Bell, *, lr: float, torque: float, phases, orbit: PeriodicOrbit,
                     amp_guess, amin: float, amax: float, transcription, free_lr=None,
                     time_limit: float = 60.0, print_level: int = 0,
                     max_horizontal: float | None = None,
                     max_iter: int = MAX_ITER) -> LaunchNLPSolution:
    """One NLP for a fixed phase sequence (see the module docstring).

    Returns
    -------
    LaunchNLPSolution
        The :func:`~bellopt.optimize.nlp.solve_ipopt` statistics plus
        ``durations`` (s), ``amplitudes`` (N m), ``lr`` (m), ``objective`` (s).
    """
    b = NLPBuilder(alpha=bell.alpha)
    p_num = bell.vector(lr)
    if free_lr is not None:
        lo, hi = free_lr
        lr_var = b.var("lr", 1, lo, hi, lr)
        p = ca.vertcat(ca.DM(p_num[:-1]), lr_var)
    else:
        lr_var = ca.DM(lr)
        p = ca.DM(p_num)
    n_push = max(ph.push for ph in phases) + 1
    lb = np.full(n_push, amin / amax)
    lb[0] = max(lb[0], 0.01)  # the first push starts the bell in +phi1 (sgn(0) = +1)
    a = b.var("a", n_push, lb, 1.0, np.clip(np.asarray(amp_guess) / amax, lb, 1.0))
    amps = [amax * a[j] for j in range(n_push)]
    chain = add_phase_chain(b, transcription, phases, ca.DM.zeros(4), p, amps, p_guess=p_num,
                            amp_guess=amp_guess, end_guard=False, max_horizontal=max_horizontal)
    side = phases[-1].end_side
    if free_lr is not None:
        Y0 = b.var("orbit_x0", 4, -math.inf, math.inf, orbit.states[0])
        n_op = max(ph.push for ph in orbit.phases) + 1
        och = add_phase_chain(b, transcription, orbit.phases, Y0, p, [torque] * n_op,
                              p_guess=p_num, amp_guess=[torque] * n_op, name="o",
                              x_start_guess=orbit.states[0])
        b.constrain(och.end - Y0)
        k = [i for i, ph in enumerate(orbit.phases)
             if ph.end == "zone_exit" and ph.end_side == side][0]
        b.constrain(chain.end_before - och.nodes[k][-1])
    else:
        b.constrain(chain.end_before - ca.DM(orbit.zone_exits[side]))
    b.objective = sum(chain.durations)
    b.finalize()
    sol = solve_ipopt(b, time_limit=time_limit, print_level=print_level, max_iter=max_iter)
    w = ca.vertcat(*b.w)
    out = ca.Function("out", [w], [ca.vertcat(*chain.durations), ca.vertcat(*amps), lr_var])
    d, A, lr_opt = (np.asarray(v).ravel() for v in out(sol.w))
    return LaunchNLPSolution(
        status=sol.status, success=sol.success,
        message="" if sol.success else IPOPT_HINTS.get(sol.status, ""), w=sol.w,
        f=sol.f, iterations=sol.iterations, wall_time=sol.wall_time,
        n_variables=sol.n_variables, n_constraints=sol.n_constraints,
        g_violation=sol.g_violation, durations=d, amplitudes=A, lr=float(lr_opt[0]),
        objective=float(d.sum()))


def _attempt(bell, lr, torque, phases, orbit, amp_guess, amin, amax, tr, free_lr, deadline,
             print_level, log, max_horizontal=None, max_iter=MAX_ITER, *, passes: int):
    """Solve, replay, re-solve on the replay's sequence until they agree (at most 3 rounds);
    the :class:`_Found` with ``passes`` passes, or None."""
    for _ in range(3):
        remaining = deadline - time.process_time()
        if remaining < 1.0:
            log.append({"passes": sum(ph.end == "zone_exit" for ph in phases),
                        "status": "time_limit"})
            return None
        sol = solve_launch_nlp(bell, lr=lr, torque=torque, phases=phases, orbit=orbit,
                               amp_guess=amp_guess, amin=amin, amax=amax, transcription=tr,
                               free_lr=free_lr, time_limit=min(remaining, SOLVE_LIMIT),
                               print_level=print_level, max_horizontal=max_horizontal,
                               max_iter=max_iter)
        n_pass = sum(ph.end == "zone_exit" for ph in phases)
        entry = {k: getattr(sol, k) for k in ("status", "iterations", "wall_time", "n_variables",
                                              "n_constraints", "g_violation", "objective")}
        entry["passes"] = n_pass
        entry["max_iter"] = int(max_iter)
        log.append(entry)
        entry["success"] = bool(sol.success)
        if not sol.success:
            return None
        # IPOPT may exceed a bound by its relaxation (~1e-8 relative): the schedule keeps it.
        sol = replace(sol, amplitudes=np.clip(sol.amplitudes, amin, amax))
        t0 = np.concatenate([[0.0], np.cumsum(sol.durations)[:-1]])
        sched = schedule_from_pushes(phases, t0, sol.durations, sol.amplitudes)
        lr_s = sol.lr
        rep = simulate(bell, lr=lr_s, torque=torque, t_end=sol.objective + 2.0, launch=sched)
        rph = phases_from_events(rep.events, n_passes=n_pass)
        ok_seq = _signature(rph) == _signature(phases)
        x_end = np.asarray(rph[-1].x1) if rph else np.full(4, np.nan)
        if free_lr is None:
            err = float(np.max(np.abs(x_end - orbit.zone_exits[phases[-1].end_side])))
        else:
            err = 0.0 if ok_seq else math.inf  # the moved orbit is checked by validation
        entry["replay_matches"] = bool(ok_seq)
        entry["replay_end_error"] = err
        if ok_seq and err < REPLAY_TOL:
            return _Found(sol, sched, passes, phases)
        if sum(ph.end == "zone_exit" for ph in rph) < n_pass:
            return None
        phases = rph
        amp_guess = push_amplitudes(phases, sched, torque, lr_s)
    return None


#: Relative excess over the ``max_horizontal`` cap that validation accepts: the NLP
#: bounds ``|H|`` at its nodes only, the replay samples it at 200 Hz and at every event.
CAP_TOL = 0.02


def launch_peak_loads(bell, *, lr: float, torque: float, schedule, t_end: float) -> dict:
    """Peak bearing loads of a launch from rest over ``[0, t_end]`` (200 Hz samples and events).

    Parameters
    ----------
    bell : Bell
    lr, torque : float
        m, N m.
    schedule : Schedule
    t_end : float
        End of the launch, s.

    Returns
    -------
    dict
        ``peak_horizontal`` (peak ``|H|``), ``peak_vertical``, ``min_vertical`` and the
        bell's ``weight`` ``(M + m) g``, all N (:meth:`bellopt.loads.Loads.peaks`), and
        ``t_end`` (s).
    """
    res = simulate(bell, lr=lr, torque=torque, t_end=t_end, launch=schedule,
                   sample_rate=200.0)
    ld = loads(res)
    return {**ld.peaks(0.0, t_end), "weight": ld.weight, "t_end": float(t_end)}


@dataclass(frozen=True)
class _Found:
    """A replay-checked solution of the search: the NLP's, its schedule, its number of
    passes and the phase sequence it was solved on."""

    solution: LaunchNLPSolution
    schedule: PiecewiseConstant
    passes: int
    phases: list


@dataclass
class _PassSearch:
    """The pass-count search of :func:`optimize_launch`: what stays fixed during it, the
    attempts made (memoised: a solution, or a failure with at most as many iterations)
    and their log (the solver report's ``attempts``)."""

    bell: Bell
    lr: float
    torque: float
    orbit: PeriodicOrbit
    guess: object  # the guess run (SimulationResult) whose events give the phases
    pump: object  # its schedule
    amin: float
    amax: float
    transcription: object
    deadline: float  # process time, s
    print_level: int
    max_horizontal: float | None
    guess_name: str
    log: list = field(default_factory=list)
    tried: dict = field(default_factory=dict)

    def time_left(self) -> bool:
        return time.process_time() < self.deadline - 1.0

    def attempt(self, n: int, periods: int, max_iter: int = MAX_ITER) -> _Found | None:
        """The solution with ``n`` passes, the guess ending with ``periods`` orbit periods,
        at most ``max_iter`` IPOPT iterations; None if none."""
        key = (n, periods)
        if key in self.tried:
            found, iterations = self.tried[key]
            if found is not None or iterations >= max_iter:
                return found
        self.tried[key] = (None, max_iter)
        head = n - 2 * periods
        if head < 1 or not self.time_left():
            return None
        phases = phases_from_events(self.guess.events, n_passes=head)
        if sum(ph.end == "zone_exit" for ph in phases) < head:
            return None
        if periods:
            phases = append_orbit(phases, self.orbit.phases, periods)
        amp_guess = push_amplitudes(phases, self.pump, self.torque, self.lr)
        n_log = len(self.log)
        got = _attempt(self.bell, self.lr, self.torque, phases, self.orbit, amp_guess,
                       self.amin, self.amax, self.transcription, None, self.deadline,
                       self.print_level, self.log, self.max_horizontal, max_iter=max_iter,
                       passes=n)
        for e in self.log[n_log:]:
            e["guess"] = f"{self.guess_name}, {head} passes" + (
                f" + {periods} orbit period(s)" if periods else "")
        self.tried[key] = (got, max_iter)
        return got

    def first_of(self, n: int, tails, max_iter: int) -> _Found | None:
        """The first solution with ``n`` passes over the guess variants ``tails``."""
        for periods in tails:
            got = self.attempt(n, periods, max_iter)
            if got is not None:
                return got
        return None

    def run(self, start: int, n_pump: int, last: int) -> _Found | None:
        """Upwards from ``start`` in steps of SEARCH_STEP to the first solution (at most
        ``last`` passes), then downwards one pass at a time while solutions are found:
        first quick (two guess variants, few iterations), then, if that found nothing,
        thorough (every variant, from the energy-pumping count ``n_pump``)."""
        best = None
        for tails, max_iter, n in ((SEARCH_TAILS, SEARCH_MAX_ITER, start),
                                   (GUESS_TAILS, MAX_ITER, n_pump)):
            while best is None and n <= last and self.time_left():
                best = self.first_of(n, tails, max_iter)
                n += SEARCH_STEP
            while best is not None and best.passes > 1 and self.time_left():
                got = self.first_of(best.passes - 1, tails, max_iter)
                if got is None:
                    break
                best = got
            if best is not None:
                return best
        return None


def _free_lr(search: _PassSearch, best: _Found, free_lr) -> _Found:
    """Joint design: from the best fixed-l_r launch, l_r free and the orbit in the NLP; the
    fixed-l_r launch where that fails or is not shorter."""
    n_log = len(search.log)
    got = _attempt(search.bell, search.lr, search.torque, best.phases, search.orbit,
                   push_amplitudes(best.phases, best.schedule, search.torque, search.lr),
                   search.amin, search.amax, search.transcription, free_lr, search.deadline,
                   search.print_level, search.log, search.max_horizontal, passes=best.passes)
    for e in search.log[n_log:]:
        e["guess"] = "best fixed-l_r launch, l_r free"
    if got is not None and got.solution.objective <= best.solution.objective:
        return got
    search.log.append({"passes": best.passes, "status": "kept the fixed-l_r launch",
                       "note": "the free-l_r solve failed or was not shorter"})
    return best


def optimize_launch(bell: Bell | None = None, *, lr: float, torque: float,
                    target: str | None = None, amax: float | None = None, amin: float = 0.0,
                    braking: bool = False, free_lr=None, transcription=None,
                    time_limit: float = 60.0, passes: int | None = None,
                    max_extra_passes: int = 10, robustness: bool = True,
                    uncertainty=None, plants: int = 64, seed: int = 0,
                    print_level: int = 0, max_horizontal: float | None = None) -> LaunchResult:
    """Time-optimal launch from rest onto the target ringing scheme.

    Parameters
    ----------
    bell : Bell, optional
        Default: the reference bell.
    lr : float
        Yoke offset, m (the start value if ``free_lr``).
    torque : float
        Nominal torque ``T`` after the launch, N m.
    target : str, optional
        Target scheme; default the attractor at ``T`` from rest.
    amax : float, optional
        Largest amplitude per push, N m; default :func:`default_amax`.
    amin : float
        Smallest amplitude, N m (>= 0 unless ``braking``).
    braking : bool
        Allow ``A < 0`` (down to ``-amax`` when ``amin`` is 0).
    free_lr : (float, float), optional
        Bounds of ``l_r`` (m) to make it a design variable.
    transcription : Transcription, optional
        Default :class:`~bellopt.orbit.transcription.MultipleShooting`.
    time_limit : float
        CPU-time budget for all solves, s (CPU, not wall: the same attempts on a loaded
        machine; each IPOPT solve also stops at its own ``SOLVE_LIMIT`` of CPU).
    passes : int, optional
        Try only this number of zone exits (no search).
    max_extra_passes : int
        How far above the energy-pumping launch's pass count the search goes.
    robustness : bool
        Replay the validated schedule on plants sampled from ``uncertainty``
        (:mod:`bellopt.robust`) and give the "robust" verdict.
    uncertainty : UncertaintySet, optional
        Default: the default set of :class:`bellopt.robust.UncertaintySet`.
    plants, seed : int
        Number of sampled plants and their seed.
    print_level : int
        IPOPT's print level.
    max_horizontal : float, optional
        Cap on the bearings' horizontal force ``|H|`` during the launch, N: a
        constraint of the NLP at every node; validation simulates the launch and
        fails it if its peak ``|H|`` exceeds the cap by more than :data:`CAP_TOL`.

    Returns
    -------
    LaunchResult

    Raises
    ------
    ParameterError
        Bad arguments; :class:`~bellopt.orbit.periodic.OrbitNotFound` for an
        unusable target (unstable, sticking, not the attractor).
    """
    # The time limit is the search's: a first run's compile of the simulator (numba, about a
    # minute, then cached) must not use it up before the first solve.
    simulate(t_end=0.01)
    start = time.perf_counter()
    pb = _problem(bell, lr, torque, amax, amin, braking, free_lr, max_horizontal)
    if robustness:  # an impossible plant is refused before any work
        uncertainty = UncertaintySet() if uncertainty is None else uncertainty
        uncertainty.check(pb.bell, pb.lr)
    tr = MultipleShooting() if transcription is None else transcription
    settings = LaunchSettings(amax=pb.amax, amin=pb.amin, braking=braking, free_lr=pb.free_lr,
                              transcription=tr.describe(), time_limit=time_limit,
                              max_horizontal=max_horizontal)
    # CPU seconds, not wall: on a loaded machine the search makes the same attempts.
    deadline = time.process_time() + float(time_limit)
    orbit = find_orbit(pb.bell, lr=pb.lr, torque=pb.torque, target=target)
    bound = launch_time_bound(orbit, max(abs(pb.amin), pb.amax), pb.bell.vector(pb.lr))
    base = dict(lr=pb.lr, torque=pb.torque, target=orbit.scheme, orbit=orbit, bound=bound,
                settings=settings)
    guess = _guess(pb, orbit, target)
    if guess is None:
        return LaunchResult(status="unreachable", wall_time=time.perf_counter() - start,
                            message=f"A_max = {pb.amax:g} N m never brings the bell to the "
                                    f"target orbit's energy: raise amax", **base)
    search = _PassSearch(
        bell=pb.bell, lr=pb.lr, torque=pb.torque, orbit=_pick_mirror(orbit, guess.run, guess.passes),
        guess=guess.run, pump=guess.schedule, amin=pb.amin, amax=pb.amax, transcription=tr,
        deadline=deadline, print_level=print_level, max_horizontal=max_horizontal,
        guess_name=guess.name)
    best = _best(search, guess, passes, max_extra_passes, pb.free_lr)
    if best is None:
        return _no_launch(search, base, start, passes)
    return _validated(search, best, pb.free_lr, base, start, robustness=robustness,
                      uncertainty=uncertainty, plants=plants, seed=seed)


@dataclass(frozen=True)
class _Problem:
    """The checked arguments of :func:`optimize_launch`."""

    bell: Bell
    lr: float
    torque: float
    amax: float
    amin: float
    free_lr: tuple | None
    max_horizontal: float | None


def _problem(bell, lr, torque, amax, amin, braking, free_lr, max_horizontal) -> _Problem:
    """The arguments checked (ParameterError) and completed with their defaults."""
    bell = heart_of_lodz() if bell is None else bell
    lr = bell.check_lr(lr, where="lr")
    torque = _positive(torque, "torque")
    amax = default_amax(torque, lr, bell) if amax is None else _positive(amax, "amax")
    amin = float(amin)
    if braking and amin == 0.0:
        amin = -amax
    if amin < 0 and not braking:
        raise ParameterError(f"amin = {amin:g} N m < 0 is braking: pass braking=True to allow it")
    if not amin < amax:
        raise ParameterError(f"need amin < amax, got amin = {amin:g}, amax = {amax:g} N m")
    if max_horizontal is not None and not (isinstance(max_horizontal, (int, float))
                                           and math.isfinite(max_horizontal)
                                           and max_horizontal > 0):
        raise ParameterError(f"max_horizontal must be a positive force in N, got {max_horizontal!r}")
    if free_lr is not None:
        lo, hi = (bell.check_lr(v, where="free_lr") for v in free_lr)
        if not lo <= lr <= hi:
            raise ParameterError(f"lr = {lr:g} m must lie within free_lr = ({lo:g}, {hi:g})")
        free_lr = (lo, hi)
    return _Problem(bell, lr, torque, amax, amin, free_lr, max_horizontal)


@dataclass(frozen=True)
class _Guess:
    """The launch whose run the search reads its phase sequences from: energy pumping, or a
    seed of a scheme that coexists with the one reached from rest."""

    schedule: PiecewiseConstant
    run: object  # SimulationResult
    passes: int  # zone exits while it pumps
    name: str
    coexisting: bool


def _guess(pb: _Problem, orbit: PeriodicOrbit, target) -> _Guess | None:
    """The search's guess; None if ``A_max`` never brings the bell to the orbit's energy."""
    bell, lr, torque = pb.bell, pb.lr, pb.torque
    pump, t_sw = energy_pumping(bell, lr=lr, torque=torque, amax=pb.amax, orbit=orbit)
    if not math.isfinite(t_sw):
        return None
    guess = simulate(bell, lr=lr, torque=torque, t_end=t_sw + 120.0, launch=pump)
    n_pump = int(np.count_nonzero(guess.events.select("zone_exit").t <= t_sw + 1e-9))
    coexist = None if target is None else coexisting_seed(bell, lr=lr, torque=torque,
                                                          orbit=orbit, amax=pb.amax, t_switch=t_sw)
    if coexist is not None:  # a scheme that coexists with the one reached from rest
        return _Guess(coexist.schedule, coexist.run, coexist.passes,
                      f"coexisting-scheme seed: {coexist.note}", coexisting=True)
    return _Guess(pump, guess, n_pump, "energy pumping", coexisting=False)


def _best(search: _PassSearch, guess: _Guess, passes, max_extra_passes: int,
          free_lr) -> _Found | None:
    """The shortest launch found: of ``passes`` passes or searched, then with l_r free."""
    if passes is not None:
        best = search.first_of(passes, GUESS_TAILS, MAX_ITER)
    else:
        # a coexisting-scheme seed ends near the target orbit: its own count comes first
        n_pump = guess.passes
        best = search.run(n_pump + (0 if guess.coexisting else SEARCH_START), n_pump,
                          n_pump + max_extra_passes)
    if best is not None and free_lr is not None:
        best = _free_lr(search, best, free_lr)
    return best


def _guess_passes(search: _PassSearch) -> int:
    """The initial guess's motor passes (its zone exits); an attempt can take these and
    the longest orbit tail, ``2 * max(GUESS_TAILS)`` more."""
    return int(np.count_nonzero(search.guess.events.select("zone_exit").t >= 0.0))


def _no_launch(search: _PassSearch, base: dict, start: float, passes=None) -> LaunchResult:
    """The result when no attempt gave a launch: the last IPOPT status and a hint."""
    log = search.log
    last = next((e for e in reversed(log) if "status" in e), {"status": "not_run"})
    st = last["status"]
    hint = IPOPT_HINTS.get(st, "try other amplitude bounds or more passes")
    if st == "not_run" and passes is not None:
        motor = _guess_passes(search)
        most = motor + 2 * max(GUESS_TAILS)
        if passes > most:
            # no NLP could be set up: the guess has too few passes to take its phases from
            hint = (f"{passes} passes asked for, but the initial guess ({search.guess_name}) "
                    f"has {motor} motor passes, so at most {most} can be set up: ask for "
                    "fewer passes, or give none to search for the count")
    if search.max_horizontal is not None:
        # the launch ends on the orbit: no cap below the orbit's own peak |H| is feasible
        hint += (f"; or raise the cap on |H| ({search.max_horizontal / 1e3:.4g} kN), which must "
                 f"lie above the target orbit's own peak")
    return LaunchResult(status="solver_failed", solver=SolverStats(attempts=tuple(log)),
                        wall_time=time.perf_counter() - start,
                        message=f"no launch found (IPOPT status {st}): {hint}", **base)


def _validated(search: _PassSearch, best: _Found, free_lr, base: dict, start: float, *,
               robustness, uncertainty, plants, seed) -> LaunchResult:
    """The best launch replayed by the simulator (and on the plants), with its loads."""
    bell, torque, orbit, cap = search.bell, search.torque, search.orbit, search.max_horizontal
    sol, sched, n = best.solution, best.schedule, best.passes
    lr_opt = sol.lr
    solver = SolverStats(attempts=tuple(search.log), **{k: getattr(sol, k) for k in (
        "status", "iterations", "wall_time", "n_variables", "n_constraints", "g_violation")})
    val = validate_schedule(bell, lr=lr_opt, torque=torque, schedule=sched, target=orbit.scheme,
                            robustness=robustness, uncertainty=uncertainty, plants=plants,
                            seed=seed)
    base.update(lr=lr_opt)
    if free_lr is not None:
        try:
            moved = find_orbit(bell, lr=lr_opt, torque=torque, target=orbit.scheme)
            base["orbit"] = moved
            base["bound"] = launch_time_bound(moved, max(abs(search.amin), search.amax),
                                              bell.vector(lr_opt))
        except ParameterError as exc:
            val = val.failed(f"at the optimised l_r: {exc}")
    peaks = launch_peak_loads(bell, lr=lr_opt, torque=torque, schedule=sched,
                              t_end=sol.objective)
    if cap is not None:
        peak = peaks["peak_horizontal"]
        if peak > cap * (1 + CAP_TOL):
            val = val.failed(f"the simulated launch's peak |H| {peak / 1e3:.4g} kN exceeds the "
                             f"cap {cap / 1e3:.4g} kN")
    ttr = val.transient_time
    base["bound"] = base["bound"].with_ratio(ttr)
    common = dict(objective=sol.objective, transient_time=ttr, passes=n,
                  amplitudes=sol.amplitudes, validation=val, solver=solver,
                  launch_loads=peaks,
                  wall_time=time.perf_counter() - start, **base)
    if not val.passed:
        return LaunchResult(status="failed_validation", schedule=None,
                            message="the optimised schedule failed validation: "
                                    + "; ".join(val.reasons), **common)
    return LaunchResult(status="ok", schedule=sched,
                        message=f"launch of {n} passes onto {orbit.scheme} in "
                                f"{sol.objective:.4g} s (simulated transient {ttr:.4g} s)",
                        **common)

def _positive(v, name):
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {v!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(f"{name} must be a positive number, got {v!r}")
    return v
