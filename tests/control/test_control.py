"""Closed-loop launch controller: estimator, closed loop vs replay, end to end, CLI."""
from __future__ import annotations

import dataclasses
import importlib
import inspect
import json
import re
from pathlib import Path

import numpy as np
import pytest

from bellopt import control
from bellopt.classify import classify
from bellopt.cli import main
from bellopt.control import (
    ControllerMismatch,
    EstimatorSettings,
    controller_from_schedule,
    estimate,
    load_controller,
    save_controller,
)
from bellopt.control.staged import audible, run_staged, table
from bellopt.params import heart_of_lodz, save_bell
from bellopt.robust import Plant
from bellopt.sim.schedules import PiecewiseConstant
from bellopt.sim.simulator import Simulator, simulate

ROOT = Path(__file__).resolve().parents[2]


def _problem(name):
    rep = json.loads((ROOT / "results/launch" / name / "report.json").read_text())
    sched = PiecewiseConstant.from_csv(ROOT / "results/launch" / name / "schedule.csv")
    return rep, sched


@pytest.fixture(scope="module")
def double_kiss():
    rep, sched = _problem("double_kiss")
    ctl = controller_from_schedule(heart_of_lodz(), lr=rep["lr"], torque=rep["torque"],
                                   target=rep["target"], schedule=sched,
                                   amin=rep["settings"]["amin"], amax=rep["settings"]["amax"])
    return ctl, sched, rep


def _plant(ctl, *, gain, D_b=1.0, D_c=1.0, k=1.0, B_b=1.0, dlr=0.0, label="test plant"):
    b = ctl.bell
    return Plant(bell=b.replace(D_b=b.D_b * D_b, D_c=b.D_c * D_c, k=b.k * k, B_b=b.B_b * B_b),
                 lr=ctl.lr + dlr, torque_gain=gain, label=label)


def test_estimator_recovers_known_offsets():
    rep, sched = _problem("falling_2_reference")
    nom = heart_of_lodz()
    true = nom.replace(D_b=nom.D_b * 1.2, D_c=nom.D_c * 0.8, k=nom.k * 0.8, B_b=nom.B_b * 0.97)
    gain, lr = 0.95, -0.01
    run = simulate(true, lr=lr, torque=gain * rep["torque"], t_end=30.0,
                   launch=table(sched.rows, gain), sample_rate=10.0)
    st = EstimatorSettings()
    e = estimate(nom, lr=0.0, torque=rep["torque"], settings=st, rows=list(sched.rows),
                 sample_t=run.sample_t, sample_phi1=run.sample_x[:, 0],
                 sample_w1=run.sample_x[:, 2])
    assert e.gain == pytest.approx(0.95, abs=0.002)
    assert e.values["D_b"] == pytest.approx(true.D_b, rel=0.01)
    assert e.values["B_b"] == pytest.approx(true.B_b, rel=0.002)
    assert e.lr == pytest.approx(-0.01, abs=0.0005)
    # the clapper's parameters are seen only through the bell: looser, but well off nominal
    assert e.values["D_c"] == pytest.approx(true.D_c, rel=0.05)
    assert e.values["k"] == pytest.approx(true.k, rel=0.05)


def test_moving_horizon_fit_finds_the_clapper_where_the_run_from_rest_fails():
    # A double-kiss plant on which the fit of the whole run from rest stalls
    # after about 30 s (a stick the model places on the other side).
    rep, sched = _problem("double_kiss")
    nom = heart_of_lodz()
    true = nom.replace(D_b=nom.D_b * 0.91, k=nom.k * 1.04, B_b=nom.B_b * 1.017)
    gain, lr = 1.03, rep["lr"] + 0.006
    run = simulate(true, lr=lr, torque=gain * rep["torque"], t_end=40.0,
                   launch=table(sched.rows, gain), sample_rate=10.0)
    st, sx = run.sample_t, run.sample_x
    kw = dict(lr=rep["lr"], torque=rep["torque"], rows=list(sched.rows))
    early = st <= 20.0
    prev = estimate(nom, settings=EstimatorSettings(), sample_t=st[early],
                    sample_phi1=sx[early, 0], sample_w1=sx[early, 2], **kw)
    assert prev.t0 == 0.0 and prev.info is not None
    data = dict(sample_t=st, sample_phi1=sx[:, 0], sample_w1=sx[:, 2], z0=prev.z, **kw)
    from_rest = estimate(nom, settings=EstimatorSettings(window=0.0), **data)
    e = estimate(nom, settings=EstimatorSettings(), prev=prev, **data)
    assert from_rest.t0 == 0.0 and from_rest.cost > EstimatorSettings().restart_cost
    assert e.t0 == pytest.approx(40.0 - EstimatorSettings().window)
    assert e.cost < EstimatorSettings().restart_cost < from_rest.cost
    x = simulate(true, lr=lr, torque=gain * rep["torque"], t_end=e.t0,
                 launch=table(sched.rows, gain)).x
    assert e.x0[0] == x[0] and e.x0[2] == x[2]  # the bell as the encoder measured it
    assert e.x0[1] - e.x0[0] == pytest.approx(x[1] - x[0], abs=5e-3)
    assert e.x0[3] - e.x0[2] == pytest.approx(x[3] - x[2], abs=5e-3)
    assert e.gain == pytest.approx(gain, abs=0.01) and e.lr == pytest.approx(lr, abs=1e-3)


