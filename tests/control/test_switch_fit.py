"""The closed loop on a drive's zone switch alone: the switch times, the fit, the launch."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bellopt.control import EstimatorSettings, controller_from_schedule, load_controller, save_controller
from bellopt.control.switch_fit import estimate_from_switch, switch_sigma, switch_times
from bellopt.design.problem import load_problem
from bellopt.design.recommend import ELIGIBLE, recommend_launch
from bellopt.params import ParameterError
from bellopt.robust import Plant, UncertaintySet, sample_plants
from bellopt.sim.schedules import PiecewiseConstant
from bellopt.sim.simulator import simulate

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def double_kiss():
    d = ROOT / "results/launch/double_kiss"
    rep = json.loads((d / "report.json").read_text())
    bell = load_problem(ROOT / "problems/launch_double_kiss.toml").bell
    sched = PiecewiseConstant.from_csv(d / "schedule.csv")
    ctl = controller_from_schedule(bell, lr=rep["lr"], torque=rep["torque"], target=rep["target"],
                                   schedule=sched, amin=rep["settings"]["amin"],
                                   amax=rep["settings"]["amax"],
                                   estimator=EstimatorSettings(sensor="zone-switch"))
    return ctl, sched, rep


def test_switch_times_alternate_opening_and_closing():
    run = simulate(load_problem(ROOT / "problems/reference.toml").bell, lr=0.0, torque=229.6,
                   t_end=60.0)
    t, kind = switch_times(run.events)
    assert len(t) == run.events.count("zone_enter") + run.events.count("zone_exit") > 20
    assert np.all(np.diff(t) > 0)
    # from rest the bell starts inside the zone: it leaves first, then enters and leaves
    assert kind[0] == 1 and np.all(np.abs(np.diff(kind)) == 1)


def test_the_fit_learns_the_motor_and_the_damping_from_the_switch_times(double_kiss):
    ctl, sched, rep = double_kiss
    est = ctl.estimator
    truth = Plant(bell=ctl.bell.replace(D_b=ctl.bell.D_b * 1.3), lr=ctl.lr, torque_gain=0.95,
                  label="test")
    rows = [tuple(r) for r in sched.rows]
    run = simulate(truth.bell, lr=truth.lr, torque=0.95 * ctl.torque, t_end=25.0,
                   launch=PiecewiseConstant(tuple((a, b, 0.95 * amp) for a, b, amp in rows)))
    t, kind = switch_times(run.events)
    t = t + np.random.default_rng(3).normal(0.0, est.switch_noise, len(t))
    fit = estimate_from_switch(ctl.bell, lr=ctl.lr, torque=ctl.torque, settings=est, rows=rows,
                               switch_t=t, switch_kind=kind)
    assert abs(fit.gain - 0.95) < 0.01, fit.values
    assert abs(fit.bell.D_b / (1.3 * ctl.bell.D_b) - 1) < 0.1, fit.values
    # at the truth the times are off by their noise: the cost is about one per time, halved
    assert fit.cost < len(t), (fit.cost, len(t))
    assert fit.info is not None and fit.n_samples == len(t)
    # too few switch events: no fit, the prior
    few = estimate_from_switch(ctl.bell, lr=ctl.lr, torque=ctl.torque, settings=est, rows=rows,
                               switch_t=t[:3], switch_kind=kind[:3])
    assert few.gain == 1.0 and few.cost == 0.0


def test_the_switch_closed_loop_reaches_a_plant_the_zone_switch_law_misses(double_kiss, tmp_path):
    """On the double kiss, plant sobol:48 of the default set settles in a six-strike orbit
    under the zone-switch law (the benchmark's figure); the closed loop on the same switch
    replans for the bell it learns and lands on the double kiss."""
    ctl, _, rep = double_kiss
    assert ctl.name == "switch_closed_loop"
    plants = sample_plants(UncertaintySet(), ctl.bell, ctl.lr, n=64, seed=0)
    plant = next(p for p in plants if p.label == "sobol:48")
    res = ctl.run(plant, t_end=900.0)
    assert res.status == "ok" and res.scheme_settled == "double_kiss", res.message
    assert res.transient_time < 60.0
    # the controller file keeps what the drive senses, and bellopt launch runs it
    save_controller(ctl, tmp_path / "c.json")
    back = load_controller(tmp_path / "c.json")
    assert back.estimator.sensor == "zone-switch" and back.name == "switch_closed_loop"
    from bellopt.cli import main

    assert main(["launch", str(tmp_path / "c.json"), "--torque-gain", "0.97", "--duration",
                 "300", "--out", str(tmp_path / "run")]) == 0
    rep = json.loads((tmp_path / "run" / "report.json").read_text())
    assert rep["status"] == "ok" and rep["scheme_settled"] == "double_kiss", rep["message"]


def test_settings_refuse_an_unknown_sensor_and_a_negative_noise():
    with pytest.raises(ParameterError, match="sensor must be one of"):
        EstimatorSettings(sensor="radar")
    with pytest.raises(ParameterError, match="switch_noise"):
        EstimatorSettings(sensor="zone-switch", switch_noise=-1e-3)
    assert switch_sigma(EstimatorSettings(switch_noise=1e-3)) == 1e-3
    assert switch_sigma(EstimatorSettings(switch_noise=0.0)) > 0
    assert switch_sigma(EstimatorSettings(sigma_switch=5e-4)) == 5e-4


def test_a_zone_switch_drive_may_run_the_switch_closed_loop_and_none_may_not():
    assert "switch_closed_loop" in ELIGIBLE["zone-switch"]
    assert "switch_closed_loop" not in ELIGIBLE["none"]
    fig = dict(nominal=13.0, median=15.0, p95=18.0, worst=20.0, n_missed=0, n_no_target_orbit=0)
    launches = {"zone_switch": dict(fig, p95=100.0, worst=224.0), "switch_closed_loop": fig}
    assert recommend_launch(launches, sensor="zone-switch").launch == "switch_closed_loop"


def test_optimize_refuses_switch_loop_options_out_of_place(tmp_path, capsys):
    from bellopt.cli import main

    base = ["optimize", "--lr", "-0.05", "--torque", "200", "--out", str(tmp_path / "x")]
    assert main(base + ["--closed-loop-sensor", "zone-switch"]) == 2
    assert "--closed-loop-sensor needs --closed-loop" in capsys.readouterr().err
    assert main(base + ["--closed-loop", "--closed-loop-sensor", "zone-switch",
                        "--microphone", "0.003"]) == 2
    assert "--microphone is for an encoder controller" in capsys.readouterr().err
    assert main(base + ["--hold-settled"]) == 2
    assert "--hold-settled needs --zone-switch" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_optimize_writes_a_switch_controller_that_bellopt_launch_runs(tmp_path):
    from bellopt.cli import main

    code = main(["optimize", "--lr", "-0.05", "--torque", "200", "--target", "falling_1",
                 "--no-robustness", "--closed-loop", "--closed-loop-sensor", "zone-switch",
                 "--switch-noise", "5e-4", "--out", str(tmp_path)])
    assert code == 0
    ctl = load_controller(tmp_path / "controller.json")
    assert ctl.estimator.sensor == "zone-switch" and ctl.estimator.switch_noise == 5e-4
    code = main(["launch", str(tmp_path / "controller.json"), "--torque-gain", "0.96",
                 "--duration", "900", "--out", str(tmp_path / "launch")])
    assert code == 0
    rep = json.loads((tmp_path / "launch" / "report.json").read_text())
    assert rep["status"] == "ok", rep
