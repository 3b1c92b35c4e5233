"""The zone-switch launch: what the drive sees, the law, replay, file, CLI, the robust evaluation."""
from __future__ import annotations

import importlib
import json
from pathlib import Path

import numpy as np
import pytest

from bellopt.classify import classify
from bellopt.cli import main
from bellopt.control.zone_switch import (
    ZoneSwitchLaunch,
    crossings,
    fit_zone_switch,
    load_zone_switch,
    save_zone_switch,
    zone_switch_from_dict,
    zone_switch_from_schedule,
    zone_switch_to_dict,
)
from bellopt.params import ParameterError, heart_of_lodz, save_bell
from bellopt.robust import OpenLoopLaunch, Plant, evaluate_launches
from bellopt.robust.uncertainty import nominal_plant
from bellopt.sim.model import MOTOR_ZONE
from bellopt.sim.schedules import PiecewiseConstant
from bellopt.sim.simulator import simulate

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def falling_1():
    d = ROOT / "results/launch/falling_1"
    rep = json.loads((d / "report.json").read_text())
    sched = PiecewiseConstant.from_csv(d / "schedule.csv")
    zs = zone_switch_from_schedule(heart_of_lodz(), lr=rep["lr"], torque=rep["torque"],
                                   target=rep["target"], schedule=sched,
                                   amin=rep["settings"]["amin"], amax=rep["settings"]["amax"])
    return zs, sched, rep


def _plant(zs, *, gain, D_b=1.0, label="test plant"):
    b = zs.bell
    return Plant(bell=b.replace(D_b=b.D_b * D_b), lr=zs.lr, torque_gain=gain, label=label)


def test_crossing_times_measure_the_speed_at_the_bottom():
    run = simulate(heart_of_lodz(), lr=0.0, torque=229.6, t_end=200.0)
    tau = crossings(run.events)
    assert len(tau) > 100 and np.all(tau > 0)
    ex = run.events.select("zone_exit")
    w = np.abs(ex.x_before[-1, 2])
    # a crossing of the zone (2 x 12 degrees) at about the exit speed
    assert 0.8 < tau[-1] * w / (2 * MOTOR_ZONE) < 1.25


def test_nominal_bell_follows_the_plan_exactly_despite_the_noise(falling_1):
    zs, sched, rep = falling_1
    r = zs.run(nominal_plant(zs.bell, zs.lr), t_end=600.0)
    assert r.status == "ok", r.message
    # the dead band keeps the timing noise from moving the nominal bell's pushes
    plan_rows = [a for _, _, a in r.commanded[:len(zs.plan)]]
    np.testing.assert_allclose(plan_rows, zs.plan, rtol=0, atol=1e-9)
    assert abs(r.hold - zs.torque) < 1e-9
    assert r.transient_time <= 1.05 * rep["transient_time"]


def test_the_law_removes_the_open_loop_floor_on_a_detuned_plant(falling_1):
    zs, sched, rep = falling_1
    zs = zs.with_gains(gain=12.0)  # the gain fit_zone_switch keeps on this problem's corners
    plant = _plant(zs, gain=0.95, D_b=1.2, label="weak motor, heavy damping")
    closed = zs.run(plant, t_end=900.0)
    assert closed.status == "ok", closed.message
    assert all(zs.amin <= a <= zs.amax for _, _, a in closed.commanded)
    # it pushes harder than the plan on a bell that is slower at the bottom
    assert closed.hold > zs.torque
    op = simulate(plant.bell, lr=plant.lr, torque=0.95 * zs.torque, t_end=900.0,
                  launch=PiecewiseConstant(tuple((a, b, 0.95 * v) for a, b, v in sched.rows)))
    c = classify(op)
    assert c.scheme == zs.target
    assert closed.transient_time < 0.9 * c.transient_time, (closed.transient_time,
                                                             c.transient_time)
    no_feedback = zs.with_gains(gain=0.0).run(plant, t_end=900.0)
    assert closed.transient_time < 0.9 * no_feedback.transient_time


def test_the_trend_test_of_the_settled_hold():
    from bellopt.control.zone_switch import _no_trend

    rng = np.random.default_rng(0)
    noise = rng.normal(0.0, 1.0, 60)
    assert _no_trend(noise, 2.0, 0.0)                       # scatter alone: settled
    assert not _no_trend(noise + np.linspace(0, 3, 60), 2.0, 0.0)  # a drift of 3 sd: not
    assert _no_trend(np.full(20, 5.0), 2.0, 1e-9)           # constant: settled
    assert not _no_trend(np.r_[np.full(10, 5.0), np.full(10, 5.1)], 2.0, 1e-9)


def test_a_noisy_switch_holds_once_the_feedback_has_settled(falling_1):
    zs, _, _ = falling_1
    # a 1 ms switch: the law's pushes scatter by a few per cent of T, so a plant is not
    # periodic until the hold; holding once settled comes long before n_feedback pushes
    zs = zs.with_gains(gain=12.0, timing_noise=1e-3, deadband=3e-3, n_hold=10)
    plant = _plant(zs, gain=0.95, D_b=1.2, label="weak motor, heavy damping")
    by_count = zs.run(plant, t_end=900.0)
    settled = zs.with_gains(hold_sigmas=2.0).run(plant, t_end=900.0)
    assert by_count.status == settled.status == "ok", (by_count.message, settled.message)
    k_count = next(p["k"] for p in by_count.pushes if p["phase"] == "hold")
    k_settled = next(p["k"] for p in settled.pushes if p["phase"] == "hold")
    assert k_count == len(zs.plan) + zs.n_feedback
    assert 2 * zs.n_hold + len(zs.plan) <= k_settled < k_count
    assert settled.transient_time < 0.5 * by_count.transient_time, (
        settled.transient_time, by_count.transient_time)
    # the file keeps the setting
    assert zone_switch_from_dict(zone_switch_to_dict(zs.with_gains(hold_sigmas=2.0))) \
        .hold_sigmas == 2.0


