"""Continuation of periodic orbits: equations, simulation agreement, located bifurcations."""
import math
import re

import numpy as np
import pytest

from bellopt.continuation import (
    ContinuationOptions,
    OrbitNotFound,
    continue_orbit,
    start_orbit,
)
from bellopt.continuation.branch import run_branch
from bellopt.continuation.verify import check_boundary, check_orbit
from bellopt.params import ParameterError, heart_of_lodz


@pytest.fixture(scope="module")
def falling_2_branch():
    return continue_orbit(lr=0.0, torque=229.6, to=222.0, step=2.0, scheme="falling_2")


def test_branch_points_solve_the_orbit_equations(falling_2_branch):
    res = falling_2_branch
    assert res.status == "ok" and len(res.points) >= 4
    assert res.points[-1].value == pytest.approx(222.0, abs=1e-9)
    for p in res.points:
        q = res.base["q0"].copy()
        q[-1] = p.value
        r = res.systems[p.segment].residual(p.z, q)
        assert np.max(np.abs(r)) < 1e-9
        assert p.scheme == "falling_2" and p.stable


def test_branch_points_match_a_simulation_over_one_period(falling_2_branch):
    res = falling_2_branch
    for i in (0, len(res.points) // 2, len(res.points) - 1):
        chk = check_orbit(res, i)
        assert chk.same_sequence
        assert chk.state_error < 1e-7
        assert abs(chk.period_error) < 1e-7


def test_multipliers_agree_with_the_optimisers_orbit(falling_2_branch):
    from bellopt import simulate
    from bellopt.orbit.periodic import orbit_from_run

    orb = orbit_from_run(simulate(lr=0.0, torque=229.6, t_end=900.0))
    mine = falling_2_branch.points[0].multipliers
    assert np.allclose(sorted(np.abs(mine)), sorted(np.abs(orb.multipliers)), atol=1e-7)


def test_start_error_names_the_scheme_found():
    with pytest.raises(OrbitNotFound, match="settles in"):
        start_orbit(lr=0.0, torque=229.6, scheme="flying_1", search=5.0, search_step=5.0)


def test_orbit_by_continuation_where_rest_gives_another_scheme():
    # at l_r = 0, T = 190 the bell from rest settles in falling_1; falling_2 coexists
    st = start_orbit(lr=0.0, torque=190.0, scheme="falling_2")
    assert "continued" in st.info
    orb = st.periodic_orbit()
    assert orb.scheme == "falling_2" and orb.stable and orb.torque == 190.0


# -- located special points on constructed systems ----------------------------------
class _Scalar:
    """A one-unknown 'orbit' system: residual F(x, lam) and a multiplier m(x, lam)."""

    phases = ()
    n_calls = (1,)
    n = 0
    signature = "toy"

    def __init__(self, F, Fx, Fl, mult):
        self.F, self.Fx, self.Fl, self.mult = F, Fx, Fl, mult

    def unpack(self, z):
        return np.zeros((0, 4)), np.array([1.0])

    def residual(self, z, q):
        return np.array([self.F(z[0], q[-1])])

    def jacobians(self, z, q, k):
        return self.residual(z, q), np.array([[self.Fx(z[0], q[-1])]]), np.array([self.Fl(z[0], q[-1])])

    def multipliers(self, z, q):
        return np.array([self.mult(z[0], q[-1]), 0.3, 0.1], dtype=complex)

    def tests(self, z, q):
        return {"duration:0": 1.0}

    def trajectory(self, z, q):
        return [np.zeros((2, 4))]


def _q(lam):
    q = np.append(heart_of_lodz().vector(0.0), lam)
    return q


def test_fold_of_a_constructed_map_is_located():
    # fixed points of f(x) = x + (x^2 + lam) / 4: x = -sqrt(-lam), multiplier 1 + x / 2;
    # the branch turns back at lam = 0 where the multiplier is +1
    sys = _Scalar(lambda x, lam: (x * x + lam) / 4, lambda x, lam: x / 2, lambda x, lam: 0.25,
                  lambda x, lam: 1 + x / 2)
    res = run_branch(heart_of_lodz(), _q(-1.0), "torque", 1.0, sys, np.array([-1.0]),
                     scheme="toy", start_info="", options=ContinuationOptions(step=0.1))
    folds = [s for s in res.special if s.kind == "fold"]
    assert len(folds) == 1
    assert folds[0].value == pytest.approx(0.0, abs=1e-4)
    assert folds[0].detail["critical_multiplier"][0] == pytest.approx(1.0, abs=1e-2)
    assert res.status == "stopped"  # it cannot reach lam = 1: the branch turns back


def test_period_doubling_of_a_constructed_map_is_located():
    # f(x) = -(1 + lam) x: fixed point 0, multiplier -(1 + lam) through -1 at lam = 0
    sys = _Scalar(lambda x, lam: -(2 + lam) * x, lambda x, lam: -(2 + lam), lambda x, lam: -x,
                  lambda x, lam: -(1 + lam))
    res = run_branch(heart_of_lodz(), _q(-0.5), "torque", 0.47, sys, np.array([0.0]),
                     scheme="toy", start_info="", options=ContinuationOptions(step=0.1))
    pd = [s for s in res.special if s.kind == "period_doubling"]
    assert res.status == "ok" and len(pd) == 1
    assert pd[0].value == pytest.approx(0.0, abs=1e-4)
    assert pd[0].detail["stable_before"] and not pd[0].detail["stable_after"]


class _Pair(_Scalar):
    """A fixed point whose two leading multipliers are the complex pair r e^(+-i theta)."""

    def __init__(self, radius, theta=0.7):
        super().__init__(lambda x, lam: x, lambda x, lam: 1.0, lambda x, lam: 0.0, None)
        self.radius, self.theta = radius, theta

    def multipliers(self, z, q):
        mu = self.radius(q[-1]) * np.exp(1j * self.theta)
        return np.array([mu, np.conj(mu), 0.1], dtype=complex)


def test_torus_of_a_constructed_map_is_located():
    # a complex pair of modulus 1 + lam leaves the unit circle at lam = 0 (Neimark-Sacker)
    sys = _Pair(lambda lam: 1.0 + lam)
    res = run_branch(heart_of_lodz(), _q(-0.5), "torque", 0.47, sys, np.array([0.0]),
                     scheme="toy", start_info="", options=ContinuationOptions(step=0.1))
    tori = [s for s in res.special if s.kind == "torus"]
    assert res.status == "ok" and len(tori) == 1, [s.kind for s in res.special]
    assert tori[0].value == pytest.approx(0.0, abs=1e-4)
    assert not [s for s in res.special if s.kind in ("fold", "period_doubling")]


# -- the l_r = 0 boundaries, checked by simulation ------------------------------------
@pytest.mark.slow
def test_lower_end_of_falling_2_at_lr_0():
    res = continue_orbit(lr=0.0, torque=215.0, scheme="falling_2", to=160.0, step=2.0)
    b = res.boundaries()
    assert b and b[0].kind == "branch_point" and 165.0 < b[0].value < 170.0
    chk = check_boundary(res, b[0], offset=0.5)
    assert chk.confirmed, chk


@pytest.mark.slow
def test_upper_end_of_falling_1_at_lr_0():
    res = continue_orbit(lr=0.0, torque=150.0, scheme="falling_1", to=230.0, step=2.0)
    b = res.boundaries()
    assert b and b[0].kind == "grazing" and 205.0 < b[0].value < 207.5
    chk = check_boundary(res, b[0], offset=0.5)
    assert chk.confirmed, chk
    assert not math.isnan(b[0].value)


# -- multistability map, basin stability, CLI ---------------------------------------
def test_multistability_map_of_a_small_grid_contains_each_from_rest_scheme():
    from bellopt.continuation.coexistence import coexistence_map
    from bellopt.diagram import compute_diagram
    from bellopt.diagram.grid import Axis, Grid

    g = Grid(x=Axis("lr", -0.05, 0.05, 0.05), y=Axis("torque", 175.0, 205.0, 15.0))
    d = compute_diagram(g, workers=1, progress=False)
    m = coexistence_map(d, workers=1)
    t = m.table
    for scheme, found in zip(t["scheme"], t["stable_schemes"]):
        assert scheme in found.split("|")
    assert (t["n_stable"] == t["stable_schemes"].str.count(r"\|") + 1).all()
    # at l_r = 0 between the two boundaries both falling schemes are stable
    row = t[(t["lr"].abs() < 1e-9) & (t["torque"] == 190.0)].iloc[0]
    assert {"falling_1", "falling_2"} <= set(row["stable_schemes"].split("|"))


def test_basin_stability_is_reproducible_and_per_kind():
    from bellopt.continuation.basin import DISTURBANCES, basin_stability

    a = basin_stability(lr=0.0, torque=229.6, n=12, seed=3)
    b = basin_stability(lr=0.0, torque=229.6, n=12, seed=3)
    assert a.to_pandas().equals(b.to_pandas())
    assert set(a.per_kind) == set(DISTURBANCES)
    assert sum(v["n"] for v in a.per_kind.values()) == 12
    assert 0.0 <= a.share <= 1.0
    # falling_1 at T = 190 (l_r = 0) is knocked into falling_2 by a double push
    c = basin_stability(lr=0.0, torque=190.0, scheme="falling_1", n=6, seed=0)
    dp = c.per_kind["double_push"]
    assert dp["returned"] == 0 and dp["goes_to"] == {"falling_2": 1}


def test_cli_continue_writes_branch_points_and_figure(tmp_path):
    import json

    from bellopt.cli import main

    out = tmp_path / "c"
    rc = main(["continue", "--lr", "0", "--torque", "229.6", "--scheme", "falling_2",
               "--param", "torque", "--to", "225", "--step", "2", "--out", str(out)])
    assert rc == 0
    lines = (out / "branch.csv").read_text().splitlines()
    assert lines[0].startswith("parameter,period,bell_amplitude,clapper_amplitude,"
                               "max_multiplier_modulus,stable,signature")
    assert len(lines) >= 4
    pts = json.loads((out / "points.json").read_text())
    assert pts[-1]["kind"] == "end" and pts[-1]["value"] == pytest.approx(225.0)
    assert (out / "branch.png").stat().st_size > 0


def test_cli_continue_start_error_is_a_one_line_user_error(tmp_path, capsys):
    from bellopt.cli import main

    rc = main(["continue", "--lr", "0", "--torque", "229.6", "--scheme", "no_impact",
               "--to", "230", "--search", "5", "--out", str(tmp_path / "c")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert "no no_impact orbit found" in err and "settles in" in err


@pytest.mark.slow
def test_launch_onto_falling_2_at_190_validates():
    from bellopt.optimize import optimize_launch

    res = optimize_launch(lr=0.0, torque=190.0, target="falling_2", time_limit=400.0,
                          robustness=False)
    assert res.status == "ok", res.message
    assert res.validation.scheme_2min == "falling_2"
    assert res.validation.scheme_settled == "falling_2"


def test_exact_boundaries_of_a_column_match_the_located_ends():
    from bellopt.continuation.coexistence import coexistence_map, exact_boundaries
    from bellopt.diagram import compute_diagram
    from bellopt.diagram.grid import Axis, Grid

    g = Grid(x=Axis("lr", 0.0, 0.0, 0.01), y=Axis("torque", 150.0, 225.0, 25.0))
    m = coexistence_map(compute_diagram(g, workers=1, progress=False), workers=1)
    b = exact_boundaries(m, bell=heart_of_lodz(), lr_values=[0.0], schemes=("falling_1", "falling_2"))
    f2 = b[b["scheme"] == "falling_2"].iloc[0]
    f1 = b[b["scheme"] == "falling_1"].iloc[0]
    assert f2["T_low"] == pytest.approx(166.298, abs=0.01) and f2["kind_low"] == "branch_point"
    assert f1["T_high"] == pytest.approx(206.265, abs=0.01) and f1["kind_high"] == "grazing"


def test_one_yoke_one_torque_two_schemes_each_with_its_own_launch():
    from types import SimpleNamespace

    from bellopt.continuation.coexistence import coexistence_map
    from bellopt.continuation.tables import multi_scheme_designs
    from bellopt.diagram import compute_diagram
    from bellopt.diagram.grid import Axis, Grid

    class Cache(dict):
        def put(self, k, v):
            self[k] = v

    # falling_2 is reached from rest at 225 N m and carried down to 200 by the sweep
    g = Grid(x=Axis("lr", 0.0, 0.0, 0.01), y=Axis("torque", 175.0, 225.0, 25.0))
    m = coexistence_map(compute_diagram(g, workers=1, progress=False), workers=1)
    rows = multi_scheme_designs(m, heart_of_lodz(), ["falling_1", "falling_2"],
                                SimpleNamespace(lo=0.0, hi=0.0), SimpleNamespace(lo=175.0, hi=200.0),
                                limit=1, cache=Cache(), key_fn=lambda *a: repr(a), t_settle=1200.0)
    assert set(rows["scheme"]) == {"falling_1", "falling_2"} and rows["validated"].all()
    launch = dict(zip(rows["scheme"], rows["launch"]))
    assert launch["falling_1"] == "constant"  # from rest at 175 N m
    assert launch["falling_2"] == "hold"      # via a torque where falling_2 is reached from rest


def test_continuation_in_a_bell_field_matches_the_simulated_bell():
    res = continue_orbit(lr=0.0, torque=229.6, param="k", to=0.07, step=0.01, scheme="falling_2")
    assert res.status == "ok" and res.points[-1].value == pytest.approx(0.07)
    chk = check_orbit(res, len(res.points) - 1)  # simulated with the changed bell
    assert chk.same_sequence and chk.state_error < 1e-7


@pytest.mark.slow
def test_fold_of_double_kiss_is_located_and_confirmed():
    res = continue_orbit(lr=0.15, torque=275.0, scheme="double_kiss", to=100.0, step=5.0)
    folds = [s for s in res.special if s.kind == "fold"]
    assert folds and 174.0 < folds[0].value < 176.0
    assert check_boundary(res, folds[0], offset=0.5).confirmed


@pytest.mark.parametrize("param, to, fragment", [
    ("k", 1.5, "Bell.k must lie in [0, 1]"),
    ("motor_zone", -0.1, "motor_zone"),
])
def test_an_end_value_that_is_no_possible_bell_is_refused_up_front(param, to, fragment):
    with pytest.raises(ParameterError, match=re.escape(fragment)):
        continue_orbit(lr=0.0, torque=229.6, scheme="falling_2", param=param, to=to)


def test_the_zone_of_a_cos_drive_is_continued_with_its_profile():
    """Past 12 deg the reference's cos push would reverse with its wavenumber held: the
    wavenumber follows the zone, and the orbit at the end is the simulator's (a plain run
    of the wider-zone bell from rest settles on it)."""
    from bellopt import classify, simulate
    from bellopt.continuation.orbits import parameter_vector, with_parameter
    from bellopt.continuation.system import PARAM_INDEX

    res = continue_orbit(lr=0.0, torque=229.6, scheme="falling_2", param="motor_zone", to=0.3)
    end = res.points[-1]
    assert end.value == pytest.approx(0.3) and end.scheme == "falling_2"
    assert check_orbit(res, -1).period_error < 1e-8
    wide = heart_of_lodz().replace(motor_zone=0.3)
    assert wide.motor_wavenumber == pytest.approx(math.pi / 0.6)
    c = classify(simulate(wide, lr=0.0, torque=229.6, t_end=2400.0), judge="settled")
    assert c.scheme == "falling_2" and end.period == pytest.approx(c.period, rel=1e-6)
    # a flat drive's wavenumber stays 0
    flat = heart_of_lodz().replace(motor_wavenumber=0.0)
    q = with_parameter(flat, parameter_vector(flat, 0.0, 229.6), "motor_zone", 0.3)
    assert q[PARAM_INDEX["motor_zone"]] == 0.3 and q[PARAM_INDEX["motor_wavenumber"]] == 0.0
