"""``bellopt optimize`` and ``bellopt compare-launch`` (registered by :mod:`bellopt.cli`).

::

    bellopt optimize --lr LR --torque T [--target SCHEME] [--amax A] [--amin A] [--braking]
                     [--free-lr LO HI] [--passes N] [--time-limit S] [--no-robustness]
                     [--bell B.toml] --out DIR [--json]
    bellopt compare-launch --lr LR --torque T [--target SCHEME] [--amax A]
                     [--time-limit S] [--passes N] [--bell B.toml] --out DIR [--json]

``optimize`` writes ``DIR/schedule.csv`` (``t_start,t_end,amplitude``; the
amplitude is ``T`` after the last row; only for a validated launch),
``DIR/report.json`` and ``DIR/launch.png``. ``compare-launch`` writes
``DIR/comparison.json``, ``DIR/comparison.csv``, ``DIR/comparison.png`` and
the optimised launch's ``schedule.csv`` and ``report.json``. Exit code 1 when
no validated launch was found (the report says why), 2 for user errors.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

from .._io import write_json
from ..params import REFERENCE_TORQUE
from ._common import (
    EXIT_INCOMPLETE,
    EXIT_OK,
    UsageError,
    _number,
    _outdir,
    _positive,
    _print_json,
    add_bell,
    add_lr,
    add_torque,
    bell_option,
)

__all__ = ["register"]


def _add_common(p):
    add_lr(p, help="yoke offset l_r, m (default 0, the reference yoke)")
    add_torque(p, positive=True, help=f"nominal motor torque T after the launch, N m (> 0; "
                                      f"default {REFERENCE_TORQUE})")
    p.add_argument("--target", default=None, metavar="SCHEME",
                   help="target ringing scheme (default: the attractor at T from rest); "
                        "falling_2, falling_1, flying_2, flying_1, double_kiss, no_impact")
    p.add_argument("--amax", type=_positive, default=None, metavar="A",
                   help="largest amplitude per motor pass, N m (default max(2 T, peak of "
                        "the quadratic launch))")
    p.add_argument("--time-limit", type=_positive, default=60.0, metavar="S",
                   help="wall-time budget of the optimiser, s (default 60)")
    add_bell(p)
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="output directory (created)")
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")


def register(sub) -> None:
    """Add ``optimize`` and ``compare-launch`` to the subparsers ``sub``."""
    p = sub.add_parser("optimize", help="time-optimal launch onto a ringing scheme (IPOPT)",
                       description="Find the shortest torque schedule from rest onto the target "
                                   "orbit (multiple shooting over the hybrid phases, IPOPT), "
                                   "validated by simulation.")
    _add_common(p)
    p.add_argument("--amin", type=_number, default=0.0, metavar="A",
                   help="smallest amplitude per pass, N m (default 0; < 0 needs --braking)")
    p.add_argument("--braking", action="store_true", help="allow negative amplitudes (braking)")
    p.add_argument("--free-lr", type=_number, nargs=2, default=None, metavar=("LO", "HI"),
                   help="make l_r a design variable within [LO, HI] m (joint design)")
    p.add_argument("--passes", type=int, default=None, metavar="N",
                   help="try only launches of N zone exits (default: search)")
    p.add_argument("--no-robustness", action="store_true",
                   help="skip the +-5%% T and l_r robustness replays")
    p.add_argument("--closed-loop", action="store_true",
                   help="also write DIR/controller.json: a closed-loop controller that starts "
                        "from this launch and learns the bell (run it with 'bellopt launch')")
    p.set_defaults(func=cmd_optimize)

    p = sub.add_parser("compare-launch", help="compare constant, quadratic, energy-pumping and "
                                              "optimised launches",
                       description="Simulate the four launches from rest and tabulate transient "
                                   "time, peak torque and motor energy; plot the schedules and "
                                   "the bell's amplitude.")
    _add_common(p)
    p.add_argument("--passes", type=int, default=None, metavar="N",
                   help="optimised launch: try only N zone exits (default: search)")
    p.set_defaults(func=cmd_compare)


def _bell(args):
    """The bell of the common options, after checking them (before any work)."""
    bell = bell_option(args.bell)
    bell.check_lr(args.lr, where="--lr")
    if args.passes is not None and args.passes < 1:
        raise UsageError(f"--passes must be >= 1, got {args.passes}")
    if args.target is not None:
        from ..classify import SCHEMES

        if args.target not in SCHEMES:
            raise UsageError(f"--target: unknown scheme {args.target!r}; one of "
                             f"{', '.join(SCHEMES)}")
    return bell


def _save(fig, path: Path) -> None:
    fig.savefig(path, dpi=130)


def _write_launch(out: Path, res, bell) -> None:
    (out / "schedule.csv").unlink(missing_ok=True)
    if res.schedule is not None:
        res.schedule.to_csv(out / "schedule.csv")
    write_json(out / "report.json", res.to_dict())
    import matplotlib

    matplotlib.use("Agg")
    from ..optimize.plot import plot_launch
    from ..sim.simulator import simulate

    rep = None
    if res.schedule is not None:
        t_end = max(60.0, 1.5 * res.transient_time) if math.isfinite(res.transient_time) else 120.0
        rep = simulate(bell, lr=res.lr, torque=res.torque, t_end=t_end, schedule=res.schedule)
    _save(plot_launch(res, rep), out / "launch.png")


def _summary(res) -> str:
    lines = [f"status: {res.status} ({res.message})"]
    if res.status in ("ok", "failed_validation"):
        b = res.bound
        lines += [f"target: {res.target}; l_r = {res.lr:.6g} m, T = {res.torque:g} N m, "
                  f"A_max = {res.settings['amax']:g} N m; {res.passes} passes",
                  f"launch time (NLP): {res.objective:.4g} s; simulated transient time: "
                  f"{res.transient_time:.4g} s",
                  f"lower bound: {b['time']:.4g} s ({b['passes']} passes x {b['half_period']:.4g} s)"
                  f"; ratio {b.get('ratio', float('nan')):.3g}",
                  f"scheme at 2 min: {res.validation['scheme_2min']}; settled: "
                  f"{res.validation['scheme_settled']}"]
        rob = res.validation.get("robustness") or []
        if rob:
            lines.append("robustness (+-5%): " + ", ".join(
                f"{c['parameter']}={c['value']:.4g}: {'reached' if c['reached'] else 'missed'}"
                for c in rob))
    s = res.solver
    if "status" in s:
        lines.append(f"IPOPT: {s['status']}, {s['iterations']} iterations, {s['wall_time']:.3g} s, "
                     f"{s['n_variables']} variables")
    lines.append(f"solves tried: {len(s.get('attempts', []))}; wall time {res.wall_time:.3g} s")
    return "\n".join(lines)


def cmd_optimize(args) -> int:
    from ..optimize import optimize_launch

    bell = _bell(args)
    out = _outdir(args.out)
    res = optimize_launch(bell, lr=args.lr, torque=args.torque, target=args.target,
                          amax=args.amax, amin=args.amin, braking=args.braking,
                          free_lr=tuple(args.free_lr) if args.free_lr else None,
                          time_limit=args.time_limit, passes=args.passes,
                          robustness=not args.no_robustness)
    _write_launch(out, res, bell)
    wrote_ctl = False
    if args.closed_loop:
        (out / "controller.json").unlink(missing_ok=True)
        if res.schedule is not None:
            from ..control import controller_from_schedule, save_controller

            save_controller(controller_from_schedule(
                bell, lr=res.lr, torque=res.torque, target=res.target, schedule=res.schedule,
                amin=res.settings["amin"], amax=res.settings["amax"]), out / "controller.json")
            wrote_ctl = True
    if args.json:
        _print_json(res.to_dict())
    else:
        print(_summary(res))
        print(f"wrote {out}/report.json, {out}/launch.png"
              + (f", {out}/schedule.csv" if res.schedule is not None else "")
              + (f", {out}/controller.json" if wrote_ctl else ""))
        if args.closed_loop and not wrote_ctl:
            print("no controller.json: there is no validated launch to start from")
    return EXIT_OK if res.ok else EXIT_INCOMPLETE


_COLUMNS = ("launch", "transient_time", "scheme_2min", "scheme_settled", "reaches_target",
            "peak_torque", "motor_energy")


def cmd_compare(args) -> int:
    from ..optimize.compare import compare_launches

    bell = _bell(args)
    out = _outdir(args.out)
    cmp = compare_launches(bell, lr=args.lr, torque=args.torque, target=args.target,
                           amax=args.amax, time_limit=args.time_limit, passes=args.passes)
    res = cmp["optimisation"]
    _write_launch(out, res, bell)
    table = [{k: r.get(k) for k in _COLUMNS} for r in cmp["rows"]]
    with (out / "comparison.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=_COLUMNS)
        w.writeheader()
        w.writerows(table)
    report = {"lr": cmp["lr"], "torque": cmp["torque"], "target": cmp["target"],
              "amax": cmp["amax"], "launches": table, "ratios": cmp["ratios"],
              "bound": cmp["bound"], "optimisation_status": res.status,
              "optimisation_message": res.message, "solve_time": res.wall_time}
    write_json(out / "comparison.json", report)
    import matplotlib

    matplotlib.use("Agg")
    from ..optimize.plot import plot_comparison

    _save(plot_comparison(cmp), out / "comparison.png")
    if args.json:
        _print_json(report)
    else:
        print(f"launches onto {cmp['target']}: l_r = {cmp['lr']:g} m, T = {cmp['torque']:g} N m, "
              f"A_max = {cmp['amax']:g} N m")
        print(f"{'launch':<16}{'transient s':>12}{'peak N m':>10}{'motor J':>10}  2 min / settled")
        for r in table:
            print(f"{r['launch']:<16}{_f(r['transient_time']):>12}{_f(r['peak_torque']):>10}"
                  f"{_f(r['motor_energy']):>10}  {r['scheme_2min']} / {r['scheme_settled']}")
        q = cmp["ratios"]
        print(f"optimised / quadratic = {_f(q['optimised_over_quadratic'], 3)}; "
              f"/ energy pumping = {_f(q['optimised_over_energy_pumping'], 3)}; "
              f"/ lower bound = {_f(q['optimised_over_bound'], 3)}")
        if not res.ok:
            print(f"optimiser: {res.status}: {res.message}")
        print(f"wrote {out}/comparison.csv, comparison.json, comparison.png, report.json, launch.png")
    return EXIT_OK if res.ok else EXIT_INCOMPLETE


def _f(v, digits=4):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{digits}g}"
