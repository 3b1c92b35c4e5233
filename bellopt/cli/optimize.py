"""``bellopt optimize`` and ``bellopt compare-launch`` (registered by :mod:`bellopt.cli`).

::

    bellopt optimize --lr LR --torque T [--target SCHEME] [--amax A] [--amin A] [--braking]
                     [--max-horizontal KN | --max-horizontal-factor X]
                     [--free-lr LO HI] [--passes N] [--time-limit S] [--no-robustness]
                     [--robust] [--uncertainty K=V,...] [--plants N] [--seed S]
                     [--bell B.toml] --out DIR [--json]
    bellopt compare-launch --lr LR --torque T [--target SCHEME] [--amax A] [--robust]
                     [--uncertainty K=V,...] [--plants N] [--seed S]
                     [--time-limit S] [--passes N] [--bell B.toml] --out DIR [--json]

``optimize`` writes ``DIR/schedule.csv`` (``t_start,t_end,amplitude``; the
amplitude is ``T`` after the last row; only for a validated launch),
``DIR/report.json`` (with the launch's peak bearing loads, ``launch_peak_horizontal_kN``
and friends), ``DIR/launch.png`` and ``DIR/robustness.png`` (the
transient over the sampled plants); with ``--robust`` the schedule is the
robust open-loop one (:mod:`bellopt.optimize.robust`). ``compare-launch`` writes
``DIR/comparison.json``, ``DIR/comparison.csv``, ``DIR/comparison.png``,
``DIR/robustness.png`` and the optimised launch's ``schedule.csv`` and ``report.json``
(with ``--robust`` also ``DIR/robust_schedule.csv``). Exit code 1 when
no validated launch was found (the report says why), 2 for user errors.
"""
from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from .. import _interrupt, _progress
from .._io import figure_bytes, write_atomic, write_csv, write_json
from ..design.recommend import recommend_launch
from ..params import REFERENCE_TORQUE, ParameterError
from ._common import (
    EXIT_INCOMPLETE,
    EXIT_OK,
    UsageError,
    _nonnegative,
    _number,
    _outdir,
    _positive,
    _print_json,
    add_bell,
    add_lr,
    add_quiet,
    add_torque,
    bell_option,
)

__all__ = ["register"]


