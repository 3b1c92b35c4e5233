"""The launch and design rules (bellopt.design.recommend), and the shipped tables obey them."""
import json
import math
from pathlib import Path

import pandas as pd
import pytest

from bellopt.design.problem import ProblemError, problem_from_dict
from bellopt.design.recommend import (
    ELIGIBLE,
    LAUNCH_KINDS,
    LimitsError,
    rank_designs,
    recommend_launch,
)

ROOT = Path(__file__).resolve().parents[2]


def _s(nominal, p95, worst, missed=0, no_orbit=0, **kw):
    return dict(nominal=nominal, median=nominal, p95=p95, worst=worst, n_missed=missed,
                n_no_target_orbit=no_orbit, **kw)


def test_worst_case_beats_nominal():
    # the nominal-fastest launch (optimised) is the worst over the plants
    launches = {"constant": _s(700, None, None, missed=3), "quadratic": _s(690, 710, 720),
                "energy_pumping": _s(320, 450, 468), "optimised": _s(25, 448, 498)}
    r = recommend_launch(launches, sensor="none")
    assert r.launch == "energy_pumping"
    assert [x["launch"] for x in r.ranking] == ["energy_pumping", "optimised", "quadratic",
                                                 "constant"]
    assert "468 s" in r.reason


def test_ties_go_to_p95_then_nominal_and_misses_rank_last():
    launches = {"constant": _s(30, 50, 60), "quadratic": _s(20, 40, 60),
                "energy_pumping": _s(10, 40, 60), "optimised": _s(5, 6, math.inf, missed=1)}
    r = recommend_launch(launches, sensor="none")
    assert [x["launch"] for x in r.ranking] == ["energy_pumping", "quadratic", "constant",
                                                 "optimised"]
    # not replayed on the plants: after every replayed launch
    r = recommend_launch({"constant": {"nominal": 5.0}, "quadratic": _s(20, 40, 60)})
    assert r.launch == "quadratic"
    r = recommend_launch({"constant": {"nominal": 50.0}, "quadratic": {"nominal": 40.0}})
    assert r.launch == "quadratic" and "not replayed" in r.reason


def test_plants_without_a_target_orbit_are_left_out():
    # both miss the 5 plants without an orbit; the closed loop misses nothing else
    launches = {"optimised": _s(13, math.inf, math.inf, missed=10, no_orbit=5,
                                n_target_exists=59, worst_target_exists=math.inf,
                                p95_target_exists=math.inf),
                "closed_loop": _s(13, math.inf, math.inf, missed=5, no_orbit=5,
                                  n_target_exists=59, worst_target_exists=18.8,
                                  p95_target_exists=17.5)}
    assert recommend_launch(launches, sensor="encoder").launch == "closed_loop"
    # a drive without an encoder cannot run it
    r = recommend_launch(launches, sensor="none")
    assert r.launch == "optimised" and r.ineligible == ("closed_loop",)
    assert "misses 5" in r.reason


def test_sensor_decides_what_is_eligible():
    launches = {"optimised": _s(20, 400, 490), "zone_switch": _s(22, 40, 50),
                "closed_loop": _s(21, 22, 25)}
    assert recommend_launch(launches, sensor="none").launch == "optimised"
    assert recommend_launch(launches, sensor="zone-switch").launch == "zone_switch"
    assert recommend_launch(launches, sensor="encoder").launch == "closed_loop"
    with pytest.raises(ValueError, match="unknown sensor 'gps'"):
        recommend_launch(launches, sensor="gps")


def _frame():
    return pd.DataFrame({
        "lr": [-0.96, -0.96, -1.0, -1.02], "torque": [575.0, 550.0, 550.0, 600.0],
        "transient_worst": [50.0, 60.0, 70.0, math.nan],
        "stability_margin_torque": [150.0, 150.0, 100.0, 10.0],
        "stability_margin_lr": [0.3, 0.3, 0.4, 0.1], "basin_stability": [0.91, 0.915, 0.9, 0.5],
        "peak_motor_torque": [4955.0, 4383.0, 4709.0, 5000.0]})


