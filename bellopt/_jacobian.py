"""Forward-difference Jacobians of residual functions with an absolute step.

scipy's ``diff_step`` is relative to ``|p|``; the fits here (the closed loop's
estimators, the identification) work on relative offsets from a prior that sit
near 0, where a relative step vanishes (a start at ``z = 1e-20`` froze a fit).
"""
from __future__ import annotations

import numpy as np

__all__ = ["FD_STEP", "forward_jacobian"]

#: Absolute finite-difference step of the offsets.
FD_STEP = 1e-6


def forward_jacobian(fun, p, r0, hi, *, jump: float | None = None) -> np.ndarray:
    """Forward differences of ``fun`` at ``p`` (where it is ``r0``), backward where the
    step :data:`FD_STEP` would cross the upper bound.

    Parameters
    ----------
    fun : callable
        ``fun(p) -> ndarray, shape (m,)``.
    p : ndarray, shape (n,)
    r0 : ndarray, shape (m,)
        ``fun(p)``.
    hi : ndarray, shape (n,)
        Upper bounds of ``p``.
    jump : float or None
        A residual that changes by more than this over one step jumps (a strike that
        changes partner): its derivative is taken as 0, not as a slope that swamps the
        column.

    Returns
    -------
    ndarray, shape (m, n)
    """
    J = np.empty((len(r0), len(p)))
    for i in range(len(p)):
        q = np.array(p, float)
        h = FD_STEP if q[i] + FD_STEP <= hi[i] else -FD_STEP
        q[i] += h
        d = fun(q) - r0
        if jump is not None:
            d[np.abs(d) > jump] = 0.0
        J[:, i] = d / h
    return J