def _add_common(p):
    add_lr(p, help="yoke offset l_r, m (default 0, the reference yoke)")
    add_torque(p, positive=True, help=f"nominal motor torque T, N m (> 0): the amplitude "
                                      f"of every push after the launch; the launch itself "
                                      f"pushes up to --amax, by default max(2 T, the "
                                      f"quadratic launch's peak); default {REFERENCE_TORQUE}")
    p.add_argument("--target", default=None, metavar="SCHEME",
                   help="target ringing scheme (default: the attractor at T from rest); "
                        "falling_2, falling_1, flying_2, flying_1, double_kiss, no_impact")
    p.add_argument("--amax", type=_positive, default=None, metavar="A",
                   help="largest amplitude per motor pass, N m (default max(2 T, peak of "
                        "the quadratic launch))")
    p.add_argument("--time-limit", type=_positive, default=60.0, metavar="S",
                   help="CPU-time budget of the optimiser, s (default 60; CPU, not wall, so a "
                   "loaded machine makes the same attempts)")
    add_bell(p)
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="output directory (created)")
    p.add_argument("--uncertainty", default=None, metavar="K=V,...",
                   help="uncertainty set for the robustness replays: relative +- per Bell field "
                        "and for torque_gain (the delivered torque), absolute m for lr; e.g. "
                        "torque_gain=0.05,D_b=0.2 ('none': nominal only), or a TOML file with "
                        "an [uncertainty] table (the uncertainty.toml of 'bellopt identify'); "
                        "default "
                        "torque_gain=0.05,D_b=0.2,D_c=0.2,k=0.2,B_b=0.03,lr=0.01")
    p.add_argument("--plants", type=int, default=64, metavar="N",
                   help="plants sampled from the set (default 64)")
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="seed of the plant sample (default 0)")
    p.add_argument("--robust", action="store_true",
                   help="the robust open-loop schedule (one time table with the smallest "
                        "worst-case transient over scenarios of the uncertainty set): optimize "
                        "writes it instead of the nominal optimum; compare-launch adds it as "
                        "the launch robust_open_loop")
    p.add_argument("--sensor", default="none", metavar="SENSOR",
                   help="what the drive senses: none, zone-switch, encoder, encoder+microphone "
                        "(default none). The launch recommended is one it can run; "
                        "compare-launch also builds and compares the launches it adds (the "
                        "zone-switch law and a closed loop)")
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    add_quiet(p)
    p.set_defaults(kept="nothing was written (files already in {out} are unchanged; an "
                        "interrupted IPOPT solve is never recorded)")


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
    p.add_argument("--max-horizontal", type=_number, default=None, metavar="KN",
                   help="cap on the bearings' peak horizontal force |H| during the launch, kN "
                        "(> 0): a constraint of the NLP at every node; the simulated launch "
                        "fails validation if its peak exceeds the cap by more than 2 %% "
                        "(default: no cap)")
    p.add_argument("--max-horizontal-factor", type=_number, default=None, metavar="X",
                   help="the same cap as a factor of the bell's weight (M + m) g (> 0); not "
                        "with --max-horizontal")
    p.add_argument("--free-lr", type=_number, nargs=2, default=None, metavar=("LO", "HI"),
                   help="make l_r a design variable within [LO, HI] m (joint design)")
    p.add_argument("--passes", type=int, default=None, metavar="N",
                   help="try only launches of N zone exits (default: search)")
    p.add_argument("--no-robustness", action="store_true",
                   help="skip the robustness replays over the sampled plants")
    p.add_argument("--closed-loop", action="store_true",
                   help="also write DIR/controller.json: a closed-loop controller that starts "
                        "from this launch and learns the bell (run it with 'bellopt launch')")
    p.add_argument("--closed-loop-sensor", choices=("encoder", "zone-switch"), default="encoder",
                   help="with --closed-loop: what the controller learns the bell from: the "
                        "encoder (default) or only the times its zone switch opens and closes "
                        "(a drive without an encoder; --switch-noise sets their timing noise)")
    p.add_argument("--microphone", type=_number, default=None, metavar="SIGMA",
                   help="with --closed-loop: the controller also hears the clapper's strikes, "
                        "with timing noise SIGMA s (e.g. 0.003); default: angle encoder only")
    p.add_argument("--zone-switch", action="store_true",
                   help="also write DIR/zone_switch.json: a launch for a drive whose only "
                        "sensor is its zone switch, fitted on the uncertainty set's corners "
                        "(run it with 'bellopt launch')")
    p.add_argument("--switch-noise", type=_nonnegative, default=None, metavar="SIGMA",
                   help="with --zone-switch or --closed-loop-sensor zone-switch: the switch's "
                        "timing noise on every opening and closing, s (default 1e-4); the "
                        "zone-switch launch's dead band is three times it")
    p.add_argument("--hold-settled", action="store_true",
                   help="with --zone-switch: hold the amplitude as soon as the feedback has "
                        "settled, not after a fixed count of pushes (for a noisy switch)")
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
    # lazy: import time (a command loads only what it runs)
    from ..robust import UncertaintySet
    from ..robust.uncertainty import MAX_PLANTS

    bell = bell_option(args.bell)
    bell.check_lr(args.lr, where="--lr")
    args.uset = (UncertaintySet() if args.uncertainty is None
                 else UncertaintySet.parse(args.uncertainty))
    try:
        args.uset.check(bell, args.lr)
    except ParameterError as exc:
        raise UsageError(f"--uncertainty: {exc}") from None
    if not 1 <= args.plants <= MAX_PLANTS:
        raise UsageError(f"--plants must be from 1 to {MAX_PLANTS}, got {args.plants}")
    if args.passes is not None and args.passes < 1:
        raise UsageError(f"--passes must be >= 1, got {args.passes}")
    # lazy: import time (a command loads only what it runs)
    from ..design.recommend import SENSORS

    if args.sensor not in SENSORS:
        raise UsageError(f"--sensor: unknown sensor {args.sensor!r}; one of "
                         f"{', '.join(SENSORS)}")
    if args.target is not None:
        # lazy: import time (a command loads only what it runs)
        from ..classify import SCHEMES

        if args.target not in SCHEMES:
            raise UsageError(f"--target: unknown scheme {args.target!r}; one of "
                             f"{', '.join(SCHEMES)}")
    return bell


def _horizontal_cap(args, bell) -> float | None:
    """The launch's cap on ``|H|`` (N) from ``--max-horizontal`` (kN) or
    ``--max-horizontal-factor`` (x weight); None without either."""
    kn, factor = args.max_horizontal, args.max_horizontal_factor
    if kn is not None and factor is not None:
        raise UsageError("--max-horizontal and --max-horizontal-factor give the same cap: "
                         "give one of them")
    if kn is not None:
        if kn <= 0:
            raise UsageError(f"--max-horizontal must be a positive force in kN, got {kn:g}")
        return kn * 1e3
    if factor is not None:
        if factor <= 0:
            raise UsageError(f"--max-horizontal-factor must be a positive factor of the "
                             f"weight, got {factor:g}")
        return factor * (bell.M + bell.m) * bell.g
    return None