def test_trim_pushes_stay_in_the_band_and_bad_fits_are_not_acted_on(double_kiss):
    ctl, _, _ = double_kiss
    plant = _plant(ctl, gain=1.03, D_b=0.91, k=1.04, B_b=1.017, dlr=0.006)
    res = ctl.run(plant, t_end=300.0)
    assert res.status == "ok", res.message
    band = ctl.settings.trim_band * ctl.torque
    n_plan = len(ctl.plan)
    # on this plant every push after the nominal plan's is a trim (none extends the plan)
    for p in res.pushes[n_plan:]:
        if p["commanded"] is not None:
            assert abs(p["commanded"] - ctl.torque) <= band + 1e-9, p
    for p in res.pushes:
        if p["commanded"] is None:
            continue
        # a fit the model cannot explain is never acted on: no landing is computed from it
        held = p["fit_cost"] > ctl.settings.trust_cost
        assert p["held"] == held and np.isnan(p["miss"]) == held, p


def test_closed_loop_equals_open_loop_replay_of_the_realised_schedule(double_kiss):
    ctl, _, _ = double_kiss
    plant = _plant(ctl, gain=0.96, D_b=0.85, B_b=1.01)
    res = ctl.run(plant, t_end=150.0)
    assert res.schedule.rows and len(res.schedule.rows) == len(res.commanded)
    for (a, b, got), (a2, b2, cmd) in zip(res.schedule.rows, res.commanded):
        assert (a, b) == (a2, b2) and got == pytest.approx(0.96 * cmd, rel=1e-15)
    rep = simulate(plant.bell, lr=plant.lr, torque=0.96 * ctl.torque, t_end=150.0,
                   launch=res.schedule)
    a, b = res.run.impacts, rep.impacts
    assert len(a) == len(b) > 50
    np.testing.assert_allclose(a.t, b.t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.x_before, b.x_before, rtol=0, atol=1e-9)
    assert ctl.realise(plant, ctl.torque).rows == res.schedule.rows


def test_end_to_end_closed_loop_beats_the_open_loop_optimum_worst_case(double_kiss):
    ctl, sched, rep = double_kiss
    plants = [_plant(ctl, gain=0.95, D_b=0.8, label="weak motor, light damping"),
              _plant(ctl, gain=1.05, D_b=1.2, B_b=0.97, dlr=-0.01, label="strong motor"),
              _plant(ctl, gain=0.95, D_b=1.2, D_c=0.8, dlr=-0.01, label="weak motor, heavy")]
    closed, opened = [], []
    for p in plants:
        r = ctl.run(p)
        assert r.status == "ok", r.message
        assert all(ctl.amin <= a <= ctl.amax for _, _, a in r.commanded)
        closed.append(r.transient_time)
        o = simulate(p.bell, lr=p.lr, torque=p.torque_gain * ctl.torque, t_end=2400.0,
                     launch=table(sched.rows, p.torque_gain))
        c = classify(o)
        opened.append(c.transient_time if c.scheme == ctl.target else np.inf)
    assert max(closed) < max(opened), (closed, opened)
    assert max(closed) <= 1.5 * rep["transient_time"], closed
    nominal = ctl.run(_plant(ctl, gain=1.0, label="nominal"))
    assert nominal.transient_time <= 1.1 * rep["transient_time"]


def test_cli_launch_output_replays_identically(double_kiss, tmp_path, capsys):
    ctl, _, _ = double_kiss
    save_controller(ctl, tmp_path / "controller.json")
    assert load_controller(tmp_path / "controller.json") == ctl
    plant = _plant(ctl, gain=0.97, D_b=1.1, k=0.9)
    save_bell(plant.bell, tmp_path / "plant.toml")
    out = tmp_path / "run"
    code = main(["launch", str(tmp_path / "controller.json"), "--bell", str(tmp_path / "plant.toml"),
                 "--torque-gain", "0.97", "--duration", "150", "--out", str(out)])
    assert code == 0
    report = json.loads((out / "report.json").read_text())
    assert report["status"] == "ok" and (out / "launch.png").stat().st_size > 0
    assert len(report["pushes"]) == len(report["schedule"]) + 1
    assert {"decision_time", "estimates", "received"} <= set(report["pushes"][0])
    capsys.readouterr()
    code = main(["simulate", "--launch", str(out / "schedule.csv"), "--torque",
                 repr(0.97 * ctl.torque), "--lr", repr(ctl.lr), "--bell",
                 str(tmp_path / "plant.toml"), "--duration", "150", "--json"])
    assert code == 0
    replay = json.loads(capsys.readouterr().out)["impacts"]
    again = ctl.run(Plant(plant.bell, ctl.lr, 0.97, "plant"), t_end=150.0).run.impacts
    assert len(replay) == len(again) > 50
    np.testing.assert_allclose([i["t"] for i in replay], again.t, rtol=0, atol=1e-9)
    np.testing.assert_allclose([i["w1_before"] for i in replay], again.x_before[:, 2], atol=1e-9)


