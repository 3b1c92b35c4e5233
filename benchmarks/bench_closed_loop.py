"""Closed-loop launch controller on the four launch problems, over a plant sample.

For each ``problems/launch_*.toml`` the controller is made from the shipped
open-loop optimum (``results/launch/<name>/schedule.csv``) and run in closed
loop on the nominal plant and the plants of ``bellopt.robust.sample_plants`` over
the default uncertainty set (corners, then Sobol); the open-loop optimum is
replayed on the same plants. Prints a Markdown table and writes
``results/closed_loop/bench.json``. Timings are wall times on a shared
machine (other jobs running): compare them with the open-loop replay time
printed next to them, measured in the same process.

    python benchmarks/bench_closed_loop.py [--plants N] [--seed S] [--jobs J]
        [--microphone SIGMA] [--out FILE] [PROBLEM ...]

``--microphone 0.003``: the controller also hears the clapper's strikes (impact
times with 3 ms noise); default: the angle encoder only.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bellopt.classify import classify
from bellopt.control import EstimatorSettings, controller_from_schedule
from bellopt.control.staged import table
from bellopt.params import heart_of_lodz
from bellopt.robust import UncertaintySet, nominal_plant, sample_plants
from bellopt.sim.schedules import PiecewiseConstant
from bellopt.sim.simulator import simulate

PROBLEMS = {"falling_2_reference": "launch_falling_2_reference",
            "flying_2_low_lr": "launch_flying_2_low_lr", "double_kiss": "launch_double_kiss",
            "falling_1": "launch_falling_1"}


def _controller(name, microphone=0.0):
    rep = json.loads((ROOT / "results/launch" / name / "report.json").read_text())
    sched = PiecewiseConstant.from_csv(ROOT / "results/launch" / name / "schedule.csv")
    ctl = controller_from_schedule(heart_of_lodz(), lr=rep["lr"], torque=rep["torque"],
                                   target=rep["target"], schedule=sched,
                                   amin=rep["settings"]["amin"], amax=rep["settings"]["amax"],
                                   estimator=EstimatorSettings(sigma_impact=microphone))
    return ctl, sched, rep


def _open_loop(plant, sched, torque, target):
    g = plant.torque_gain
    t0 = time.perf_counter()
    run = simulate(plant.bell, lr=plant.lr, torque=g * torque, t_end=2400.0,
                   launch=table(sched.rows, g))
    wall = time.perf_counter() - t0
    c = classify(run)
    return (c.transient_time if c.scheme == target else math.nan), c.scheme, wall


def _plants(ctl, n: int, seed: int) -> list:
    """The nominal plant, then the robustness package's sample of the default set."""
    return [nominal_plant(ctl.bell, ctl.lr),
            *sample_plants(UncertaintySet(), ctl.bell, ctl.lr, n=n, seed=seed)]


def _one(args):
    name, i, n_plants, seed, microphone = args
    ctl, sched, _ = _controller(name, microphone)
    plant = _plants(ctl, n_plants, seed)[i]
    res = ctl.run(plant)
    ol, ol_scheme, ol_wall = _open_loop(plant, sched, ctl.torque, ctl.target)
    cmd = [a for _, _, a in res.commanded]
    out = {"problem": name, "plant": plant.label, "status": res.status,
           "transient": res.transient_time if res.status == "ok" else math.nan,
           "transient_any": res.transient_time, "scheme_2min": res.scheme_2min,
           "scheme_settled": res.scheme_settled, "pushes": len(cmd),
           "within_bounds": bool(all(ctl.amin <= a <= ctl.amax for a in cmd)),
           "decision_median": float(np.median(res.decision_times)),
           "decision_max": float(np.max(res.decision_times)), "wall": res.wall_time,
           "budget_hits": int(sum(p.get("budget_hit", False) for p in res.pushes)),
           "open_loop": ol, "open_loop_scheme": ol_scheme, "open_loop_wall": ol_wall}
    if res.status != "ok":
        # Does any launch reach the target on this plant? (constant and quadratic from rest)
        found = []
        for s in ("constant", "quadratic"):
            r = simulate(plant.bell, lr=plant.lr, torque=plant.torque_gain * ctl.torque,
                         t_end=2400.0, launch=s)
            found.append(f"{s}: {classify(r).scheme}")
        out["other_launches"] = "; ".join(found)
    return out


