"""DOP853 on the bell's four states, compiled (numba): steps, error control, dense output.

Private part of the kernel (:mod:`bellopt.sim._kernel` drives it). The error
control is scipy's (``scipy.integrate._ivp.rk``): the 5th/3rd-order blended
estimate, safety 0.9, factors in [0.2, 10], no growth right after a rejection
(the factor ``err ** (-1/8)`` is computed to 1e-5, :func:`_step_factor`).
The right-hand side of each phase comes from :mod:`bellopt.sim._generated`.

Shapes: ``x`` (4,), ``K`` (16, 4) stage derivatives (rows 0..11 the stages,
12 the derivative at the step end, 13..15 the dense-output stages), ``F``
(7, 4) coefficients of the 7th-order interpolant. ``c`` holds the motor
amplitude's quadratic piece, ``gate`` the motor's sign times on/off.
"""

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from . import _generated as G
from ._dop853 import _A_EXTRA, _AX_IDX, _B, _C, _C_EXTRA, _D, _D_IDX, _E3, _E5, _NZ_IDX, _NZ_PTR, _NZ_VAL
from ._jit import FASTMATH

#: Value of a guard that is not watched (never crosses zero).
INACTIVE = 1.0
# Step-size control.
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
# Stages that enter the error estimate (the others have zero weight in both estimators).
_E_IDX = np.flatnonzero((_E5 != 0.0) | (_E3 != 0.0)).astype(np.int64)


@njit(cache=True, inline='always')
def amp(t, c):
    """Motor amplitude ``c0 + c1 t + c2 t^2`` at ``t`` (N m)."""
    return c[0] + t * (c[1] + t * c[2])


@njit(cache=True, inline='always')
def _free(x, p, u):
    """Free-flight rate at ``x``; outside the motor zone (``u = 0``) the body without the motor."""
    return G.free_rhs(x, p, u) if u != 0.0 else G.free_rhs_off(x, p, u)


@njit(cache=True, inline='always')
def _stuck(x, p, u, sigma):
    """Stuck-phase rate and contact torque at ``x`` (motor-off body when ``u = 0``)."""
    return G.stuck_rhs(x, p, u, float(sigma)) if u != 0.0 else G.stuck_rhs_off(x, p, u, float(sigma))


@njit(cache=True, _nrt=False)
def rhs(x, p, u, mode, sigma, out):
    """Write the state's rate into ``out``; return the contact torque (stuck) or INACTIVE.

    The contact torque is the release guard; taking it from the same
    evaluation saves a second call of the stuck right-hand side. Not inlined: its four
    bodies (free or stuck, motor on or off) would be compiled again at every call site.
    """
    if mode == 0:
        d = _free(x, p, u)
        out[0] = d[0]
        out[1] = d[1]
        out[2] = d[2]
        out[3] = d[3]
        return INACTIVE
    r = _stuck(x, p, u, sigma)
    out[0] = r[0]
    out[1] = r[1]
    out[2] = r[2]
    out[3] = r[3]
    return r[4]


@njit(cache=True, _nrt=False, fastmath=FASTMATH)
def step(t, x, h, p, c, gate, mode, sigma, K, xnew):
    """One DOP853 step of length ``h`` from ``(t, x)`` into ``xnew``; ``K[0]`` holds f(t, x).

    Fills the stages ``K[1..11]``. ``p`` is best a tuple (:func:`params_tuple`):
    the stage states are tuples too, so that the compiler keeps them in registers
    (arrays there cost a reference count per stage and a trip through memory).
    """
    x0, x1, x2, x3 = x[0], x[1], x[2], x[3]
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
        y = (x0 + h * a0, x1 + h * a1, x2 + h * a2, x3 + h * a3)
        u = amp(t + _C[i] * h, c) * gate
        if mode == 0:
            d = _free(y, p, u)
            K[i, 0] = d[0]
            K[i, 1] = d[1]
            K[i, 2] = d[2]
            K[i, 3] = d[3]
        else:
            e = _stuck(y, p, u, sigma)
            K[i, 0] = e[0]
            K[i, 1] = e[1]
            K[i, 2] = e[2]
            K[i, 3] = e[3]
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
    xnew[0] = x0 + h * b0
    xnew[1] = x1 + h * b1
    xnew[2] = x2 + h * b2
    xnew[3] = x3 + h * b3


