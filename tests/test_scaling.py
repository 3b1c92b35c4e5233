"""No default left at the reference bell's size: launch, robustness window, basin kicks."""
import math

import numpy as np
import pytest

import bellopt
from bellopt import heart_of_lodz
from bellopt.continuation.basin import BasinOptions
from bellopt.design.problem import ProblemError, load_problem
from bellopt.design.solver import ROBUSTNESS_WINDOW, robustness_window
from bellopt.params import bell_scale, scale_bell
from bellopt.sim.schedules import QuadraticLaunch, as_schedule

S = 0.68


def test_reference_keeps_the_papers_values():
    ref = heart_of_lodz()
    assert QuadraticLaunch.for_bell(ref) == QuadraticLaunch(D1=200.0, D2=24000.0)
    assert as_schedule("quadratic", bell=ref) == QuadraticLaunch()
    assert robustness_window(ref) == ROBUSTNESS_WINDOW == (0.05, 50.0)
    assert BasinOptions().for_bell(ref) == BasinOptions(scale_with_bell=False)
    sc = bell_scale(ref)
    assert (sc.length, sc.torque, sc.time) == (1.0, 1.0, 1.0)


def test_scaled_bell_gets_scaled_defaults():
    small = scale_bell(heart_of_lodz(), S)
    sc = bell_scale(small)
    assert (sc.length, sc.torque, sc.time) == pytest.approx((S, S ** 4, S ** 0.5), rel=1e-12)
    q = QuadraticLaunch.for_bell(small)
    assert q.D1 == pytest.approx(200 * S ** 5, rel=1e-12)
    assert q.D2 / q.D1 == pytest.approx(120 * S ** 0.5, rel=1e-12)
    assert robustness_window(small) == pytest.approx((0.05 * S, 50 * S ** 4), rel=1e-12)
    b = BasinOptions().for_bell(small)
    assert b.bell_velocity == pytest.approx(0.3 / S ** 0.5, rel=1e-12)
    assert b.dip_max == pytest.approx(5.0 * S ** 0.5, rel=1e-12)
    assert b.clapper_angle == 0.15
    assert BasinOptions(scale_with_bell=False).for_bell(small).bell_velocity == 0.3


def test_quadratic_launch_is_similar_on_a_scaled_bell():
    """The derived launch on the scaled bell makes the reference's launch, times x sqrt(s)."""
    ref, small = heart_of_lodz(), scale_bell(heart_of_lodz(), S)
    lr, T, t_end = -0.3, 229.6, 60.0
    a = bellopt.simulate(ref, lr=lr, torque=T, t_end=t_end, launch="quadratic")
    b = bellopt.simulate(small, lr=lr * S, torque=T * S ** 4, t_end=t_end * math.sqrt(S),
                         launch="quadratic")
    np.testing.assert_allclose(b.x[:2], a.x[:2], atol=1e-6)
    # with the reference's constants the small bell's launch is nearly constant drive
    c = bellopt.simulate(small, lr=lr * S, torque=T * S ** 4, t_end=t_end * math.sqrt(S),
                         launch=QuadraticLaunch())
    assert np.max(np.abs(c.x[:2] - a.x[:2])) > 1e-2


def test_problem_quadratic_constants(tmp_path):
    base = ("[bell]\nscale_from = 'reference'\nscale = 0.68\n[design]\nlr = -0.1\ntorque = 50.0\n"
            "[target]\nschemes = ['falling_2']\n")
    p = tmp_path / "p.toml"
    p.write_text(base)
    prob = load_problem(p)
    assert prob.quadratic == QuadraticLaunch.for_bell(prob.bell)
    p.write_text(base + "[motor]\nquadratic_D1 = 40.0\nquadratic_D2 = 3000.0\n")
    assert load_problem(p).quadratic == QuadraticLaunch(D1=40.0, D2=3000.0)
    p.write_text(base + "[motor]\nquadratic_D1 = -4.0\n")
    with pytest.raises(ProblemError, match=r"\[motor\]: QuadraticLaunch.D1 must be a positive"):
        load_problem(p)
