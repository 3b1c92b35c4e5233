"""The kernel's inlined sine and cosine against extended-precision references."""
import math

import numpy as np
import pytest
from numba import njit

from bellopt.sim._jit import FASTMATH
from bellopt.sim._trig import REDUCE_LIMIT, sincos


def _many_py(xs, s, c):
    for i in range(xs.size):
        s[i], c[i] = sincos(xs[i])


_many = njit(cache=False)(_many_py)
#: As compiled into the kernel: its functions let multiply-adds fuse (bellopt/sim/_jit.py).
_many_fused = njit(cache=False, fastmath=FASTMATH)(_many_py)


def _ulp_error(got, want):
    return np.abs(got.astype(np.longdouble) - want) / np.spacing(np.abs(want.astype(float)))


@pytest.mark.parametrize("fused", [False, True])
@pytest.mark.parametrize("scale", [0.7, 3.2, 40.0, 1e4, REDUCE_LIMIT])
def test_sincos_within_one_ulp(scale, fused):
    if np.finfo(np.longdouble).nmant < 60:
        pytest.skip("no extended precision on this platform")
    rng = np.random.default_rng(7)
    xs = np.concatenate([rng.uniform(-scale, scale, 20000),
                         [k * math.pi / 2 for k in range(-8, 9)],  # near the reduction's edges
                         np.nextafter(math.pi / 4, [0.0, 4.0]), [0.0, -0.0, 1e-300]])
    s, c = np.empty_like(xs), np.empty_like(xs)
    (_many_fused if fused else _many)(xs, s, c)
    X = xs.astype(np.longdouble)
    assert _ulp_error(s, np.sin(X)).max() < 1.0
    assert _ulp_error(c, np.cos(X)).max() < 1.0


def test_beyond_the_reduction_range_and_nonfinite():
    xs = np.array([2 * REDUCE_LIMIT, -1e12, np.inf, np.nan])
    s, c = np.empty_like(xs), np.empty_like(xs)
    _many(xs, s, c)
    np.testing.assert_array_equal(s[:2], np.sin(xs[:2]))
    np.testing.assert_array_equal(c[:2], np.cos(xs[:2]))
    assert np.isnan(s[2:]).all() and np.isnan(c[2:]).all()