def _png(fig) -> bytes:
    return figure_bytes(fig, dpi=130)


def _recommend(ev, sensor: str) -> dict:
    """The launch rule (:func:`bellopt.design.recommend.recommend_launch`) over an evaluation."""
    launches = {} if ev is None else {s.launch: s.to_dict() for s in ev.summaries}
    return recommend_launch(launches, sensor=sensor).to_dict()


def _write_files(out: Path, files: dict) -> None:
    """Write a group of files whole: ``{name: bytes, str, callable(path) or None (remove)}``.

    An interrupt received while they are written waits until the group is complete.
    """
    with _interrupt.deferred():
        for name, data in files.items():
            path = out / name
            if data is None:
                path.unlink(missing_ok=True)
                path.with_name(path.stem + ".units.json").unlink(missing_ok=True)
            elif callable(data):
                data(path)
            else:
                write_atomic(path, data)


def _launch_files(out: Path, res, bell, sensor: str = "none") -> dict:
    """The files of one launch (rendered, not written yet): schedule, report, figures."""
    report = res.to_dict()
    rob = res.validation.robustness if res.validation is not None else None
    if rob is not None:
        # the rule over what this run evaluated (compare-launch sets it against the others)
        report["recommendation"] = recommend_launch({rob.summary.launch: rob.to_dict()},
                                                    sensor=sensor).to_dict()
    files = {"schedule.csv": res.schedule.to_csv if res.schedule is not None else None,
             "report.json": lambda path: write_json(path, report)}
    # lazy: import time (a command loads only what it runs)
    from ..optimize.plot import plot_launch
    from ..sim.simulator import simulate

    rep = None
    if res.schedule is not None:
        t_end = max(60.0, 1.5 * res.transient_time) if math.isfinite(res.transient_time) else 120.0
        rep = simulate(bell, lr=res.lr, torque=res.torque, t_end=t_end, launch=res.schedule)
    files["launch.png"] = _png(plot_launch(res, rep))
    rob = res.validation.robustness if res.validation is not None else None
    files["robustness.png"] = None
    if rob is not None:
        # lazy: import time (a command loads only what it runs)
        from ..robust.evaluate import result_from_entry
        from ..robust.plot import plot_robustness

        ev = result_from_entry(rob.to_dict(), target=res.target, torque=res.torque, lr=res.lr)
        files["robustness.png"] = _png(plot_robustness(ev))
    return files


def _summary(res) -> str:
    lines = [f"status: {res.status} ({res.message})"]
    if res.status in ("ok", "failed_validation"):
        b = res.bound
        lines += [f"target: {res.target}; l_r = {res.lr:.6g} m, T = {res.torque:g} N m, "
                  f"A_max = {res.settings.amax:g} N m; {res.passes} passes",
                  f"launch time (NLP): {res.objective:.4g} s; simulated transient time: "
                  f"{res.transient_time:.4g} s",
                  f"lower bound: {b.time:.4g} s ({b.passes} passes x {b.half_period:.4g} s)"
                  f"; ratio {b.ratio:.3g}",
                  f"scheme at 2 min: {res.validation.scheme_2min}; settled: "
                  f"{res.validation.scheme_settled}"]
        if res.launch_loads:
            lines.append(_loads_line(res))
        rob = res.validation.robustness
        if rob is not None:
            lines.append(_robust_line(rob.summary))
    s = res.solver
    if s.status != "not_run":
        lines.append(f"IPOPT: {s.status}, {s.iterations} iterations, {s.wall_time:.3g} s, "
                     f"{s.n_variables} variables")
    lines.append(f"solves tried: {len(s.attempts)}; wall time {res.wall_time:.3g} s")
    return "\n".join(lines)


def _loads_line(res) -> str:
    """The launch's peak bearing loads (the report's ``launch_*`` keys) and the cap."""
    f = res.launch_load_figures
    cap = res.settings.max_horizontal if res.settings is not None else None
    return (f"launch loads (0 to {res.launch_loads['t_end']:.4g} s): peak |H| "
            f"{f['launch_peak_horizontal_kN']:.4g} kN ({f['launch_horizontal_factor']:.3g} x "
            f"weight), V {f['launch_min_vertical_kN']:.4g} to {f['launch_peak_vertical_kN']:.4g}"
            f" kN" + (f"; cap on |H| {cap / 1e3:.4g} kN" if cap is not None else ""))


