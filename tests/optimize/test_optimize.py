"""Tests of the launch optimiser (bellopt.optimize): target orbit, Floquet
multipliers, saltation matrices, the NLP and its validation by simulation."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bellopt import heart_of_lodz, simulate
from bellopt.classify import classify
from bellopt.optimize import MultipleShooting, OrbitNotFound, find_orbit, optimize_launch
from bellopt.optimize.bounds import launch_time_bound, linear_half_period
from bellopt.optimize.launch import default_amax, solve_launch_nlp
from bellopt.optimize.pushes import energy_pumping, push_amplitudes
from bellopt.orbit.periodic import _calls, _flow, flow_jacobian, saltation
from bellopt.orbit.phases import append_orbit, phases_from_events
from bellopt.sim.schedules import QuadraticLaunch

BELL = heart_of_lodz()
# The double-kiss problem is the smallest launch of the benchmark (7 passes).
DK = dict(lr=0.15, torque=275.0)


@pytest.fixture(scope="module")
def ref_orbit():
    return find_orbit(BELL, lr=0.0, torque=229.6)


@pytest.fixture(scope="module")
def dk_launch():
    # 16 plants of the default set: the robustness replays of the default 64 cost about a
    # minute here (plants off the double-kiss orbit are followed by continuation)
    return optimize_launch(BELL, **DK, passes=7, time_limit=60.0, plants=16)


def _fd_flow(x0, t, torque, lr, eps=1e-6):
    """Central-difference Jacobian of the simulator's flow map x0 -> x(t)."""
    J = np.zeros((4, 4))
    for j in range(4):
        d = np.zeros(4)
        d[j] = eps
        a = simulate(BELL, lr=lr, torque=torque, t_end=t, x0=x0 + d).x
        b = simulate(BELL, lr=lr, torque=torque, t_end=t, x0=x0 - d).x
        J[:, j] = (a - b) / (2 * eps)
    return J


def test_reference_orbit_is_the_stable_falling_2_orbit(ref_orbit):
    o = ref_orbit
    assert o.scheme == "falling_2"
    assert o.residual < 1e-10
    assert o.stable and np.max(np.abs(o.multipliers)) < 1
    # the Newton orbit is the simulated attractor: period and the zone-exit states
    run = simulate(BELL, lr=0.0, torque=229.6, t_end=2400.0)
    assert o.period == pytest.approx(classify(run).period, abs=1e-8)
    ex = run.events.select("zone_exit")
    side = int(ex.side[-1])
    assert np.max(np.abs(ex.x_before[-1] - o.zone_exits[side])) < 1e-8
    # symmetric scheme: the two zone exits are mirror images
    assert o.symmetric
    np.testing.assert_allclose(o.zone_exits[1], -o.zone_exits[-1], atol=1e-9)


def test_periodic_orbit_residual_closes_the_orbit(ref_orbit):
    """Integrating the phases from the Newton states returns to the start."""
    o, p = ref_orbit, BELL.vector(0.0)
    from bellopt.orbit.phases import phase_reset

    x = o.states[0]
    for ph, d in zip(o.phases, o.durations):
        x = np.asarray(phase_reset(ph, _flow(ph, x, p, 229.6, d, _calls(d)), p)).ravel()
    assert np.max(np.abs(x - o.states[0])) < 1e-10


def test_floquet_multipliers_match_finite_difference_monodromy(ref_orbit):
    o, p = ref_orbit, BELL.vector(0.0)
    # base point in the middle of the second phase (free flight, outside the zone)
    x_mid = np.asarray(_flow(o.phases[1], o.states[1], p, 229.6, 0.5 * o.durations[1],
                             _calls(o.durations[1]))).ravel()
    M_fd = _fd_flow(x_mid, o.period, 229.6, 0.0)
    ev = np.linalg.eigvals(M_fd)
    # one eigenvalue is 1 (along the flow); the others are the Floquet multipliers
    j = int(np.argmin(np.abs(ev - 1)))
    assert abs(ev[j] - 1) < 1e-4
    fd = np.sort(np.abs(np.delete(ev, j)))[::-1]
    np.testing.assert_allclose(fd, np.abs(o.multipliers), atol=2e-4)
    # and the monodromy's trivial eigenvalue is there too
    assert np.min(np.abs(np.linalg.eigvals(o.monodromy) - 1)) < 1e-8


