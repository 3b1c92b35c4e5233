"""The result contract: ``status``/``message`` on results, ``to_pandas`` where there are rows,
and every task's entry function reachable from ``import bellopt``."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import pandas as pd

import bellopt
from bellopt.classify import Classification
from bellopt.diagram import Diagram, Grid
from bellopt.diagram.compute import table_status
from bellopt.optimize import LaunchResult, LaunchSettings
from bellopt.params import heart_of_lodz
from bellopt.sim.schedules import PiecewiseConstant


def _table(statuses):
    return pd.DataFrame({"cell": range(len(statuses)), "status": statuses,
                         "message": ["" if s == "ok" else f"stopped at cell {i}"
                                     for i, s in enumerate(statuses)]})


def test_table_status_counts_the_unfinished_cells():
    assert table_status(_table(["ok", "ok"])) == ("ok", "")
    status, message = table_status(_table(["ok", "step_too_small", "error", "error"]))
    assert status == "incomplete"
    assert message == ("3 cell(s) did not finish (status error, step_too_small); "
                       "e.g. cell 1: stopped at cell 1")


def test_diagram_has_status_and_message():
    d = Diagram(table=_table(["ok", "error"]), grid=Grid(), judge="settled", at=2400.0,
                window=120.0, launch="Constant()", bell=heart_of_lodz(), early_stop=None)
    assert d.status == "incomplete" and d.message.startswith("1 cell(s) did not finish")


def test_classification_status_says_whether_a_period_was_found():
    kw = dict(scheme="other", judge="settled", impacts_per_period=0, sides=(), courses=(),
              periodicity_error=math.nan, bell_amplitude=0.1, clapper_amplitude=0.1,
              max_energy_dissipated=0.0, transient_time=math.nan, window=(0.0, 1.0),
              message="no period")
    assert Classification(period=math.nan, **kw).status == "no_period"
    assert Classification(period=2.0, **kw).status == "ok"
    assert "status" not in Classification(period=2.0, **kw).to_dict()  # the file format is unchanged


def test_launch_result_to_pandas_gives_the_pushes():
    rows = ((1.0, 1.5, 400.0), (3.0, 3.25, -120.0))
    df = LaunchResult(status="ok", message="", schedule=PiecewiseConstant(rows)).to_pandas()
    assert list(df.columns) == ["t_start", "t_end", "amplitude"]
    assert [tuple(r) for r in df.itertuples(index=False)] == list(rows)
    assert len(LaunchResult(status="unreachable", message="no").to_pandas()) == 0


def test_every_entry_function_is_reachable_from_the_package():
    for name in ("compute_diagram", "compute_best_diagram", "compare_launches",
                 "optimize_launch", "optimize_robust_launch", "basin_stability",
                 "coexistence_map", "continue_orbit", "find_orbit", "evaluate_launches", "solve"):
        assert callable(getattr(bellopt, name)), name
        assert name in dir(bellopt) and name in bellopt.__all__


def test_import_bellopt_leaves_the_task_layers_unloaded():
    code = ("import sys, bellopt; print(sorted(m for m in sys.modules if m.split('.')[:2] in "
            "(['bellopt', 'control'], ['bellopt', 'optimize'], ['bellopt', 'design'])))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_design_stability_and_selecting_launch_keep_their_file_keys():
    from bellopt.continuation.design import DesignStability, SelectingLaunch

    margin = {"margin": 63.3, "lower_bound": False,
              "below": {"value": 166.3, "kind": "branch_point"}, "above": None}
    basin = {"status": "ok", "message": "75.0% of 4 disturbances return to falling_2",
             "scheme": "falling_2", "lr": 0.0, "torque": 229.6, "n": 4, "seed": 0,
             "share": 0.75, "per_kind": {"bell_velocity": {"n": 4, "returned": 3, "share": 0.75,
                                                           "goes_to": {"falling_1": 1}}},
             "options": {"bell_velocity": 0.3, "clapper_angle": 0.15, "clapper_velocity": 0.5,
                         "dip_min": 2.0, "dip_max": 5.0, "return_tol": 1e-3, "t_max": 600.0,
                         "check_every": 30.0, "scale_with_bell": False},
             "wall_time": 12.5}
    ok = {"stability_margin_torque": 63.3, "stability_margin_lr": 0.059,
          "stability_margin_is_lower_bound": False, "basin_stability": 0.75,
          "margin_torque": margin, "margin_lr": dict(margin, lower_bound=True, below=None),
          "basin": basin}
    got = DesignStability.from_dict(ok)
    assert got.status == "ok" and got.margin_torque.below.kind == "branch_point"
    assert got.margin_lr.status == "lower_bound" and got.margin_torque.above is None
    assert got.basin.share == 0.75 and got.basin.per_kind["bell_velocity"]["returned"] == 3
    assert list(got.to_dict().items()) == list(ok.items())
    # through JSON (as the cache and summary.json hold it): the same keys and values
    again = DesignStability.from_dict(json.loads(json.dumps(got.to_dict())))
    assert again == got and json.dumps(again.to_dict()) == json.dumps(ok)
    # a basin summary's options are kept as stored (one from before scale_with_bell too)
    older = dict(ok, basin=dict(basin, options={k: v for k, v in basin["options"].items()
                                                if k != "scale_with_bell"}))
    assert json.dumps(DesignStability.from_dict(older).to_dict()) == json.dumps(older)
    none = {"stability_margin_torque": math.nan, "stability_margin_lr": math.nan,
            "stability_margin_is_lower_bound": False, "basin_stability": math.nan,
            "error": "no orbit"}
    got = DesignStability.from_dict(none)
    assert got.status == "no_orbit" and got.message == "no orbit" and got.margin_torque is None
    assert got.basin is None
    assert list(got.to_dict()) == list(none) and got.to_dict()["error"] == "no orbit"
    sel = {"launch": None, "hold_torque": math.nan, "hold_time": math.nan, "validated": False}
    got = SelectingLaunch.from_dict(sel)
    assert got.status == "not_found" and list(got.to_dict()) == list(sel)
    assert SelectingLaunch.from_dict(dict(sel, launch="constant", validated=True)).status == "ok"


def test_robustness_entry_and_robust_search_render_the_report_keys():
    from dataclasses import fields

    from bellopt.optimize.results import RobustnessEntry, RobustSearch, Validation
    from bellopt.robust.evaluate import LaunchRobustness

    s = LaunchRobustness(launch="optimised", nominal=20.0, median=21.0, p95=25.0, worst=26.0,
                         on_target_2min_share=1.0, on_target_settled_share=1.0, n_plants=2,
                         n_missed=0, worst_peak_torque=400.0, robust=True, reason="within")
    rows = ({"launch": "optimised", "plant": "nominal"},)
    entry = RobustnessEntry(status="ok", message="", summary=s, uncertainty={"plants": 2},
                            criterion={"ratio_to_nominal": 1.5, "limit_s": 120.0}, plants=rows)
    d = entry.to_dict()
    assert list(d) == [f.name for f in fields(LaunchRobustness)] + ["uncertainty", "criterion",
                                                                    "plants"]
    assert d["plants"] == list(rows) and d["worst"] == 26.0
    v = Validation(passed=True, transient_time=20.0, scheme_2min="a", scheme_settled="a")
    assert v.to_dict()["robustness"] == {} and v.robust is None
    v = v.with_robustness(entry)
    assert v.robust is True and v.to_dict()["robustness"] == d
    search = RobustSearch(status="ok", message="", objective="o", scenarios=("nominal",),
                          dropped_scenarios=(), selection_plants=("c1",), solves=({"passes": 7},),
                          candidates=({"candidate": "a", "selection_worst": 30.0,
                                       "selection_p95": 29.0, "nominal": 20.0, "missed": 0},),
                          kept="a", k_periods=6)
    settings = LaunchSettings(amax=400.0, amin=0.0, extra={"robust": search}).to_dict()
    assert list(settings)[-1] == "robust" and settings["robust"] == search.to_dict()
    assert list(search.to_dict()) == ["objective", "scenarios", "dropped_scenarios",
                                      "selection_plants", "solves", "candidates", "kept",
                                      "k_periods"]
    assert list(search.to_pandas()["candidate"]) == ["a"]


def test_ipopt_solution_is_typed_with_status_message_and_to_dict():
    import numpy as np

    from bellopt.optimize.nlp import IPOPT_HINTS, IpoptSolution

    sol = IpoptSolution(w=np.array([1.0, 2.5]), f=3.0, status="Infeasible_Problem_Detected",
                        success=False, iterations=12, wall_time=0.5, n_variables=2,
                        n_constraints=1, g_violation=0.1)
    assert sol.message == "Infeasible_Problem_Detected: " + IPOPT_HINTS[sol.status]
    d = sol.to_dict()
    assert d["w"] == [1.0, 2.5] and d["status"] == sol.status and d["iterations"] == 12
