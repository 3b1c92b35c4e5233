"""Robustness of launches (bellopt.robust): uncertainty sets, sampled plants, the
evaluation over plants, the "robust" verdict, and the CLI end to end."""
from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from bellopt import heart_of_lodz, simulate
from bellopt.classify import classify
from bellopt.cli import main
from bellopt.design.problem import ProblemError, problem_from_dict
from bellopt.optimize.validate import replay
from bellopt.robust import (
    ROBUST_LIMIT,
    ROBUST_RATIO,
    OpenLoopLaunch,
    Plant,
    UncertaintyError,
    UncertaintySet,
    evaluate_launches,
    robust_verdict,
    sample_plants,
)
from bellopt.robust.evaluate import RealisedSchedule
from bellopt.sim.schedules import Constant, PiecewiseConstant, QuadraticLaunch

BELL = heart_of_lodz()


def test_default_set_is_the_stated_one():
    assert UncertaintySet().mapping == {"torque_gain": 0.05, "D_b": 0.2, "D_c": 0.2, "k": 0.2,
                                        "B_b": 0.03, "lr": 0.01}
    assert UncertaintySet().corners() == ("D_b", "lr", "torque_gain")


def test_sampling_is_reproducible_from_the_seed_and_stays_in_the_box():
    u = UncertaintySet()
    a = sample_plants(u, BELL, 0.0, n=20, seed=3)
    b = sample_plants(u, BELL, 0.0, n=20, seed=3)
    c = sample_plants(u, BELL, 0.0, n=20, seed=4)
    assert a == b and len(a) == 20
    assert a[:8] == c[:8]  # the corners do not depend on the seed
    assert a[8:] != c[8:]
    labels = [p.label for p in a]
    assert labels[0] == "corner:D_b-,lr-,torque_gain-" and labels[8] == "sobol:0"
    assert len(set(labels)) == 20
    for p in a:
        assert 0.95 - 1e-12 <= p.torque_gain <= 1.05 + 1e-12 and abs(p.lr) <= 0.01 + 1e-12
        assert abs(p.bell.D_b / BELL.D_b - 1) <= 0.2 + 1e-12
        assert abs(p.bell.B_b / BELL.B_b - 1) <= 0.03 + 1e-12
        assert p.bell.M == BELL.M  # not in the set
    # the corners are exactly at the ends of their ranges
    assert {p.torque_gain for p in a[:8]} == {0.95, 1.05}
    assert {p.lr for p in a[:8]} == {-0.01, 0.01}
    gains = np.array([p.torque_gain for p in a[8:]])
    assert gains.min() < 0.97 and gains.max() > 1.03  # the Sobol points spread over the range


@pytest.mark.parametrize("ranges, key", [
    ({"k": 25.0}, "k"),                    # relative >= 1
    ({"torque_gain": 1.2}, "torque_gain"),
    ({"M": -0.1}, "M"),                    # negative half-width
    ({"lr": 0.3}, "lr"),                   # l_r + 0.3 >= L
    ({"B_b": 0.95}, "B_b"),                # B_b below M L^2
    ({"wobble": 0.1}, "wobble"),           # unknown key
])
def test_impossible_ranges_are_refused_naming_the_key(ranges, key):
    with pytest.raises(UncertaintyError, match=key):
        u = UncertaintySet(ranges=ranges)
        sample_plants(u, BELL, 0.0, n=4)


def test_k_range_reaching_above_one_is_refused():
    bell = BELL.replace(k=0.9)
    with pytest.raises(UncertaintyError, match="k = \\+0.2"):
        UncertaintySet(ranges={"k": 0.2}).check(bell, 0.0)


def test_parse_cli_and_problem_table():
    u = UncertaintySet.parse("torque_gain=0.05, D_b=0.2")
    assert u.mapping == {"torque_gain": 0.05, "D_b": 0.2}
    assert UncertaintySet.parse("none").mapping == {}
    with pytest.raises(UncertaintyError, match="--uncertainty: D_b"):
        UncertaintySet.parse("D_b=abc")
    base = {"design": {"lr": 0.0, "torque": 229.6}, "target": {"schemes": ["falling_2"]}}
    p = problem_from_dict(dict(base, uncertainty={"torque_gain": 0.1, "plants": 8, "seed": 2}))
    assert p.uncertainty.mapping == {"torque_gain": 0.1} and p.plants == 8 and p.seed == 2
    assert problem_from_dict(base).uncertainty == UncertaintySet()
    with pytest.raises(ProblemError, match="lr"):
        problem_from_dict(dict(base, design={"lr": [0.0, 0.2], "torque": 229.6},
                               uncertainty={"lr": 0.05}))


