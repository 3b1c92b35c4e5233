"""The periodic-orbit equations of one phase sequence, as compiled CasADi functions.

An orbit is the multiple-shooting solution of the Poincaré map at a zone
exit (the same equations as :mod:`bellopt.orbit.periodic`): unknowns
``z = (vec(Y), D)``, the state at the start of each of the ``n`` phases and
each phase's duration; equations: continuity through each phase's reset and
the guard of each phase's ending event. The functions are built once per
phase sequence with a fixed number of integrator calls per phase, so the
residual is a smooth function of ``z`` and of every model parameter
``q = (p[15], T)`` along a branch.

Besides the residual, a :class:`PhaseSystem` evaluates what continuation
watches at a solution: the monodromy (saltation included) reduced to the
section ``phi1 = +-pi/15``, and the *admissibility tests* whose sign change
means the phase sequence no longer describes the motion (a phase of zero
length, an impact approached at zero speed, an interior minimum of an
impact guard or of the distance to the zone edge reaching zero).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..orbit.phases import Phase, phase_guard, phase_reset, phase_rhs
from ..orbit.transcription import MultipleShooting
from ..params import PARAM_ORDER

__all__ = ["PARAM_INDEX", "PhaseSystem", "build_system", "signature"]

_SUB = 8  # RK4 steps per interval-function call (as the target-orbit solver)
#: RK4 step of the continued orbits, s. Coarser than the target-orbit solver's
#: (``ORBIT_STEP``): the orbit still matches the simulator to about 1e-9 over a
#: period (tests), and each point costs 2.5 times less.
STEP = 5e-3
#: Index into ``q = (p[15], T)`` of each continuation parameter name.
PARAM_INDEX = {**{n: i for i, n in enumerate(PARAM_ORDER)}, "torque": len(PARAM_ORDER)}
_CODE = {"impact": "i", "stick": "s", "release": "r", "zone_enter": "e", "zone_exit": "x",
         "motor_reverse": "m"}


def signature(phases) -> str:
    """Short text of a phase sequence: one token per ending event, e.g. ``i+ e+ x+ i- e- x-``.

    Parameters
    ----------
    phases : sequence of Phase

    Returns
    -------
    str
        ``i`` impact, ``s`` stick, ``r`` release, ``e``/``x`` zone entry/exit, ``m`` motor
        reversal; the sign is the contact side or zone edge.
    """
    out = []
    for ph in phases:
        side = "" if ph.end == "motor_reverse" else ("+" if ph.end_side > 0 else "-")
        out.append(_CODE[ph.end] + side)
    return " ".join(out)


def _calls(d: float) -> int:
    return max(1, math.ceil(abs(d) / (_SUB * STEP)))


@functools.cache
def _flow_function(mode: str, n_calls: int, with_jac: bool) -> ca.Function:
    """``(a0, p[15], u, gate, sigma, h[, e]) -> A[na, n_calls]``: ``n_calls`` interval calls of
    length ``h`` at gated amplitude ``u``; column ``k`` is the state after call ``k``, followed
    (with ``with_jac``) by ``d x / d x0`` (16, column-major), ``d d * d x / d d`` (4, ``d`` the
    phase length ``n_calls h``) and ``d x / d q e`` (4), the derivative in the parameter that
    the unit vector ``e`` picks from ``q = (p, T)`` (``gate = s * zone`` relates ``u`` to ``T``)."""
    fun = MultipleShooting(substeps=_SUB, method="rk4").interval_function(mode)
    nq = len(PARAM_ORDER) + 1
    x, p = ca.SX.sym("x", 4), ca.SX.sym("p", nq - 1)
    u, gate, sg, h = ca.SX.sym("u"), ca.SX.sym("gate"), ca.SX.sym("sigma"), ca.SX.sym("h")
    xn = fun(x, p, u, sg, h)[0]
    if not with_jac:
        step = ca.Function("step", [x, p, u, gate, sg, h], [xn])
        return step.mapaccum(f"flow_{mode}_{n_calls}", n_calls)
    A, b, c = ca.SX.sym("A", 4, 4), ca.SX.sym("b", 4), ca.SX.sym("c", 4)
    e = ca.SX.sym("e", nq)  # selects the parameter (unit vector in q)
    Fx = ca.jacobian(xn, x)
    cn = ca.mtimes(Fx, c) + ca.jtimes(xn, ca.vertcat(p, u), ca.vertcat(e[:-1], e[-1] * gate))
    bn = ca.mtimes(Fx, b) + ca.jacobian(xn, h) * h  # d h / d d = h / d
    a = ca.vertcat(x, ca.vec(A), b, c)
    an = ca.vertcat(xn, ca.vec(ca.mtimes(Fx, A)), bn, cn)
    step = ca.Function("step", [a, p, u, gate, sg, h, e], [an])
    return step.mapaccum(f"flowjac_{mode}_{n_calls}", n_calls)


@functools.cache
def _event_functions(mode: str, sigma: int, zone: int, sign: int, end: str, end_side: int,
                     nmode: str, nsigma: int, nzone: int, nsign: int) -> ca.Function:
    """``(x_end, q) -> v`` of an event: the reset ``x_plus`` (4,), the guard ``g`` (1,) and
    their Jacobians ``dR/dx`` (4, 4), ``dR/dq`` (4, nq), ``dg/dx`` (1, 4), ``dg/dq`` (1, nq)
    and the saltation matrix ``S`` (4, 4), each flattened column-major into one vector
    (:func:`_unpack_event`): one output converts to numpy at a seventh of the cost."""
    ph = Phase(mode, sigma, zone, sign, 0, 0, end, end_side, 0.0, 0.0, (), ())
    nxt = Phase(nmode, nsigma, nzone, nsign, 0, 0, "zone_exit", 1, 0.0, 0.0, (), ())
    x, q = ca.SX.sym("x", 4), ca.SX.sym("q", len(PARAM_ORDER) + 1)
    p, amp = q[:-1], q[-1]
    R = phase_reset(ph, x, p)
    g = phase_guard(ph, x, p, amp)
    DR, gh = ca.jacobian(R, x), ca.jacobian(g, x)
    fm = phase_rhs(ph, x, p, amp)
    fp = ca.substitute(phase_rhs(nxt, x, p, amp), x, R)
    S = DR + ca.mtimes(fp - ca.mtimes(DR, fm), gh) / ca.mtimes(gh, fm)
    parts = [R, g, DR, ca.jacobian(R, q), gh, ca.jacobian(g, q), S]
    return ca.Function("event", [x, q], [ca.vertcat(*(ca.vec(v) for v in parts))])


def _unpack_event(v, nq: int):
    """``(R, g, DR, Rq, gh, gq, S)`` as arrays from the packed output of :func:`_event_functions`."""
    v = np.asarray(v, float).ravel()
    shapes = ((4, 1), (1, 1), (4, 4), (4, nq), (1, 4), (1, nq), (4, 4))
    out, i = [], 0
    for r, c in shapes:
        out.append(v[i:i + r * c].reshape((r, c), order="F"))
        i += r * c
    return out


def _event_of(ph: Phase, nxt: Phase) -> ca.Function:
    return _event_functions(ph.mode, ph.sigma, ph.zone, ph.sign, ph.end, ph.end_side,
                            nxt.mode, nxt.sigma, nxt.zone, nxt.sign)


def _seed(k, nq: int):
    """The direction in ``q`` that a derivative is taken along: the unit vector of index
    ``k``, or ``k`` itself when it is a vector (a straight path in parameter space)."""
    if isinstance(k, (int, np.integer)):
        return np.eye(nq)[k]
    return np.asarray(k, float)


def _flow(ph: Phase, n_calls: int, x0, d, q, k):
    """The phase's flow: end state, the states at the call boundaries (n_calls + 1, 4) and,
    if ``k`` is given (an index into ``q`` or a direction, :func:`_seed`), ``d x_end / d
    (x0, d, q along k)`` as (4, 4), (4,), (4,) arrays."""
    gate = float(ph.sign * ph.zone)
    u, h = float(q[-1]) * gate, float(d) / n_calls
    x0 = np.asarray(x0, float)
    args = [q[:-1], u, gate, float(ph.sigma), h]
    if k is None:
        a0 = x0
    else:
        a0 = np.concatenate([x0, np.eye(4).ravel(), np.zeros(8)])
        args.append(_seed(k, len(q)))
    out = np.asarray(_flow_function(ph.mode, n_calls, k is not None)(a0, *args))
    X = np.vstack([x0, out[:4].T])
    jac = None
    if k is not None:
        last = out[:, -1]
        jac = (last[4:20].reshape(4, 4, order="F"), last[20:24] / float(d), last[24:28])
    return X[-1], X, jac


@dataclass
class PhaseSystem:
    """Orbit equations of one phase sequence.

    Attributes
    ----------
    phases : tuple of Phase
        The sequence (one period, starting just after a zone exit).
    n_calls : tuple of int
        Interval-function calls per phase (RK4 step about :data:`STEP` s at build time).
    """

    phases: tuple
    n_calls: tuple
    _cache: dict = field(repr=False, default_factory=dict)

    @property
    def n(self) -> int:
        """Number of phases."""
        return len(self.phases)

    @property
    def signature(self) -> str:
        """See :func:`signature`."""
        return signature(self.phases)

    def pack(self, states, durations) -> np.ndarray:
        """Unknown vector ``z`` (5 n,) from states and durations.

        Parameters
        ----------
        states : array_like, shape (n, 4)
            Start state of each phase, rad and rad/s.
        durations : array_like, shape (n,)
            s.
        """
        return np.concatenate([np.asarray(states, float).ravel(), np.asarray(durations, float)])

    def unpack(self, z):
        """States (n, 4) and durations (n,) (s) of an unknown vector.

        Parameters
        ----------
        z : array_like, shape (5 n,)
        """
        z = np.asarray(z, float)
        return z[:4 * self.n].reshape(self.n, 4), z[4 * self.n:]

    def _eval(self, z, q, k):
        key = (np.asarray(z, float).tobytes(), np.asarray(q, float).tobytes())
        seed = None if k is None else _seed(k, len(q))
        hit = self._cache.get(key)
        if hit is not None and (k is None or (hit[0] is not None
                                              and np.array_equal(hit[0], seed))):
            return hit[1]
        n, need_jac = self.n, k is not None
        Y, D = self.unpack(z)
        r = np.zeros(5 * n)
        Jz, Jq = np.zeros((5 * n, 5 * n)), np.zeros(5 * n)
        traj, mono = [], np.eye(4)
        for i, ph in enumerate(self.phases):
            xe, X, jac = _flow(ph, self.n_calls[i], Y[i], D[i], q, k)
            traj.append(X)
            R, g, DR, Rq, gh, gq, S = _unpack_event(
                _event_of(ph, self.phases[(i + 1) % n])(xe, q), len(q))
            j = (i + 1) % n
            r[5 * i:5 * i + 4] = R.ravel() - Y[j]
            r[5 * i + 4] = g.item()
            if need_jac:
                A, b, C = jac
                gh = gh.ravel()
                Jz[5 * i:5 * i + 4, 4 * i:4 * i + 4] = DR @ A
                Jz[5 * i:5 * i + 4, 4 * j:4 * j + 4] -= np.eye(4)
                Jz[5 * i:5 * i + 4, 4 * n + i] = DR @ b
                Jz[5 * i + 4, 4 * i:4 * i + 4] = gh @ A
                Jz[5 * i + 4, 4 * n + i] = gh @ b
                if isinstance(k, (int, np.integer)):  # one parameter: its column
                    Jq[5 * i:5 * i + 4] = DR @ C + Rq[:, k]
                    Jq[5 * i + 4] = gh @ C + gq.ravel()[k]
                else:
                    Jq[5 * i:5 * i + 4] = DR @ C + Rq @ seed
                    Jq[5 * i + 4] = gh @ C + gq.ravel() @ seed
                mono = S @ A @ mono
        out = (r, Jz, Jq, traj, mono)
        self._cache.clear()  # one point at a time: callers ask several things of it
        self._cache[key] = (seed, out)  # the direction its Jq is along (None: none)
        return out

    def residual(self, z, q) -> np.ndarray:
        """Residual (5 n,) of the orbit equations.

        Parameters
        ----------
        z : ndarray, shape (5 n,)
            Unknowns: the phases' start states (rad, rad/s), then their durations (s).
        q : ndarray, shape (16,)
            Model parameters in the model's order, then the torque amplitude ``T`` (N m).
        """
        return self._eval(z, q, None)[0]

    def jacobians(self, z, q, k: int):
        """Residual (5 n,), its Jacobian in ``z`` (5 n, 5 n) and its derivative in ``q[k]`` (5 n,)
        (or along the direction ``k``).

        Parameters
        ----------
        z : ndarray, shape (5 n,)
            Unknowns: the phases' start states (rad, rad/s), then their durations (s).
        q : ndarray, shape (16,)
            Model parameters in the model's order, then the torque amplitude ``T`` (N m).
        k : int or ndarray, shape (16,)
            Index into ``q`` of the parameter to differentiate by, or a direction in ``q``
            (the derivative along it).
        """
        r, Jz, Jk, _, _ = self._eval(z, q, k)
        return r, Jz, Jk

    def trajectory(self, z, q):
        """States along each phase at the call boundaries: list of (n_calls_i + 1, 4) arrays.

        Parameters
        ----------
        z : ndarray, shape (5 n,)
            Unknowns: the phases' start states (rad, rad/s), then their durations (s).
        q : ndarray, shape (16,)
            Model parameters in the model's order, then the torque amplitude ``T`` (N m).
        """
        return self._eval(z, q, None)[3]

    def monodromy(self, z, q) -> np.ndarray:
        """Monodromy matrix (4, 4) at the start of phase 0 (saltation matrices included).

        Parameters
        ----------
        z : ndarray, shape (5 n,)
            Unknowns: the phases' start states (rad, rad/s), then their durations (s).
        q : ndarray, shape (16,)
            Model parameters in the model's order, then the torque amplitude ``T`` (N m).
        """
        hit = self._cache.get((np.asarray(z, float).tobytes(), np.asarray(q, float).tobytes()))
        return self._eval(z, q, hit[0] if hit and hit[0] is not None else len(q) - 1)[4]

    def multipliers(self, z, q) -> np.ndarray:
        """The three Floquet multipliers (complex), by decreasing modulus.

        The monodromy is projected along the flow onto the section
        ``phi1 = const`` (phase 0 starts on it); the projected map sends the
        section to itself, and its restriction to ``(phi2, w1, w2)`` is the
        Poincaré map's Jacobian, whose eigenvalues are the multipliers (no
        trivial eigenvalue to pick out).

        Parameters
        ----------
        z : ndarray, shape (5 n,)
            Unknowns: the phases' start states (rad, rad/s), then their durations (s).
        q : ndarray, shape (16,)
            Model parameters in the model's order, then the torque amplitude ``T`` (N m).
        """
        Y, _ = self.unpack(z)
        M = self.monodromy(z, q)
        ph = self.phases[0]
        f0 = np.asarray(_rhs_function(ph.mode, ph.sigma, ph.zone, ph.sign)(Y[0], q)).ravel()
        P = (np.eye(4) - np.outer(f0, np.eye(4)[0]) / f0[0]) @ M
        mu = np.linalg.eigvals(P[1:, 1:])
        return mu[np.argsort(-np.abs(mu))]

    def tests(self, z, q) -> dict:
        """Admissibility tests, each positive while the sequence describes the motion.

        Keys ``"<kind>:<phase>"`` with kind ``duration`` (phase length, s),
        ``approach`` (relative speed towards the contact at an impact, rad/s),
        ``contact`` (smallest interior minimum of an impact guard in a free
        phase, rad) and ``zone`` (smallest interior minimum of the distance
        to the motor-zone edge, rad, on the side the phase must not cross).

        Parameters
        ----------
        z : ndarray, shape (5 n,)
            Unknowns: the phases' start states (rad, rad/s), then their durations (s).
        q : ndarray, shape (16,)
            Model parameters in the model's order, then the torque amplitude ``T`` (N m).
        """
        _, D = self.unpack(z)
        out = {}
        alpha = float(q[PARAM_INDEX["alpha"]])
        zone = float(q[PARAM_INDEX["motor_zone"]])
        for i, (ph, X) in enumerate(zip(self.phases, self.trajectory(z, q))):
            out[f"duration:{i}"] = float(D[i])
            if ph.end == "impact":
                xe = X[-1]
                out[f"approach:{i}"] = float(ph.end_side * (xe[3] - xe[2]))
            if ph.mode == "free":
                r = X[:, 1] - X[:, 0]
                out[f"contact:{i}"] = min(_interior_min(alpha - r), _interior_min(alpha + r))
            edge = zone - np.abs(X[:, 0])
            out[f"zone:{i}"] = _interior_min(edge if ph.zone else -edge)
        return out


@functools.cache
def _rhs_function(mode: str, sigma: int, zone: int, sign: int) -> ca.Function:
    ph = Phase(mode, sigma, zone, sign, 0, 0, "zone_exit", 1, 0.0, 0.0, (), ())
    x, q = ca.SX.sym("x", 4), ca.SX.sym("q", len(PARAM_ORDER) + 1)
    return ca.Function("rhs", [x, q], [phase_rhs(ph, x, q[:-1], q[-1])])


def _interior_min(g: np.ndarray) -> float:
    """Smallest interior local minimum of samples ``g`` (parabola through the three
    samples around it); ``inf`` if ``g`` has none (monotone or minimal at an end)."""
    best = math.inf
    for k in np.flatnonzero((g[1:-1] <= g[:-2]) & (g[1:-1] <= g[2:])) + 1:
        a, b, c = g[k - 1], g[k], g[k + 1]
        den = a - 2 * b + c
        best = min(best, b - (a - c) ** 2 / (8 * den) if den > 0 else b)
    return float(best)


def build_system(phases, durations=None) -> PhaseSystem:
    """The orbit equations of a phase sequence.

    Parameters
    ----------
    phases : sequence of Phase
        One period, starting just after a zone exit, ending at a zone exit.
    durations : array_like, shape (n,), optional
        Phase durations (s) that set the number of integrator calls per phase
        (default: the phases' own).

    Returns
    -------
    PhaseSystem
    """
    phases = tuple(phases)
    d_ref = [ph.duration for ph in phases] if durations is None else list(durations)
    return PhaseSystem(phases=phases, n_calls=tuple(_calls(d) for d in d_ref))