def test_pareto_front_and_score():
    r = rank_designs(_frame())
    f = r.frame
    assert len(f) == 3  # the row without replays is not judged
    assert f["pareto"].all()  # each is best on something
    assert r.recommended in f.index and f.loc[r.recommended, "recommended_design"]
    # a dominated design leaves the front
    g = _frame()
    g.loc[2, ["stability_margin_lr", "basin_stability"]] = [0.2, 0.8]
    f = rank_designs(g).frame
    assert not f.loc[2, "pareto"] and math.isnan(f.loc[2, "design_score"])
    # weights decide: only the launch counts -> the fastest worst case
    r = rank_designs(_frame(), weights={"launch_worst": 1, "stability_margin_torque": 0,
                                        "stability_margin_lr": 0, "basin_stability": 0,
                                        "peak_motor_torque": 0})
    assert r.recommended == 0


def test_limits_filter_and_name_the_closest():
    r = rank_designs(_frame(), limits={"max_launch_worst": 55.0})
    assert r.recommended == 0 and list(r.frame["meets_limits"]) == [True, False, False]
    with pytest.raises(LimitsError, match=r"max_launch_worst = 40.*closest: l_r = -0.96 m, "
                                          r"T = 575 N m \(transient_worst = 50\)"):
        rank_designs(_frame(), limits={"max_launch_worst": 40.0})


def test_loads_columns_are_criteria_when_present():
    g = _frame()
    g["peak_horizontal_kN"] = [30.0, 20.0, 10.0, math.nan]
    r = rank_designs(g)
    assert "peak_horizontal_kN" in r.criteria
    assert "peak_horizontal_kN" not in rank_designs(_frame()).criteria


BASE = {"design": {"lr": 0.0, "torque": 229.6}, "target": {"schemes": ["falling_2"]}}


@pytest.mark.parametrize("patch, match", [
    ({"motor": {"sensor": "lidar"}}, r"motor.sensor = 'lidar' is not known; allowed: 'none'"),
    ({"objective": {"max_launch_wurst": 60}}, r"unknown key 'max_launch_wurst' in \[objective\]"),
    ({"objective": {"weights": {"speed": 1}}}, r"unknown key 'speed' in \[objective.weights\]"),
    ({"objective": {"weights": {"launch_worst": -1}}}, r"objective.weights.launch_worst must"),
    ({"motor": {"sensor": "zone-switch", "switch_noise": -1e-3}},
     r"motor.switch_noise must be a number of s >= 0, got -0.001"),
    ({"motor": {"switch_noise": 1e-3}}, r"they need motor.sensor = 'zone-switch'"),
    ({"motor": {"hold_settled": True}}, r"they need motor.sensor = 'zone-switch'"),
])
def test_problem_file_errors(patch, match):
    with pytest.raises(ProblemError, match=match):
        problem_from_dict({**BASE, **patch})


def test_problem_file_keys():
    p = problem_from_dict({**BASE, "motor": {"sensor": "zone-switch"},
                           "objective": {"maximise": "robustness", "max_launch_worst": 60,
                                         "min_stability_margin_torque": 20,
                                         "weights": {"launch_worst": 2}}})
    assert p.motor.sensor == "zone-switch" and p.robust_open_loop
    assert p.limits == {"max_launch_worst": 60.0, "min_stability_margin_torque": 20.0}
    assert p.weights == {"launch_worst": 2.0}
    q = problem_from_dict(BASE)
    assert q.motor.sensor == "none" and not q.robust_open_loop
    assert (q.motor.switch_noise, q.motor.hold_settled) == (None, False)