def _robust_line(rob) -> str:
    return (f"robustness over {rob.n_plants} plants: nominal / median / p95 / worst = "
            f"{_f(rob.nominal)} / {_f(rob.median)} / {_f(rob.p95)} / "
            f"{_f(rob.worst)} s; on target at 2 min {rob.on_target_2min_share:.0%}, "
            f"settled {rob.on_target_settled_share:.0%}; "
            f"{'robust' if rob.robust else 'not robust'} ({rob.reason})")


def _check_sensor_options(args) -> None:
    """The closed-loop and zone-switch options that only make sense together."""
    if args.microphone is not None and not (args.closed_loop and args.microphone > 0):
        raise UsageError("--microphone needs --closed-loop and a timing noise > 0 s, got "
                         f"{args.microphone:g}")
    switch_loop = args.closed_loop and args.closed_loop_sensor == "zone-switch"
    if args.hold_settled and not args.zone_switch:
        raise UsageError("--hold-settled needs --zone-switch")
    if args.switch_noise is not None and not (args.zone_switch or switch_loop):
        raise UsageError("--switch-noise needs --zone-switch or --closed-loop-sensor zone-switch")
    if args.closed_loop_sensor != "encoder" and not args.closed_loop:
        raise UsageError("--closed-loop-sensor needs --closed-loop")
    if switch_loop and args.microphone is not None:
        raise UsageError("--microphone is for an encoder controller, not --closed-loop-sensor "
                         "zone-switch")


def _controller(args, res, bell):
    """The closed-loop controller around the validated launch ``res`` (``--closed-loop``)."""
    # lazy: import time (a command loads only what it runs)
    from ..control import controller_from_schedule
    from ..control.for_sensor import estimator_settings, prior_spreads

    _progress.note("closed-loop controller: building it from the launch")
    kind = "switch_closed_loop" if args.closed_loop_sensor == "zone-switch" else "closed_loop"
    est = estimator_settings(kind, microphone=args.microphone or 0.0,
                             switch_noise=args.switch_noise, prior=prior_spreads(args.uset))
    return controller_from_schedule(
        bell, lr=res.lr, torque=res.torque, target=res.target, schedule=res.schedule,
        amin=res.settings.amin, amax=res.settings.amax, estimator=est)


def _sensor_launches(args, bell, nominal):
    """compare-launch ``--sensor``: the launches the drive's sensor runs, around the
    nominal optimum (none without a validated one)."""
    if args.sensor == "none" or nominal is None or not nominal.ok:
        return ()
    # lazy: import time (a command loads only what it runs)
    from ..control.for_sensor import prior_spreads, sensor_launches

    _progress.note(f"launches of a drive with {args.sensor}: fitting the zone-switch law's "
                   "gains, building the closed loop")
    return sensor_launches(bell, lr=nominal.lr, torque=nominal.torque, target=nominal.target,
                           schedule=nominal.schedule, amin=nominal.settings.amin,
                           amax=nominal.settings.amax, sensor=args.sensor,
                           uncertainty=args.uset, seed=args.seed,
                           prior=prior_spreads(args.uset))


def cmd_optimize(args) -> int:
    # lazy: import time (a command loads only what it runs)
    from ..optimize import optimize_launch

    bell = _bell(args)
    if args.robust and args.free_lr:
        raise UsageError("--robust and --free-lr cannot be combined")
    _check_sensor_options(args)
    cap = _horizontal_cap(args, bell)
    if args.robust and cap is not None:
        raise UsageError("--robust cannot be combined with --max-horizontal or "
                         "--max-horizontal-factor (the robust search has no load cap)")
    out = _outdir(args.out)
    kw = dict(lr=args.lr, torque=args.torque, target=args.target, amax=args.amax,
              amin=args.amin, braking=args.braking, time_limit=args.time_limit,
              passes=args.passes, robustness=not args.no_robustness, uncertainty=args.uset,
              plants=args.plants, seed=args.seed)
    if args.robust:
        # lazy: import time (a command loads only what it runs)
        from ..optimize.robust import optimize_robust_launch

        res = optimize_robust_launch(bell, **kw)
    else:
        res = optimize_launch(bell, free_lr=tuple(args.free_lr) if args.free_lr else None,
                              max_horizontal=cap, **kw)
    files = _launch_files(out, res, bell, sensor=args.sensor)
    wrote_ctl = False
    if args.closed_loop:
        files["controller.json"] = None
        if res.schedule is not None:
            # lazy: import time (a command loads only what it runs)
            from ..control import save_controller

            ctl = _controller(args, res, bell)
            files["controller.json"] = lambda path: save_controller(ctl, path)
            wrote_ctl = True
    _write_files(out, files)
    wrote_zs = _write_zone_switch(args, out, res, bell) if args.zone_switch else None
    if args.json:
        _print_json(res.to_dict())
    else:
        _print_optimize(args, out, res, wrote_ctl, wrote_zs)
    return EXIT_OK if res.ok else EXIT_INCOMPLETE


