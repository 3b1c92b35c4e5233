"""Learning the bell from its zone switch alone: the times the motor zone opens and closes.

A drive without an encoder still has the switch that turns its motor on and
off at the edges of the motor zone. Its openings and closings carry the
bell's speed through the zone (the crossing time) and its swing's period (the
time between passes), and an impact or a stick of the clapper moves every
later one. The fit runs the estimated bell from rest on the commanded time
table (the generated kernel of the CasADi model, as the encoder's estimator)
and sets each measured switch time against the model's nearest one of the
same edge kind, over the switch's noise level and capped at ``max_impact_shift``,
with the prior ``z`` as the encoder's estimator has it. There is no moving
window: nothing measures the bell's state, so every fit starts from rest.
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
from scipy.optimize import least_squares

from .._jacobian import forward_jacobian
from ..params import ParameterError
from ..sim.events import EVENT_CODE
from .estimator import (
    MIN_SIGMA_SWITCH,
    Estimate,
    EstimatorSettings,
    _information,
    _OutOfTime,
    apply_estimate,
    model_run,
    nearest_offset,
)

__all__ = ["SWITCH_KINDS", "estimate_from_switch", "switch_sigma", "switch_times"]

#: The events a zone switch sees: the bell entering and leaving the motor zone.
SWITCH_KINDS = ("zone_enter", "zone_exit")
_BAD = 1e3


def switch_times(events) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and kinds (0 opening, 1 closing) of the switch events in ``events``.

    Parameters
    ----------
    events : EventLog

    Returns
    -------
    (ndarray, ndarray), shape (n,) each
    """
    ev = events.select(*SWITCH_KINDS)
    return np.asarray(ev.t, float), (np.asarray(ev.kind) == EVENT_CODE["zone_exit"]).astype(int)


def switch_sigma(settings: EstimatorSettings) -> float:
    """The switch times' noise level in the fit, s.

    Parameters
    ----------
    settings : EstimatorSettings
        Its ``sigma_switch``, or when that is 0 its ``switch_noise`` (at least
        :data:`~bellopt.control.estimator.MIN_SIGMA_SWITCH`).

    Returns
    -------
    float
    """
    return settings.sigma_switch or max(settings.switch_noise, MIN_SIGMA_SWITCH)


def _residual(z, bell, lr, torque, settings, rows, t, kind):
    n_out = len(t) + len(z)
    try:
        e = apply_estimate(bell, lr, settings, z)
        e.bell.check_lr(e.lr)
    except ParameterError:
        return np.full(n_out, _BAD)
    run = model_run(e, torque, rows, float(t[-1]) + settings.max_impact_shift)
    if run.status != "ok":
        return np.full(n_out, _BAD)
    mt, mk = switch_times(run.events)
    cap = settings.max_impact_shift
    d = np.full(len(t), cap)
    for k in (0, 1):
        own = mt[mk == k]
        if len(own):
            d[kind == k] = nearest_offset(own, t[kind == k])
    return np.r_[np.clip(d, -cap, cap) / switch_sigma(settings), z]


def estimate_from_switch(bell, *, lr: float, torque: float, settings: EstimatorSettings, rows,
                         switch_t, switch_kind, z0=None, restart: bool = True,
                         deadline: float = math.inf) -> Estimate:
    """Fit the bell to the zone switch's times seen so far.

    Parameters
    ----------
    bell : Bell
        Nominal bell.
    lr : float
        Nominal yoke offset, m.
    torque : float
        Commanded ``T``, N m (the amplitude outside the rows).
    settings : EstimatorSettings
        Its ``parameters``, ``prior``, ``bound``, ``sigma_switch`` (or ``switch_noise``),
        ``max_nfev``, ``max_nfev_warm``, ``restart_cost``, ``min_switch_events`` and
        ``max_impact_shift`` (cap of a time's residual) are used.
    rows : list of (float, float, float)
        Commanded time table so far, s, s, N m.
    switch_t : ndarray, shape (n,)
        Measured switch times, s, sorted.
    switch_kind : ndarray of int, shape (n,)
        0 for the bell entering the zone, 1 for leaving it.
    z0 : array_like, optional
        Warm start (default: nominal).
    restart : bool
        Redo a warm-started fit ending above ``restart_cost`` from nominal.
    deadline : float
        ``time.perf_counter()`` value at which the fit stops with the best point so far.

    Returns
    -------
    Estimate
        ``cost`` half the sum of squared residuals, ``n_samples`` the switch events fitted.
    """
    npar = len(settings.parameters)
    z0 = np.zeros(npar) if z0 is None else np.clip(np.asarray(z0, float), -settings.bound,
                                                   settings.bound)
    t, kind = np.asarray(switch_t, float), np.asarray(switch_kind, int)
    if len(t) < settings.min_switch_events:
        return apply_estimate(bell, lr, settings, z0)
    args = (bell, lr, torque, settings, rows, t, kind)
    lo, hi = np.full(npar, -settings.bound), np.full(npar, settings.bound)
    best = {"cost": math.inf, "z": z0, "info": None, "late": False, "run_cost": math.inf}
    last = [None, None]  # the last point evaluated and its residuals

    def fun(z):
        if time.perf_counter() > deadline:
            best["late"] = True
            raise _OutOfTime
        r = _residual(z, *args)
        cost = 0.5 * float(r @ r)
        if cost < best["cost"]:
            best.update(cost=cost, z=np.array(z, float))
        last[:] = [np.array(z, float), r]
        return r

    def jac(z):
        # least_squares asks for the Jacobian where it has just evaluated the residuals
        r0 = last[1] if last[0] is not None and np.array_equal(last[0], z) else fun(z)
        return forward_jacobian(fun, z, r0, hi)

    warm = bool(np.any(z0 != 0))
    starts = [(z0, settings.max_nfev_warm if warm else settings.max_nfev)]
    if warm and restart:
        starts.append((np.zeros(npar), settings.max_nfev))
    for start, nfev in starts:
        if best["cost"] <= settings.restart_cost or best["late"]:
            break
        try:
            r = least_squares(fun, start, jac=jac, method="trf", bounds=(lo, hi), max_nfev=nfev,
                              x_scale="jac", xtol=1e-10, ftol=1e-10)
            # the Jacobian at the end of the best completed run (the best point evaluated
            # may be one of its finite-difference steps, a hair lower)
            if r.cost < best["run_cost"]:
                best.update(info=_information(r.jac, npar), run_cost=float(r.cost))
        except _OutOfTime:
            pass
    e = apply_estimate(bell, lr, settings, best["z"])
    return replace(e, cost=float(best["cost"]), n_samples=len(t), out_of_time=best["late"],
                   info=best["info"])