@njit(cache=True, inline='always')
def error_parts(K, h, x, xnew, rtol, atol):
    """scipy's DOP853 error norm of the step as ``(a, d)``: the norm is ``a / sqrt(d)``
    (accept when ``a * a < d``), ``a = 0`` when it is zero."""
    e5 = 0.0
    e3 = 0.0
    for j in range(4):
        sc = atol + rtol * max(abs(x[j]), abs(xnew[j]))
        a5 = 0.0
        a3 = 0.0
        for q in range(_E_IDX.shape[0]):
            m = _E_IDX[q]
            a5 += _E5[m] * K[m, j]
            a3 += _E3[m] * K[m, j]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    return abs(h) * e5, (e5 + 0.01 * e3) * 4.0


@intrinsic
def _bits(typingctx, v):
    """The IEEE bits of a float64, as an int64."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return types.int64(types.float64), codegen


@intrinsic
def _from_bits(typingctx, b):
    """The float64 whose IEEE bits are ``b`` (int64)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return types.float64(types.int64), codegen


_ONE_BITS = 1023 << 52
_MANTISSA = (1 << 52) - 1
#: 2 ** (-r / 16), r = 0..15.
_POW2_16 = 2.0 ** (-np.arange(16) / 16.0)
#: m ** (-1/16) on [1, 2] as a quartic in m - 1 (Chebyshev fit, within 1e-5).
_R16 = (0.9999901463414388, -0.062181377196378784, 0.03069585026753356,
        -0.014644820234700002, 0.0037506469496263045)


@njit(cache=True, inline='always')
def _step_factor(a, d):
    """The controller's factor ``0.9 err ** (-1/8)`` for the norm ``err = a / sqrt(d)``, to 1e-5.

    ``err ** (-1/8) = q ** (-1/16)``, ``q = a * a / d = m 2^k`` (``m`` in [1, 2)): a
    quartic in ``m`` and a table of ``2 ** (-r / 16)``. On the path from one step to the
    next this is one division and a few multiplications where ``err ** (1/8)`` by square
    roots took a square root, a division, three more square roots and a division.
    A factor off by 1e-5 changes the next step's size by that much, which moves the
    solution far less than its error (the local errors go as ``h ** 9``). Returns 0 for
    an infinite or NaN norm (as ``0.9 / inf``: the smallest factor).
    """
    q = a * a / d
    if not q < 1e300:
        return 0.0
    q = max(q, 1e-20)  # err 1e-10: the factor is capped at 10 below that anyway
    b = _bits(q)
    k = (b >> 52) - 1023
    t = _from_bits((b & _MANTISSA) | _ONE_BITS) - 1.0
    r = _R16[0] + t * (_R16[1] + t * (_R16[2] + t * (_R16[3] + t * _R16[4])))
    return _SAFETY * r * _POW2_16[k & 15] * _from_bits((1023 - (k >> 4)) << 52)


