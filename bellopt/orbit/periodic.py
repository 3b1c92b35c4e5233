"""The target: a periodic orbit of the driven bell and its Floquet multipliers.

The orbit's phase sequence (impacts, zone entries and exits of one period)
comes from a long forward simulation at constant torque ``T``; the orbit is
then found by Newton's method on the Poincaré map whose section is a zone
exit (``phi1 = +-pi/15``), written in multiple-shooting form: the unknowns
are the state at the start of each phase and each phase's duration, the
equations are continuity through each phase's reset map and the guard
equality at each phase end. All equations are the CasADi model's.

Stability: the monodromy matrix is the product over the phases of the flow's
Jacobian ``Phi_i`` and the saltation matrix ``S_i`` of the event ending the
phase,

    S = DR + (f+ - DR f-) grad(h)^T / (grad(h)^T f-),

with ``h`` the guard, ``R`` the reset, ``f-``/``f+`` the vector fields before
and after. One eigenvalue is 1 (along the flow); the other three are the
Floquet multipliers; the orbit is stable when all have modulus below 1.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ..classify import classify
from ..params import PARAM_ORDER, ParameterError
from ..sim.events import CONTACT_KINDS
from ..sim.model import build_model
from .phases import Phase, phase_guard, phase_reset, phase_rhs, phases_from_events
from .transcription import MultipleShooting

__all__ = ["PeriodicOrbit", "OrbitNotFound", "orbit_from_run", "period_phases",
           "monodromy", "saltation", "flow_jacobian"]

#: Integrator step for the orbit (RK4), s: residuals ~1e-12.
ORBIT_STEP = 2e-3
_SUB = 8  # RK4 steps per call of the interval function
#: The orbit's integrator: one RK4 interval function of ``_SUB`` steps per call.
_ORBIT_TRANSCRIPTION = MultipleShooting(substeps=_SUB, method="rk4")


class OrbitNotFound(ParameterError):
    """No usable periodic orbit: not reached, unstable, unsupported (sticking), or Newton's
    method did not converge. The message says which, and where."""


@dataclass
class PeriodicOrbit:
    """A periodic orbit of the bell at constant torque.

    Attributes
    ----------
    scheme : str
        Ringing scheme (from the classifier).
    lr, torque : float
        Yoke offset (m) and torque amplitude ``T`` (N m).
    phases : list of Phase
        One period, starting just after a zone exit and ending at a zone exit.
    states : ndarray, shape (n, 4)
        State at the start of each phase.
    durations : ndarray, shape (n,)
        Phase durations, s.
    period : float
        s.
    multipliers : ndarray of complex, shape (3,)
        Floquet multipliers, by decreasing modulus.
    stable : bool
    residual : float
        Max-norm of the Newton residual at the solution.
    iterations : int
        Newton iterations.
    monodromy : ndarray, shape (4, 4)
        At the start of phase 0.
    zone_exits : dict
        ``{side: state}``: the state (before the event) at the orbit's zone
        exit on edge ``side`` (+1/-1); the launch ends on one of them.
    energy : tuple of float
        Smallest and largest total energy at the phase ends, J.
    """

    scheme: str
    lr: float
    torque: float
    phases: list
    states: np.ndarray
    durations: np.ndarray
    period: float
    multipliers: np.ndarray
    stable: bool
    residual: float
    iterations: int
    monodromy: np.ndarray
    zone_exits: dict = field(default_factory=dict)
    energy: tuple = (math.nan, math.nan)

    @property
    def symmetric(self) -> bool:
        """True if the orbit is its own mirror image (``phi -> -phi``)."""
        a, b = self.zone_exits.get(1), self.zone_exits.get(-1)
        return a is not None and b is not None and bool(np.allclose(a, -b, atol=1e-6))

    def mirrored(self) -> PeriodicOrbit:
        """The mirror image (``phi -> -phi``): the same scheme, impacts on the other sides.
        The model is mirror-symmetric, so it is an orbit with the same multipliers."""
        def flip(ph):
            return replace(ph, sigma=-ph.sigma, sign=-ph.sign, bell_side=-ph.bell_side,
                           end_side=-ph.end_side, x0=tuple(-v for v in ph.x0),
                           x1=tuple(-v for v in ph.x1))

        return replace(self, phases=[flip(ph) for ph in self.phases], states=-self.states,
                       zone_exits={-k: -v for k, v in self.zone_exits.items()})

    def impacts_after_exit(self, side: int) -> tuple:
        """Contact sides of the impacts between the zone exit on edge ``side`` and the next exit.

        Parameters
        ----------
        side : int
            Edge of the motor zone, +1 or -1.

        Returns
        -------
        tuple of int
        """
        n = len(self.phases)
        k = next(i for i, ph in enumerate(self.phases) if ph.end == "zone_exit" and ph.end_side == side)
        out = []
        for j in range(1, n + 1):
            ph = self.phases[(k + j) % n]
            if ph.end == "zone_exit":
                break
            if ph.end in CONTACT_KINDS:
                out.append(ph.end_side)
        return tuple(out)

    def to_dict(self) -> dict:
        """JSON-ready summary (the ``orbit`` entry of ``report.json``)."""
        return {"scheme": self.scheme, "lr": self.lr, "torque": self.torque,
                "period": self.period, "n_phases": len(self.phases),
                "events": [ph.end for ph in self.phases],
                "multipliers": [[float(m.real), float(m.imag)] for m in self.multipliers],
                "multiplier_moduli": [float(abs(m)) for m in self.multipliers],
                "stable": bool(self.stable), "newton_residual": self.residual,
                "newton_iterations": self.iterations,
                "zone_exit_states": {str(k): [float(v) for v in x] for k, x in self.zone_exits.items()},
                "energy_range": list(self.energy)}


def _flow(ph: Phase, x, p, amp, d, n_calls: int):
    fun = _ORBIT_TRANSCRIPTION.interval_function(ph.mode)
    u = amp * ph.sign * ph.zone
    for _ in range(n_calls):
        x = fun(x, p, u, float(ph.sigma), d / n_calls)[0]
    return x


def _calls(d: float) -> int:
    return max(1, int(math.ceil(d / (_SUB * ORBIT_STEP))))


def _newton(phases, p, amp, Y0, d0, tol=1e-11, max_iter=30):
    n = len(phases)
    Y = ca.MX.sym("Y", 4, n)
    D = ca.MX.sym("D", n)
    res = []
    for i, ph in enumerate(phases):
        xe = _flow(ph, Y[:, i], p, amp, D[i], _calls(d0[i]))
        res.append(phase_reset(ph, xe, p) - Y[:, (i + 1) % n])
        res.append(phase_guard(ph, xe, p, amp))
    z = ca.vertcat(ca.vec(Y), D)
    r = ca.vertcat(*res)
    F = ca.Function("orbit_residual", [z], [r, ca.jacobian(r, z)])
    zk = np.concatenate([np.asarray(Y0, float).ravel(), np.asarray(d0, float)])
    err, it = math.inf, 0
    for it in range(1, max_iter + 1):  # noqa: B007 (the count is returned)
        rv, J = F(zk)
        rv, J = np.asarray(rv).ravel(), np.asarray(J)
        err = float(np.max(np.abs(rv)))
        if err < tol:
            break
        zk = zk - np.linalg.lstsq(J, rv, rcond=None)[0]
    rv = np.asarray(F(zk)[0]).ravel()
    err = float(np.max(np.abs(rv)))
    return zk[:4 * n].reshape(n, 4), zk[4 * n:], err, it


def flow_jacobian(ph: Phase, x0, duration: float, p, amp: float):
    """End state and Jacobian ``d x(end) / d x0`` of phase ``ph``'s flow over ``duration`` s.

    Parameters
    ----------
    ph : Phase
    x0 : array_like, shape (4,)
        Start state ``(phi1, phi2, w1, w2)``, rad and rad/s.
    duration : float
        Length of the flow, s.
    p : array_like, shape (15,)
        Model parameter vector.
    amp : float
        Torque amplitude during the phase, N m.

    Returns
    -------
    x_end : ndarray, shape (4,)
    Phi : ndarray, shape (4, 4)
    """
    # The chain rule over the integrator's calls, each with its compiled Jacobian: building
    # the symbolic Jacobian of the whole unrolled flow instead costs seconds per phase.
    fun = _interval_jacobian(ph.mode)
    n = _calls(duration)
    u, sigma, h = amp * ph.sign * ph.zone, float(ph.sigma), duration / n
    x, Phi = np.asarray(x0, float), np.eye(4)
    for _ in range(n):
        x, J = fun(x, p, u, sigma, h)
        x = np.asarray(x).ravel()
        Phi = np.asarray(J) @ Phi
    return x, Phi


@functools.cache
def _interval_jacobian(mode: str) -> ca.Function:
    """``(x[4], p[15], u, sigma, h) -> (x_next[4], d x_next / d x [4x4])`` of one call of the
    orbit's integrator."""
    fun = _ORBIT_TRANSCRIPTION.interval_function(mode)
    x, p = ca.SX.sym("x", 4), ca.SX.sym("p", len(PARAM_ORDER))
    u, sigma, h = ca.SX.sym("u"), ca.SX.sym("sigma"), ca.SX.sym("h")
    xe = fun(x, p, u, sigma, h)[0]
    return ca.Function(f"interval_jacobian_{mode}", [x, p, u, sigma, h], [xe, ca.jacobian(xe, x)])