def test_the_drive_s_switch_reaches_its_launch_and_the_cache_key():
    import dataclasses

    from bellopt.control.zone_switch import ZoneSwitchLaunch, noisy_switch
    from bellopt.design.solver import _switch_key

    p = problem_from_dict({**BASE, "motor": {"sensor": "zone-switch", "switch_noise": 1e-3,
                                             "hold_settled": True}})
    assert (p.motor.switch_noise, p.motor.hold_settled) == (1e-3, True)
    kw = noisy_switch(p.motor.switch_noise, hold_settled=p.motor.hold_settled)
    assert kw == {"timing_noise": 1e-3, "deadband": 3e-3, "hold_sigmas": 2.0, "n_hold": 10}
    assert set(kw) <= {f.name for f in dataclasses.fields(ZoneSwitchLaunch)}
    assert noisy_switch() == {}
    # a drive without a sensor keeps the cache keys it had; a switch gets its own
    assert _switch_key(problem_from_dict(BASE)) == ()
    plain = problem_from_dict({**BASE, "motor": {"sensor": "zone-switch"}})
    assert repr(plain.motor) == repr(p.motor)
    assert _switch_key(plain) != _switch_key(p) and _switch_key(plain)[0][1:3] == (None, False)
    # and the solver builds the drive's launch with them
    import json

    from bellopt.design.solver import _sensor_launches
    from bellopt.sim.schedules import PiecewiseConstant

    d = ROOT / "results/launch/falling_1"
    rep = json.loads((d / "report.json").read_text())
    sched = PiecewiseConstant.from_csv(d / "schedule.csv")
    built = _sensor_launches(p, rep["lr"], rep["torque"], rep["target"], sched,
                             rep["settings"]["amin"], rep["settings"]["amax"])
    assert [b.kind for b in built] == ["zone_switch", "switch_closed_loop"]
    zs, msg = built[0].launch, built[0].message
    assert (zs.timing_noise, zs.deadband, zs.hold_sigmas, zs.n_hold) == (1e-3, 3e-3, 2.0, 10)
    # its gains fitted on the set's corners, as optimize --zone-switch does
    assert msg.startswith("gains ") and zs.gain == 12.0, msg
    # the switch closed loop listens to the same switch
    assert built[1].launch.estimator.switch_noise == 1e-3
    zs = _sensor_launches(plain, rep["lr"], rep["torque"], rep["target"], sched,
                          rep["settings"]["amin"], rep["settings"]["amax"])[0].launch
    assert zs.timing_noise == ZoneSwitchLaunch.timing_noise and zs.gain == 12.0


def _shipped():
    for summary in sorted((ROOT / "results").glob("*/summary.json")):
        s = json.loads(summary.read_text())
        if s.get("launches"):
            yield pytest.param(summary.parent, id=summary.parent.name)


@pytest.mark.parametrize("folder", list(_shipped()))
def test_shipped_tables_recommend_the_worst_case_best(folder):
    """On every shipped problem's table the recommended launch's worst transient is at most
    the worst of every other launch kind evaluated there (that the sensor can run)."""
    s = json.loads((folder / "summary.json").read_text())
    if "launch_rule" not in s:  # visible in every run until the folder is regenerated
        pytest.xfail(f"{folder.name}: summary.json predates the launch rule; regenerate it "
                     f"with bellopt solve problems/{folder.name}.toml")
    t = pd.read_csv(folder / "design_table.csv")
    eligible = ELIGIBLE[s["sensor"]]
    checked = 0
    for _, row in t[t["transient_worst"].notna()].iterrows():
        rec = row["recommended_launch"]
        worst = row[f"worst_{rec}"]
        assert worst == row["transient_worst"]
        for k in LAUNCH_KINDS:
            # a kind newer than the table has no column there: it was not evaluated
            other = row.get(f"worst_{k}", math.nan)
            if k in eligible and not (isinstance(other, float) and math.isnan(other)):
                assert worst <= other, (folder.name, row["lr"], row["torque"], rec, k)
                checked += 1
    assert checked > 0
    # each evaluated launch says where it lands; one that reaches the row's scheme on the
    # nominal bell (a finite nominal transient) lands on it
    assert "launch_schemes" in t, f"{folder.name}: regenerate it with bellopt solve"
    for _, row in t[t["launch_schemes"] != "not evaluated"].iterrows():
        lands = dict(item.split(" ") for item in row["launch_schemes"].split("; "))
        for k, scheme in lands.items():
            nominal = row.get(f"transient_{k}")
            if isinstance(nominal, float) and math.isfinite(nominal):
                assert scheme == row["scheme"], (folder.name, k, scheme, row["scheme"])


