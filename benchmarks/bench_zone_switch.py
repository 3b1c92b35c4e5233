"""Benchmark of the zone-switch launch on a bell that is not known exactly.

For each launch problem (problems/launch_*.toml) the zone-switch launch
(bellopt.control.zone_switch) and the closed loop that learns the bell from
the same switch's times (bellopt.control.switch_fit, ``switch_closed_loop``)
are built around the shipped open-loop optimum
(results/launch/<problem>/schedule.csv), the zone-switch launch's gains chosen by
fit_zone_switch on the uncertainty set's 8 corners (the first 8 of the
evaluation plants), and both are replayed with the quadratic launch on the
default set's plants (64, seed 0, plus the nominal plant; 2400 s runs, judged
as every launch is). The switch's timing noise (standard deviation on every
opening and closing) is the launch's default unless --noise is given.
Prints nominal, median, p95, worst (also over the plants on which the target
has a stable orbit, and over the plants both launches reach), worst divided
by the quadratic launch's worst, nominal divided by the open-loop optimum's,
and one plant's 120 s replay of the realised schedule against the plain
scipy reference (tests/independent_scipy.py) in the same process.

    python benchmarks/bench_zone_switch.py [--problem NAME] [--plants N] [--seed S]
                                           [--noise S] [--workers W] [--json OUT.json]
                                           [--out DIR]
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
from bench_robust import _clean, _common_worst, _f, _scipy_ratio  # noqa: E402

from bellopt.control import EstimatorSettings, controller_from_schedule  # noqa: E402
from bellopt.control.zone_switch import (  # noqa: E402
    ZoneSwitchLaunch,
    fit_zone_switch,
    save_zone_switch,
    zone_switch_from_schedule,
)
from bellopt.robust import OpenLoopLaunch, UncertaintySet, evaluate_launches, sample_plants  # noqa: E402
from bellopt.sim import PiecewiseConstant, QuadraticLaunch  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default=None, help="run only this problem")
    ap.add_argument("--plants", type=int, default=64, help="plants of the set (default 64)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--noise", type=float, default=None, help="switch timing noise, s")
    ap.add_argument("--set", default="", metavar="K=V,...",
                    help="other settings of the launch, e.g. n_feedback=200")
    ap.add_argument("--workers", type=int, default=2, help="replay processes (default 2)")
    ap.add_argument("--json", type=Path, default=None, help="write the numbers as JSON")
    ap.add_argument("--out", type=Path, default=None,
                    help="write DIR/<problem>/zone_switch.json (the fitted launch)")
    args = ap.parse_args(argv)
    uset = UncertaintySet()
    out = []
    for pb in launch_problems():
        if args.problem and pb["name"] != args.problem:
            continue
        t0 = time.perf_counter()
        d = ROOT / "results" / "launch" / pb["name"]
        rep = json.loads((d / "report.json").read_text())
        extra = {} if args.noise is None else {"timing_noise": args.noise,
                                               "deadband": 3.0 * args.noise}
        for kv in filter(None, args.set.split(",")):
            k, v = kv.split("=")
            extra[k.strip()] = type(getattr(ZoneSwitchLaunch, k.strip()))(float(v))
        optimum_schedule = PiecewiseConstant.from_csv(d / "schedule.csv")
        zs = zone_switch_from_schedule(pb["bell"], lr=pb["lr"], torque=pb["torque"],
                                       target=rep["target"], schedule=optimum_schedule,
                                       amin=rep["settings"]["amin"],
                                       amax=rep["settings"]["amax"], **extra)
        corners = sample_plants(uset, pb["bell"], pb["lr"], n=8)
        fit = fit_zone_switch(zs, corners, workers=args.workers)
        zs = fit.launch
        plants = sample_plants(uset, pb["bell"], pb["lr"], n=args.plants, seed=args.seed)
        quad = OpenLoopLaunch("quadratic", QuadraticLaunch(), lr=pb["lr"])
        ctl = controller_from_schedule(
            pb["bell"], lr=pb["lr"], torque=pb["torque"], target=rep["target"],
            schedule=optimum_schedule, amin=rep["settings"]["amin"],
            amax=rep["settings"]["amax"], estimator=EstimatorSettings(
                sensor="zone-switch", switch_noise=zs.timing_noise))
        t1 = time.perf_counter()
        ev = evaluate_launches([quad, zs, ctl], plants, torque=pb["torque"], target=rep["target"],
                               bell=pb["bell"], lr=pb["lr"], workers=args.workers,
                               uncertainty=uset, seed=args.seed)
        t_eval = time.perf_counter() - t1
        s, q = ev.summary("zone_switch"), ev.summary("quadratic")
        qc, zc, n_common = _common_worst(ev, "quadratic", "zone_switch")
        c = ev.summary("switch_closed_loop")
        qc2, cc, n_common2 = _common_worst(ev, "quadratic", "switch_closed_loop")
        optimum = float(rep["transient_time"])
        row = {"problem": pb["name"], "lr": pb["lr"], "torque": pb["torque"],
               "target": rep["target"], "plants": args.plants, "seed": args.seed,
               "timing_noise": zs.timing_noise, "fit": fit.to_dict(),
               "launches": [x.to_dict() for x in ev.summaries],
               "open_loop_optimum": optimum, "nominal_over_optimum": s.nominal / optimum,
               "worst_over_quadratic_worst": s.worst / q.worst if q.worst > 0 else math.nan,
               "worst_over_quadratic_worst_target_exists":
                   s.worst_target_exists / q.worst_target_exists
                   if q.worst_target_exists > 0 else math.nan,
               "common_plants": {"n": n_common, "quadratic_worst": qc, "zone_switch_worst": zc,
                                 "ratio": zc / qc if qc > 0 else math.nan},
               "switch_closed_loop": {
                   "nominal_over_optimum": c.nominal / optimum,
                   # a quadratic launch that misses a plant has no finite worst to compare
                   "worst_over_quadratic_worst_target_exists":
                       c.worst_target_exists / q.worst_target_exists
                       if 0 < q.worst_target_exists < math.inf else math.nan,
                   "common_plants": {"n": n_common2, "quadratic_worst": qc2,
                                     "switch_closed_loop_worst": cc,
                                     "ratio": cc / qc2 if qc2 > 0 else math.nan},
                   "rows": [r for r in ev.rows if r["launch"] == "switch_closed_loop"]},
               "no_target_orbit": sorted({r["plant"] for r in ev.rows
                                          if r["status"] == "no_target_orbit"}),
               "evaluation_wall_time": t_eval, "settings": extra,
               "rows": [r for r in ev.rows if r["launch"] == "zone_switch"]}
        plant = plants[0]
        row["scipy_over_bellopt"], row["scipy_state_diff"] = _scipy_ratio(pb, zs, plant)
        t2 = time.perf_counter()
        zs.realise(plant, pb["torque"])
        row["realise_wall_time"] = time.perf_counter() - t2
        row["wall_time"] = time.perf_counter() - t0
        out.append(row)
        print(f"\n{pb['name']}: l_r = {pb['lr']:g} m, T = {pb['torque']:g} N m -> "
              f"{rep['target']}; {args.plants} plants + nominal; switch timing noise "
              f"{zs.timing_noise * 1e3:g} ms")
        print(f"  fit on the 8 corners: {fit.message} ({fit.wall_time:.0f} s)")
        print(f"  {'launch':<14}{'nominal':>9}{'median':>9}{'p95':>9}{'worst':>9}"
              f"{'worst*':>9}{'settled':>8}")
        for x in ev.summaries:
            print(f"  {x.launch:<14}{_f(x.nominal):>9}{_f(x.median):>9}{_f(x.p95):>9}"
                  f"{_f(x.worst):>9}{_f(x.worst_target_exists):>9}"
                  f"{x.on_target_settled_share:>8.0%}")
        print("  (worst*: over the plants on which the target has a stable orbit)")
        print(f"  zone switch worst / quadratic worst = {_f(row['worst_over_quadratic_worst'], 3)}"
              f"; where the target exists {_f(row['worst_over_quadratic_worst_target_exists'], 3)}"
              f"; over the {n_common} plants both reach {_f(zc)} / {_f(qc)} s = "
              f"{_f(row['common_plants']['ratio'], 3)} (target <= 0.5, and <= 120 s)")
        print(f"  nominal / open-loop optimum = {_f(s.nominal)} / {_f(optimum)} s = "
              f"{_f(row['nominal_over_optimum'], 3)} (target <= 1.3)")
        cl = row["switch_closed_loop"]
        print(f"  switch closed loop: worst / quadratic worst where the target exists "
              f"{_f(cl['worst_over_quadratic_worst_target_exists'], 3)}; over the "
              f"{n_common2} plants both reach {_f(cc)} / {_f(qc2)} s = "
              f"{_f(cl['common_plants']['ratio'], 3)}; nominal / optimum "
              f"{_f(cl['nominal_over_optimum'], 3)}")
        if row["no_target_orbit"]:
            print(f"  target has no stable orbit on {len(row['no_target_orbit'])} plant(s): "
                  f"{', '.join(row['no_target_orbit'])}")
        print(f"  one plant's 120 s replay: scipy reference {row['scipy_over_bellopt']:.0f}x "
              f"slower; final states differ by {row['scipy_state_diff']:.1e}; the zone-switch "
              f"run on that plant {row['realise_wall_time']:.2f} s")
        print(f"  wall time {row['wall_time']:.0f} s (evaluation {t_eval:.0f} s; machine shared)")
        if args.out:
            (args.out / pb["name"]).mkdir(parents=True, exist_ok=True)
            save_zone_switch(zs, args.out / pb["name"] / "zone_switch.json")
        if args.json:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(_clean(out), indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
