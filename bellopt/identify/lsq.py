"""The least squares of :func:`~bellopt.identify.identify` and its profile-likelihood intervals.

The residuals are in noise units (each group over its estimated noise level),
so ``2 cost`` is a chi-square and the 95 % interval of one parameter is where
its *profile* (the cost with that parameter fixed and every other unknown,
nuisances included, fitted again) rises by ``chi2_1(0.95) / 2 = 1.92`` above
the minimum. The linearised interval (estimate +- 1.96 standard errors from
``(J^T J)^-1``) is the same thing for a model linear in its parameters. A
swing is not: along the poorly determined combinations (the bell's bearing
damping against the clapper's, the restitution against both) the cost can be
flatter, or steeper, away from the minimum than its curvature there says, and
the profile follows the cost itself. On the identification benchmark's 2700
intervals the two kinds hold the truth equally often (see the identification
guide), so the linearised one is the default.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares

from .._jacobian import forward_jacobian

__all__ = ["PROFILE_RISE", "covariance", "least_squares_fit", "profile_interval"]

#: Rise of the cost (half the chi-square) at the ends of a 95 % profile interval:
#: ``scipy.stats.chi2.ppf(0.95, 1) / 2``.
PROFILE_RISE = 1.920729410347062
_Z95 = math.sqrt(2 * PROFILE_RISE)  # 1.959964: the normal quantile of the same level
_JUMP = 1.0         # noise units: a residual change this large over one FD step is a jump


def covariance(J):
    """``(J^T J)^-1`` (pseudo-inverse), or ``inf`` where it cannot be formed.

    Parameters
    ----------
    J : ndarray, shape (n_residuals, n_unknowns)
        Jacobian of the residuals in noise units.

    Returns
    -------
    ndarray, shape (n_unknowns, n_unknowns)
    """
    JtJ = J.T @ J
    try:
        return np.linalg.pinv(JtJ, rcond=1e-14)
    except np.linalg.LinAlgError:
        return np.full(JtJ.shape, np.inf)


def least_squares_fit(residual, theta, bounds, *, nfev: int, fixed: tuple | None = None):
    """Bounded least squares of ``residual(theta)`` with a jump-aware Jacobian.

    Parameters
    ----------
    residual : callable
        ``residual(theta) -> ndarray`` of all the unknowns (noise units).
    theta : ndarray, shape (n,)
        Start.
    bounds : (ndarray, ndarray)
        Lower and upper bounds of every unknown, shape (n,) each.
    nfev : int
        Most residual evaluations.
    fixed : (int, float) or None
        Index of an unknown held at a value (the profile); the others are fitted.

    Returns
    -------
    scipy.optimize.OptimizeResult
        With ``x`` of *all* unknowns (the fixed one included) and ``jac`` of the
        fitted ones.
    """
    lo, hi = (np.asarray(b, float) for b in bounds)
    theta = np.array(theta, float)
    free = np.arange(len(theta))
    if fixed is not None:
        i, v = fixed
        theta[i] = v
        free = free[free != i]
    lo_f, hi_f = lo[free], hi[free]
    last = {}

    def full(th):
        q = theta.copy()
        q[free] = th
        return q

    def fun(th):
        r = residual(full(th))
        last["x"], last["r"] = np.array(th), r
        return r

    def jac(th):
        r0 = last["r"] if "x" in last and np.array_equal(last["x"], th) else fun(th)
        # A strike that changes partner (or audibility) within the step jumps by up to
        # the cap; a smooth change is ~1e-4 noise units here. Jumps are not slopes: as
        # slopes they swamped the column (the fit froze, its error bar shrank to 1e-8).
        return forward_jacobian(lambda q: residual(full(q)), th, r0, hi_f, jump=_JUMP)

    r = least_squares(fun, np.clip(theta[free], lo_f, hi_f), jac=jac, bounds=(lo_f, hi_f),
                      method="trf", x_scale="jac", max_nfev=nfev, xtol=1e-10, ftol=1e-10,
                      gtol=1e-10)
    r.x = full(r.x)
    return r


def profile_interval(residual, theta, bounds, i: int, se: float, cost0: float, *,
                     nfev: int = 30, steps: int = 3, tol: float = 0.05):
    """The 95 % profile-likelihood interval of unknown ``i``.

    Each end is found by a few secant steps on the signed root
    ``r(x) = sqrt(2 (profile(x) - cost0))``, which is linear in ``x`` for a model
    linear in its parameters (then the first step, at the linearised end, is exact).

    Parameters
    ----------
    residual : callable
        ``residual(theta) -> ndarray`` (noise units).
    theta : ndarray, shape (n,)
        The fit's unknowns.
    bounds : (ndarray, ndarray)
        Bounds of every unknown.
    i : int
        The unknown profiled.
    se : float
        Its linearised standard error (first step: ``theta[i] +- 1.96 se``).
    cost0 : float
        The cost at the fit, ``sum(residual**2) / 2``.
    nfev : int
        Residual evaluations per profile point.
    steps : int
        Most secant steps per end.
    tol : float
        Accepted error of ``r`` against 1.96.

    Returns
    -------
    low, high : float
        The interval's ends, in the unknown's own (offset) units; a bound of the
        unknown where the profile does not rise enough before it.
    n_fits : int
        Profile points fitted.
    """
    lo, hi = (np.asarray(b, float) for b in bounds)
    (low, n_low), (high, n_high) = (
        _profile_end(residual, theta, bounds, i, side * _Z95 * se, cost0, lo[i] if side < 0
                     else hi[i], nfev=nfev, steps=steps, tol=tol) for side in (-1.0, 1.0))
    return low, high, n_low + n_high


def _profile_end(residual, theta, bounds, i, d, cost0, limit, *, nfev, steps, tol):
    """One end of :func:`profile_interval`, first tried at ``theta[i] + d``: ``(x, fits)``."""
    lo, hi = bounds[0][i], bounds[1][i]
    x_hat = float(theta[i])
    warm = np.array(theta, float)
    for n in range(1, steps + 1):
        x = float(np.clip(x_hat + d, lo, hi))
        r = least_squares_fit(residual, warm, bounds, nfev=nfev, fixed=(i, x))
        rise = float(r.cost) - cost0
        root = math.sqrt(2 * rise) if rise > 0 else 0.0
        if abs(root - _Z95) <= tol:
            return x, n
        if root <= 0.0:  # flat (or lower: the fit was not quite at its minimum)
            if x == limit:
                return x, n
            d *= 2.0
            continue
        warm = r.x
        d_new = (x - x_hat) * _Z95 / root
        if x == limit and abs(d_new) >= abs(x - x_hat):
            return x, n  # the profile has not risen to the level inside the bounds
        d = d_new
    return float(np.clip(x_hat + d, lo, hi)), steps


def bootstrap_spread(residuals, theta, bounds, *, nfev: int = 60):
    """Standard deviation of the refitted unknowns over synthetic recordings.

    A parametric bootstrap: each recording is simulated from the fitted model
    with the fit's own noise levels, and refitted from the fit (``theta``).
    Unlike ``(J^T J)^-1`` it sees how the estimate moves with the noise beyond
    the minimum's curvature: where impacts (strikes that change partner, a
    clapper that sticks or not) make the cost rougher than a quadratic bowl.

    Parameters
    ----------
    residuals : iterable of callable
        One ``residual(theta) -> ndarray`` (noise units) per synthetic recording.
    theta : ndarray, shape (n,)
        The fit's unknowns (each refit's start).
    bounds : (ndarray, ndarray)
        Bounds of every unknown.
    nfev : int
        Residual evaluations per refit.

    Returns
    -------
    sd : ndarray, shape (n,)
        Standard deviation of each unknown over the refits (``ddof = 1``).
    n_draws : int
        Refits made.
    """
    draws = [least_squares_fit(res, theta, bounds, nfev=nfev).x for res in residuals]
    return np.std(np.array(draws), axis=0, ddof=1), len(draws)