def saltation(ph: Phase, nxt: Phase, x_end, p, amp: float):
    """Saltation matrix (4, 4) of the event ending ``ph`` at state ``x_end`` (before it);
    ``nxt`` is the phase after the event. Also returns the state after the reset.

    ``S = DR + (f+ - DR f-) grad(h)^T / (grad(h)^T f-)``.

    Parameters
    ----------
    ph, nxt : Phase
        The phase the event ends and the phase after it.
    x_end : array_like, shape (4,)
        State just before the event, rad and rad/s.
    p : array_like, shape (15,)
        Model parameter vector.
    amp : float
        Torque amplitude, N m.

    Returns
    -------
    S : ndarray, shape (4, 4)
    x_after : ndarray, shape (4,)
        State after the reset.
    """
    xs = ca.SX.sym("x", 4)
    R = phase_reset(ph, xs, p)
    DR = np.asarray(ca.Function("dr", [xs], [ca.jacobian(R, xs)])(x_end))
    xp = np.asarray(ca.Function("r", [xs], [R])(x_end)).ravel()
    fm = np.asarray(ca.Function("f", [xs], [phase_rhs(ph, xs, p, amp)])(x_end)).ravel()
    fp = np.asarray(ca.Function("f", [xs], [phase_rhs(nxt, xs, p, amp)])(xp)).ravel()
    h = phase_guard(ph, xs, p, amp)
    gh = np.asarray(ca.Function("gh", [xs], [ca.jacobian(h, xs)])(x_end)).ravel()
    return DR + np.outer(fp - DR @ fm, gh) / float(gh @ fm), xp


