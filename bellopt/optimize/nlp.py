"""The NLP of a phase-wise hybrid trajectory: variables, constraints, IPOPT.

:class:`NLPBuilder` collects decision variables (with bounds and a guess),
constraints and the shooting intervals; :func:`add_phase_chain` states a
sequence of phases (dynamics, guard equality at each phase end, guards not
crossed at the nodes, reset maps linking phases) on top of any
:class:`~bellopt.orbit.transcription.Transcription`. The launch problem
(:mod:`bellopt.optimize.launch`) and the joint-design orbit both use it.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .. import _interrupt, _progress
from ..orbit.phases import Phase, phase_guard, phase_reset
from ..params import ZONE_INDEX
from ..sim.events import CONTACT_KINDS
from ..sim.model import build_model

__all__ = ["NLPBuilder", "add_phase_chain", "PhaseChain", "IPOPT_HINTS", "IpoptSolution", "solve_ipopt",
           "integrate_phase"]

INF = math.inf
#: Smallest relative speed ``|w2 - w1|`` before an impact in the NLP, rad/s.
APPROACH_SPEED = 0.05


class NLPBuilder:
    """Decision variables, constraints and deferred shooting intervals of one NLP."""

    def __init__(self, alpha: float = math.inf):
        self.alpha = alpha  # contact angle, rad: bound on phi2 - phi1 between nodes
        self.w, self.lbw, self.ubw, self.w0 = [], [], [], []
        self.g, self.lbg, self.ubg = [], [], []
        self._intervals = {}
        self.objective = 0

    def var(self, name: str, n: int, lb, ub, guess) -> ca.MX:
        """A new column of ``n`` decision variables."""
        v = ca.MX.sym(name, n)
        self.w.append(v)
        self.lbw += list(np.broadcast_to(np.asarray(lb, float), (n,)))
        self.ubw += list(np.broadcast_to(np.asarray(ub, float), (n,)))
        self.w0 += list(np.broadcast_to(np.asarray(guess, float), (n,)))
        return v

    def constrain(self, expr, lb=0.0, ub=0.0) -> None:
        """``lb <= expr <= ub`` (equality by default)."""
        expr = ca.vec(expr)
        n = expr.shape[0]
        self.g.append(expr)
        self.lbg += list(np.broadcast_to(np.asarray(lb, float), (n,)))
        self.ubg += list(np.broadcast_to(np.asarray(ub, float), (n,)))

    def interval(self, fun: ca.Function, x, p, u, sigma, h, x_next) -> None:
        """Defer ``x_next = fun(x, p, u, sigma, h)``; all intervals of one function
        become one mapped call at :meth:`finalize` (fast to differentiate)."""
        self._intervals.setdefault(fun, []).append((x, u, sigma, h, x_next, p))

    def finalize(self):
        """The continuity constraints of all deferred intervals."""
        for fun, rows in self._intervals.items():
            n = len(rows)
            X = ca.horzcat(*[r[0] for r in rows])
            U = ca.horzcat(*[r[1] for r in rows])
            S = ca.horzcat(*[r[2] for r in rows])
            H = ca.horzcat(*[r[3] for r in rows])
            P = ca.horzcat(*[r[5] for r in rows])
            Xn = ca.horzcat(*[r[4] for r in rows])
            out, r_sub = fun.map(n)(X, P, U, S, H)
            self.constrain(out - Xn)
            if fun.name().startswith("interval_free") and r_sub.numel() and math.isfinite(self.alpha):
                self.constrain(r_sub, -self.alpha, self.alpha)
        self._intervals = {}

    def problem(self):
        return {"x": ca.vertcat(*self.w), "f": self.objective, "g": ca.vertcat(*self.g)}


def integrate_phase(fun: ca.Function, x0, p, u, sigma, duration, n):
    """Node states of a phase by the transcription's own integrator, shape (n+1, 4)."""
    xs = [np.asarray(x0, float)]
    for _ in range(n):
        xs.append(np.asarray(fun(xs[-1], p, u, sigma, duration / n)[0]).ravel())
    return np.array(xs)


@dataclass
class PhaseChain:
    """What :func:`add_phase_chain` created: per phase the duration variable and
    the node states (symbols), and the state after the last phase."""

    durations: list = field(default_factory=list)
    nodes: list = field(default_factory=list)
    end: object = None
    end_before: object = None