def test_a_sample_beyond_max_plants_is_refused_before_it_is_drawn(capsys):
    """A hundred million plants (250 GB of bells) used to fill the memory while being
    drawn; the sampler, the problem file and the command line all refuse it at once."""
    import time

    from bellopt.robust.uncertainty import MAX_PLANTS

    u = UncertaintySet.parse("torque_gain=0.05")
    t0 = time.perf_counter()
    with pytest.raises(UncertaintyError, match=f"from 1 to {MAX_PLANTS}"):
        sample_plants(u, BELL, 0.0, n=100_000_000)
    assert time.perf_counter() - t0 < 1.0
    assert len(sample_plants(u, BELL, 0.0, n=3)) == 3
    base = {"design": {"lr": 0.0, "torque": 229.6}, "target": {"schemes": ["falling_2"]}}
    with pytest.raises(ProblemError, match="uncertainty.plants must be at most"):
        problem_from_dict(dict(base, uncertainty={"torque_gain": 0.1, "plants": MAX_PLANTS + 1}))
    assert main(["compare-launch", "--plants", str(MAX_PLANTS + 1), "--out", "unused"]) == 2
    assert "--plants must be from 1 to" in capsys.readouterr().err


def test_open_loop_launch_realises_the_gain_on_every_amplitude():
    plant = Plant(bell=BELL, lr=-0.3, torque_gain=1.1, label="x")
    q = OpenLoopLaunch("quadratic", QuadraticLaunch(), lr=-0.3).realise(plant, 400.0)
    assert isinstance(q, RealisedSchedule)
    t = np.array([0.0, 30.0, 119.0, 200.0])
    want = 1.1 * QuadraticLaunch().amplitude(t, 400.0, -0.3)
    np.testing.assert_allclose(q.amplitude(t, 1.1 * 400.0, -0.3), want, rtol=1e-12)
    tab = OpenLoopLaunch("t", PiecewiseConstant(((0.0, 5.0, 600.0),))).realise(plant, 400.0)
    assert tab.rows == ((0.0, 5.0, 660.0),)
    np.testing.assert_allclose(tab.amplitude([1.0, 9.0], 440.0), [660.0, 440.0])
    c = OpenLoopLaunch("c", Constant()).realise(plant, 400.0)
    assert c.amplitude(50.0, 440.0) == pytest.approx(440.0)


@pytest.fixture(scope="module")
def small_eval():
    u = UncertaintySet()
    plants = sample_plants(u, BELL, 0.0, n=3, seed=0)
    pump = PiecewiseConstant(((0.0, 20.0, 459.2),))
    launches = [OpenLoopLaunch("constant", Constant(), lr=0.0),
                OpenLoopLaunch("pump", pump, lr=0.0)]
    ev = evaluate_launches(launches, plants, torque=229.6, target="falling_2", bell=BELL,
                           lr=0.0, workers=2, uncertainty=u, seed=0)
    return ev, plants, pump


def test_nominal_row_equals_a_plain_replay(small_eval):
    ev, _, pump = small_eval
    r = replay(BELL, lr=0.0, torque=229.6, schedule=pump)
    row = next(x for x in ev.rows if x["launch"] == "pump" and x["plant"] == "nominal")
    assert row["transient_time"] == r.transient_time
    assert row["scheme_settled"] == r.scheme_settled == "falling_2"
    assert ev.summary("pump").nominal == r.transient_time


def test_a_plant_row_equals_a_replay_with_the_gain_applied(small_eval):
    ev, plants, _ = small_eval
    p = plants[1]
    res = simulate(p.bell, lr=p.lr, torque=p.torque_gain * 229.6, t_end=2400.0,
                   launch=PiecewiseConstant(((0.0, 20.0, p.torque_gain * 459.2),)))
    c = classify(res)
    row = next(x for x in ev.rows if x["launch"] == "pump" and x["plant"] == p.label)
    want = c.transient_time if c.scheme == "falling_2" else math.nan
    assert row["transient_time"] == pytest.approx(want, abs=1e-9, nan_ok=True)
    assert row["peak_torque"] == pytest.approx(p.torque_gain * 459.2)


