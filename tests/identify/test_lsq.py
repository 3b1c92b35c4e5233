"""Profile-likelihood intervals of the identification's least squares, against closed forms
and a brute-force profile."""
import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from bellopt.identify.lsq import (
    PROFILE_RISE,
    bootstrap_spread,
    covariance,
    least_squares_fit,
    profile_interval,
)

T = np.linspace(0.0, 4.0, 40)
BOUNDS = (np.array([-5.0, -5.0]), np.array([5.0, 5.0]))


def _fit(residual, start):
    r = least_squares_fit(residual, np.asarray(start, float), BOUNDS, nfev=200)
    se = np.sqrt(np.diag(covariance(np.asarray(r.jac))))
    return r, se


def _line(seed, a=0.3, b=0.7):
    """A straight line with unit noise, fitted: ``(residual, fit, standard errors)``."""
    y = a + b * T + np.random.default_rng(seed).normal(0.0, 1.0, len(T))

    def residual(th):
        return th[0] + th[1] * T - y

    return (residual, *_fit(residual, [0.0, 0.0]))


def test_a_model_linear_in_its_parameters_gets_the_linearised_interval():
    residual, r, se = _line(1)
    for i in (0, 1):
        lo, hi, n = profile_interval(residual, r.x, BOUNDS, i, se[i], float(r.cost))
        assert lo == pytest.approx(r.x[i] - 1.959964 * se[i], rel=1e-6, abs=1e-9)
        assert hi == pytest.approx(r.x[i] + 1.959964 * se[i], rel=1e-6, abs=1e-9)
        assert n == 2  # the first step, at the linearised end, is exact


def test_a_nonlinear_model_gets_the_brute_force_profile_and_an_asymmetric_interval():
    # exponential decay, rate th[1] known poorly: its profile is flatter on the slow side
    rng = np.random.default_rng(2)
    y = 2.0 * np.exp(-0.9 * T) + rng.normal(0.0, 0.25, len(T))

    def residual(th):
        return (th[0] * np.exp(-th[1] * T) - y) / 0.25

    r, se = _fit(residual, [1.0, 0.5])
    lo, hi, _ = profile_interval(residual, r.x, BOUNDS, 1, se[1], float(r.cost))

    def profile(b):  # the cost with the rate held, the amplitude fitted (closed form in a)
        e = np.exp(-b * T)
        a = float(e @ y / (e @ e))
        return 0.5 * float(np.sum(((a * e - y) / 0.25) ** 2)) - float(r.cost) - PROFILE_RISE

    b_hat = minimize_scalar(lambda b: profile(b), bracket=(0.5, 0.9, 1.5)).x
    want_lo = brentq(profile, b_hat - 2.0, b_hat)
    want_hi = brentq(profile, b_hat, b_hat + 2.0)
    assert lo == pytest.approx(want_lo, rel=0.02)
    assert hi == pytest.approx(want_hi, rel=0.02)
    lin = 1.959964 * se[1]
    assert (hi - r.x[1]) != pytest.approx(r.x[1] - lo, rel=0.05)  # not symmetric
    assert abs((hi - lo) - 2 * lin) > 1e-3


def test_an_end_beyond_the_bounds_is_the_bound():
    residual, r, se = _line(3, 0.0, 0.05)
    tight = (np.array([-5.0, r.x[1] - 0.5 * se[1]]), np.array([5.0, 5.0]))
    lo, hi, _ = profile_interval(residual, r.x, tight, 1, se[1], float(r.cost))
    assert lo == pytest.approx(tight[0][1])
    assert hi == pytest.approx(r.x[1] + 1.959964 * se[1], rel=1e-6)


def test_the_bootstrap_spread_of_a_linear_model_is_its_standard_error():
    _, r, se = _line(4)
    fitted = r.x[0] + r.x[1] * T
    draw = np.random.default_rng(5)

    def synthetic(n):
        for _ in range(n):
            y_b = fitted + draw.normal(0.0, 1.0, len(T))
            yield lambda th, y_b=y_b: th[0] + th[1] * T - y_b

    sd, n = bootstrap_spread(synthetic(400), r.x, BOUNDS)
    assert n == 400
    # 400 draws: the spread's own relative error is about 1 / sqrt(800) = 3.5 %
    assert sd == pytest.approx(se, rel=0.12)


def test_interval_options_are_checked():
    from bellopt.identify.fit import IdentifyOptions
    from bellopt.params import ParameterError

    with pytest.raises(ParameterError, match="intervals must be"):
        IdentifyOptions(intervals="jackknife")
    with pytest.raises(ParameterError, match="n_bootstrap"):
        IdentifyOptions(intervals="bootstrap", n_bootstrap=2)
