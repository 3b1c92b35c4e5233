"""Problem files: every shipped problem loads; bad input names file, key and what is allowed."""
import glob
import math
from pathlib import Path

import pytest

from bellopt.cli import main
from bellopt.design.problem import ProblemError, load_problem
from bellopt.design.table import robustness_margins

ROOT = Path(__file__).resolve().parents[2]
GOOD = """
name = "t"
[design]
lr = [0.0, 0.02]
torque = 229.6
[target]
schemes = ["falling_2"]
"""


@pytest.mark.parametrize("path", sorted(glob.glob(str(ROOT / "problems" / "*.toml"))))
def test_shipped_problems_load(path):
    p = load_problem(path)
    assert p.schemes and len(p.lr.values()) >= 1 and len(p.torque.values()) >= 1


def test_shipped_problems_cover_the_required_cases():
    probs = {Path(f).stem: load_problem(f) for f in glob.glob(str(ROOT / "problems" / "*.toml"))}
    assert probs["reference"].lr.fixed and probs["reference"].torque.fixed
    assert "flying_2" in probs["flying_redesign"].schemes
    assert len(probs["two_schemes"].schemes) == 2
    assert probs["small_bell"].bell.name != "Heart of Lodz"


def _write(tmp_path, text):
    p = tmp_path / "p.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("text,pattern", [
    (GOOD + "colour = 'red'\n", r"p.toml: unknown key 'colour'"),
    (GOOD.replace("[target]", "[design2]\nx=1\n[target]"), r"unknown key 'design2'"),
    (GOOD.replace("torque = 229.6", "torque = 229.6\ntorq_step = 1"),
     r"unknown key 'torq_step' in \[design\]"),
    (GOOD.replace("torque = 229.6", 'torque = "big"'), r"design.torque must be a number"),
    (GOOD.replace("[0.0, 0.02]", "[0.02, 0.0]"), r"design.lr = \[0.02, 0\] is reversed"),
    (GOOD.replace("[0.0, 0.02]", "0.3"), r"design.lr = 0.3 m is outside"),
    (GOOD.replace("[0.0, 0.02]", "[0.0, 0.02]\nlr_step = 0"), r"lr_step must be a positive"),
    (GOOD.replace('["falling_2"]', '["falling_3"]'),
     r"'falling_3' is not a ringing scheme; allowed: falling_2"),
    (GOOD + "[objective]\nminimise = 'cost'\n", r"objective.minimise = 'cost' is not known"),
    (GOOD + "[motor]\namin = -5.0\n", r"motor.amin = -5.0 N m: .* need motor.braking = true"),
    (GOOD + "[bell]\nmass = 3\n", r"unknown key\(s\) mass in \[bell\]"),
    (GOOD + "[bell]\nbase = 'reference'\nk = 3.0\n", r"\[bell\]: Bell.k must lie in \[0, 1\]"),
    (GOOD + "[bell]\nk = 0.3\n", r"\[bell\]: missing M, m, B_b, B_c, L, l, l_c, alpha, D_c, "
     r"D_b; give them"),
    (GOOD + "[bell]\nfile = 'nowhere.toml'\n", r"bell.file: .*nowhere.toml: no such bell file"),
    ("[design\n", r"not valid TOML"),
    (GOOD + "[motor]\nprofile = 'square'\n", r"\[motor\]: motor profile must be one of cos, flat"),
    (GOOD + "[motor]\nzone_deg = 120\n", r"\[motor\]: the zone's half-width must be below 90"),
])
def test_bad_problem_is_refused(tmp_path, text, pattern):
    with pytest.raises(ProblemError, match=pattern):
        load_problem(_write(tmp_path, text))