def test_summary_is_consistent_with_the_rows(small_eval):
    ev, plants, _ = small_eval
    df = ev.to_pandas()
    assert len(df) == 2 * (len(plants) + 1)  # every plant kept, misses included
    for s in ev.summaries:
        g = df[(df.launch == s.launch) & df.in_set]
        t = np.where(g.status == "ok", g.transient_time, np.inf)
        assert s.worst == t.max() and s.n_missed == int(np.sum(~np.isfinite(t)))
        assert s.median <= s.p95 <= s.worst
        assert s.on_target_settled_share == pytest.approx(g.on_target_settled.mean())
        assert s.robust == robust_verdict(s.nominal, s.worst, s.n_missed)[0]
    d = ev.to_dict()
    assert d["criterion"] == {"ratio_to_nominal": ROBUST_RATIO, "limit_s": ROBUST_LIMIT}
    assert len(d["plants"]) == len(df)


def test_evaluation_does_not_depend_on_the_worker_count(small_eval):
    ev, plants, pump = small_eval
    again = evaluate_launches([OpenLoopLaunch("pump", pump, lr=0.0)], plants, torque=229.6,
                              target="falling_2", bell=BELL, lr=0.0, workers=1)
    mine = [r for r in ev.rows if r["launch"] == "pump"]
    assert [r["transient_time"] for r in again.rows] == pytest.approx(
        [r["transient_time"] for r in mine], nan_ok=True)


def test_robust_verdict():
    assert robust_verdict(40.0, 60.0, 0)[0]
    assert not robust_verdict(40.0, 60.1, 0)[0]           # > 1.5 x nominal
    assert not robust_verdict(100.0, 121.0, 0)[0]         # > 120 s
    assert robust_verdict(100.0, 120.0, 0)[0]
    assert not robust_verdict(40.0, math.inf, 1)[0]       # a plant missed the target
    ok, why = robust_verdict(math.nan, 50.0, 0)
    assert not ok and "nominal" in why


def test_compare_launch_writes_robustness_fields(tmp_path, capsys):
    out = tmp_path / "cmp"
    code = main(["compare-launch", "--lr", "0.15", "--torque", "275", "--passes", "7",
                 "--plants", "2", "--uncertainty", "torque_gain=0.05,D_b=0.2", "--out", str(out),
                 "--json"])
    rep = json.loads(capsys.readouterr().out)
    assert code == 0
    # the four launches, as the full-size (slow) compare-launch test checks them
    t = {r["launch"]: r["transient_time"] for r in rep["launches"]}
    assert list(t) == ["constant", "quadratic", "energy_pumping", "optimised"]
    assert all(v is not None and v > 0 for v in t.values())
    assert t["optimised"] <= 0.5 * t["quadratic"] and t["optimised"] <= t["energy_pumping"]
    assert all(r["reaches_target"] and r["motor_energy"] > 0 for r in rep["launches"])
    for f in ("comparison.json", "comparison.png", "schedule.csv"):
        assert (out / f).exists(), f
    rob = rep["robustness"]
    assert rob["uncertainty"]["ranges"] == {"torque_gain": 0.05, "D_b": 0.2}
    assert [s["launch"] for s in rob["launches"]] == ["constant", "quadratic", "energy_pumping",
                                                      "optimised"]
    assert len(rob["plants"]) == 4 * 3
    with (out / "comparison.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    for k in ("transient_median", "transient_p95", "transient_worst", "on_target_2min_share",
              "on_target_settled_share", "worst_peak_torque", "robust"):
        assert k in rows[0]
    report = json.loads((out / "report.json").read_text())
    v = report["validation"]["robustness"]
    assert v["n_plants"] == 2 and len(v["plants"]) == 3 and isinstance(report["validation"]["robust"], bool)
    assert (out / "robustness.png").stat().st_size > 1000


@pytest.mark.parametrize("spec, words", [("k=25", "k"), ("lr=0.5", "lr"), ("D_b=x", "D_b"),
                                         ("foo=0.1", "foo")])