def test_realised_schedule_replays_to_the_same_run(falling_1):
    zs, _, _ = falling_1
    plant = _plant(zs, gain=1.03, D_b=0.9, label="sobol:7")
    r = zs.run(plant, t_end=300.0)
    again = zs.realise(plant, zs.torque)
    assert again.rows == r.schedule.rows  # the timing noise is seeded by the plant's label
    other = zs.with_gains(seed=1).realise(plant, zs.torque)
    assert other.rows != again.rows
    assert zs.with_gains(timing_noise=0.0).realise(plant, zs.torque).rows != again.rows


def test_file_round_trip_and_bad_files(falling_1, tmp_path):
    zs, _, _ = falling_1
    save_zone_switch(zs, tmp_path / "zone_switch.json")
    assert load_zone_switch(tmp_path / "zone_switch.json") == zs
    d = zone_switch_to_dict(zs)
    assert zone_switch_from_dict(json.loads(json.dumps(d))) == zs
    bad = dict(d, settings=dict(d["settings"], gian=1.0))
    with pytest.raises(ParameterError, match="gian"):
        zone_switch_from_dict(bad)
    with pytest.raises(ParameterError, match="version"):
        zone_switch_from_dict(dict(d, version=99))
    with pytest.raises(ParameterError, match="made for T"):
        zs.realise(_plant(zs, gain=1.0), 2 * zs.torque)


def test_cli_launch_runs_a_zone_switch_file(falling_1, tmp_path, capsys):
    zs, _, _ = falling_1
    save_zone_switch(zs, tmp_path / "zone_switch.json")
    plant = _plant(zs, gain=0.97, D_b=1.1)
    save_bell(plant.bell, tmp_path / "plant.toml")
    out = tmp_path / "run"
    code = main(["launch", str(tmp_path / "zone_switch.json"), "--bell",
                 str(tmp_path / "plant.toml"), "--torque-gain", "0.97", "--duration", "900",
                 "--out", str(out)])
    assert code == 0
    report = json.loads((out / "report.json").read_text())
    assert report["kind"] == "zone_switch" and report["status"] == "ok"
    assert (out / "launch.png").stat().st_size > 0
    rows = PiecewiseConstant.from_csv(out / "schedule.csv").rows
    assert len(rows) == len(report["schedule"]) and rows[-1][2] == pytest.approx(
        0.97 * report["hold"])


def test_fit_and_robust_evaluation_at_a_small_size(falling_1):
    zs, sched, rep = falling_1
    plants = [_plant(zs, gain=0.95, D_b=1.2, label="heavy"),
              _plant(zs, gain=1.05, D_b=0.8, label="light")]
    fit = fit_zone_switch(zs, plants, grid=((0.0, 0.0), (0.0, 24.0)), t_end=600.0)
    assert fit.status == "ok" and len(fit.trials) == 2
    assert fit.launch.gain == 24.0  # feedback beats none on these plants
    assert fit.trials[1]["worst"] < fit.trials[0]["worst"]
    ev = evaluate_launches([OpenLoopLaunch("optimised", sched, lr=zs.lr), fit.launch], plants,
                           torque=zs.torque, target=zs.target, bell=zs.bell, lr=zs.lr,
                           t_settle=900.0, workers=1, check_target=False)
    s, o = ev.summary("zone_switch"), ev.summary("optimised")
    assert s.n_missed == 0 and s.worst < o.worst
    assert isinstance(fit.launch, ZoneSwitchLaunch)


def test_public_api_is_documented():
    mod = importlib.import_module("bellopt.control.zone_switch")
    for name in mod.__all__:
        assert getattr(mod, name).__doc__ or not callable(getattr(mod, name)), name


def test_optimize_writes_the_zone_switch_launch_for_a_noisy_switch(falling_1, tmp_path, capsys):
    from types import SimpleNamespace

    from bellopt.cli.optimize import _write_zone_switch
    from bellopt.robust import UncertaintySet

    zs, sched, rep = falling_1
    res = SimpleNamespace(schedule=sched, lr=zs.lr, torque=zs.torque, target=zs.target,
                          settings=SimpleNamespace(amin=zs.amin, amax=zs.amax))
    args = SimpleNamespace(uset=UncertaintySet(), seed=0, switch_noise=1e-3, hold_settled=True)
    msg = _write_zone_switch(args, tmp_path, res, zs.bell)
    got = load_zone_switch(tmp_path / "zone_switch.json")
    assert (got.timing_noise, got.deadband, got.hold_sigmas, got.n_hold) == (1e-3, 3e-3, 2.0, 10)
    assert "worst" in msg
    # the options need --zone-switch
    assert main(["optimize", "--lr", "-0.05", "--torque", "200", "--switch-noise", "1e-3",
                 "--out", str(tmp_path / "x")]) == 2
    assert "needs --zone-switch" in capsys.readouterr().err


@pytest.mark.slow
def test_optimize_zone_switch_writes_a_runnable_file(tmp_path):
    code = main(["optimize", "--lr", "-0.05", "--torque", "200", "--target", "falling_1",
                 "--no-robustness", "--zone-switch", "--out", str(tmp_path)])
    assert code == 0
    zs = load_zone_switch(tmp_path / "zone_switch.json")
    assert (zs.target, zs.torque, zs.lr) == ("falling_1", 200.0, -0.05) and zs.gain > 0
    code = main(["launch", str(tmp_path / "zone_switch.json"), "--torque-gain", "0.96",
                 "--duration", "900", "--out", str(tmp_path / "launch")])
    assert code == 0
