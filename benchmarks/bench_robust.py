"""Benchmark of the launches on a bell that is not known exactly.

For each launch problem (problems/launch_*.toml) and the default uncertainty
set (64 plants: the corners of D_b, lr, torque_gain and a scrambled Sobol
sample, seed 0) every launch kind is replayed from rest on every plant
(2400 s, classifier as in the launch validation) and tabulated: transient
time on the nominal plant, median, 95th percentile and worst over the
plants (a plant that misses the target counts as infinite), the shares on
the target after 2 minutes and settled, and the "robust" verdict (worst <=
1.5 x nominal and <= 120 s). Launch kinds: constant, quadratic, energy
pumping, optimised, robust open loop, and any registered in LAUNCH_KINDS
(the closed-loop controller is one of them). Also checks the robust open loop's target
(worst <= 0.5 x the quadratic launch's worst on the same plants; also given
over the plants both reach, and over the plants on which the target has a stable
orbit at all: evaluate_launches checks every missed plant) and times one plant's replay against the plain
scipy reference (tests/independent_scipy.py) in the same process.

    python benchmarks/bench_robust.py [--problem NAME] [--plants N] [--workers W]
                                      [--json OUT.json] [--figures DIR]

The shipped results/robust/benchmark.json joins four runs, one --problem each,
two at a time with --workers 1 (the --json file holds the problems of one run).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_optimize import launch_problems  # noqa: E402
from independent_scipy import simulate_scipy  # noqa: E402

from bellopt import simulate  # noqa: E402
from bellopt.optimize import optimize_launch  # noqa: E402
from bellopt.optimize.compare import compare_launches  # noqa: E402
from bellopt.optimize.robust import optimize_robust_launch  # noqa: E402
from bellopt.robust import OpenLoopLaunch, UncertaintySet, sample_plants  # noqa: E402

#: Optimiser budget, s: generous, since the machine is shared (the solves time out under load).
TIME_LIMIT = 180.0


def _robust_open_loop(pb, uset, seed, nominal):
    res = optimize_robust_launch(pb["bell"], lr=pb["lr"], torque=pb["torque"],
                                 target=pb["target"], amax=pb["amax"], robustness=False,
                                 uncertainty=uset, seed=seed, time_limit=TIME_LIMIT,
                                 nominal=nominal)
    if not res.ok:
        return None, f"robust open loop: {res.status}: {res.message}"
    return OpenLoopLaunch("robust_open_loop", res.schedule, lr=pb["lr"]), res.message


def _closed_loop(pb, uset, seed, nominal):
    """The closed-loop controller, started from the shipped open-loop optimum of the problem."""
    import json

    from bellopt.control import controller_from_schedule
    from bellopt.sim import PiecewiseConstant

    d = ROOT / "results" / "launch" / pb["name"]
    rep = json.loads((d / "report.json").read_text())
    ctl = controller_from_schedule(pb["bell"], lr=pb["lr"], torque=pb["torque"],
                                   target=rep["target"],
                                   schedule=PiecewiseConstant.from_csv(d / "schedule.csv"),
                                   amin=rep["settings"]["amin"], amax=rep["settings"]["amax"])
    return ctl, "closed loop from results/launch/<problem>/schedule.csv"


LAUNCH_KINDS = {"robust_open_loop": _robust_open_loop, "closed_loop": _closed_loop}


def _scipy_ratio(pb, launch, plant):
    """Wall time of the scipy reference over bellopt's for one plant's 120 s replay."""
    T = plant.torque_gain * pb["torque"]
    sched = launch.realise(plant, pb["torque"])
    t0 = time.perf_counter()
    fast = simulate(plant.bell, lr=plant.lr, torque=T, t_end=120.0, launch=sched)
    t_fast = time.perf_counter() - t0
    params = {k: getattr(plant.bell, k) for k in ("M", "m", "B_b", "B_c", "L", "l", "l_c",
                                                  "alpha", "D_c", "D_b", "k", "g")}
    t0 = time.perf_counter()
    ref = simulate_scipy(120.0, params=params, lr=plant.lr,
                         amplitude=lambda t: float(sched.amplitude(t, T, plant.lr)))
    t_ref = time.perf_counter() - t0
    diff = max(abs(a - b) for a, b in zip(fast.x, ref["final_state"]))
    return t_ref / t_fast, float(diff)


def _common_worst(ev, a, b):
    """Worst transient of launches a and b over the plants both bring onto the target."""
    rows = [r for r in ev.rows if r["in_set"]]
    ok = {}
    for r in rows:
        ok.setdefault(r["plant"], {})[r["launch"]] = r["transient_time"] if r["status"] == "ok" \
            else math.nan
    both = [v for v in ok.values() if math.isfinite(v.get(a, math.nan))
            and math.isfinite(v.get(b, math.nan))]
    if not both:
        return math.nan, math.nan, 0
    return max(v[a] for v in both), max(v[b] for v in both), len(both)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default=None, help="run only this problem")
    ap.add_argument("--plants", type=int, default=64, help="plants of the set (default 64)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2, help="replay processes (default 2)")
    ap.add_argument("--json", type=Path, default=None, help="write the numbers as JSON")
    ap.add_argument("--figures", type=Path, default=None,
                    help="write DIR/<problem>/robustness.png (and robust_schedule.csv)")
    args = ap.parse_args(argv)
    uset = UncertaintySet()
    out = []
    for pb in launch_problems():
        if args.problem and pb["name"] != args.problem:
            continue
        t0 = time.perf_counter()
        extra, notes = [], {}
        # one nominal optimisation: the optimised row and the robust search's start
        nominal = optimize_launch(pb["bell"], lr=pb["lr"], torque=pb["torque"],
                                  target=pb["target"], amax=pb["amax"], time_limit=TIME_LIMIT,
                                  robustness=False)
        notes["optimised"] = {"note": nominal.message, "wall_time": nominal.wall_time}
        for name, factory in LAUNCH_KINDS.items():
            t1 = time.perf_counter()
            launch, note = factory(pb, uset, args.seed, nominal)
            notes[name] = {"note": note, "wall_time": time.perf_counter() - t1}
            if launch is not None:
                extra.append(launch)
        c = compare_launches(pb["bell"], lr=pb["lr"], torque=pb["torque"], target=pb["target"],
                             amax=pb["amax"], uncertainty=uset, plants=args.plants,
                             seed=args.seed, extra_launches=extra, time_limit=TIME_LIMIT,
                             optimised=nominal, workers=args.workers)
        ev = c.robustness
        worst = {s.launch: s.worst for s in ev.summaries}
        q, r, n_common = _common_worst(ev, "quadratic", "robust_open_loop")
        ratio = worst.get("robust_open_loop", math.nan) / worst["quadratic"] \
            if worst["quadratic"] > 0 else math.nan
        w_ex = {s.launch: s.worst_target_exists for s in ev.summaries}
        ratio_ex = w_ex.get("robust_open_loop", math.nan) / w_ex["quadratic"] \
            if w_ex["quadratic"] > 0 else math.nan
        row = {"problem": pb["name"], "lr": pb["lr"], "torque": pb["torque"],
               "target": c.target, "plants": args.plants,
               "launches": [s.to_dict() for s in ev.summaries], "notes": notes,
               "robust_over_quadratic_worst": ratio,
               "robust_over_quadratic_worst_target_exists": ratio_ex,
               "no_target_orbit": sorted({r["plant"] for r in ev.rows
                                          if r["status"] == "no_target_orbit"}),
               "common_plants": {"n": n_common, "quadratic_worst": q,
                                 "robust_open_loop_worst": r},
               "wall_time": time.perf_counter() - t0}
        if c.optimisation.schedule is not None:
            opt = OpenLoopLaunch("optimised", c.optimisation.schedule, lr=pb["lr"])
            plant = sample_plants(uset, pb["bell"], pb["lr"], n=1)[0]
            row["scipy_over_bellopt"], row["scipy_state_diff"] = _scipy_ratio(pb, opt, plant)
        out.append(row)
        print(f"\n{pb['name']}: l_r = {pb['lr']:g} m, T = {pb['torque']:g} N m -> {c.target}; "
              f"{args.plants} plants + nominal")
        print(f"  {'launch':<18}{'nominal':>9}{'median':>9}{'p95':>9}{'worst':>9}"
              f"{'2 min':>7}{'settled':>8}  robust")
        for s in ev.summaries:
            print(f"  {s.launch:<18}{_f(s.nominal):>9}{_f(s.median):>9}{_f(s.p95):>9}"
                  f"{_f(s.worst):>9}{s.on_target_2min_share:>7.0%}{s.on_target_settled_share:>8.0%}"
                  f"  {'yes' if s.robust else 'no'}")
        if not c.optimisation.ok:
            print(f"  {'optimised':<18} failed: {c.optimisation.message}")
        for name, n in notes.items():
            print(f"  {name}: {n['note']} ({n['wall_time']:.0f} s)")
        print(f"  robust open loop worst / quadratic worst = {_f(ratio, 3)} (target <= 0.5); over "
              f"the {row['common_plants']['n']} plants both reach: {_f(r)} / {_f(q)} s")
        if row["no_target_orbit"]:
            print(f"  target has no stable orbit on {len(row['no_target_orbit'])} plant(s): "
                  f"{', '.join(row['no_target_orbit'])}; over the others: robust open loop "
                  f"worst / quadratic worst = {_f(ratio_ex, 3)}")
            for s in ev.summaries:
                print(f"    {s.launch:<18} worst where the target exists {_f(s.worst_target_exists)}"
                      f" s (p95 {_f(s.p95_target_exists)}, {s.n_target_exists} plants)")
        if "scipy_over_bellopt" in row:
            print(f"  one plant's 120 s replay: scipy reference {row['scipy_over_bellopt']:.0f}x "
                  f"slower; final states differ by {row['scipy_state_diff']:.1e}")
        print(f"  wall time {row['wall_time']:.0f} s (machine shared)")
        if args.figures:
            import matplotlib

            matplotlib.use("Agg")
            from bellopt.robust.plot import plot_robustness

            d = args.figures / pb["name"]
            d.mkdir(parents=True, exist_ok=True)
            plot_robustness(ev).savefig(d / "robustness.png", dpi=110)
            rob = next((x for x in extra if x.name == "robust_open_loop"), None)
            if rob is not None:  # the kept robust table, to replay it without the search
                rob.schedule.to_csv(d / "robust_schedule.csv")
        if args.json:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(_clean(out), indent=2) + "\n")
    return 0


def _clean(o):
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, float) and not math.isfinite(o):
        return None if math.isnan(o) else "inf"
    return o


def _f(v, digits=4):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "missed"
    return f"{v:.{digits}g}"


if __name__ == "__main__":
    sys.exit(main())