def test_saltation_matrix_matches_finite_differences_through_an_impact(ref_orbit):
    o, p = ref_orbit, BELL.vector(0.0)
    ph, nxt = o.phases[0], o.phases[1]
    assert ph.end == "impact"
    ta, tb = 0.5 * o.durations[0], 0.3 * o.durations[1]
    xa = np.asarray(_flow(ph, o.states[0], p, 229.6, ta, _calls(ta))).ravel()
    x_imp, Phi_a = flow_jacobian(ph, xa, o.durations[0] - ta, p, 229.6)
    S, x_plus = saltation(ph, nxt, x_imp, p, 229.6)
    _, Phi_b = flow_jacobian(nxt, x_plus, tb, p, 229.6)
    J = Phi_b @ S @ Phi_a
    J_fd = _fd_flow(xa, o.durations[0] - ta + tb, 229.6, 0.0)
    np.testing.assert_allclose(J, J_fd, atol=1e-5 * np.max(np.abs(J_fd)))
    # the correction term matters: the reset's Jacobian alone is wrong
    import casadi as ca

    from bellopt.orbit.phases import phase_reset

    xs = ca.SX.sym("x", 4)
    DR = np.asarray(ca.Function("dr", [xs], [ca.jacobian(phase_reset(ph, xs, p), xs)])(x_imp))
    assert np.max(np.abs(Phi_b @ DR @ Phi_a - J_fd)) > 1e-2 * np.max(np.abs(J_fd))


def test_sticking_and_wrong_targets_are_refused():
    with pytest.raises(OrbitNotFound, match="not the attractor"):
        find_orbit(BELL, lr=0.0, torque=229.6, target="flying_2", t_settle=600.0)
    with pytest.raises(OrbitNotFound, match="sticking"):
        find_orbit(BELL, lr=0.2, torque=300.0)


def test_mirror_orbit_of_an_asymmetric_scheme():
    o = find_orbit(BELL, lr=-0.05, torque=200.0)
    assert o.scheme == "falling_1" and not o.symmetric
    m = o.mirrored()
    np.testing.assert_allclose(m.zone_exits[1], -o.zone_exits[-1])
    assert m.impacts_after_exit(1) == tuple(-s for s in o.impacts_after_exit(-1))


def test_lower_bound_counts_passes_and_half_periods(ref_orbit):
    p = BELL.vector(0.0)
    b = launch_time_bound(ref_orbit, 459.2, p)
    per_pass = 459.2 * 2 / 7.5
    assert b.energy_per_pass == pytest.approx(per_pass)
    assert b.passes == math.ceil((b.energy_needed - 459.2 / 7.5) / per_pass)
    assert b.time == pytest.approx(b.passes * b.half_period)
    assert b.half_period <= linear_half_period(p) + 1e-12
    assert 1.0 < b.half_period < ref_orbit.period / 2 + 1e-12


def test_optimised_launch_is_validated_by_simulation(dk_launch):
    r = dk_launch
    assert r.status == "ok", r.message
    assert r.target == "double_kiss"
    v = r.validation
    assert v.passed and v.scheme_2min == "double_kiss" and v.scheme_settled == "double_kiss"
    # replay of the schedule from rest: the bell is on the target orbit at the launch's end
    run = simulate(BELL, **DK, t_end=r.objective + 1.0, launch=r.schedule)
    orbit = find_orbit(BELL, **DK)
    ex = run.events.select("zone_exit")
    k = int(np.argmin(np.abs(ex.t - r.objective)))
    assert abs(ex.t[k] - r.objective) < 1e-3
    end = ex.x_before[k]
    dist = min(np.max(np.abs(end - x)) for o in (orbit, orbit.mirrored()) for x in o.zone_exits.values())
    assert dist < 1e-3
    # the simulated transient is the classifier's, and it beats the quadratic launch by 2x
    q = simulate(BELL, **DK, t_end=2400.0, launch=QuadraticLaunch())
    assert r.transient_time <= 0.5 * classify(q).transient_time
    assert r.transient_time <= r.objective + 1e-6
    # amplitudes within the bounds, physical lower bound respected
    assert np.all(r.amplitudes <= default_amax(275.0, 0.15)) and np.all(r.amplitudes >= 0)
    assert r.bound.time <= r.transient_time
    # robustness was run on 16 plants of the default set and is reported per plant
    rob = v.robustness.summary
    assert rob.n_plants == 16 and len(v.robustness.plants) == 17 and v.robust in (True, False)
    assert rob.nominal == pytest.approx(r.transient_time)
    assert rob.median <= rob.p95 <= rob.worst
    d = r.to_dict()
    assert d["status"] == "ok" and d["schedule"] and d["solver"]["status"] == "Solve_Succeeded"


def test_transcription_can_be_swapped_without_touching_the_problem():
    orbit = find_orbit(BELL, **DK)
    amax = default_amax(275.0, 0.15)
    pump, _ = energy_pumping(BELL, **DK, amax=amax, orbit=orbit)
    g = simulate(BELL, **DK, t_end=60.0, launch=pump)
    phases = append_orbit(phases_from_events(g.events, n_passes=5), orbit.phases, 1)
    guess = push_amplitudes(phases, pump, 275.0, 0.15)
    out = []
    for tr in (MultipleShooting(), MultipleShooting(node_dt=0.5, substeps=10)):
        sol = solve_launch_nlp(BELL, **DK, phases=phases, orbit=orbit, amp_guess=guess, amin=0.0,
                               amax=amax, transcription=tr)
        assert sol.success and sol.status == "Solve_Succeeded", sol.status
        assert sol.objective == pytest.approx(sol.durations.sum())
        out.append(sol)
    assert out[0].n_variables > out[1].n_variables
    assert out[0].objective == pytest.approx(out[1].objective, abs=1e-3)


