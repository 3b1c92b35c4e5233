"""Agreement with an independent high-accuracy integration (scipy DOP853, rtol 1e-10).

``independent_scipy.py`` implements the same hybrid model straight from the
model reference (docs/model.rst) with ``solve_ivp`` and event restarts, without importing bellopt.
"""
import numpy as np
import pytest
from independent_scipy import quadratic_launch, simulate_scipy

from bellopt import QuadraticLaunch, simulate

# (lr, T): the reference bell and others over the diagram, one with sticking.
# Cells with a chaotic transient (e.g. lr=-0.6, T=412.5) are left out: there
# any two integrations part after ~60 s (a 1e-12 s difference grows 15-fold
# every 9 s), see test_physics.test_convergence_under_tighter_tolerances.
CASES = [(0.0, 229.6), (-1.2, 600.0), (0.1, 300.0), (0.2, 229.6), (0.0, 412.5)]


@pytest.mark.parametrize("lr,torque", CASES)
def test_impact_times_agree_with_scipy(lr, torque):
    ours = simulate(lr=lr, torque=torque, t_end=120.0)
    ref = simulate_scipy(120.0, lr=lr, amplitude=torque, rtol=1e-10, atol=1e-12)
    t_ref = np.array([d["t"] for d in ref["impacts"]] + [d["t"] for d in ref["sticks"]])
    t_ref.sort()
    imp = ours.impacts
    assert len(imp) == len(t_ref) > 5
    np.testing.assert_allclose(imp.t, t_ref, rtol=0, atol=1e-6)
    assert ours.events.count("stick") == len(ref["sticks"])
    assert ours.events.count("release") == len(ref["releases"])
    np.testing.assert_allclose(ours.x, ref["final_state"], atol=1e-5)


def test_quadratic_launch_agrees_with_scipy():
    # Strong launches (e.g. lr=-1.2, T=600: A(0) = 8376 N m) have chaotic transients.
    lr, torque = 0.1, 300.0
    ours = simulate(lr=lr, torque=torque, t_end=150.0, launch=QuadraticLaunch())
    ref = simulate_scipy(150.0, lr=lr, amplitude=quadratic_launch(torque, lr))
    t_ref = np.array([d["t"] for d in ref["impacts"]])
    assert len(ours.impacts) == len(t_ref) > 5
    np.testing.assert_allclose(ours.impacts.t, t_ref, rtol=0, atol=1e-6)


def test_amplitude_table_with_a_jump_agrees_with_scipy():
    """A table whose amplitude jumps (at 120 s, where the reference restarts too)."""
    from bellopt import PiecewiseConstant

    lr, torque = 0.0, 229.6
    table = PiecewiseConstant(((0.0, 120.0, 400.0),))
    ours = simulate(lr=lr, torque=torque, t_end=200.0, launch=table)
    ref = simulate_scipy(200.0, lr=lr, amplitude=lambda t: 400.0 if t < 120.0 else torque)
    t_ref = np.array([d["t"] for d in ref["impacts"]])
    assert len(ours.impacts) == len(t_ref) > 20
    np.testing.assert_allclose(ours.impacts.t, t_ref, rtol=0, atol=1e-6)


@pytest.mark.parametrize("zone_deg, profile", [(15.0, "flat"), (9.0, "cos")])
def test_another_motor_zone_and_profile_agree_with_scipy(zone_deg, profile):
    """A drive other than the reference's (zone half-width and torque profile as bell
    parameters) against the independent model with the same zone and profile."""
    import dataclasses
    import math

    from bellopt import heart_of_lodz
    from bellopt.params import motor_wavenumber

    zone = math.radians(zone_deg)
    k = motor_wavenumber(zone, profile)
    bell = dataclasses.replace(heart_of_lodz(), motor_zone=zone, motor_wavenumber=k)
    ours = simulate(bell, lr=0.0, torque=229.6, t_end=120.0)
    ref = simulate_scipy(120.0, lr=0.0, amplitude=229.6, zone=zone, wavenumber=k)
    t_ref = np.array([d["t"] for d in ref["impacts"]] + [d["t"] for d in ref["sticks"]])
    t_ref.sort()
    assert len(ours.impacts) == len(t_ref) > 5
    np.testing.assert_allclose(ours.impacts.t, t_ref, rtol=0, atol=1e-6)
    np.testing.assert_allclose(ours.x, ref["final_state"], atol=1e-5)
    # the zone edges are where the drive says
    edges = ours.events.select("zone_exit").x_before[:, 0]
    np.testing.assert_allclose(np.abs(edges), zone, atol=1e-9)
    # and the other drive changes the motion: the reference drive's run differs
    assert not np.array_equal(simulate(lr=0.0, torque=229.6, t_end=120.0).impacts.t[:5],
                              ours.impacts.t[:5])
