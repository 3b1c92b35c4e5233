"""Sine and cosine for the compiled kernel, inlined (numba).

A DOP853 step of the bell evaluates the right-hand side 12 times and each
evaluation needs the sine and cosine of a few angles; through the C library
these calls are about 95 % of a bare step. Here they are the classic fdlibm
algorithms (Sun Microsystems' freely distributable libm, as in FreeBSD's
``k_sin.c``, ``k_cos.c`` and the medium case of ``e_rem_pio2.c``): reduction by
``pi/2`` in three parts (Cody and Waite) and minimax polynomials on
``[-pi/4, pi/4]``. Errors stay below one unit in the last place, like the C
library, but being plain arithmetic they inline into the step, share the
reduction between the sine and cosine of one angle and leave the compiler
free to schedule them.

Arguments beyond ``REDUCE_LIMIT`` in magnitude (never reached by a bell's
angles) go to the C library.
"""
import math

from numba import njit

__all__ = ["sincos", "sin", "cos", "REDUCE_LIMIT"]

#: Largest |x| reduced here (2^19 pi/2, fdlibm's medium range); beyond it the C library.
REDUCE_LIMIT = 823549.6653973004

_INVPIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e+00   # first 33 bits of pi/2
_PIO2_1T = 6.07710050650619224932e-11  # pi/2 - _PIO2_1
_PIO2_2 = 6.07710050630396597660e-11   # second 33 bits
_PIO2_2T = 2.02226624879595063154e-21  # pi/2 - (_PIO2_1 + _PIO2_2)
_PIO2_3 = 2.02226624871116645580e-21   # third 33 bits
_PIO2_3T = 8.47842766036889956997e-32  # pi/2 - (_PIO2_1 + _PIO2_2 + _PIO2_3)

_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10

_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


@njit(cache=True, inline='always')
def _ksin(x, y):
    """sin(x + y) for |x + y| <= pi/4, ``y`` the tail of the reduced argument."""
    z = x * x
    v = z * x
    r = _S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))
    return x - ((z * (0.5 * y - v * r) - y) - v * _S1)


@njit(cache=True, inline='always')
def _kcos(x, y):
    """cos(x + y) for |x + y| <= pi/4."""
    z = x * x
    w = z * z
    r = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


@njit(cache=True, inline='always')
def _reduce(x):
    """``(n, y0, y1)`` with ``x = n pi/2 + y0 + y1``, ``|y0 + y1| <= pi/4`` (about)."""
    fn = float(round(x * _INVPIO2))
    r = x - fn * _PIO2_1
    w = fn * _PIO2_1T
    y0 = r - w
    # A second and third round only when the first lost too many bits (x near a multiple of pi/2).
    if abs(y0) < 1.52587890625e-05 * abs(x):  # lost more than 16 bits
        t = r
        w = fn * _PIO2_2
        r = t - w
        w = fn * _PIO2_2T - ((t - r) - w)
        y0 = r - w
        if abs(y0) < 1.7763568394002505e-15 * abs(x):  # more than 49
            t = r
            w = fn * _PIO2_3
            r = t - w
            w = fn * _PIO2_3T - ((t - r) - w)
            y0 = r - w
    y1 = (r - y0) - w
    return int(fn) & 3, y0, y1


@njit(cache=True, inline='always')
def sincos(x):
    """``(sin x, cos x)`` sharing one argument reduction."""
    if abs(x) <= 0.7853981633974483:
        return _ksin(x, 0.0), _kcos(x, 0.0)
    if not abs(x) <= REDUCE_LIMIT:
        return math.sin(x), math.cos(x)
    n, y0, y1 = _reduce(x)
    s = _ksin(y0, y1)
    c = _kcos(y0, y1)
    if n == 0:
        return s, c
    if n == 1:
        return c, -s
    if n == 2:
        return -s, -c
    return -c, s


@njit(cache=True, inline='always')
def sin(x):
    """sin x."""
    return sincos(x)[0]


@njit(cache=True, inline='always')
def cos(x):
    """cos x."""
    return sincos(x)[1]
