"""How low can a robust open-loop schedule go? The best one found for the set's corners alone.

The robust open-loop target of bench_robust.py is "worst transient over the 64
plants at most 0.5 x the quadratic launch's worst on them". The 64 plants begin
with the 8 corners of the set's three most influential keys (D_b, lr,
torque_gain), so the worst over the 64 is at least the worst over those 8. This
benchmark runs the robust search (bellopt.optimize.robust.optimize_robust_launch:
multi-scenario NLP, candidates judged by simulation, Nelder-Mead polish) with
the 8 corners as its only selection plants, so that every simulated judgement
and the whole polish aim at them and at nothing else, and prints the worst
transient it reaches there, next to the quadratic launch's worst over the 64
plants and the shipped robust schedule (results/robust/<problem>/robust_schedule.csv)
on the same corners. If even this schedule stays above the target, no schedule that
search can find meets it on the 64 plants. Where a launch misses some plants (the
double kiss: no launch reaches the plants without a stable target orbit), the worst over
the plants it reaches is given too, against the quadratic launch's worst over the plants
that one reaches. With --selection N the search runs on N plants of the whole set
(its corners, then Sobol points seeded seed + 1, as the shipped search with 24) instead:
the search's best on the very plants it aims at. It also times one plant's replay
against the plain scipy reference (tests/independent_scipy.py) in the same process.

    python benchmarks/robust_floor.py [--problem NAME] [--selection N] [--evaluations N]
                                      [--json OUT.json]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT / "tests"))

from bench_optimize import launch_problems  # noqa: E402
from bench_robust import _clean, _f, _scipy_ratio  # noqa: E402

from bellopt.optimize.robust import optimize_robust_launch  # noqa: E402
from bellopt.robust import OpenLoopLaunch, UncertaintySet, evaluate_launches, sample_plants  # noqa: E402
from bellopt.sim import PiecewiseConstant, QuadraticLaunch  # noqa: E402

#: Optimiser budget of the nominal optimisation, s (as bench_robust.py).
TIME_LIMIT = 180.0


def _reached_worst(ev, name):
    """Worst transient over the plants the launch brings onto the target, and their count."""
    t = [r["transient_time"] for r in ev.rows
         if r["launch"] == name and r["in_set"] and r["status"] == "ok"]
    return (max(t) if t else math.nan), len(t)


def _problem(pb, evaluations, plants, seed, selection):
    t0 = time.perf_counter()
    uset = UncertaintySet()
    keys = uset.corners()
    corner_set = UncertaintySet(ranges={k: dict(uset.ranges)[k] for k in keys})
    full = sample_plants(uset, pb["bell"], pb["lr"], n=plants, seed=seed)
    if selection:  # the whole set: its corners, then Sobol points seeded seed + 1
        search_set, n_sel = uset, selection
        chosen = sample_plants(uset, pb["bell"], pb["lr"], n=selection, seed=seed + 1)
    else:
        search_set, n_sel = corner_set, 2 ** len(keys)
        chosen = sample_plants(corner_set, pb["bell"], pb["lr"], n=n_sel, seed=seed)
        assert [p.label for p in full[:len(chosen)]] == [p.label for p in chosen]
    res = optimize_robust_launch(pb["bell"], lr=pb["lr"], torque=pb["torque"],
                                 target=pb["target"], amax=pb["amax"], robustness=False,
                                 uncertainty=search_set, seed=seed, time_limit=TIME_LIMIT,
                                 selection=n_sel, polish_evaluations=evaluations)
    if not res.ok:
        return {"problem": pb["name"], "status": res.status, "message": res.message}
    launches = [OpenLoopLaunch("search_best", res.schedule, lr=pb["lr"])]
    shipped = ROOT / "results" / "robust" / pb["name"] / "robust_schedule.csv"
    if shipped.is_file():
        launches.append(OpenLoopLaunch("shipped_robust", PiecewiseConstant.from_csv(shipped),
                                       lr=pb["lr"]))
    quad = OpenLoopLaunch("quadratic", QuadraticLaunch(), lr=pb["lr"])
    common = dict(torque=pb["torque"], target=pb["target"], bell=pb["bell"], lr=pb["lr"],
                  check_target=False)
    ev = evaluate_launches(launches + [quad], chosen, **common)
    ev_q = evaluate_launches([quad], full, **common)
    q = ev_q.summary("quadratic")
    q_rows = [r for r in ev_q.rows if r["in_set"]]
    q_at = max(q_rows, key=lambda r: r["transient_time"] if r["status"] == "ok" else math.inf)
    q_reached, _ = _reached_worst(ev_q, "quadratic")
    row = {"problem": pb["name"], "lr": pb["lr"], "torque": pb["torque"],
           "target": pb["target"], "selection": [p.label for p in chosen],
           "quadratic_worst_64": q.worst, "quadratic_worst_64_at": q_at["plant"],
           "quadratic_missed_64": q.n_missed, "quadratic_worst_reached_64": q_reached,
           "message": res.message, "launches": {}, "search": res.settings.extra["robust"].to_dict()}
    for s in ev.summaries:
        w, n = _reached_worst(ev, s.launch)
        row["launches"][s.launch] = {"nominal": s.nominal, "worst_on_selection": s.worst,
                                     "missed_on_selection": s.n_missed,
                                     "worst_on_reached_selection": w, "reached": n}
    best = row["launches"]["search_best"]["worst_on_reached_selection"]
    row["search_best_over_quadratic_worst_64"] = best / q.worst if q.worst > 0 else math.nan
    row["search_best_over_quadratic_worst_reached_64"] = best / q_reached
    row["scipy_over_bellopt"], row["scipy_state_diff"] = _scipy_ratio(pb, launches[0], chosen[0])
    row["wall_time"] = time.perf_counter() - t0
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default=None, help="run only this problem")
    ap.add_argument("--evaluations", type=int, default=160, help="polish evaluations")
    ap.add_argument("--plants", type=int, default=64)
    ap.add_argument("--selection", type=int, default=0,
                    help="search on this many plants of the whole set (its corners, then Sobol "
                         "points seeded seed + 1) instead of the 8 corners alone")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    out = []
    for pb in launch_problems():
        if args.problem and pb["name"] != args.problem:
            continue
        row = _problem(pb, args.evaluations, args.plants, args.seed, args.selection)
        out.append(row)
        print(f"\n{pb['name']}: l_r = {pb['lr']:g} m, T = {pb['torque']:g} N m -> {pb['target']}")
        if "launches" not in row:
            print(f"  robust search failed: {row['status']}: {row['message']}")
            continue
        where = f"{args.selection} selection plants" if args.selection else "8 corners"
        print(f"  quadratic launch, worst over the {args.plants} plants: "
              f"{_f(row['quadratic_worst_64'])} s (at {row['quadratic_worst_64_at']}; "
              f"{row['quadratic_missed_64']} missed; {_f(row['quadratic_worst_reached_64'])} s "
              f"over the others)")
        for name, s in row["launches"].items():
            print(f"  {name:<16} nominal {_f(s['nominal']):>7} s, worst on the {where} "
                  f"{_f(s['worst_on_selection']):>7} s ({s['missed_on_selection']} missed; "
                  f"{_f(s['worst_on_reached_selection'])} s over the {s['reached']} reached)")
        print(f"  best found for the {where} alone / quadratic worst = "
              f"{_f(row['search_best_over_quadratic_worst_64'], 3)}; over the plants each "
              f"reaches: {_f(row['search_best_over_quadratic_worst_reached_64'], 3)} "
              f"(target <= 0.5)")
        print(f"  one corner's 120 s replay: scipy reference {row['scipy_over_bellopt']:.0f}x "
              f"slower; final states differ by {row['scipy_state_diff']:.1e}")
        print(f"  wall time {row['wall_time']:.0f} s")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(_clean(out), indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