def test_a_controller_with_a_microphone_hears_the_strikes_and_replays_identically(double_kiss):
    ctl, _, _ = double_kiss
    ctl = dataclasses.replace(ctl, estimator=EstimatorSettings(sigma_impact=0.003))
    plant = _plant(ctl, gain=1.03, D_b=0.91, k=1.04, B_b=1.017, dlr=0.006)
    sim = Simulator(plant.bell, lr=plant.lr, torque=1.03 * ctl.torque,
                    sample_t=np.arange(1501) / 10.0)
    seen = []

    def decide(k, meas, rows):
        seen.append(meas)
        return None if k >= 6 else ctl.plan[k]

    run_staged(sim, decide, gain=1.03, audible_speed=ctl.estimator.audible_speed)
    full = simulate(plant.bell, lr=plant.lr, torque=1.03 * ctl.torque, t_end=seen[-1].t,
                    launch=sim.schedule)
    heard = audible(full.impacts, ctl.estimator.audible_speed)
    assert len(heard) > 3 and len(heard) < len(full.impacts) + 1
    np.testing.assert_allclose(seen[-1].impact_t, heard[heard <= seen[-1].t], atol=1e-9)
    res = ctl.run(plant, t_end=150.0)
    assert res.status == "ok", res.message
    rep = simulate(plant.bell, lr=plant.lr, torque=1.03 * ctl.torque, t_end=150.0,
                   launch=res.schedule)
    np.testing.assert_allclose(res.run.impacts.t, rep.impacts.t, rtol=0, atol=1e-9)


def test_optimize_refuses_a_microphone_without_closed_loop(tmp_path, capsys):
    code = main(["optimize", "--lr", "0", "--torque", "229.6", "--microphone", "0.003",
                 "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "--microphone" in err and len(err.strip().splitlines()) == 1


def test_a_controller_for_another_bell_or_torque_says_so(double_kiss, tmp_path, capsys):
    ctl, _, _ = double_kiss
    save_controller(ctl, tmp_path / "c.json")
    save_bell(ctl.bell.replace(M=3000.0), tmp_path / "other.toml")
    code = main(["launch", str(tmp_path / "c.json"), "--bell", str(tmp_path / "other.toml"),
                 "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "M = 2633" in err and len(err.strip().splitlines()) == 1
    with pytest.raises(ControllerMismatch, match="T = 275"):
        ctl.realise(_plant(ctl, gain=1.0), 300.0)
    with pytest.raises(ControllerMismatch, match="torque_gain"):
        ctl.check(_plant(ctl, gain=1.5), ctl.torque)
    (tmp_path / "bad.json").write_text("{}")
    assert main(["launch", str(tmp_path / "bad.json"), "--out", str(tmp_path / "o")]) == 2


MODULES = [control] + [importlib.import_module(f"bellopt.control.{m}") for m in
                       ("staged", "replan", "estimator", "plot", "io")] + [
    importlib.import_module("bellopt.orbit.poincare")]


@pytest.mark.parametrize("mod", MODULES, ids=lambda m: m.__name__)
def test_public_api_is_documented(mod):
    for name in mod.__all__:
        obj = getattr(mod, name)
        if not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue
        assert obj.__doc__, name
        members = [obj] + [m for n, m in vars(obj).items() if inspect.isfunction(m)
                           and not n.startswith("_")] if inspect.isclass(obj) else [obj]
        for f in members:
            assert f.__doc__, f"{name}.{f.__name__}"
            if inspect.isfunction(f) and f.__name__ not in ("to_dict", "from_dict", "to_pandas"):
                params = [p for p in inspect.signature(f).parameters if p not in ("self", "cls")]
                if params:
                    assert "Parameters\n" in f.__doc__, f"{name}.{f.__name__}"
                for p in params:
                    assert re.search(rf"^\s+[\w, ]*\b{p}\b[\w, ]*( :|$)", f.__doc__, re.MULTILINE), \
                        f"{name}.{f.__name__}: {p}"


@pytest.mark.slow
def test_optimize_closed_loop_writes_a_runnable_controller(tmp_path):
    code = main(["optimize", "--lr", "0.15", "--torque", "275", "--target", "double_kiss",
                 "--no-robustness", "--closed-loop", "--out", str(tmp_path)])
    assert code == 0
    ctl = load_controller(tmp_path / "controller.json")
    assert (ctl.target, ctl.torque, ctl.lr) == ("double_kiss", 275.0, 0.15) and len(ctl.plan) >= 4
    code = main(["launch", str(tmp_path / "controller.json"), "--torque-gain", "1.03",
                 "--duration", "150", "--out", str(tmp_path / "launch")])
    assert code == 0