def monodromy(phases, states, durations, p, amp):
    """Monodromy matrix (4, 4) at the start of phase 0, saltation matrices included.

    Parameters
    ----------
    phases : list of Phase
    states : ndarray, shape (n, 4)
        Start state of each phase.
    durations : ndarray, shape (n,)
        s.
    p : ndarray, shape (15,)
    amp : float
        Torque amplitude of every push, N m.
    """
    n = len(phases)
    M = np.eye(4)
    for i, ph in enumerate(phases):
        x_end, J = flow_jacobian(ph, states[i], durations[i], p, amp)
        S, _ = saltation(ph, phases[(i + 1) % n], x_end, p, amp)
        M = S @ J @ M
    return M


def _multipliers(M, f0):
    """The three non-trivial eigenvalues (drop the one whose eigenvector is the flow)."""
    vals, vecs = np.linalg.eig(M)
    f0 = f0 / np.linalg.norm(f0)
    align = [abs(np.vdot(vecs[:, j] / np.linalg.norm(vecs[:, j]), f0)) for j in range(4)]
    j = int(np.argmax(np.array(align) - 10 * np.abs(vals - 1.0)))
    rest = np.delete(vals, j)
    return rest[np.argsort(-np.abs(rest))]


def period_phases(events, period: float, *, side: int | None = None):
    """The phases of the last period of a run, from one zone exit to the one a period later.

    Parameters
    ----------
    events : EventLog
        The run's events; the motion at their end is (close to) periodic, free at zone exits.
    period : float
        The period, s.
    side : int, optional
        Zone edge (+1/-1) of the section; default the edge of the last zone exit.

    Returns
    -------
    list of Phase
        Starting just after a zone exit, ending at a zone exit on the same edge.

    Raises
    ------
    OrbitNotFound
        If the bell leaves the motor zone fewer than four times (twice on edge ``side``).
    """
    ex = events.select("zone_exit")
    if side is not None:
        keep = ex.side == side
        ex = type(ex)(ex.t[keep], ex.kind[keep], ex.side[keep], ex.x_before[keep],
                      ex.x_after[keep], ex.energy_dissipated[keep])
    if len(ex) < (2 if side is not None else 4):
        raise OrbitNotFound("the bell never leaves the motor zone on the attractor: no orbit to aim at")
    t_end = float(ex.t[-1])
    k = int(np.argmin(np.abs(ex.t - (t_end - period))))
    state = dict(mode="free", sigma=0, zone=0, sign=0)
    return phases_from_events(events, t_from=float(ex.t[k]), x_from=ex.x_after[k],
                              t_until=t_end + 1e-9, state=state)


