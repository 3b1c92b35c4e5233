"""Re-planning: the rest of the launch (its landing) planned on the estimated bell.

Given the estimated bell, the state at the start of the current push (bell
measured, clapper from the model) and a plan of commanded amplitudes for
the remaining pushes, the *miss* is the state at the zone exit that ends
the plan's last push minus the target orbit's exit state there, in units of
the orbit's amplitude scale, plus its slow-mode component weighted by
``1 / (1 - mu)`` (what the bell removes only slowly counts more). The plan
is improved by Gauss-Newton steps on the amplitudes (bounded linear least
squares per step, finite-difference Jacobian through the simulator on the
plan's time table, step accepted on the event-driven prediction) with a
small pull towards the previous plan.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import lsq_linear

from ..sim.simulator import NO_PASSAGES, Simulator, simulate
from .staged import nudge_into_zone, run_staged, table

__all__ = ["Prediction", "improve_plan", "miss_vector", "predict"]

_OPTS = NO_PASSAGES
_FD = 1e-4  # relative amplitude step of the Jacobian


@dataclass
class Prediction:
    """A predicted rest of the launch.

    Attributes
    ----------
    ok : bool
        The plan's last push ended at a zone exit.
    exit_state : ndarray, shape (4,)
    exit_side : int
    boundaries : list of (float, float)
        Row times of the pushes (relative to the push start now), s.
    t_exit : float
        Time of the landing exit from now, s.
    """

    ok: bool
    exit_state: np.ndarray
    exit_side: int
    boundaries: list
    t_exit: float


def _start(x0, zone):
    return nudge_into_zone(x0, zone) if abs(x0[2]) > 0 else np.array(x0, float)


def predict(est, torque: float, x0, amps) -> Prediction:
    """Event-driven prediction of the rest of a launch.

    Parameters
    ----------
    est : Estimate
        The bell believed in.
    torque : float
        Commanded ``T``, N m.
    x0 : array_like, shape (4,)
        State at the current push start.
    amps : sequence of float
        Commanded amplitudes of this and the next pushes, N m.
    """
    sim = Simulator(est.bell, lr=est.lr, torque=est.gain * torque,
                    x0=_start(x0, est.bell.motor_zone), options=_OPTS)
    n = len(amps)
    run = run_staged(sim, lambda k, m, rows: float(amps[k]) if k < n else None, gain=est.gain,
                     max_pushes=n + 1)
    bounds = [(a, b) for a, b, _ in run.rows]
    if run.status != "ok" or len(run.rows) < n:
        return Prediction(False, np.full(4, np.nan), 0, bounds, np.nan)
    t_last, t_next = run.decisions[n - 1], run.decisions[n]
    ex = run.events.select("zone_exit").window(t_last, t_next)
    if not len(ex):
        return Prediction(False, np.full(4, np.nan), 0, bounds, np.nan)
    return Prediction(True, ex.x_before[-1].copy(), int(ex.side[-1]), bounds, float(ex.t[-1]))


def _predict_table(est, torque, x0, amps, bounds, side):
    """Exit state after the plan, with the row times held fixed (for the Jacobian)."""
    rows = [(a, b, amp) for (a, b), amp in zip(bounds, amps)]
    t_end = bounds[-1][1] + 0.5
    run = simulate(est.bell, lr=est.lr, torque=est.gain * torque,
                   x0=_start(x0, est.bell.motor_zone), t_end=t_end,
                   launch=table(rows, est.gain), options=_OPTS)
    ex = run.events.select("zone_exit").window(bounds[-1][0], bounds[-1][1])
    ex = ex.x_before[ex.side == side]
    return ex[-1] if len(ex) else None


def miss_vector(x_exit, side: int, orbit, target=None) -> np.ndarray:
    """Miss ``(dphi2, dw1, dw2, w * slow) / scale`` of a zone-exit state.

    Parameters
    ----------
    x_exit : array_like, shape (4,)
    side : int
        Edge of the exit, +1/-1.
    orbit : TargetOrbit
    target : array_like, shape (4,), optional
        Exit state aimed at (default: the nearest of the orbit's candidates).
    """
    if target is None:
        cands = orbit.candidates(side)
        target = min(cands, key=lambda c: float(np.max(np.abs(x_exit - c))))
    d = (np.asarray(x_exit) - target)[1:] / orbit.scale
    mu = float(orbit.multipliers[0])
    slow = float(orbit.slow_left[side] @ d) / max(1.0 - mu, 1e-3)
    return np.concatenate([d, [slow]])


def improve_plan(est, torque: float, x0, plan, orbit, *, amin: float, amax: float,
                 reg: float = 1e-3, max_iter: int = 4, tol: float = 1e-4, n_free: int = 8,
                 deadline: float = math.inf):
    """Gauss-Newton improvement of ``plan`` (commanded amplitudes, N m).

    Parameters
    ----------
    est : Estimate
    torque : float
        Commanded ``T``, N m.
    x0 : array_like, shape (4,)
        State at the current push start.
    plan : array_like, shape (n,)
        Amplitudes of the current and later pushes, N m.
    orbit : TargetOrbit
        Of the estimated bell at the estimated delivered ``T``.
    amin, amax : float
        Amplitude bounds, N m.
    reg : float
        Weight of the pull towards ``plan`` (amplitudes in units of ``amax``).
    max_iter : int
    tol : float
        Stop when the miss's max-norm is below this.
    n_free : int
        Only the plan's last ``n_free`` amplitudes move (the earlier ones are
        revised at later pushes anyway, and this bounds the decision time).
    deadline : float
        ``time.perf_counter()`` value after which no further iteration starts.

    Returns
    -------
    plan : ndarray
    miss : float
        Max-norm of the final miss vector (inf if the prediction failed).
    prediction : Prediction
    """
    a = np.clip(np.asarray(plan, float), amin, amax)
    a_ref = a.copy()
    pred = predict(est, torque, x0, a)
    if not pred.ok:
        return a, np.inf, pred
    target = min(orbit.candidates(pred.exit_side),
                 key=lambda c: float(np.max(np.abs(pred.exit_state - c))))
    r = miss_vector(pred.exit_state, pred.exit_side, orbit, target)
    for _ in range(max_iter):
        if np.max(np.abs(r)) < tol or time.perf_counter() > deadline:
            break
        x_tab = _predict_table(est, torque, x0, a, pred.boundaries, pred.exit_side)
        if x_tab is None:
            break
        r_tab = miss_vector(x_tab, pred.exit_side, orbit, target)
        free = np.arange(max(0, len(a) - n_free), len(a))
        J = np.zeros((len(r), len(a)))
        for j in free:
            h = _FD * amax * (1 if a[j] + _FD * amax <= amax else -1)
            ap = a.copy()
            ap[j] += h
            xe = _predict_table(est, torque, x0, ap, pred.boundaries, pred.exit_side)
            if xe is None:
                continue
            J[:, j] = (miss_vector(xe, pred.exit_side, orbit, target) - r_tab) / (h / amax)
        J = J[:, free]
        A = np.vstack([J, reg * np.eye(len(free))])
        b = np.concatenate([-r, -reg * (a - a_ref)[free] / amax])
        lo, hi = (amin - a[free]) / amax, (amax - a[free]) / amax
        step = np.zeros(len(a))
        step[free] = lsq_linear(A, b, bounds=(np.minimum(lo, 0), np.maximum(hi, 0))).x * amax
        improved = False
        for _ls in range(4):
            cand = np.clip(a + step, amin, amax)
            pc = predict(est, torque, x0, cand)
            if pc.ok and pc.exit_side == pred.exit_side:
                rc = miss_vector(pc.exit_state, pc.exit_side, orbit, target)
                if np.max(np.abs(rc)) < np.max(np.abs(r)):
                    a, r, pred, improved = cand, rc, pc, True
                    break
            step *= 0.5
        if not improved:
            break
    return a, float(np.max(np.abs(r))), pred
