"""The cost of a bare DOP853 step on the bell's equations, as the yardstick of the kernel.

A compiled loop of nothing but adaptive DOP853 steps (12 evaluations of the
generated free-flight right-hand side, scipy's error norm and step control)
from a swinging state, without events, guards, logging or dense output. It
uses the coefficients and generated equations of the package but none of the
kernel's code, so it measures the same yardstick for any version of the kernel.
The kernel's cost per step divided by this one is its overhead factor.
"""
from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from bellopt import heart_of_lodz
from bellopt.sim import _generated as G
from bellopt.sim._dop853 import _B, _E3, _E5, _NZ_IDX, _NZ_PTR, _NZ_VAL


@njit(cache=False)
def _bare_run(x, p, u, h, n, rtol, atol):
    K = np.empty((13, 4))
    xs = np.empty(4)
    xn = np.empty(4)
    d = G.free_rhs_off(x, p, u)
    for j in range(4):
        K[0, j] = d[j]
    tries = 0
    for _ in range(n):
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
                xs[0] = x[0] + h * a0
                xs[1] = x[1] + h * a1
                xs[2] = x[2] + h * a2
                xs[3] = x[3] + h * a3
                d = G.free_rhs_off(xs, p, u)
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
            xn[0] = x[0] + h * b0
            xn[1] = x[1] + h * b1
            xn[2] = x[2] + h * b2
            xn[3] = x[3] + h * b3
            d = G.free_rhs_off(xn, p, u)
            for j in range(4):
                K[12, j] = d[j]
            e5 = 0.0
            e3 = 0.0
            for j in range(4):
                sc = atol + rtol * max(abs(x[j]), abs(xn[j]))
                a5 = 0.0
                a3 = 0.0
                for m in range(13):
                    a5 += _E5[m] * K[m, j]
                    a3 += _E3[m] * K[m, j]
                e5 += (a5 / sc) ** 2
                e3 += (a3 / sc) ** 2
            err = 0.0 if e5 == 0.0 else h * e5 / math.sqrt((e5 + 0.01 * e3) * 4.0)
            fac = 10.0 if err == 0.0 else min(10.0, max(0.2, 0.9 * err ** (-1.0 / 8.0)))
            if err < 1.0:
                for j in range(4):
                    x[j] = xn[j]
                    K[0, j] = K[12, j]
                h = min(h * fac, 0.1)
                break
            h *= fac
    return tries


def bare_step_seconds(n: int = 20000, repeat: int = 5, rtol: float = 1e-10,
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
    x0 = np.array([0.8, 0.5, 0.3, -1.0])
    _bare_run(x0.copy(), p, 0.0, 1e-3, 10, rtol, atol)  # compile
    best = math.inf
    for _ in range(repeat):
        x = x0.copy()
        t0 = time.perf_counter()
        tries = _bare_run(x, p, 0.0, 1e-3, n, rtol, atol)
        best = min(best, (time.perf_counter() - t0) / tries)
    return best