def orbit_from_run(run, *, scheme: str | None = None) -> PeriodicOrbit:
    """The periodic orbit at the end of a long constant-torque run (Newton-refined).

    Parameters
    ----------
    run : SimulationResult
        Settled on a periodic attractor at constant amplitude ``run.torque``.
    scheme : str, optional
        Classification to report (default: classify ``run``).

    Raises
    ------
    OrbitNotFound
        If the end of the run is not periodic, sticks, or Newton fails.
    """
    c = classify(run)
    scheme = c.scheme if scheme is None else scheme
    if not math.isfinite(c.period):
        raise OrbitNotFound(f"the motion at l_r = {run.lr:g} m, T = {run.torque:g} N m does not "
                          f"settle on a periodic orbit ({c.scheme}: {c.message})")
    if c.scheme == "sticking" or run.events.window(run.t - c.period - 1, run.t).count("stick"):
        raise OrbitNotFound("sticking targets are not supported by the optimiser (the clapper "
                          "rests on the bell on the attractor)")
    phases = period_phases(run.events, c.period)
    p = run.bell.vector(run.lr)
    amp = float(run.torque)
    Y0 = np.array([ph.x0 for ph in phases])
    d0 = np.array([ph.duration for ph in phases])
    Y, D, err, it = _newton(phases, p, amp, Y0, d0)
    if not err < 1e-8:
        raise OrbitNotFound(f"Newton's method on the Poincaré map did not converge "
                          f"(residual {err:.3g}) for the {scheme} orbit")
    M = monodromy(phases, Y, D, p, amp)
    xs = ca.SX.sym("x", 4)
    f0 = np.asarray(ca.Function("f", [xs], [phase_rhs(phases[0], xs, p, amp)])(Y[0])).ravel()
    mult = _multipliers(M, f0)
    mdl = build_model()
    zone_exits = {}
    energies = []
    for i, ph in enumerate(phases):
        if ph.end == "zone_exit":  # no reset: the next phase starts where this one ends
            zone_exits[ph.end_side] = Y[(i + 1) % len(phases)].copy()
        Tk, V = mdl.energy(Y[i], p)
        energies.append(float(Tk + V))
    return PeriodicOrbit(scheme=scheme, lr=float(run.lr), torque=amp, phases=phases, states=Y,
                         durations=D, period=float(D.sum()), multipliers=mult,
                         stable=bool(np.max(np.abs(mult)) < 1.0), residual=err, iterations=it,
                         monodromy=M, zone_exits=zone_exits,
                         energy=(float(min(energies)), float(max(energies))))