def _print_optimize(args, out, res, wrote_ctl, wrote_zs) -> None:
    """``optimize``'s summary on the terminal: the launch, its replay and the files."""
    print(_summary(res))
    if res.schedule is not None and res.validation is not None:
        print(f"replay: {_replay(out / 'schedule.csv', res, args.bell)}  "
              f"(settled: {res.validation.scheme_settled})")
    print(f"wrote {out}/report.json, {out}/launch.png"
          + (f", {out}/schedule.csv" if res.schedule is not None else "")
          + (f", {out}/controller.json" if wrote_ctl else "")
          + (f", {out}/zone_switch.json" if wrote_zs else ""))
    if args.closed_loop and not wrote_ctl:
        print("no controller.json: there is no validated launch to start from")
    if wrote_zs:
        print(f"zone-switch launch: {wrote_zs}")
    elif args.zone_switch:
        print("no zone_switch.json: there is no validated launch to start from")


def _replay(schedule_csv: Path, res, bell_path) -> str:
    """The ``bellopt classify`` command that replays a launch from rest and judges it settled."""
    import shlex

    return ("bellopt classify" + (f" --bell {shlex.quote(str(bell_path))}" if bell_path else "")
            + f" --lr {res.lr:.10g} --torque {res.torque:.10g} --launch "
            f"{shlex.quote(str(schedule_csv))} --at 2400")


def _write_zone_switch(args, out, res, bell):
    """Fit and write ``zone_switch.json`` from the validated launch; the fit's message."""
    (out / "zone_switch.json").unlink(missing_ok=True)
    if res.schedule is None:
        return None
    # lazy: import time (a command loads only what it runs)
    from ..control.zone_switch import fitted_zone_switch, save_zone_switch

    fit = fitted_zone_switch(bell, lr=res.lr, torque=res.torque, target=res.target,
                             schedule=res.schedule, amin=res.settings.amin,
                             amax=res.settings.amax, uncertainty=args.uset, seed=args.seed,
                             noise=args.switch_noise, hold_settled=args.hold_settled)
    save_zone_switch(fit.launch, out / "zone_switch.json")
    return fit.message


_COLUMNS = ("launch", "transient_time", "scheme_2min", "scheme_settled", "reaches_target",
            "peak_torque", "motor_energy", "transient_median", "transient_p95", "transient_worst",
            "on_target_2min_share", "on_target_settled_share", "worst_peak_torque", "robust")