def test_ipopt_failure_gives_status_and_hint_not_a_traceback():
    r = optimize_launch(BELL, **DK, passes=2, robustness=False, time_limit=30.0)
    assert r.status == "solver_failed" and r.schedule is None
    assert "IPOPT status" in r.message and ":" in r.message
    assert r.solver.attempts and all("status" in a for a in r.solver.attempts)
    assert not math.isfinite(r.transient_time)


def test_more_passes_than_the_guess_holds_says_how_many_it_can():
    """A pass count beyond what the initial guess holds sets up no NLP at all: the message
    says so and gives the most it can take, not 'try more passes'."""
    r = optimize_launch(BELL, **DK, passes=100000, robustness=False, time_limit=30.0)
    assert r.status == "solver_failed" and not r.solver.attempts
    assert "100000 passes asked for" in r.message and "at most" in r.message, r.message
    most = int(r.message.split("at most ")[1].split()[0])
    assert 1 < most < 100000
    assert "more passes" not in r.message


def test_an_amax_the_simulation_cannot_take_is_a_user_error_not_unreachable():
    """amax = 1e300 N m stops the integrator at t = 0; it used to come back as 'unreachable:
    raise amax'."""
    from bellopt.params import ParameterError

    with pytest.raises(ParameterError, match="amax = 1e\\+300 N m.*lower amax"):
        optimize_launch(BELL, **DK, amax=1e300, robustness=False)


def test_too_small_amax_is_unreachable():
    r = optimize_launch(BELL, **DK, amax=60.0, robustness=False)
    assert r.status == "unreachable" and "raise amax" in r.message


def test_bad_arguments_raise_parameter_errors():
    from bellopt.params import ParameterError

    with pytest.raises(ParameterError, match="braking"):
        optimize_launch(BELL, **DK, amin=-10.0)
    with pytest.raises(ParameterError, match="amin < amax"):
        optimize_launch(BELL, **DK, amin=600.0, amax=500.0)
    with pytest.raises(ParameterError, match="free_lr"):
        optimize_launch(BELL, **DK, free_lr=(0.0, 0.1))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["falling_2_reference", "flying_2_low_lr", "double_kiss",
                                  "falling_1"])
def test_benchmark_problem_meets_the_targets(name):
    from pathlib import Path

    from bellopt.design.problem import load_problem
    from bellopt.optimize.compare import compare_launches

    pb = load_problem(Path(__file__).resolve().parents[2] / "problems" / f"launch_{name}.toml")
    c = compare_launches(pb.bell, lr=pb.lr.lo, torque=pb.torque.lo, target=pb.schemes[0],
                         amax=pb.motor.amax, robustness=False)
    assert c.optimisation.ok, c.optimisation.message
    assert c.ratios["optimised_over_quadratic"] <= 0.5
    assert c.ratios["optimised_over_energy_pumping"] <= 1.0
    assert c.optimisation.wall_time <= 60.0


def test_phases_from_a_simulation_end_on_their_guards():
    import casadi as ca

    from bellopt.orbit.phases import phase_guard

    run = simulate(BELL, **DK, t_end=40.0, launch=QuadraticLaunch())
    phases = phases_from_events(run.events, n_passes=9)
    assert sum(ph.end == "zone_exit" for ph in phases) == 9
    ex = run.events.select("zone_exit")
    assert phases[-1].t0 + phases[-1].duration == pytest.approx(ex.t[8], abs=1e-12)
    p = BELL.vector(0.15)
    for a, b in zip(phases, phases[1:]):
        assert b.t0 == pytest.approx(a.t0 + a.duration, abs=1e-12)
        g = float(phase_guard(a, ca.DM(a.x1), p, 300.0)) if a.end != "release" else 0.0
        assert abs(g) < 1e-8
        assert (a.push >= 0) == bool(a.zone)


def test_joint_design_with_free_lr():
    fixed = optimize_launch(BELL, **DK, passes=7, robustness=False)
    r = optimize_launch(BELL, **DK, passes=7, free_lr=(0.14, 0.16), robustness=False)
    assert fixed.ok and r.ok, r.message
    assert 0.14 - 1e-9 <= r.lr <= 0.16 + 1e-9
    # warm-started from the fixed-l_r launch, kept only if no longer
    assert r.objective <= fixed.objective + 1e-6
    assert any("l_r free" in a.get("guess", "") for a in r.solver.attempts)
    # the reported orbit is the one at the optimised l_r, and the replay reaches it
    assert r.orbit.lr == pytest.approx(r.lr)
    assert r.validation.scheme_settled == "double_kiss"


def test_more_passes_than_the_guess_holds_say_how_many_can_be_set_up():
    res = optimize_launch(BELL, lr=0.0, torque=229.6, target="falling_2", passes=100_000,
                          robustness=False)
    assert not res.ok and res.solver.attempts == ()
    assert "has 94 motor passes, so at most 100 can be set up" in res.message
