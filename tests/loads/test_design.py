"""Design problems with a [belfry] table: load columns, limits, the load objective."""
import pandas as pd
import pytest

from bellopt.design.problem import ProblemError, load_problem
from bellopt.design.solver import solve
from bellopt.loads.belfry import LOAD_DESIGN_COLUMNS

PROBLEM = """
name = "belfry_small"
[design]
lr = [0.0, 0.1]
lr_step = 0.1
torque = [225.0, 250.0]
torque_step = 25.0
[target]
schemes = ["falling_2"]
[objective]
minimise = "horizontal_load"
[belfry]
max_horizontal = {limit}      # kN
modes = [{{frequency = 3.5, damping = 0.02, mass = 2.0e5}}]
[outputs]
optimise_launch = false
figures = false
settled_at = 900.0
"""


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    d = tmp_path_factory.mktemp("belfry")
    (d / "p.toml").write_text(PROBLEM.format(limit=1.5))
    return solve(load_problem(d / "p.toml"), results_dir=d / "results", workers=1,
                 progress=False)


def test_load_columns_limits_and_objective(solved):
    t = pd.read_csv(solved.out_dir / "design_table.csv")
    assert set(LOAD_DESIGN_COLUMNS) <= set(t.columns)
    assert len(t) >= 2
    ok = t[t["belfry_ok"]]
    bad = t[~t["belfry_ok"]]
    # The limit is checked on the worst of launch and settled peaks.
    worst = t[["peak_horizontal_kN", "launch_peak_horizontal_kN"]].max(axis=1)
    assert ((worst > 1.5) == ~t["belfry_ok"]).all()
    assert len(bad) and len(ok)
    assert bad["belfry_violations"].str.contains("max_horizontal").all()
    # Designs within the limits first, each group by smallest horizontal load.
    assert t["belfry_ok"].tolist() == sorted(t["belfry_ok"].tolist(), reverse=True)
    assert ok["peak_horizontal_kN"].is_monotonic_increasing
    assert solved.summary["best"]["belfry_ok"]
    assert (t["sway_mm"] > 0).all() and (t["frequency_margin"] >= 0).all()


@pytest.mark.parametrize("body,word", [
    ("max_horizontal_N = 3000", "unknown key"),
    ("max_horizontal_factor = 2500", "factor of the weight"),
    ("max_horizontal = -1", "positive"),
    ("modes = [[1.5, 1.5, 2e5]]", "damping"),
    ("modes = [[0, 0.02, 2e5]]", "frequency"),
    ("max_sway = 5", "needs the tower"),
])
def test_bad_belfry_table_is_refused(tmp_path, body, word):
    text = PROBLEM.split("[belfry]")[0] + "[belfry]\n" + body + "\n"
    (tmp_path / "p.toml").write_text(text)
    with pytest.raises(ProblemError, match=word):
        load_problem(tmp_path / "p.toml")


def test_min_margins_mark_designs_and_decide_the_best(solved, tmp_path):
    """``[target] min_margin_lr/_torque``: designs short of either margin get ``margin_ok =
    False``, come after those that meet both and are never the best."""
    t0 = pd.read_csv(solved.out_dir / "design_table.csv")
    # the grid's smallest lr margin and its largest torque margin: some designs fall short
    lr_need = float(t0["robustness_margin_lr"].min())
    T_need = float(t0["robustness_margin_torque"].max())
    text = PROBLEM.format(limit=1.5).replace(
        'schemes = ["falling_2"]',
        f'schemes = ["falling_2"]\nmin_margin_lr = {lr_need}\nmin_margin_torque = {T_need}')
    p = solved.out_dir.parent.parent / "p_margins.toml"
    p.write_text(text)
    got = solve(load_problem(p), results_dir=solved.out_dir.parent, workers=1, progress=False)
    t = pd.read_csv(got.out_dir / "design_table.csv")
    meets = (t["robustness_margin_lr"] >= lr_need - 1e-12) & (t["robustness_margin_torque"] >= T_need - 1e-9)
    assert (t["margin_ok"] == meets).all()
    assert 0 < meets.sum() < len(t)  # the limits cut: the check could fail either way
    ok = (t["margin_ok"] & t["belfry_ok"]).tolist()
    assert ok == sorted(ok, reverse=True)
    if any(ok):
        assert got.summary["best"]["margin_ok"] and got.summary["best"]["belfry_ok"]
    else:
        assert got.status == "no_candidates" and "[target] margins" in got.message


@pytest.mark.parametrize("value", ["-0.1", "nan"])
def test_a_bad_min_margin_is_refused(tmp_path, value):
    text = PROBLEM.format(limit=1.5).replace(
        'schemes = ["falling_2"]', f'schemes = ["falling_2"]\nmin_margin_lr = {value}')
    (tmp_path / "p.toml").write_text(text)
    with pytest.raises(ProblemError, match="min_margin_lr"):
        load_problem(tmp_path / "p.toml")


def test_shipped_belfry_redesign_recommends_a_design_within_its_margins_and_limits():
    """The shipped tower redesign: its first row (the recommended design) meets the
    problem's margins and belfry limits, and no design that misses them comes before
    one that meets them."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    prob = load_problem(root / "problems" / "belfry_redesign.toml")
    t = pd.read_csv(root / "results" / "belfry_redesign" / "design_table.csv")
    assert prob.min_margin == (0.1, 50.0)
    best = t.iloc[0]
    assert best["robustness_margin_lr"] >= prob.min_margin[0] - 1e-12
    assert best["robustness_margin_torque"] >= prob.min_margin[1] - 1e-9
    assert best["belfry_ok"] and best["margin_ok"] and best["scheme"] == "falling_2"
    ok = (t["margin_ok"] & t["belfry_ok"]).tolist()
    assert ok == sorted(ok, reverse=True)
    # the smallest horizontal load among the designs that meet everything
    assert best["peak_horizontal_kN"] == t.loc[t["margin_ok"] & t["belfry_ok"],
                                               "peak_horizontal_kN"].min()