def _stats(v):
    v = np.asarray(v, float)
    bad = ~np.isfinite(v)
    if bad.any():
        return {"median": math.nan, "p95": math.nan, "worst": math.inf, "n_failed": int(bad.sum())}
    return {"median": float(np.median(v)), "p95": float(np.percentile(v, 95)),
            "worst": float(np.max(v)), "n_failed": 0}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problems", nargs="*", default=list(PROBLEMS))
    ap.add_argument("--plants", type=int, default=64,
                    help="plants sampled from the default uncertainty set (plus the nominal one)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--microphone", type=float, default=0.0, metavar="SIGMA",
                    help="the controller also hears impact times with this noise, s "
                         "(default 0: angle encoder only)")
    ap.add_argument("--out", type=Path, default=ROOT / "results/closed_loop/bench.json")
    a = ap.parse_args(argv)
    tasks = [(p, i, a.plants, a.seed, a.microphone) for p in a.problems
             for i in range(1 + a.plants)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(_one, tasks))
    summary = []
    print("| problem | open-loop optimum (nominal) | closed loop nominal | median | p95 | worst "
          "| worst / optimum | worst on the reached plants / optimum | on target "
          "| open-loop worst | decision median / max, s | wall per run max, s | bounds |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for p in a.problems:
        rs = [r for r in rows if r["problem"] == p]
        opt = json.loads((ROOT / "results/launch" / p / "report.json").read_text())["transient_time"]
        cl, olw = _stats([r["transient"] for r in rs]), _stats([r["open_loop"] for r in rs])
        nom = rs[0]["transient"]
        reached = [r["transient"] for r in rs if r["status"] == "ok"]
        s = {"problem": p, "optimum": opt, "nominal": nom, **cl,
             "worst_reached": max(reached, default=math.inf),
             "ratio_reached": max(reached, default=math.inf) / opt,
             "ratio_worst": cl["worst"] / opt, "ratio_nominal": nom / opt,
             "on_target": sum(r["status"] == "ok" for r in rs), "n": len(rs),
             "open_loop_worst": olw["worst"], "open_loop_failed": olw["n_failed"],
             "decision_median": float(np.median([r["decision_median"] for r in rs])),
             "decision_max": float(max(r["decision_max"] for r in rs)),
             "wall_max": float(max(r["wall"] for r in rs)),
             "open_loop_wall": float(np.median([r["open_loop_wall"] for r in rs])),
             "within_bounds": all(r["within_bounds"] for r in rs),
             "budget_hits": sum(r["budget_hits"] for r in rs),
             "decisions": sum(r["pushes"] + 1 for r in rs)}
        summary.append(s)
        print(f"| {p} | {opt:.1f} | {nom:.1f} | {s['median']:.1f} | {s['p95']:.1f} | "
              f"{s['worst']:.1f} | {s['ratio_worst']:.2f} | {s['ratio_reached']:.2f} | "
              f"{s['on_target']}/{s['n']} | "
              f"{olw['worst']:.1f}"
              f"{' (' + str(olw['n_failed']) + ' off target)' if olw['n_failed'] else ''} | "
              f"{s['decision_median']:.3f} / {s['decision_max']:.3f} | {s['wall_max']:.1f} | "
              f"{'ok' if s['within_bounds'] else 'VIOLATED'} |")
    for s in summary:
        print(f"{s['problem']}: {s['budget_hits']} of {s['decisions']} decisions hit the wall budget")
    for r in rows:
        if r["status"] != "ok":
            print(f"not reached: {r['problem']} {r['plant']}: settled {r['scheme_settled']}, "
                  f"2 min {r['scheme_2min']}; {r.get('other_launches', '')}")
    print(f"total wall {time.perf_counter() - t0:.0f} s for {len(rows)} closed-loop runs "
          f"({a.jobs} processes); one open-loop 2400 s replay takes "
          f"{np.median([r['open_loop_wall'] for r in rows]):.3f} s")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"summary": summary, "runs": rows}, indent=1,
                                default=float) + "\n")


if __name__ == "__main__":
    main()
