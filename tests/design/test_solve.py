"""`bellopt solve` end to end on a small problem: outputs, provenance, reuse."""
import json
from pathlib import Path

import pandas as pd
import pytest

from bellopt.cli import main
from bellopt.design.problem import load_problem
from bellopt.design.recommend import LAUNCH_KINDS
from bellopt.design.solver import solve
from bellopt.design.table import DESIGN_COLUMNS

SMALL = """
name = "small"
description = "test"
[design]
lr = [0.0, 0.02]
lr_step = 0.02
torque = [225.0, 250.0]
torque_step = 25.0
[target]
schemes = ["falling_2"]
[objective]
minimise = "impact_energy"
[outputs]
optimise_launch = false
settled_at = 900.0
"""


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    d = tmp_path_factory.mktemp("solve")
    (d / "small.toml").write_text(SMALL)
    res = solve(load_problem(d / "small.toml"), results_dir=d / "results", workers=1,
                progress=False)
    return d, res


def test_outputs_and_table(solved):
    d, res = solved
    out = d / "results" / "small"
    assert res.status == "ok" and res.out_dir == out
    for f in ("design_table.csv", "design_table.md", "summary.json", "diagram_settled.png",
              "diagram_perceived.png"):
        assert (out / f).stat().st_size > 0
    t = pd.read_csv(out / "design_table.csv")
    assert tuple(t.columns) == DESIGN_COLUMNS
    assert len(t) >= 2 and set(t["scheme_settled"]) == {"falling_2"}
    # sorted by the objective: smallest impact energy first
    assert t["max_energy_dissipated"].is_monotonic_increasing
    assert (t["robustness_margin_lr"] >= 0).all() and (t["robustness_margin_torque"] >= 0).all()
    assert t["transient_constant"].between(0, 900).all()
    s = json.loads((out / "summary.json").read_text())
    prov = s["provenance"]
    assert prov["bellopt"] and prov["casadi"] and "ipopt" in prov
    assert "optimise_launch = false" in prov["problem_source"]
    assert set(s["timings_s"]) >= {"diagram_settled", "diagram_perceived", "candidates"}


def test_rerun_reuses_and_gives_the_same_table(solved):
    d, first = solved
    again = solve(load_problem(d / "small.toml"), results_dir=d / "results", workers=1,
                  progress=False)
    pd.testing.assert_frame_equal(again.table.frame, first.table.frame)
    assert again.summary["cache_hits"] >= len(first.table)
    assert again.summary["timings_s"]["diagram_settled"] < first.summary["timings_s"]["diagram_settled"]


def test_cli_solve(solved, capsys):
    d, _ = solved
    code = main(["solve", str(d / "small.toml"), "--results", str(d / "cli"), "--quiet",
                 "--workers", "1"])
    assert code == 0
    out = capsys.readouterr().out
    assert "small: ok" in out and "best: l_r" in out
    assert (d / "cli" / "small" / "design_table.md").exists()


def test_two_schemes_by_torque_gives_a_yoke_summary(tmp_path):
    text = SMALL.replace('name = "small"', 'name = "two"').replace(
        'schemes = ["falling_2"]', 'schemes = ["falling_1", "falling_2"]').replace(
        "torque = [225.0, 250.0]", "torque = [150.0, 275.0]")
    (tmp_path / "two.toml").write_text(text)
    res = solve(load_problem(tmp_path / "two.toml"), results_dir=tmp_path, workers=1,
                progress=False)
    assert res.status == "ok"
    yokes = pd.read_csv(tmp_path / "two" / "yokes.csv")
    assert len(yokes) >= 1
    # every listed yoke gives both schemes, falling_1 below falling_2 in torque
    assert (yokes["cells_falling_1"] > 0).all() and (yokes["cells_falling_2"] > 0).all()
    assert (yokes["torque_min_falling_1"] < yokes["torque_max_falling_2"]).all()
    assert set(res.table.frame["scheme"]) == {"falling_1", "falling_2"}
    assert "Yokes that give every wanted scheme" in (tmp_path / "two" / "design_table.md").read_text()