def _node_bounds(ph: Phase, zone: float):
    lb, ub = [-INF] * 4, [INF] * 4
    if ph.zone:
        lb[0], ub[0] = -zone, zone
        if ph.sign > 0:
            lb[2] = 0.0
        else:
            ub[2] = 0.0
    elif ph.bell_side > 0:
        lb[0] = zone
    else:
        ub[0] = -zone
    return lb, ub


def add_phase_chain(b: NLPBuilder, tr, phases, x_start, p, amps, *, p_guess, amp_guess,
                    name: str = "", duration_bounds=None, end_guard: bool = True,
                    x_start_guess=None, max_horizontal: float | None = None) -> PhaseChain:
    """State a sequence of phases in the NLP.

    Parameters
    ----------
    b : NLPBuilder
    tr : Transcription
    phases : list of Phase
        With their guessed durations and start states (from a simulation).
    x_start : casadi.MX, shape (4,)
        State at the start of the first phase (expression or numbers).
    p : casadi.MX, shape (15,)
        Model parameters (``l_r`` may be a decision variable; the motor zone may not).
    amps : list of casadi.MX
        Amplitude of each push, N m (indexed by ``Phase.push``).
    p_guess, amp_guess : array_like
        Numbers for the guess.
    duration_bounds : callable, optional
        ``(phase) -> (lb, ub)`` in s; default ``(0.25 d, 2 d + 0.3)`` with ``d`` the
        guessed duration.
    end_guard : bool
        Impose the guard equality at the end of the last phase (off when the
        caller pins the end state, which implies it).
    x_start_guess : array_like, optional
        Guess of the first phase's start state (default ``phases[0].x0``).
    max_horizontal : float, optional
        Cap on the bearings' horizontal force ``|H|`` (N, docs/model.rst, 'Loads on the
        bearings') at every node, in the phase's own dynamics.

    Returns
    -------
    PhaseChain
    """
    m = build_model()
    chain = PhaseChain()
    x = x_start
    xg = np.asarray(phases[0].x0 if x_start_guess is None else x_start_guess, float)
    for i, ph in enumerate(phases):
        fun = tr.interval_function(ph.mode)
        d_g = max(ph.duration, 1e-4)
        lb, ub = duration_bounds(ph) if duration_bounds else (0.25 * d_g, 2 * d_g + 0.3)
        d = b.var(f"{name}d{i}", 1, lb, ub, d_g)
        K = tr.n_intervals(d_g)
        amp = amps[ph.push] if ph.push >= 0 else 0.0
        ag = float(amp_guess[ph.push]) if ph.push >= 0 else 0.0
        sig = float(ph.sigma)
        guess = integrate_phase(fun, np.asarray(ph.x0, float) if i else xg, p_guess,
                                ag * ph.sign * ph.zone, sig, d_g, K)
        nlb, nub = _node_bounds(ph, float(p_guess[ZONE_INDEX]))
        nodes = [x]
        u = amp * ph.sign * ph.zone
        for k in range(1, K + 1):
            xk = b.var(f"{name}x{i}_{k}", 4, nlb, nub, guess[k])
            b.interval(fun, nodes[-1], p, u, sig, d / K, xk)
            nodes.append(xk)
        # Guards that must not be crossed inside the phase (checked at the nodes).
        for k, xk in enumerate(nodes[1:], start=1):
            last = k == K
            if ph.mode == "free":
                g = m.guards(xk, p)
                for side, gi in ((1, g[0]), (-1, g[1])):
                    if not (last and ph.end in CONTACT_KINDS and ph.end_side == side):
                        b.constrain(gi, 0.0, INF)
            elif not (last and ph.end == "release"):
                b.constrain(m.stuck_rhs(xk, p, u, sig)[1], 0.0, INF)
            if max_horizontal is not None:
                h = (m.loads_free(xk, p, u) if ph.mode == "free" else
                     m.loads_stuck(xk, p, u, sig))[0]
                b.constrain(h, -max_horizontal, max_horizontal)
        if end_guard or i < len(phases) - 1:
            b.constrain(phase_guard(ph, nodes[-1], p, amp))
        # The event is a crossing *into* the guard, with an approach speed of at least
        # APPROACH_SPEED at impacts: a trajectory that crossed the guard between nodes
        # cannot end on its way back out, and no impact is grazing (a grazing impact
        # is where the phase sequence changes: replays would not follow it).
        xe = nodes[-1]
        if ph.end == "impact":
            b.constrain(ph.end_side * (xe[3] - xe[2]), APPROACH_SPEED, INF)
        elif ph.end == "stick":
            b.constrain(ph.end_side * (xe[3] - xe[2]), 0.0, INF)
        elif ph.end == "zone_enter":
            b.constrain(-ph.end_side * xe[2], 0.0, INF)
        chain.durations.append(d)
        chain.nodes.append(nodes)
        chain.end_before = nodes[-1]
        x = phase_reset(ph, nodes[-1], p)
    chain.end = x
    return chain