def test_cli_bad_problem_exit_2_and_nothing_written(tmp_path, capsys):
    p = _write(tmp_path, GOOD + "colour = 'red'\n")
    results = tmp_path / "results"
    assert main(["solve", str(p), "--results", str(results)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown key 'colour'" in err and "Traceback" not in err
    assert not results.exists()
    assert main(["solve", str(tmp_path / "missing.toml"), "--results", str(results)]) == 2
    assert "no such problem file" in capsys.readouterr().err


def test_robustness_margins():
    import pandas as pd

    lr = [-0.02, -0.01, 0.0, 0.01, 0.02, 0.03]
    cells = pd.DataFrame({"lr": lr * 2, "torque": [100.0] * 6 + [200.0] * 6,
                          "s": ["a", "b", "a", "a", "a", "a"] + ["a"] * 6})
    m_lr, m_torque, lower = robustness_margins(cells, 0.02, 100.0, "a", column="s")
    assert m_lr == pytest.approx(0.01) and lower  # the grid edge at 0.03 is nearer than 'b'
    m_lr, m_torque, lower = robustness_margins(cells, 0.0, 100.0, "a", column="s")
    assert m_lr == pytest.approx(0.01) and m_torque == 0.0 and lower
    m_lr, _, _ = robustness_margins(cells, 0.01, 100.0, "a", column="s")
    assert m_lr == pytest.approx(0.02)


def test_the_motor_table_gives_the_drive_s_zone_and_profile(tmp_path):
    import math

    p = load_problem(_write(tmp_path, GOOD + "[motor]\nzone_deg = 15\nprofile = 'flat'\n"
                                             "amax = 500.0\n"))
    assert p.bell.motor_zone == pytest.approx(math.radians(15)) and p.bell.motor_wavenumber == 0
    assert p.motor.amax == 500.0
    ref = load_problem(_write(tmp_path, GOOD))
    assert ref.bell.motor_zone == math.pi / 15 and ref.bell.motor_wavenumber == 7.5


@pytest.mark.parametrize("table, old, new, value", [
    ("target", "min_margin_T", "min_margin_torque", 25.0),
    ("objective", "min_stability_margin_T", "min_stability_margin_torque", 20.0),
    ("objective.weights", "stability_margin_T", "stability_margin_torque", 2.0),
])
def test_deprecated_problem_keys(tmp_path, capsys, monkeypatch, table, old, new, value):
    import pandas as pd

    from bellopt.design import solver
    from bellopt.design.problem import problem_from_dict

    def read(tab, **keys):
        data = {"design": {"lr": 0.0, "torque": 229.6}, "target": {"schemes": ["falling_2"]}}
        node = data
        for part in tab.split("."):
            node = node.setdefault(part, {})
        node.update(keys)
        return data

    def got(p):
        return {"target": p.min_margin[1], "objective": p.limits.get(new),
                "objective.weights": p.weights.get(new)}[table]

    # the key under its name: no note
    p = problem_from_dict(read(table, **{new: value}))
    assert got(p) == value and p.notes == ()
    # the deprecated name: read as the new key, with a one-line note naming both
    data = read(table, **{old: value})
    p = problem_from_dict(data, where="p.toml")
    assert got(p) == value
    assert p.notes == (f"p.toml: [{table}] {old} is deprecated; read as {new} (rename it in "
                       "the file)",)
    assert old in str(data)  # the caller's dict is left as it was
    # both names: an error naming both
    with pytest.raises(ProblemError, match=rf"\[{table}\] gives both {old} and {new}"):
        problem_from_dict(read(table, **{old: value, new: value}))

    # on the command line: the note on stderr, and exit 2 for both names
    lines = {"target": f"[target]\nschemes = [\"falling_2\"]\n{old} = {value}\n",
             "objective": f"[target]\nschemes = [\"falling_2\"]\n[objective]\n{old} = {value}\n",
             "objective.weights": f"[target]\nschemes = [\"falling_2\"]\n[objective.weights]\n"
                                  f"{old} = {value}\n"}[table]
    (tmp_path / "old.toml").write_text("[design]\nlr = 0.0\ntorque = 229.6\n" + lines)
    monkeypatch.setattr(solver, "solve", lambda problem, **kw: solver.SolveResult(
        "no_candidates", "none", problem, solver.DesignTable(pd.DataFrame(), problem.objective),
        tmp_path, {}))
    assert main(["solve", str(tmp_path / "old.toml"), "--results", str(tmp_path / "r"),
                 "--quiet"]) == 1
    err = capsys.readouterr().err
    assert f"note: {tmp_path / 'old.toml'}: [{table}] {old} is deprecated; read as {new}" in err
    both = lines.replace(f"{old} = {value}", f"{old} = {value}\n{new} = {value}")
    (tmp_path / "both.toml").write_text("[design]\nlr = 0.0\ntorque = 229.6\n" + both)
    assert main(["solve", str(tmp_path / "both.toml"), "--results", str(tmp_path / "r"),
                 "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"gives both {old} and {new}" in err


def test_a_cache_with_the_older_entry_names_reads_like_a_fresh_one(tmp_path):
    """A user's cache.json whose launch and stability entries say l_r, T, ..._T: still hits,
    read with the design table's names."""
    import json

    from bellopt.continuation.design import DesignStability
    from bellopt.design.solver import _Cache

    margin = {"margin": 63.3, "lower_bound": False, "below": None, "above": None}
    old = {"launch-key": {"l_r": 0.0, "T": 229.6, "scheme": "falling_2", "status": "ok"},
           "stability-key": {"stability_margin_T": 63.3, "stability_margin_lr": 0.059,
                             "stability_margin_is_lower_bound": False,
                             "basin_stability": math.nan, "margin_T": margin,
                             "margin_lr": margin, "basin": None},
           "quadratic-key": [136.9, 459.2]}
    (tmp_path / "cache.json").write_text(json.dumps(old))
    c = _Cache(tmp_path / "cache.json")
    assert c.get("launch-key") == {"lr": 0.0, "torque": 229.6, "scheme": "falling_2",
                                   "status": "ok"}
    st = DesignStability.from_dict(c.get("stability-key"))
    assert st.stability_margin_torque == 63.3 and st.margin_torque.margin == 63.3
    assert c.get("quadratic-key") == [136.9, 459.2] and c.hits == 3
