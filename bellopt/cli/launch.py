"""``bellopt launch``: run a closed-loop launch controller on a bell (registered by :mod:`bellopt.cli`).

::

    bellopt launch CONTROLLER.json [--bell PLANT.toml] [--lr LR] [--torque-gain G]
                   [--duration S] --out DIR [--json]

``CONTROLLER.json`` is an encoder controller (``optimize --closed-loop``) or a
zone-switch launch (``zone_switch.json`` from ``optimize --zone-switch``).

Writes ``DIR/schedule.csv`` (``t_start,t_end,amplitude``: what the plant
received, gain times commanded; after the last row it receives gain times
``T``), ``DIR/plant_bell.toml`` (the plant's bell), ``DIR/report.json`` (with
the learnt parameters against the assumed and true ones, and the ``bellopt
simulate`` command that replays the run) and ``DIR/launch.png``. Exit code 1 when the
target is not reached (the report says so), 2 for user errors (e.g. a
controller file made for another bell).
"""
from __future__ import annotations

import math
from pathlib import Path

from .. import _interrupt
from .._io import figure_bytes, save_figure, write_atomic, write_json
from ._common import (
    EXIT_INCOMPLETE,
    EXIT_OK,
    UsageError,
    _number,
    _outdir,
    _positive,
    _print_json,
    add_max_memory,
    add_quiet,
    bell_option,
    check_run_memory,
)

__all__ = ["register"]