def test_candidates_replayed_on_plants_are_written_as_the_pareto_front(tmp_path):
    """A solve whose candidate is replayed on sampled plants writes pareto_front.csv: the
    design table's rows with a worst transient, with the ranking columns."""
    bell = json.dumps(str(Path(__file__).resolve().parents[2] / "problems" / "bells"
                          / "bell_150kg.toml"))
    (tmp_path / "p.toml").write_text(
        f'name = "front"\n[bell]\nfile = {bell}\n[design]\nlr = 0.02\ntorque = 14.0\n'
        '[target]\nschemes = ["falling_2"]\n[objective]\nminimise = "launch_time"\n'
        'candidates = 1\n[uncertainty]\nplants = 2\nD_b = 0.1\n[outputs]\n'
        'optimise_launch = true\nfigures = false\nsettled_at = 900.0\n')
    res = solve(load_problem(tmp_path / "p.toml"), results_dir=tmp_path / "out", workers=1,
                progress=False)
    assert res.status == "ok"
    front = pd.read_csv(res.out_dir / "pareto_front.csv")
    table = pd.read_csv(res.out_dir / "design_table.csv")
    replayed = table[table["transient_worst"].notna()].reset_index(drop=True)
    assert len(front) == len(replayed) == 1
    pd.testing.assert_frame_equal(front, replayed)
    assert bool(front.loc[0, "pareto"]) and front.loc[0, "recommended_launch"] in LAUNCH_KINDS


def test_a_launch_not_found_leaves_no_schedule_of_an_earlier_run(tmp_path, monkeypatch):
    """Where the launch optimisation finds nothing, the schedule and the comparison figure an
    earlier run wrote for the same design are removed: left, they would pass for this run's."""
    from types import SimpleNamespace

    import bellopt.design.solver as solver

    (tmp_path / "small.toml").write_text(SMALL)
    problem = load_problem(tmp_path / "small.toml")
    out = tmp_path / "out"
    stale = [out / "launches" / f"lr+0.000_T225_{n}" for n in
             ("schedule.csv", "schedule.units.json", "launches.png")]
    for f in stale:
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text("an earlier run's file")
    failed = SimpleNamespace(ok=False, schedule=None)
    comp = SimpleNamespace(optimisation=failed, rows=[], robustness=SimpleNamespace(
        summaries=[], to_pandas=lambda: pd.DataFrame({"plant": ["nominal"]})))
    monkeypatch.setattr(solver, "_compare_at", lambda *a, **k: (comp, {}))
    monkeypatch.setattr(solver, "_launch_entry", lambda *a, **k: {"status": "solver_failed"})
    monkeypatch.setattr(solver, "_pushes", lambda *a, **k: pd.DataFrame({"launch": []}))
    monkeypatch.setattr(solver, "_launch_figures", lambda *a, **k: [])
    entry = solver._launch(problem, 0.0, 225.0, "falling_2", solver._Cache(out / "cache.json"),
                           60.0, out)
    assert "schedule_file" not in entry
    assert [f.name for f in stale if f.exists()] == []
    assert (out / entry["pushes_file"]).exists() and (out / entry["plants_file"]).exists()


def test_an_impossible_motor_amplitude_is_named_with_the_problem_file(tmp_path):
    """amax = 1e300 N m passes the file's checks (a positive number) and only the launch
    optimisation finds it impossible: the error names the problem file and the design."""
    from bellopt.design.problem import ProblemError

    text = SMALL.replace("optimise_launch = false", "optimise_launch = true") + (
        "[motor]\namax = 1e300\n")
    (tmp_path / "amax.toml").write_text(text)
    with pytest.raises(ProblemError, match=r"^amax\.toml: the launch at l_r = .*amax = 1e\+300"):
        solve(load_problem(tmp_path / "amax.toml"), results_dir=tmp_path / "out", workers=1,
              progress=False)