#: What to try when IPOPT stops without a solution (by its return status).
IPOPT_HINTS = {
    "Infeasible_Problem_Detected": "the target orbit cannot be reached with this phase sequence "
                                   "and amplitude bounds: allow more passes or a larger A_max",
    "Restoration_Failed": "IPOPT could not restore feasibility: the initial guess is too far from "
                          "any feasible launch; try more passes or a larger A_max",
    "Maximum_Iterations_Exceeded": "no convergence within the iteration limit: try more passes "
                                   "or a finer transcription",
    "Maximum_CpuTime_Exceeded": "the time limit was reached: raise time_limit",
    "Maximum_WallTime_Exceeded": "the time limit was reached: raise time_limit",
    "Invalid_Number_Detected": "the model returned NaN or inf at some iterate: tighten the "
                               "duration bounds or use a finer transcription",
    "Search_Direction_Becomes_Too_Small": "IPOPT stalled: the problem is badly scaled near the "
                                          "solution; try another number of passes",
}


@dataclass(frozen=True)
class IpoptSolution:
    """What :func:`solve_ipopt` returns.

    Attributes
    ----------
    w : ndarray, shape (n_variables,)
        The decision variables at the end of the solve.
    f : float
        The objective there.
    status : str
        IPOPT's return status, e.g. ``"Solve_Succeeded"``.
    success : bool
        IPOPT's own verdict.
    iterations : int
    wall_time : float
        s.
    n_variables, n_constraints : int
    g_violation : float
        Largest constraint violation, in the constraints' units.
    """

    w: np.ndarray
    f: float
    status: str
    success: bool
    iterations: int
    wall_time: float
    n_variables: int
    n_constraints: int
    g_violation: float

    @property
    def message(self) -> str:
        """IPOPT's status with the hint of :data:`IPOPT_HINTS` where it fails."""
        hint = "" if self.success else IPOPT_HINTS.get(self.status, "")
        return self.status + (f": {hint}" if hint else "")

    def to_dict(self) -> dict:
        """Plain-type fields (``w`` as a list).

        Returns
        -------
        dict
        """
        return {**{k: getattr(self, k) for k in self.__dataclass_fields__ if k != "w"},
                "w": [float(v) for v in self.w]}


def solve_ipopt(b: NLPBuilder, *, time_limit: float, w0=None, print_level: int = 0,
                max_iter: int = 200, tol: float = 1e-8):
    """Solve the built NLP with IPOPT.

    A SIGINT or SIGTERM received during the solve stops IPOPT at its next
    iteration and raises :class:`bellopt._interrupt.Interrupted` (a
    :class:`KeyboardInterrupt`): an interrupted solve is never returned as a
    failed attempt.

    Returns
    -------
    IpoptSolution
    """
    prob = b.problem()
    opts = {"ipopt.print_level": print_level, "print_time": False, "ipopt.sb": "yes",
            "ipopt.max_iter": max_iter, "ipopt.tol": tol,
            # CPU time, not wall: a loaded machine must not change which attempts succeed
            "ipopt.max_cpu_time": max(1.0, float(time_limit)),
            "ipopt.mu_strategy": "adaptive", "ipopt.acceptable_iter": 0}
    opts["iteration_callback"] = _interrupt.ipopt_callback()
    start = time.perf_counter()
    solver = ca.nlpsol("launch", "ipopt", prob, opts)
    with _interrupt.native(), _progress.ipopt_attempt(int(prob["x"].shape[0]), max_iter):
        res = solver(x0=b.w0 if w0 is None else w0, lbx=b.lbw, ubx=b.ubw, lbg=b.lbg, ubg=b.ubg)
    st = solver.stats()
    w = np.asarray(res["x"]).ravel()
    g = np.asarray(res["g"]).ravel()
    viol = float(np.max(np.maximum(np.asarray(b.lbg) - g, g - np.asarray(b.ubg)), initial=0.0))
    return IpoptSolution(w=w, f=float(res["f"]), status=st.get("return_status", "unknown"),
                         success=bool(st.get("success", False)),
                         iterations=int(st.get("iter_count", -1)),
                         wall_time=time.perf_counter() - start,
                         n_variables=int(prob["x"].shape[0]),
                         n_constraints=int(prob["g"].shape[0]), g_violation=viol)
