"""End-to-end tests of ``bellopt optimize`` and ``bellopt compare-launch``."""
from __future__ import annotations

import csv
import json
import math

import pytest

from bellopt import heart_of_lodz, simulate
from bellopt.cli import main
from bellopt.loads import loads
from bellopt.optimize.launch import CAP_TOL, LAUNCH_LOAD_KEYS
from bellopt.sim.schedules import PiecewiseConstant

SMALL = ["--lr", "0.15", "--torque", "275", "--passes", "7"]
# The double kiss's time-optimal launch peaks at |H| = 296.4 N (tests/loads/test_optimize_cap.py):
# a 0.3 kN cap leaves it feasible.
CAP_KN = 0.3


def test_optimize_writes_schedule_report_and_figure(tmp_path, capsys):
    out = tmp_path / "opt"
    code = main(["optimize", *SMALL, "--no-robustness", "--max-horizontal", str(CAP_KN),
                 "--out", str(out)])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "status: ok" in text and "lower bound" in text
    rep = json.loads((out / "report.json").read_text())
    assert rep["status"] == "ok" and rep["target"] == "double_kiss"
    assert rep["validation"]["passed"] and rep["validation"]["scheme_settled"] == "double_kiss"
    assert rep["solver"]["status"] == "Solve_Succeeded" and rep["bound"]["ratio"] > 1
    with (out / "schedule.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert rows and set(rows[0]) == {"t_start", "t_end", "amplitude"}
    sched = PiecewiseConstant.from_csv(out / "schedule.csv")
    assert max(a for _, _, a in sched.rows) <= 550.0 + 1e-9
    assert (out / "launch.png").stat().st_size > 1000

    # the cap reached the optimiser (its settings) and the validated launch keeps it
    assert rep["settings"]["max_horizontal_kN"] == pytest.approx(CAP_KN)
    assert all(isinstance(rep[k], float) and math.isfinite(rep[k]) for k in LAUNCH_LOAD_KEYS)
    assert 0.0 < rep["launch_peak_horizontal_kN"] <= CAP_KN * (1 + CAP_TOL)
    assert rep["units"]["launch_peak_horizontal_kN"] == "kN"
    assert "launch_horizontal_factor" not in rep["units"]  # dimensionless
    assert f"cap on |H| {CAP_KN:g} kN" in text and "launch loads (0 to" in text

    # the report's loads are those of the written schedule, simulated again from rest
    bell = heart_of_lodz()
    t1 = rep["objective"]
    run = simulate(bell, lr=0.15, torque=275.0, t_end=t1, launch=sched, sample_rate=200.0)
    pk = loads(run).peaks(0.0, t1)
    assert rep["launch_peak_horizontal_kN"] == pytest.approx(pk["peak_horizontal"] / 1e3, rel=1e-6)
    assert rep["launch_peak_vertical_kN"] == pytest.approx(pk["peak_vertical"] / 1e3, rel=1e-6)
    assert rep["launch_min_vertical_kN"] == pytest.approx(pk["min_vertical"] / 1e3, rel=1e-6)
    weight = (bell.M + bell.m) * bell.g
    assert rep["launch_horizontal_factor"] == pytest.approx(pk["peak_horizontal"] / weight,
                                                            rel=1e-6)
    # V stays near the weight on a launch this small, and the sampling does not hide a peak:
    # five times denser samples move the peaks by less than 0.5 %
    assert pk["min_vertical"] < weight < pk["peak_vertical"]
    fine = loads(simulate(bell, lr=0.15, torque=275.0, t_end=t1, launch=sched,
                          sample_rate=1000.0)).peaks(0.0, t1)
    for k in ("peak_horizontal", "peak_vertical", "min_vertical"):
        assert fine[k] == pytest.approx(pk[k], rel=5e-3), k


def test_a_cap_as_a_factor_below_the_orbit_finds_no_launch(tmp_path, capsys):
    # 0.0095 x 26.39 kN = 250.7 N, below the double kiss orbit's own 296 N
    out = tmp_path / "low"
    # no cap-respecting launch exists: a short budget ends the search sooner, as surely
    code = main(["optimize", *SMALL, "--no-robustness", "--max-horizontal-factor", "0.0095",
                 "--time-limit", "8", "--out", str(out)])
    text = capsys.readouterr().out
    rep = json.loads((out / "report.json").read_text())
    bell = heart_of_lodz()
    assert code == 1 and rep["status"] != "ok", text
    assert rep["settings"]["max_horizontal_kN"] == pytest.approx(
        0.0095 * (bell.M + bell.m) * bell.g / 1e3)
    assert "cap on |H|" in rep["message"] or "cap" in " ".join(rep["validation"].get("reasons", ()))
    assert all(rep[k] is None for k in LAUNCH_LOAD_KEYS) or rep["status"] == "failed_validation"
    assert not (out / "schedule.csv").exists()


class _Captured(Exception):
    pass


def test_cap_as_a_factor_of_the_weight_reaches_the_optimiser_in_newtons(tmp_path, monkeypatch):
    import bellopt.optimize

    seen = {}

    def capture(bell, **kw):
        seen.update(kw, weight=(bell.M + bell.m) * bell.g)
        raise _Captured

    monkeypatch.setattr(bellopt.optimize, "optimize_launch", capture)
    with pytest.raises(_Captured):
        main(["optimize", *SMALL, "--max-horizontal-factor", "0.004", "--out", str(tmp_path)])
    assert seen["max_horizontal"] == pytest.approx(0.004 * seen["weight"], rel=1e-12)
    seen.clear()
    with pytest.raises(_Captured):
        main(["optimize", *SMALL, "--max-horizontal", "1.5", "--out", str(tmp_path)])
    assert seen["max_horizontal"] == pytest.approx(1500.0, rel=1e-12)
    seen.clear()
    with pytest.raises(_Captured):
        main(["optimize", *SMALL, "--out", str(tmp_path)])
    assert seen["max_horizontal"] is None


@pytest.mark.slow  # the default run: tests/robust/test_robust.py, the same command on 2 plants
def test_compare_launch_tables_four_launches(tmp_path, capsys):
    out = tmp_path / "cmp"
    code = main(["compare-launch", *SMALL, "--out", str(out), "--json"])
    rep = json.loads(capsys.readouterr().out)
    assert code == 0
    names = [r["launch"] for r in rep["launches"]]
    assert names == ["constant", "quadratic", "energy_pumping", "optimised"]
    t = {r["launch"]: r["transient_time"] for r in rep["launches"]}
    assert all(v is not None and v > 0 for v in t.values())
    assert t["optimised"] <= 0.5 * t["quadratic"] and t["optimised"] <= t["energy_pumping"]
    assert all(r["reaches_target"] for r in rep["launches"])
    e = {r["launch"]: r["motor_energy"] for r in rep["launches"]}
    assert all(v > 0 for v in e.values())
    for f in ("comparison.csv", "comparison.json", "comparison.png", "schedule.csv", "report.json"):
        assert (out / f).exists(), f


@pytest.mark.parametrize("argv, words", [
    (["optimize", "--lr", "0.15", "--torque", "275", "--target", "nonsense"], "unknown scheme"),
    (["optimize", "--lr", "0.5", "--torque", "275"], "must be below L"),
    (["optimize", "--lr", "0.0", "--torque", "229.6", "--target", "flying_2"], "not the attractor"),
    (["optimize", "--lr", "0.15", "--torque", "275", "--amin", "-5"], "braking"),
    (["compare-launch", "--lr", "0.15", "--torque", "-3"], "must be > 0"),
    (["optimize", *SMALL, "--max-horizontal", "0.3", "--max-horizontal-factor", "0.01"],
     "give one of them"),
    (["optimize", *SMALL, "--max-horizontal", "0"], "--max-horizontal must be a positive force"),
    (["optimize", *SMALL, "--max-horizontal-factor", "-1"], "must be a positive factor"),
    (["optimize", *SMALL, "--robust", "--max-horizontal", "0.3"], "--robust cannot be combined"),
])
def test_user_errors_exit_2_with_one_line(tmp_path, capsys, argv, words):
    code = main([*argv, "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("bellopt: error:") and words in err and err.count("\n") == 1