@njit(cache=True, inline='always')
def accepted_step(t, x, hh, p, c, gate, mode, sigma, rtol, atol, K, xnew, counters):
    """Try steps from ``hh`` down until one passes the error test.

    Returns ``(hh, h_next, rejected, lam)``: the accepted length, the
    controller's next size, whether any try was rejected, and the release
    guard at the step end (INACTIVE in free flight); ``K[12]`` is f at the
    end. ``hh = 0`` if the size fell below the round-off limit.
    ``counters[1]`` counts rejections.
    """
    rejected = False
    while True:
        if hh < 1e-14 * max(1.0, abs(t)):
            return 0.0, 0.0, rejected, INACTIVE
        step(t, x, hh, p, c, gate, mode, sigma, K, xnew)
        lam = rhs(xnew, p, amp(t + hh, c) * gate, mode, sigma, K[12])
        a, d = error_parts(K, hh, x, xnew, rtol, atol)
        if a == 0.0 or a * a < d:
            fac = _MAX_FACTOR if a == 0.0 else min(_MAX_FACTOR, _step_factor(a, d))
            if rejected:
                fac = min(1.0, fac)
            return hh, hh * fac, rejected, lam
        counters[1] += 1
        hh *= max(_MIN_FACTOR, _step_factor(a, d))
        rejected = True


@njit(cache=True, _nrt=False, fastmath=FASTMATH)
def dense_prepare(t, x, xnew, h, p, c, gate, mode, sigma, K, F):
    """Coefficients ``F`` (7, 4) of DOP853's 7th-order interpolant over the step.

    ``K[0..12]`` must hold the step's stages and f at its end; fills K[13..15].
    As in :func:`step`, the four components are summed side by side, the extra
    stages' states are tuples and their right-hand sides are inlined (compiled with
    the step's flags: this function calls no other compiled one, see
    :mod:`bellopt.sim._jit`).
    """
    x0, x1, x2, x3 = x[0], x[1], x[2], x[3]
    for s in range(3):
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        a3 = 0.0
        for q in range(_AX_IDX.shape[1]):
            m = _AX_IDX[s, q]
            a = _A_EXTRA[s, m]
            a0 += a * K[m, 0]
            a1 += a * K[m, 1]
            a2 += a * K[m, 2]
            a3 += a * K[m, 3]
        y = (x0 + h * a0, x1 + h * a1, x2 + h * a2, x3 + h * a3)
        u = amp(t + _C_EXTRA[s] * h, c) * gate
        if mode == 0:
            d = _free(y, p, u)
            K[13 + s, 0] = d[0]
            K[13 + s, 1] = d[1]
            K[13 + s, 2] = d[2]
            K[13 + s, 3] = d[3]
        else:
            e = _stuck(y, p, u, sigma)
            K[13 + s, 0] = e[0]
            K[13 + s, 1] = e[1]
            K[13 + s, 2] = e[2]
            K[13 + s, 3] = e[3]
    for j in range(4):
        dy = xnew[j] - x[j]
        F[0, j] = dy
        F[1, j] = h * K[0, j] - dy
        F[2, j] = 2.0 * dy - h * (K[12, j] + K[0, j])
    for r in range(4):
        b0 = 0.0
        b1 = 0.0
        b2 = 0.0
        b3 = 0.0
        for q in range(_D_IDX.shape[0]):
            m = _D_IDX[q]
            d = _D[r, m]
            b0 += d * K[m, 0]
            b1 += d * K[m, 1]
            b2 += d * K[m, 2]
            b3 += d * K[m, 3]
        F[3 + r, 0] = h * b0
        F[3 + r, 1] = h * b1
        F[3 + r, 2] = h * b2
        F[3 + r, 3] = h * b3


@njit(cache=True, inline='always')
def dense_component_d(F, x, s, j):
    """Component ``j`` of the interpolated state at fraction ``s`` and its derivative in ``s``
    (the value is that component of :func:`dense_eval`, bit for bit)."""
    y = 0.0
    dy = 0.0
    for i in range(7):
        y += F[6 - i, j]
        if i % 2 == 0:
            dy = dy * s + y
            y *= s
        else:
            dy = dy * (1.0 - s) - y
            y *= 1.0 - s
    return x[j] + y, dy


@njit(cache=True, inline='always')
def dense_eval(F, x, s, out):
    """Interpolated state at fraction ``s`` of the step."""
    for j in range(4):
        y = 0.0
        for i in range(7):
            y += F[6 - i, j]
            y *= s if i % 2 == 0 else (1.0 - s)
        out[j] = x[j] + y