def register(sub) -> None:
    """Add ``launch`` to the subparsers ``sub``."""
    p = sub.add_parser("launch", help="run a closed-loop launch controller on a bell",
                       description="Launch a bell from rest with a closed-loop controller "
                                   "(controller.json from 'bellopt optimize --closed-loop'): it "
                                   "learns the bell from the encoder while it launches.")
    p.add_argument("controller", type=Path, metavar="CONTROLLER.json",
                   help="controller.json (encoder) or zone_switch.json (zone switch only)")
    p.add_argument("--bell", type=Path, default=None, metavar="PLANT.toml",
                   help="the bell really there (TOML); default the controller's nominal bell")
    p.add_argument("--lr", type=_number, default=None, metavar="LR",
                   help="its yoke offset l_r, m; default the controller's")
    p.add_argument("--torque-gain", type=_positive, default=1.0, metavar="G",
                   help="delivered torque per commanded torque (default 1)")
    p.add_argument("--duration", type=_positive, default=2400.0, metavar="S",
                   help="length of the run judged settled, s (default 2400)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    add_max_memory(p)
    add_quiet(p)
    p.set_defaults(func=cmd_launch)


def _plant_label(bell, args, lr) -> str:
    where = f"{args.bell}" if args.bell else "the controller's nominal bell"
    return (f"{bell.name} ({where}), l_r = {lr:.10g} m, torque gain {args.torque_gain:.10g}")


def _parameters(res, ctl, plant) -> dict:
    """Per learnt parameter: the controller's assumption, its last estimate and the plant's value."""
    last = res.pushes[-1]["estimates"] if res.pushes else {}
    out = {}
    for name in ctl.estimator.parameters:
        if name == "lr":
            assumed, true = ctl.lr, plant.lr
        elif name == "torque_gain":
            assumed, true = 1.0, plant.torque_gain
        else:
            assumed, true = getattr(ctl.bell, name), getattr(plant.bell, name)
        out[name] = {"assumed": float(assumed), "learnt": float(last.get(name, math.nan)),
                     "true": float(true)}
    return out


def replay_command(schedule_csv, *, bell_toml, lr, torque, duration) -> str:
    """The ``bellopt simulate`` command that replays a launch as run (every option that matters)."""
    import shlex

    return (f"bellopt simulate --bell {shlex.quote(str(bell_toml))} --lr {lr:.10g} "
            f"--torque {torque:.10g} --launch {shlex.quote(str(schedule_csv))} "
            f"--duration {duration:.10g}")


def _is_zone_switch(path) -> bool:
    import json

    try:
        return json.loads(Path(path).read_text()).get("kind") == "bellopt zone-switch launch"
    except (OSError, UnicodeDecodeError, ValueError, AttributeError):
        return False  # load_controller says what is wrong with the file


def cmd_launch(args) -> int:
    # lazy: import time (a command loads only what it runs)
    from ..control import load_controller
    from ..params import save_bell
    from ..robust import Plant

    if _is_zone_switch(args.controller):
        return _launch_zone_switch(args)
    ctl = load_controller(args.controller)
    bell = ctl.bell if args.bell is None else bell_option(args.bell)
    lr = ctl.lr if args.lr is None else bell.check_lr(args.lr, where="--lr")
    _check_duration(args)
    plant = Plant(bell=bell, lr=lr, torque_gain=args.torque_gain,
                  label=_plant_label(bell, args, lr))
    ctl.check(plant, ctl.torque)
    out = _outdir(args.out)
    res = ctl.run(plant, t_end=args.duration)
    report = res.to_dict()
    params = _parameters(res, ctl, plant)
    replay = replay_command(out / "schedule.csv", bell_toml=out / "plant_bell.toml", lr=lr,
                            torque=args.torque_gain * ctl.torque, duration=args.duration)
    n_imp = len(res.run.impacts.select("impact")) if res.run is not None else None
    report.update(controller=str(args.controller), target=ctl.target, torque=ctl.torque,
                  plant={"label": plant.label,
                         "bell": str(args.bell) if args.bell else "controller's nominal bell",
                         "bell_name": bell.name, "lr": lr, "torque_gain": args.torque_gain},
                  parameters=params, impacts=n_imp,
                  replay=replay, replay_note="simulates the plant's run from rest with the "
                  "torque it received (plant_bell.toml is the plant's bell): the same impacts")
    # lazy: import time (a command loads only what it runs)
    from ..control.plot import plot_closed_loop

    png = figure_bytes(plot_closed_loop(res, ctl, parameters=params), dpi=130)
    with _interrupt.deferred():  # the files of one run go together
        res.schedule.to_csv(out / "schedule.csv")
        save_bell(bell, out / "plant_bell.toml")
        write_json(out / "report.json", report)
        write_atomic(out / "launch.png", png)
    if args.json:
        _print_json(report)
    else:
        _print_launch(res, plant, report, params, replay, out)
    return EXIT_OK if res.status == "ok" else EXIT_INCOMPLETE


def _check_duration(args) -> None:
    """``--duration``: long enough for the 2-minute judgement, and an event log that fits
    ``--max-memory``."""
    if args.duration < 120.0:
        raise UsageError(f"--duration must be at least 120 s (the 2-minute judgement), "
                         f"got {args.duration:g}")
    check_run_memory(args.duration, args.max_memory, "--duration")


def _print_launch(res, plant, report, params, replay, out) -> None:
    """The closed-loop launch's summary on the terminal."""
    tt = res.transient_time
    print(f"plant: {plant.label}")
    print(f"status: {res.status} ({res.message})")
    print(f"transient time: {tt:.4g} s" if math.isfinite(tt) else "transient time: -")
    print(f"scheme at 2 min: {res.scheme_2min}; settled: {res.scheme_settled}")
    print(f"pushes: {len(res.commanded)}; decision time median "
          f"{report['decision_time_median']:.3g} s, max {report['decision_time_max']:.3g} s")
    print("learnt parameters (assumed -> learnt, true): " + "; ".join(
        f"{k} {v['assumed']:.4g} -> {v['learnt']:.4g} ({v['true']:.4g})"
        for k, v in params.items()))
    print(f"replay: {replay}")
    print(f"wrote {out}/schedule.csv, plant_bell.toml, report.json, launch.png")


def _launch_zone_switch(args) -> int:
    # lazy: import time (a command loads only what it runs)
    from ..control.zone_switch import load_zone_switch
    from ..robust import Plant

    zs = load_zone_switch(args.controller)
    bell = zs.bell if args.bell is None else bell_option(args.bell)
    lr = zs.lr if args.lr is None else bell.check_lr(args.lr, where="--lr")
    _check_duration(args)
    plant = Plant(bell=bell, lr=lr, torque_gain=args.torque_gain,
                  label=str(args.bell or "nominal bell"))
    out = _outdir(args.out)
    res = zs.run(plant, t_end=args.duration)
    res.schedule.to_csv(out / "schedule.csv")
    report = res.to_dict()
    report.update(launch=str(args.controller), kind="zone_switch", target=zs.target,
                  torque=zs.torque, timing_noise=zs.timing_noise,
                  plant={"bell": str(args.bell) if args.bell else "nominal bell of the file",
                         "lr": lr, "torque_gain": args.torque_gain},
                  replay=(f"bellopt simulate --launch {out / 'schedule.csv'} --torque "
                          f"{args.torque_gain * zs.torque!r} --lr {lr!r}"
                          + (f" --bell {args.bell}" if args.bell else "")))
    write_json(out / "report.json", report)
    # lazy: matplotlib (figures only)
    from ..control.plot import plot_zone_switch

    save_figure(plot_zone_switch(res), out / "launch.png", dpi=130)
    if args.json:
        _print_json(report)
    else:
        tt = res.transient_time
        print(f"status: {res.status} ({res.message})")
        print(f"transient time: {tt:.4g} s" if math.isfinite(tt) else "transient time: -")
        print(f"scheme at 2 min: {res.scheme_2min}; settled: {res.scheme_settled}")
        print(f"pushes: {len(res.commanded) - 1}, then {res.hold:.4g} N m held")
        print(f"wrote {out}/schedule.csv, report.json, launch.png")
    return EXIT_OK if res.status == "ok" else EXIT_INCOMPLETE
