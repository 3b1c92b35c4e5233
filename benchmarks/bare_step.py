"""The cost of a bare DOP853 step on the bell's equations, as the yardstick of the kernel.

A compiled loop of nothing but adaptive DOP853 steps (12 evaluations of the
generated right-hand side with the motor off, scipy's error norm and step
control) from a swinging state, without events, guards, logging or dense
output. It uses the coefficients and generated equations of the package but
none of the kernel's code (but for the step control's factor, ``_step_factor``), and
the same means of speed as the kernel (stage states and parameters as tuples, no
reference counting, fused multiply-adds), so it is the fastest
step these equations allow; the kernel's cost per step divided by this one is
its overhead factor. Batches of ``BATCH`` steps restart from the swinging state,
so that the angles stay at a ringing bell's amplitudes (a bell decaying to rest
would make the sines cheaper than in any run).
"""
from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from bellopt import heart_of_lodz
from bellopt.sim import _generated as G
from bellopt.sim._dop853 import _B, _E3, _E5, _NZ_IDX, _NZ_PTR, _NZ_VAL
from bellopt.sim._integrator import _step_factor
from bellopt.sim._jit import FASTMATH

#: Steps per batch from the swinging start (about 40 s of swing).
BATCH = 500


@njit(cache=False, _nrt=False, fastmath=FASTMATH)
def _bare_run(x, pa, u, h, n, rtol, atol, K):
    p = G.params_tuple(pa)
    tries = 0
    for k in range(n):
        if k % BATCH == 0:
            X = (x[0], x[1], x[2], x[3])
            d = G.free_rhs_off(X, p, u)
            for j in range(4):
                K[0, j] = d[j]
        while True:
            tries += 1
            for i in range(1, 12):
                a0 = 0.0
                a1 = 0.0
                a2 = 0.0
                a3 = 0.0
                for q in range(_NZ_PTR[i], _NZ_PTR[i + 1]):
                    m = _NZ_IDX[q]
                    a = _NZ_VAL[q]
                    a0 += a * K[m, 0]
                    a1 += a * K[m, 1]
                    a2 += a * K[m, 2]
                    a3 += a * K[m, 3]
                d = G.free_rhs_off((X[0] + h * a0, X[1] + h * a1, X[2] + h * a2, X[3] + h * a3), p, u)
                K[i, 0] = d[0]
                K[i, 1] = d[1]
                K[i, 2] = d[2]
                K[i, 3] = d[3]
            b0 = 0.0
            b1 = 0.0
            b2 = 0.0
            b3 = 0.0
            for m in range(12):
                b = _B[m]
                b0 += b * K[m, 0]
                b1 += b * K[m, 1]
                b2 += b * K[m, 2]
                b3 += b * K[m, 3]
            xn = (X[0] + h * b0, X[1] + h * b1, X[2] + h * b2, X[3] + h * b3)
            d = G.free_rhs_off(xn, p, u)
            for j in range(4):
                K[12, j] = d[j]
            e5 = 0.0
            e3 = 0.0
            for j in range(4):
                sc = atol + rtol * max(abs(X[j]), abs(xn[j]))
                a5 = 0.0
                a3 = 0.0
                for m in range(13):
                    a5 += _E5[m] * K[m, j]
                    a3 += _E3[m] * K[m, j]
                e5 += (a5 / sc) ** 2
                e3 += (a3 / sc) ** 2
            # The norm is a / sqrt(d); the factor 0.9 norm ** (-1/8) as the kernel computes it.
            a = h * e5
            d = (e5 + 0.01 * e3) * 4.0
            fac = 10.0 if a == 0.0 else min(10.0, max(0.2, _step_factor(a, d)))
            if a == 0.0 or a * a < d:
                X = xn
                for j in range(4):
                    K[0, j] = K[12, j]
                h = min(h * fac, 0.1)
                break
            h *= fac
    return tries


def bare_step_seconds(n: int = 20000, repeat: int = 15, rtol: float = 1e-10,
                      atol: float = 1e-12) -> float:
    """Best-of-``repeat`` wall time of one bare DOP853 step (s), over ``n`` accepted steps.

    Parameters
    ----------
    n : int
        Accepted steps per timing.
    repeat : int
        Timings; the fastest counts (the machine is shared).
    rtol, atol : float
        Tolerances of the step control.
    """
    p = heart_of_lodz().vector(0.0)
    x0 = np.array([1.2, 0.9, 0.0, -1.0])  # near the reference bell's turning point
    K = np.empty((13, 4))
    _bare_run(x0.copy(), p, 0.0, 1e-3, 10, rtol, atol, K)  # compile
    best = math.inf
    for _ in range(repeat):
        x = x0.copy()
        t0 = time.perf_counter()
        tries = _bare_run(x, p, 0.0, 1e-3, n, rtol, atol, K)
        best = min(best, (time.perf_counter() - t0) / tries)
    return best
