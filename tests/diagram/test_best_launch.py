"""The best-launch 2-minute diagram: launch family, table, replay, CLI."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import bellopt
from bellopt.cli import main
from bellopt.diagram import Axis, Grid, compute_diagram
from bellopt.diagram.best import BEST_COLUMNS, compute_best_diagram, launch_comparison
from bellopt.launches import AmaxRule, landing_launch, pumping_turns
from bellopt.params import ParameterError
from bellopt.sim.schedules import PiecewiseConstant, QuadraticLaunch

# l_r = -1 m settles in flying_2 at these torques (constant drive never shows it at 2 min);
# l_r = 0 rings falling_2 under constant drive
SMALL = Grid(x=Axis("lr", -1.0, 0.0, 1.0), y=Axis("torque", 550, 600, 50))
RESULTS = Path(__file__).resolve().parents[2] / "results" / "diagrams" / "perceived_2min_best"


@pytest.fixture(scope="module")
def best(tmp_path_factory):
    out = tmp_path_factory.mktemp("best")
    return compute_best_diagram(SMALL, workers=1, out_dir=out), out


def _replay(lr, torque, schedule):
    res = bellopt.simulate(lr=lr, torque=torque, t_end=120.0, launch=schedule)
    return bellopt.classify(res, judge="perceived").scheme


def test_amax_rule_default_is_twice_t_or_the_quadratic_peak():
    r = AmaxRule()
    assert r(300.0, 0.0) == 600.0
    assert r(600.0, -1.0) == pytest.approx(QuadraticLaunch().peak(600.0, -1.0))
    assert r(600.0, -1.0) == pytest.approx(600 * (1 + 3.0 ** 2))
    assert AmaxRule.parse("factor:3")(200.0, -1.0) == 600.0
    assert AmaxRule.parse("fixed:900")(200.0, 0.0) == 900.0
    for bad in ("factor:x", "twice", "fixed:-1"):
        with pytest.raises(ParameterError):
            AmaxRule.parse(bad)


def test_landing_hits_the_wanted_amplitude():
    bell = bellopt.heart_of_lodz()
    t, amp = pumping_turns(bell, lr=-1.0, torque=600.0, amax=1200.0, t_end=60.0)
    assert np.all(np.diff(amp[:8]) > 0)  # pumping makes every swing larger
    j = int(np.nonzero(amp >= 0.8)[0][0])
    sched, a, shots = landing_launch(bell, lr=-1.0, torque=600.0, amax=1200.0,
                                     t_switch=float(t[j - 2]), pushes=2, amplitude=0.8)
    assert 0 < a <= 1200.0 and shots == 11
    res = bellopt.simulate(bell, lr=-1.0, torque=600.0, t_end=sched.rows[-1][1] + 0.01,
                           launch=sched)
    turns = res.events.select("bell_turn")
    # the last turning point of the launch has the wanted amplitude (bisection to 1200/2**10 N m)
    assert abs(turns.x_before[-1, 0]) == pytest.approx(0.8, abs=5e-3)


def test_table_columns_and_flying_cells_land(best):
    d, _ = best
    t = d.table
    assert len(t) == 4 and list(t["cell"]) == [0, 1, 2, 3]
    for col in ("scheme", "status", "launch_kind", "launch_time", "peak_torque") + BEST_COLUMNS:
        assert col in t.columns, col
    fly = t[t["lr"] == -1.0]
    assert (fly["target_scheme"] == "flying_2").all()
    assert (fly["scheme_constant"] != "flying_2").all()  # constant drive does not get there
    assert (fly["scheme"] == "flying_2").all() and (fly["launch_kind"] == "landing").all()
    assert (fly["launch_time"] < 80).all() and (fly["peak_torque"] <= fly["amax"] + 1e-9).all()
    ref = t[t["lr"] == 0.0]
    assert (ref["launch_kind"] == "constant").all() and (ref["launch_time"] == 0).all()
    assert (ref["scheme"] == ref["target_scheme"]).all()
    comp = launch_comparison(d).set_index("scheme")
    assert comp.loc["total", "settled"] == 4 and comp.loc["total", "best"] == 4
    assert comp.loc["flying_2", "constant"] == 0


def test_the_constant_columns_are_the_plain_constant_diagram(best):
    d, _ = best
    plain = compute_diagram(SMALL, judge="perceived", workers=1)
    assert list(d.table["scheme_constant"]) == list(plain.table["scheme"])


def test_every_cell_replays_to_its_scheme_from_launches_csv(best):
    d, out = best
    lt = pd.read_csv(out / "launches.csv")
    assert list(lt.columns) == ["cell", "t_start", "t_end", "amplitude"]
    for _, row in d.table.iterrows():
        sched = PiecewiseConstant.from_csv(out / "launches.csv", cell=int(row["cell"]))
        if row["launch_kind"] == "quadratic":
            sched = QuadraticLaunch()
        assert _replay(row["lr"], row["torque"], sched) == row["scheme"]


def test_rerun_resumes_to_the_same_table(best):
    d, out = best
    again = compute_best_diagram(SMALL, workers=1, out_dir=out)
    assert again.stats["cells_resumed"] == 4 and again.stats["cells_computed"] == 0
    pd.testing.assert_frame_equal(again.table.drop(columns="launch_cpu"),
                                  d.table.drop(columns="launch_cpu"))


def test_a_failing_cell_is_a_row_and_the_run_goes_on(monkeypatch):
    import bellopt.diagram.best as db

    real = db.best_launch

    def flaky(judge, **kw):
        if kw["torque"] == 600.0 and kw["lr"] == 0.0:
            raise RuntimeError("boom")
        return real(judge, **kw)

    monkeypatch.setattr(db, "best_launch", flaky)
    d = compute_best_diagram(Grid(x=Axis("lr", -0.1, 0.0, 0.1), y=Axis("torque", 550, 600, 50)),
                             workers=1)
    bad = d.table[d.table["status"] == "error"]
    assert list(bad["cell"]) == [3] and "boom" in bad["message"].iloc[0]
    assert (d.table.drop(index=bad.index)["status"] == "ok").all()


def test_targets_read_from_a_settled_diagram_must_cover_the_grid(tmp_path):
    settled = compute_diagram(Grid(x=Axis("lr", 0.0, 0.1, 0.1), y=Axis("torque", 550, 600, 50)),
                              workers=1, out_dir=tmp_path / "s")
    d = compute_best_diagram(Grid(x=Axis("lr", 0.0, 0.0, 0.1), y=Axis("torque", 600, 600, 50)),
                             target_from=tmp_path / "s", workers=1)
    assert d.table["target_scheme"].iloc[0] == settled.table["scheme"].iloc[2]
    with pytest.raises(ParameterError, match="no cell at"):
        compute_best_diagram(Grid(x=Axis("lr", -0.5, 0.0, 0.5), y=Axis("torque", 600, 600, 50)),
                             target_from=tmp_path / "s", workers=1)
    perceived = compute_diagram(settled.grid, judge="perceived", workers=1, out_dir=tmp_path / "p")
    with pytest.raises(ParameterError, match="settled"):
        compute_best_diagram(perceived.grid, target_from=tmp_path / "p", workers=1)


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("argv, fragment", [
    (["--launch", "best"], "--judge perceived"),
    (["--launch", "best", "--judge", "perceived", "--amax-rule", "triple"], "--amax-rule"),
    (["--launch", "best", "--judge", "perceived", "--target-from", "nosuch"], "no such"),
])
def test_cli_rejects_bad_best_launch_options(capsys, tmp_path, argv, fragment):
    code, _, err = run_cli(capsys, "diagram", "--lr", "0", "0.1", "0.1", "--torque", "600",
                           "650", "50", *argv, "--out", tmp_path / "o")
    assert code == 2 and err.startswith("bellopt: error: ") and fragment in err, err
    assert "Traceback" not in err and not (tmp_path / "o" / "chunks").exists()


def test_cli_best_writes_every_file_and_a_cell_replays(capsys, tmp_path, best):
    _, src = best
    code, out, err = run_cli(capsys, "diagram", "--lr", "-1", "0", "1", "--torque", "550", "600",
                             "50", "--judge", "perceived", "--launch", "best", "--quiet",
                             "--workers", "1", "--out", tmp_path / "o")
    assert code == 0, err
    for f in ("diagram.csv", "launches.csv", "comparison.csv", "comparison.png",
              "diff_vs_quadratic.png", "diff_vs_quadratic.csv", "diagram.png"):
        assert (tmp_path / "o" / f).stat().st_size > 0, f
    assert "flying_2" in out
    code, out, err = run_cli(capsys, "classify", "--lr", "-1", "--torque", "600", "--at", "120",
                             "--judge", "perceived", "--launch", tmp_path / "o" / "launches.csv",
                             "--cell", "2")
    assert code == 0 and out.startswith("flying_2"), out + err
    code, _, err = run_cli(capsys, "simulate", "--duration", "1", "--launch",
                           tmp_path / "o" / "launches.csv")
    assert code == 2 and "--cell" in err


@pytest.mark.skipif(not (RESULTS / "launches.csv").exists(), reason="no shipped best diagram")
def test_shipped_best_diagram_replays_on_a_sample_of_cells():
    t = pd.read_csv(RESULTS / "diagram.csv", keep_default_na=False, na_values=[""])
    launched = t[t["launch_kind"].isin(["landing", "pumping", "quadratic"])]
    sample = pd.concat([launched.sample(min(20, len(launched)), random_state=1),
                        t.sample(10, random_state=2)])
    for _, row in sample.iterrows():
        sched = PiecewiseConstant.from_csv(RESULTS / "launches.csv", cell=int(row["cell"]))
        if row["launch_kind"] == "quadratic":
            sched = QuadraticLaunch()
        assert _replay(row["lr"], row["torque"], sched) == row["scheme"], row["cell"]