def test_cli_exits_2_on_a_bad_sensor_and_on_unmet_limits(tmp_path, monkeypatch, capsys):
    from bellopt.cli import main
    from bellopt.design import solver
    from bellopt.design.table import DesignTable

    assert main(["compare-launch", "--sensor", "radar", "--out", str(tmp_path / "c")]) == 2
    assert "--sensor: unknown sensor 'radar'" in capsys.readouterr().err
    (tmp_path / "p.toml").write_text('[design]\nlr = 0.0\ntorque = 229.6\n[target]\n'
                                     'schemes = ["falling_2"]\n[objective]\n'
                                     'max_launch_worst = 1\n')

    def fake_solve(problem, **kw):
        return solver.SolveResult("limits_not_met", "no candidate meets the limits "
                                  "max_launch_worst = 1; closest: l_r = 0 m, T = 229.6 N m "
                                  "(transient_worst = 80.5)", problem,
                                  DesignTable(pd.DataFrame(), problem.objective), tmp_path, {})

    monkeypatch.setattr(solver, "solve", fake_solve)
    assert main(["solve", str(tmp_path / "p.toml"), "--results", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "max_launch_worst = 1" in err and "closest: l_r = 0 m" in err


def test_an_empty_plant_set_is_not_a_worst_case():
    s = _s(60.7, None, None)
    s["n_plants"] = 0
    r = recommend_launch({"energy_pumping": s, "quadratic": _s(137, 140, 150)})
    assert r.launch == "quadratic"
    assert r.ranking[1]["evaluated"] is False


def test_an_encoder_drive_gets_the_closed_loop_from_the_nominal_optimum(tmp_path):
    """solve's extra launch kinds for sensor = "encoder": the closed loop, built from the
    nominal optimum (here the shipped optimum of the reference bell) and written out."""
    from types import SimpleNamespace

    from bellopt.design.solver import _extra_kinds, _extra_launches
    from bellopt.sim import PiecewiseConstant

    d = ROOT / "results" / "launch" / "falling_2_reference"
    rep = json.loads((d / "report.json").read_text())
    nominal = SimpleNamespace(ok=True, status="ok",
                              schedule=PiecewiseConstant.from_csv(d / "schedule.csv"),
                              settings=SimpleNamespace(amin=rep["settings"]["amin"],
                                                       amax=rep["settings"]["amax"]))
    p = problem_from_dict({**BASE, "motor": {"sensor": "encoder"}})
    assert _extra_kinds(p) == ("zone_switch", "closed_loop")
    extra, notes = _extra_launches(p, 0.0, 229.6, "falling_2", nominal, tmp_path,
                                   lambda m: None, 60.0)
    assert [x.name for x in extra if x.name == "closed_loop"] == ["closed_loop"]
    assert (tmp_path / notes["closed_loop"]).is_file()
    assert _extra_kinds(problem_from_dict(BASE)) == ()


def test_compare_launch_builds_and_ranks_the_launches_a_zone_switch_drive_runs(tmp_path, capsys):
    """``--sensor zone-switch``: the zone-switch law and the switch closed loop are built
    around the optimum, compared with the four launches over the plants, written, and
    the launch recommended is one the drive runs."""
    from bellopt.cli import main
    from bellopt.control import load_controller
    from bellopt.control.zone_switch import ZoneSwitchLaunch, load_zone_switch

    out = tmp_path / "c"
    code = main(["compare-launch", "--lr", "0.15", "--torque", "275", "--passes", "7",
                 "--plants", "2", "--sensor", "zone-switch", "--out", str(out), "--json"])
    rep = json.loads(capsys.readouterr().out)
    assert code == 0
    t = {r["launch"]: r["transient_time"] for r in rep["launches"]}
    assert list(t) == ["constant", "quadratic", "energy_pumping", "optimised", "zone_switch",
                       "switch_closed_loop"]
    # on the nominal bell the switch's launches realise the optimum (within 1.3x of it)
    assert t["zone_switch"] <= 1.3 * t["optimised"]
    assert t["switch_closed_loop"] <= 1.3 * t["optimised"]
    assert [s["launch"] for s in rep["robustness"]["launches"]][-2:] == [
        "zone_switch", "switch_closed_loop"]
    assert rep["recommendation"]["launch"] in ELIGIBLE["zone-switch"]
    assert load_controller(out / "switch_controller.json").estimator.sensor == "zone-switch"
    assert load_zone_switch(out / "zone_switch.json").timing_noise == ZoneSwitchLaunch.timing_noise
    assert not (out / "controller.json").exists()


def test_every_launch_kind_has_its_own_colour_in_the_comparison_figure():
    from bellopt.optimize.plot import _COLOURS

    assert set(_COLOURS) == set(LAUNCH_KINDS)
    assert len(set(_COLOURS.values())) == len(LAUNCH_KINDS)
