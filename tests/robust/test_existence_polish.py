"""The target's existence on a plant, the missed-plant reason in the tables, the polish."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bellopt import heart_of_lodz, simulate
from bellopt.classify import classify
from bellopt.robust import OpenLoopLaunch, Plant, evaluate_launches, nominal_plant
from bellopt.robust.existence import target_orbit_on_plant
from bellopt.robust.polish import MISS_PENALTY, polish_schedule, smooth_transient
from bellopt.sim.schedules import Constant, PiecewiseConstant

BELL = heart_of_lodz()
DK = dict(lr=0.15, torque=275.0)


@pytest.fixture(scope="module")
def dk_start():
    from bellopt.continuation import start_orbit

    return start_orbit(BELL, scheme="double_kiss", **DK)


@pytest.mark.parametrize("route", ["straight", "axes"])
def test_double_kiss_orbit_is_lost_one_cm_of_lr_up_and_kept_nearby(dk_start, route):
    # l_r + 1 cm: the double-kiss branch ends at a grazing before 0.16 m
    far = Plant(BELL.replace(D_b=BELL.D_b * 0.8), 0.16, 1.05, "far")
    v = target_orbit_on_plant(far, start=dk_start, bell=BELL, route=route, **DK)
    assert v.status == "lost" and not v.exists and "grazing" in v.message
    assert v.from_nominal_state != "double_kiss"  # the independent check agrees
    near = Plant(BELL.replace(D_b=BELL.D_b * 0.9), 0.145, 0.97, "near")
    v = target_orbit_on_plant(near, start=dk_start, bell=BELL, route=route, **DK)
    assert v.status == "stable" and v.max_modulus < 1.0
    assert v.on_orbit_run == "double_kiss"
    if route == "axes":
        assert [p["param"] for p in v.path] == ["D_b", "lr", "torque"]
        assert v.path[-1]["target"] == pytest.approx(0.97 * 275.0)
    else:  # one branch, all three at once
        assert len(v.path) == 1 and v.path[0]["param"] == "straight path (D_b, lr, torque)"
        assert v.path[0]["target"] == 1.0 and v.path[0]["status"] == "ok"


def test_both_routes_reach_the_same_orbit(dk_start):
    """The straight route and the axes route end on the same orbit at the plant."""
    near = Plant(BELL.replace(D_b=BELL.D_b * 0.9), 0.145, 0.97, "near")
    a = target_orbit_on_plant(near, start=dk_start, bell=BELL, route="straight", **DK)
    b = target_orbit_on_plant(near, start=dk_start, bell=BELL, route="axes", **DK)
    assert a.max_modulus == pytest.approx(b.max_modulus, rel=1e-7)
    with pytest.raises(ValueError, match="route"):
        target_orbit_on_plant(near, start=dk_start, bell=BELL, route="diagonal", **DK)


def test_missed_plant_without_target_orbit_is_reported_not_dropped():
    far = Plant(BELL.replace(D_b=BELL.D_b * 0.8), 0.16, 1.05, "far")
    near = Plant(BELL, 0.15, 1.0, "near")
    ev = evaluate_launches([OpenLoopLaunch("constant", Constant())], (far, near),
                           target="double_kiss", bell=BELL, workers=1, **DK)
    rows = {r["plant"]: r for r in ev.rows}
    assert rows["far"]["status"] == "no_target_orbit"
    assert "no stable orbit" in rows["far"]["message"]
    s = ev.summary("constant")
    assert s.n_plants == 2 and s.n_missed == 1 and math.isinf(s.worst)  # still counted
    assert s.n_no_target_orbit == 1 and s.n_target_exists == 1
    assert s.worst_target_exists == pytest.approx(rows["near"]["transient_time"])
    assert "no stable orbit" in s.reason
    off = evaluate_launches([OpenLoopLaunch("constant", Constant())], (far,),
                            target="double_kiss", bell=BELL, workers=1, check_target=False, **DK)
    assert off.rows[1]["status"] == "missed_target" and off.summaries[0].n_target_exists == -1


def test_smooth_transient_lies_between_the_events_around_the_classifiers_time():
    run = simulate(BELL, lr=0.0, torque=229.6, t_end=900.0, launch="quadratic")
    c = classify(run)
    t = smooth_transient(run, c.scheme)
    imp = run.events.select("impact", "stick").t
    i = int(np.searchsorted(imp, c.transient_time))
    assert imp[i - 1] - 1e-9 <= t <= c.transient_time + 1e-9
    assert smooth_transient(run, "flying_1") == MISS_PENALTY


def test_polish_does_not_worsen_the_objective_and_keeps_the_bounds():
    sched = PiecewiseConstant(((0.0, 12.0, 400.0),))
    plants = (nominal_plant(BELL, 0.0), Plant(BELL.replace(D_b=BELL.D_b * 0.8), 0.0, 0.95, "c"))
    new, info = polish_schedule(sched, plants, bell=BELL, lr=0.0, torque=229.6,
                                target="falling_2", amin=0.0, amax=459.2, evaluations=8,
                                periods=1.0, t_settle=600.0)
    assert info.objective <= info.start_objective
    assert info.free >= 2
    assert info.status == ("unchanged" if new is sched else "improved")
    assert list(info.to_dict()) == ["start_worst", "worst", "start_objective", "objective",
                                    "evaluations", "free"]
    if new is not sched:
        assert all(0.0 <= a <= 459.2 for _, _, a in new.rows)
        # the rows before the window are the original's
        assert new.rows[0] == (0.0, new.rows[0][1], 400.0)


def test_compare_launch_robust_optimises_the_nominal_launch_once(tmp_path, monkeypatch, capsys):
    import types

    import bellopt.optimize as opt
    import bellopt.optimize.compare as cmp
    import bellopt.optimize.robust as rs
    from bellopt.cli import main

    calls, seen = [], {}
    real = opt.optimize_launch

    def counting(*a, **kw):
        calls.append(kw)
        return real(*a, **kw)

    def fake_robust(*a, nominal=None, **kw):  # the search itself is tested elsewhere (slow)
        seen["nominal"] = nominal
        return types.SimpleNamespace(ok=False, status="skipped", message="stub")

    monkeypatch.setattr(opt, "optimize_launch", counting)
    monkeypatch.setattr(cmp, "optimize_launch", counting)
    monkeypatch.setattr(rs, "optimize_robust_launch", fake_robust)
    code = main(["compare-launch", "--lr", "0.15", "--torque", "275", "--passes", "7",
                 "--plants", "1", "--uncertainty", "torque_gain=0.05", "--robust",
                 "--out", str(tmp_path / "c")])
    capsys.readouterr()
    assert code == 0 and len(calls) == 1
    assert seen["nominal"] is not None and seen["nominal"].ok