def test_cli_refuses_bad_uncertainty_with_exit_2(tmp_path, capsys, spec, words):
    code = main(["compare-launch", "--lr", "0.15", "--torque", "275", "--uncertainty", spec,
                 "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("bellopt: error:") and words in err
    assert err.count("\n") == 1
    assert not (tmp_path / "x").exists()  # refused before any work


def test_section_map_of_the_robust_nlp_has_the_floquet_multipliers():
    from bellopt.optimize import find_orbit
    from bellopt.optimize.robust import _sensitivity

    o = find_orbit(BELL, lr=0.0, torque=229.6)
    for side in (1, -1):
        PM, rho, E = _sensitivity(o, side, BELL.vector(0.0))
        ev = np.sort(np.abs(np.linalg.eigvals(PM)))
        # the flow direction is projected out (eigenvalue 0); the rest are the multipliers
        np.testing.assert_allclose(ev, np.sort(np.r_[0.0, np.abs(o.multipliers)]), atol=1e-6)
        assert rho == pytest.approx(np.max(np.abs(o.multipliers)), rel=1e-6)
        assert E.shape == (4 * 2, 4)  # falling_2: two impacts per period


def test_robust_search_at_a_small_size_keeps_its_best_candidate():
    """The whole robust search (multi-scenario NLPs, judgement by simulation, polish) on
    two scenario plants and two selection plants: what CI runs of it; the full size is
    the slow test below."""
    from bellopt.optimize import optimize_launch
    from bellopt.optimize.robust import optimize_robust_launch

    uset = UncertaintySet(ranges={"torque_gain": 0.05})
    nom = optimize_launch(BELL, lr=0.15, torque=275.0, target="double_kiss", passes=7,
                          robustness=False, time_limit=60.0)
    assert nom.ok, nom.message
    res = optimize_robust_launch(BELL, lr=0.15, torque=275.0, target="double_kiss",
                                 nominal=nom, uncertainty=uset, scenarios=2, selection=2,
                                 polish_evaluations=8, plants=2, solve_limit=60.0)
    assert res.ok, res.message
    rob = res.settings.extra["robust"]
    assert rob.status == "ok"
    assert len(rob.scenarios) == 3 and len(rob.selection_plants) == 2
    assert [s["passes"] for s in rob.solves if "passes" in s] == [7, 9]
    cands = {c["candidate"]: c for c in rob.candidates}
    assert {"nominal_optimum", "energy_pumping"} <= set(cands) and rob.kept in cands
    assert list(rob.to_pandas()["candidate"]) == list(cands)
    assert res.to_dict()["settings"]["robust"]["kept"] == rob.kept
    kept = cands[rob.kept]
    # fewest misses, then the smallest simulated worst over the selection plants
    assert all((kept["missed"], kept["selection_worst"]) <= (c["missed"], c["selection_worst"])
               for c in cands.values())
    assert all(nom.settings.amin - 1e-9 <= a <= nom.settings.amax + 1e-9
               for _, _, a in res.schedule.rows)
    assert res.validation.robustness.summary.n_plants == 2


@pytest.mark.slow
def test_robust_open_loop_schedule_end_to_end(tmp_path, capsys):
    out = tmp_path / "rob"
    # without the lr range: +1 cm of l_r has no double kiss at all (see the README)
    code = main(["optimize", "--lr", "0.15", "--torque", "275", "--passes", "7", "--robust",
                 "--uncertainty", "torque_gain=0.05,D_b=0.2", "--plants", "4", "--out", str(out),
                 "--json"])
    rep = json.loads(capsys.readouterr().out)
    assert code == 0 and rep["status"] == "ok"
    rob = rep["settings"]["robust"]
    cands = {c["candidate"]: c for c in rob["candidates"]}
    assert "nominal_optimum" in cands and rob["kept"] in cands
    assert {"nominal_optimum", "energy_pumping"} <= set(cands)
    kept = cands[rob["kept"]]["selection_worst"]
    assert kept is not None  # a candidate that reaches the target on every selection plant
    assert all(kept <= c["selection_worst"] for c in cands.values() if c["selection_worst"])
    sched = PiecewiseConstant.from_csv(out / "schedule.csv")
    assert all(0.0 <= a <= 550.0 + 1e-9 for _, _, a in sched.rows)
    assert rep["validation"]["robustness"]["n_plants"] == 4


def test_an_empty_uncertainty_set_calls_no_launch_robust():
    """Replayed on the nominal plant alone, a launch's robustness is not known."""
    from bellopt import heart_of_lodz
    from bellopt.robust import OpenLoopLaunch, UncertaintySet, evaluate_launches, sample_plants
    from bellopt.sim.schedules import Constant

    bell = heart_of_lodz()
    plants = sample_plants(UncertaintySet(ranges={}), bell, 0.0, n=2, seed=0)
    ev = evaluate_launches([OpenLoopLaunch("constant", Constant(), lr=0.0)], plants,
                           torque=229.6, target="falling_2", bell=bell, lr=0.0, t_settle=300.0,
                           workers=1, check_target=False)
    s = ev.summaries[0]
    assert s.n_plants == 0 and not s.robust and "not replayed" in s.reason
