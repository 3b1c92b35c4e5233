"""A periodic orbit seen at its zone exits, found on the simulator's Poincaré map.

The closed-loop controller's landing target (:mod:`bellopt.control`): the estimated
bell's orbit, re-found while the bell swings. Found by Newton's method on the
Poincaré map from a zone exit to the next exit on the same edge, evaluated by the
event-driven simulator (the model's generated kernel) with a finite-difference
Jacobian, warm-started from the previous estimate's orbit. The map's Jacobian at the fixed point gives the
Floquet multipliers; the slowest one's left eigenvector measures the part of
a miss that the bell itself removes only slowly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..classify import classify
from ..sim.simulator import NO_PASSAGES, Simulator, simulate
from .periodic import OrbitNotFound

__all__ = ["TargetOrbit", "run_scheme", "poincare_orbit", "target_orbit"]

_FD = 1e-7          # finite-difference step, rad and rad/s
_OPTS = NO_PASSAGES


@dataclass(frozen=True)
class TargetOrbit:
    """A periodic orbit seen at its zone exits.

    Attributes
    ----------
    exits : dict
        ``{side: ndarray (4,)}``: state at the exit on edge ``side`` (+1/-1).
    slow_left : dict
        ``{side: ndarray (3,)}``: left eigenvector of the slowest multiplier of
        the map at that exit, on ``(phi2, w1, w2)``, normalised to its right one.
    multipliers : ndarray, shape (3,)
        Moduli of the Floquet multipliers, decreasing.
    period : float
        s.
    scale : float
        Amplitude scale ``max(bell amplitude, max |w1|, max |w2|)``, rad or rad/s.
    symmetric : bool
        The orbit is its own mirror image.
    """

    exits: dict
    slow_left: dict
    multipliers: np.ndarray
    period: float
    scale: float
    symmetric: bool

    def candidates(self, side: int):
        """Exit states on edge ``side`` of this orbit and (if asymmetric) of its mirror image.

        Parameters
        ----------
        side : int
            +1 or -1.
        """
        out = [self.exits[side]]
        if not self.symmetric:
            out.append(-self.exits[-side])
        return out

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        return {"exits": {str(k): [float(v) for v in x] for k, x in self.exits.items()},
                "multipliers": [float(m) for m in self.multipliers], "period": self.period,
                "scale": self.scale, "symmetric": self.symmetric}


def _run(bell, lr, amp, x0, t_end):
    sim = Simulator(bell, lr=lr, torque=amp, x0=x0, options=_OPTS, sample_t=None)
    sim.advance(t_end)
    return sim


def _map(bell, lr, amp, side, y, t_max):
    """Poincaré map on ``(phi2, w1, w2)`` at the exit on edge ``side``."""
    # Start 1e-12 rad outside the zone so the run begins with the motor off.
    x0 = np.concatenate([[side * (bell.motor_zone + 1e-12)], y])
    sim = _run(bell, lr, amp, x0, t_max)
    ex = sim.events.select("zone_exit")
    ex = ex.window(1e-6)
    hit = np.flatnonzero(ex.side == side)
    if sim.status != "ok" or not len(hit):
        raise OrbitNotFound("the bell did not come back to the zone exit")
    i = int(hit[0])
    return ex.x_before[i, 1:].copy(), float(ex.t[i]), sim


def _jacobian(bell, lr, amp, side, y, t_max, fy):
    J = np.empty((3, 3))
    for j in range(3):
        yp = y.copy()
        yp[j] += _FD
        J[:, j] = (_map(bell, lr, amp, side, yp, t_max)[0] - fy) / _FD
    return J


def _slow(J):
    vals, right = np.linalg.eig(J)
    order = np.argsort(-np.abs(vals))
    vals, right = vals[order], right[:, order]
    left = np.linalg.inv(right)  # rows: left eigenvectors normalised to the right ones
    u = left[0]
    return np.abs(vals), (np.real(u) if abs(np.imag(vals[0])) < 1e-12 else np.zeros(3))


def poincare_orbit(bell, *, lr: float, torque: float, guess: dict, side: int = 1,
                   tol: float = 1e-10, max_iter: int = 12, symmetric: bool | None = None
                   ) -> TargetOrbit:
    """The orbit at constant amplitude ``torque`` (N m) near ``guess``.

    Parameters
    ----------
    bell : Bell
    lr : float
        Yoke offset, m.
    torque : float
        Delivered amplitude, N m.
    guess : dict
        ``{side: state (4,)}`` of a nearby orbit's zone exits (e.g. the nominal one).
    side : int
        Edge of the section used for Newton's method.
    tol : float
        Max-norm of ``P(y) - y`` to stop, rad and rad/s.
    max_iter : int
    symmetric : bool, optional
        Known symmetry of the scheme; default: judged from the exits found.

    Returns
    -------
    TargetOrbit

    Raises
    ------
    OrbitNotFound
    """
    y = np.asarray(guess[side], float)[1:].copy()
    t_max = 40.0
    err = math.inf
    for _ in range(max_iter):
        fy, period, _ = _map(bell, lr, torque, side, y, t_max)
        t_max = 1.6 * period
        err = float(np.max(np.abs(fy - y)))
        if err < tol:
            break
        J = _jacobian(bell, lr, torque, side, y, t_max, fy)
        y = y - np.linalg.solve(J - np.eye(3), fy - y)
    if not err < 1e-8:
        raise OrbitNotFound(f"Newton on the Poincaré map stopped at residual {err:.3g}")
    fy, period, sim = _map(bell, lr, torque, side, y, t_max)
    ex = sim.events.select("zone_exit").window(1e-6, period)
    other = ex.x_before[ex.side == -side]
    if not len(other):
        raise OrbitNotFound("the orbit does not pass the other zone edge")
    exits = {side: np.concatenate([[side * bell.motor_zone], y]), -side: other[0].copy()}
    J = _jacobian(bell, lr, torque, side, y, t_max, fy)
    mult, u = _slow(J)
    if not mult[0] < 1.0:
        raise OrbitNotFound(f"the orbit is unstable (multiplier {mult[0]:.4g})")
    y2 = exits[-side][1:]
    f2 = _map(bell, lr, torque, -side, y2, t_max)[0]
    _, u2 = _slow(_jacobian(bell, lr, torque, -side, y2, t_max, f2))
    ev = sim.events.window(0.0, period)
    scale = max(float(np.max(np.abs(ev.x_before[:, 2:]))) if len(ev) else 0.0,
                float(np.max(np.abs(ev.x_before[:, 0]))) if len(ev) else 0.0, 1e-12)
    if symmetric is None:
        symmetric = bool(np.allclose(exits[1], -exits[-1], atol=1e-6))
    return TargetOrbit(exits=exits, slow_left={side: u, -side: u2}, multipliers=mult,
                       period=period, scale=scale, symmetric=symmetric)


def run_scheme(bell, *, lr: float, torque: float, orbit: TargetOrbit,
               t_run: float = 150.0) -> str:
    """Ringing scheme of ``orbit`` (the classifier's, on a run started on it).

    Parameters
    ----------
    bell : Bell
    lr : float
        m.
    torque : float
        Delivered amplitude, N m.
    orbit : TargetOrbit
    t_run : float
        Length of the run, s.
    """
    x0 = orbit.exits[1].copy()
    x0[0] = bell.motor_zone + 1e-12
    return classify(simulate(bell, lr=lr, torque=torque, x0=x0, t_end=t_run,
                             options=_OPTS)).scheme


def target_orbit(bell, *, lr: float, torque: float, guess: dict, target: str,
                 symmetric: bool | None = None) -> TargetOrbit:
    """The orbit of scheme ``target`` near ``guess``, else the one reached from rest.

    Near a band edge the orbit continued from the nominal bell can change its
    impact pattern while an orbit of the target scheme coexists; then the
    attractor of a constant-torque (or quadratic) launch from rest is tried.

    Parameters
    ----------
    bell : Bell
    lr : float
        m.
    torque : float
        Delivered amplitude, N m.
    guess : dict
        ``{side: state (4,)}`` of a nearby orbit's zone exits.
    target : str
        Required scheme.
    symmetric : bool, optional

    Raises
    ------
    OrbitNotFound
    """
    try:
        orbit = poincare_orbit(bell, lr=lr, torque=torque, guess=guess, symmetric=symmetric)
        if run_scheme(bell, lr=lr, torque=torque, orbit=orbit) == target:
            return orbit
    except OrbitNotFound:
        pass
    for sched in ("constant", "quadratic"):
        run = simulate(bell, lr=lr, torque=torque, t_end=600.0, launch=sched, options=_OPTS)
        if run.status != "ok" or classify(run).scheme != target:
            continue
        ex = run.events.select("zone_exit")
        near = {int(ex.side[i]): ex.x_before[i].copy() for i in (-2, -1)}
        try:
            orbit = poincare_orbit(bell, lr=lr, torque=torque, guess=near)
        except OrbitNotFound:
            continue
        if run_scheme(bell, lr=lr, torque=torque, orbit=orbit) == target:
            return orbit
    raise OrbitNotFound(f"no {target} orbit found on the estimated bell")
