"""Benchmark of the launch optimiser on the launch problems of the benchmark.

For each problem (problems/launch_*.toml) prints the
validated transient times (classifier, 2400 s runs from rest) of the
constant, quadratic, energy-pumping and optimised launches, the optimiser's
wall time, the physical lower bound and the ratios optimised / quadratic,
optimised / energy pumping and optimised / bound. All non-constant launches
share A_max = max(2 T, quadratic peak).
Also times the validation replay against the plain scipy reference simulator
(tests/independent_scipy.py) over the launch, and the default ``bellopt optimize``
(:func:`bellopt.optimize.optimize_launch` with its robustness replays on the 64
plants): wall and CPU time per problem and the transient it validates
(``--optimize-only``: only that).

    python benchmarks/bench_optimize.py [--problem NAME] [--json OUT.json] [--optimize-only]

Exit code 1 if any target is missed.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from independent_scipy import simulate_scipy  # noqa: E402

from bellopt import heart_of_lodz, simulate  # noqa: E402
from bellopt.design.problem import load_problem  # noqa: E402
from bellopt.optimize.compare import compare_launches  # noqa: E402
from bellopt.optimize.launch import optimize_launch  # noqa: E402

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


def launch_problems():
    """The launch problems of the benchmark: problems/launch_*.toml (fixed l_r, T, one target)."""
    for path in sorted(PROBLEMS.glob("launch_*.toml")):
        p = load_problem(path)
        yield dict(name=p.name.removeprefix("launch_"), lr=p.lr.lo, torque=p.torque.lo,
                   target=p.schemes[0], amax=p.motor.amax, bell=p.bell)


def _scipy_ratio(res, bell):
    """Wall time of the scipy reference over bellopt's for the replay of the launch."""
    sched, T, lr = res.schedule, res.torque, res.lr
    t_end = min(2400.0, res.transient_time + 10.0)
    t0 = time.perf_counter()
    fast = simulate(bell, lr=lr, torque=T, t_end=t_end, launch=sched)
    t_fast = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref = simulate_scipy(t_end, lr=lr, amplitude=lambda t: float(sched.amplitude(t, T, lr)))
    t_ref = time.perf_counter() - t0
    x_ref = ref.get("final_state")
    diff = float(max(abs(a - b) for a, b in zip(fast.x, x_ref))) if x_ref is not None else math.nan
    return t_ref / t_fast, diff, t_end


def default_optimize(pb):
    """The default ``bellopt optimize`` of a problem, timed: (result, wall s, CPU s)."""
    t0, c0 = time.perf_counter(), time.process_time()
    res = optimize_launch(pb["bell"], lr=pb["lr"], torque=pb["torque"], target=pb["target"],
                          amax=pb["amax"])
    return res, time.perf_counter() - t0, time.process_time() - c0


def print_default_optimize(pb, res, wall, cpu):
    n_fail = sum(1 for a in res.solver.attempts if not a.get("success", False))
    print(f"  default optimize (with robustness replays): wall {wall:.1f} s, CPU {cpu:.1f} s; "
          f"{res.status}, transient {res.transient_time:.1f} s, {res.passes} passes, "
          f"{len(res.solver.attempts)} IPOPT solves ({n_fail} without a launch)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default=None, help="run only this problem")
    ap.add_argument("--json", type=Path, default=None, help="write the numbers as JSON")
    ap.add_argument("--no-scipy", action="store_true", help="skip the scipy timing")
    ap.add_argument("--optimize-only", action="store_true",
                    help="only time the default optimize of each problem")
    args = ap.parse_args(argv)
    bell = heart_of_lodz()
    simulate(t_end=1.0)  # compile (or load the cache) outside the timings
    rows, ok_all = [], True
    for pb in launch_problems():
        if args.problem and pb["name"] != args.problem:
            continue
        if args.optimize_only:
            res, wall, cpu = default_optimize(pb)
            print(f"\n{pb['name']}: l_r = {pb['lr']:g} m, T = {pb['torque']:g} N m")
            print_default_optimize(pb, res, wall, cpu)
            rows.append({"problem": pb["name"], "optimize_wall_time": wall, "optimize_cpu_time": cpu,
                         "transient_time": res.transient_time, "passes": res.passes,
                         "status": res.status})
            continue
        c = compare_launches(pb["bell"], lr=pb["lr"], torque=pb["torque"], target=pb["target"],
                             amax=pb["amax"])
        res = c.optimisation
        t = {r["launch"]: r["transient_time"] for r in c.rows}
        q = c.ratios
        ok = (res.ok and q["optimised_over_quadratic"] <= 0.5
              and q["optimised_over_energy_pumping"] <= 1.0 and res.wall_time <= 60.0)
        ok_all &= ok
        row = {"problem": pb["name"], "lr": pb["lr"], "torque": pb["torque"],
               "target": c.target, "amax": c.amax, **{f"t_{k}": v for k, v in t.items()},
               "solve_time": res.wall_time, "bound": res.bound.time if res.bound else None,
               "passes": res.passes, "bound_passes": res.bound.passes if res.bound else None, **q,
               "robust": res.validation.robust if res.validation else None,
               "status": res.status, "meets_targets": ok}
        if res.ok and not args.no_scipy:
            row["scipy_over_bellopt"], row["scipy_state_diff"], row["scipy_t_end"] = \
                _scipy_ratio(res, bell)
        rows.append(row)
        print(f"\n{pb['name']}: l_r = {pb['lr']:g} m, T = {pb['torque']:g} N m -> {c.target}, "
              f"A_max = {c.amax:g} N m")
        print(f"  transient time, s: constant {t['constant']:.1f} | quadratic {t['quadratic']:.1f}"
              f" | energy pumping {t['energy_pumping']:.1f} | optimised {t['optimised']:.1f}")
        print(f"  optimised / quadratic = {q['optimised_over_quadratic']:.3f} (<= 0.5), "
              f"/ energy pumping = {q['optimised_over_energy_pumping']:.3f} (<= 1)")
        bt, bp = (res.bound.time, res.bound.passes) if res.bound else (math.nan, None)
        print(f"  lower bound {bt:.2f} s ({bp} "
              f"passes); optimised / bound = {q['optimised_over_bound']:.2f} (aim <= 2); "
              f"{res.passes} passes")
        print(f"  solve time {res.wall_time:.1f} s (<= 60); robust over the default uncertainty "
              f"set (bellopt.robust): {res.validation.robust if res.validation else None}; "
              f"{'OK' if ok else 'TARGET MISSED'}")
        if "scipy_over_bellopt" in row:
            print(f"  validation replay (0-{row['scipy_t_end']:.0f} s): scipy reference "
                  f"{row['scipy_over_bellopt']:.0f}x slower; final states differ by "
                  f"{row['scipy_state_diff']:.1e}")
        dres, wall, cpu = default_optimize(pb)
        row.update(optimize_wall_time=wall, optimize_cpu_time=cpu,
                   optimize_transient_time=dres.transient_time)
        print_default_optimize(pb, dres, wall, cpu)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2, default=float) + "\n")
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