def cmd_compare(args) -> int:
    # lazy: import time (a command loads only what it runs)
    from ..control.for_sensor import SUFFIX
    from ..optimize.compare import compare_launches

    bell = _bell(args)
    out = _outdir(args.out)
    extra, nominal = [], None
    if args.robust or args.sensor != "none":
        # lazy: import time (a command loads only what it runs)
        from ..optimize import optimize_launch

        # one nominal optimisation: the comparison's row and the start of the others
        nominal = optimize_launch(bell, lr=args.lr, torque=args.torque, target=args.target,
                                  amax=args.amax, time_limit=args.time_limit,
                                  passes=args.passes, robustness=False)
    rob = _robust_open_loop(args, bell, nominal, extra) if args.robust else None
    built = _sensor_launches(args, bell, nominal)
    extra += [b.launch for b in built if b.launch is not None]
    cmp = compare_launches(bell, lr=args.lr, torque=args.torque, target=args.target,
                           amax=args.amax, time_limit=args.time_limit, passes=args.passes,
                           uncertainty=args.uset, plants=args.plants, seed=args.seed,
                           extra_launches=extra, optimised=nominal)
    res = cmp.optimisation
    files = _launch_files(out, res, bell, sensor=args.sensor)
    if args.robust:
        files["robust_schedule.csv"] = rob.schedule.to_csv if rob.ok else None
    table = [{k: r.get(k) for k in _COLUMNS} for r in cmp.rows]
    for suffix in SUFFIX.values():
        files[suffix.lstrip("_")] = None  # a file of an earlier run with another sensor goes
    for b in built:
        files[b.file_name] = (lambda path, b=b: b.save(path)) if b.launch else None
    files["comparison.csv"] = lambda path: write_csv(path, pd.DataFrame(table, columns=_COLUMNS))
    # comparison.json: the comparison's own dict, its launches limited to the table's columns
    report = {**cmp.to_dict(), "launches": table, "solve_time": res.wall_time,
              "robustness": cmp.robustness.to_dict(),
              "recommendation": _recommend(cmp.robustness, args.sensor)}
    files["comparison.json"] = lambda path: write_json(path, report)
    # lazy: import time (a command loads only what it runs)
    from ..optimize.plot import plot_comparison
    from ..robust.plot import plot_robustness

    files["comparison.png"] = _png(plot_comparison(cmp))
    files["robustness.png"] = _png(plot_robustness(cmp.robustness))
    _write_files(out, files)
    if args.json:
        _print_json(report)
    else:
        _print_compare(args, out, cmp, table, built, report["recommendation"])
    return EXIT_OK if res.ok else EXIT_INCOMPLETE


def _robust_open_loop(args, bell, nominal, extra: list):
    """compare-launch ``--robust``: the robust open-loop schedule, added to ``extra`` when
    it was found (its result either way)."""
    # lazy: import time (a command loads only what it runs)
    from ..optimize.robust import optimize_robust_launch
    from ..robust import OpenLoopLaunch

    rob = optimize_robust_launch(bell, lr=args.lr, torque=args.torque, target=args.target,
                                 amax=args.amax, time_limit=args.time_limit,
                                 passes=args.passes, robustness=False,
                                 uncertainty=args.uset, seed=args.seed, nominal=nominal)
    if rob.ok:
        extra.append(OpenLoopLaunch("robust_open_loop", rob.schedule, lr=args.lr))
    else:
        print(f"robust open-loop schedule: {rob.status}: {rob.message}")
    return rob


def _print_compare(args, out, cmp, table, built, rec) -> None:
    """compare-launch's summary on the terminal: the table, the ratios, the sensor's
    launches, the recommendation and the files."""
    res = cmp.optimisation
    print(f"launches onto {cmp.target}: l_r = {cmp.lr:g} m, T = {cmp.torque:g} N m, "
          f"A_max = {cmp.amax:g} N m")
    n = cmp.robustness.uncertainty["plants"]
    print(f"{'launch':<18}{'transient s':>12}{'peak N m':>10}{'motor J':>10}  2 min / settled"
          f"  | over {n} plants: median / p95 / worst s, on target 2 min / settled, robust")
    for r in table:
        print(f"{r['launch']:<18}{_f(r['transient_time']):>12}{_f(r['peak_torque']):>10}"
              f"{_f(r['motor_energy']):>10}  {r['scheme_2min']} / {r['scheme_settled']}"
              f"  | {_f(r['transient_median'])} / {_f(r['transient_p95'])} / "
              f"{_f(r['transient_worst'])}, {_pct(r['on_target_2min_share'])} / "
              f"{_pct(r['on_target_settled_share'])}, {'yes' if r['robust'] else 'no'}")
    q = cmp.ratios
    print(f"optimised / quadratic = {_f(q['optimised_over_quadratic'], 3)}; "
          f"/ energy pumping = {_f(q['optimised_over_energy_pumping'], 3)}; "
          f"/ lower bound = {_f(q['optimised_over_bound'], 3)}")
    for b in built:
        if b.launch is None:
            print(f"{b.kind}: not built: {b.message}")
        else:
            print(f"{b.kind}: {b.file_name}" + (f" ({b.message})" if b.message else ""))
    if args.sensor != "none" and not built:
        print(f"no launches of the {args.sensor}: there is no validated launch to start "
              "from")
    print(f"recommended for sensor {args.sensor!r}: {rec['launch']}: {rec['reason']}")
    if not res.ok:
        print(f"optimiser: {res.status}: {res.message}")
    print(f"wrote {out}/comparison.csv, comparison.json, comparison.png, robustness.png, "
          f"report.json, launch.png" + "".join(f", {b.file_name}" for b in built if b.launch))


def _f(v, digits=4):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "missed"
    return f"{v:.{digits}g}"


def _pct(v):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.0%}"
