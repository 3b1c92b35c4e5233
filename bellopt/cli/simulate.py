"""``bellopt simulate``, ``bellopt classify`` and ``bellopt plot-motion``.

::

    bellopt simulate    --lr LR --torque T --duration S [--launch L] [--bell B.toml]
                        [--events OUT.csv] [--json]
    bellopt classify    --lr LR --torque T --at S [--judge settled|perceived]
                        [--launch L] [--bell B.toml] [--json]
    bellopt plot-motion --lr LR --torque T --at S [--window W] [--judge J]
                        [--launch L] [--bell B.toml] [--sample-rate HZ] --out FIG.png
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

from .._io import figure_formats, save_figure, write_csv
from ._common import (
    BYTES_PER_SAMPLE,
    EXIT_INCOMPLETE,
    EXIT_OK,
    PROG,
    _positive,
    _prepare_output,
    _print_json,
    _setup,
    add_max_memory,
    add_model_options,
    check_run_memory,
    check_samples_memory,
)

__all__ = ["register"]


def register(sub) -> None:
    """Add ``simulate``, ``classify`` and ``plot-motion`` to the subparsers ``sub``."""
    p = sub.add_parser("simulate", help="simulate and summarise impacts and sticks",
                       description="Simulate from rest for --duration seconds; print the impacts "
                                   "(or a human summary) and optionally write the event log.")
    add_model_options(p)
    p.add_argument("--duration", type=_positive, required=True, metavar="S",
                   help="model time to simulate, s")
    p.add_argument("--events", type=Path, default=None, metavar="OUT.csv",
                   help="write the full event log (one row per event) as CSV")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (status, impacts, sticks, final_state, ...)")
    add_max_memory(p)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("classify", help="simulate to a time and classify the ringing scheme",
                       description="Simulate from rest to --at seconds and classify the "
                                   "ringing scheme over the last part of the run.")
    add_model_options(p)
    p.add_argument("--at", type=_positive, required=True, metavar="S",
                   help="model time at which the scheme is judged, s (e.g. 2400 = 38 min of "
                        "transient + the 120 s settled window; 120 for the 2-minute perceived diagrams)")
    p.add_argument("--judge", choices=("settled", "perceived"), default="settled",
                   help="settled: strictly periodic attractor (window 120 s); perceived: what "
                        "a listener would call proper (window 40 s); default settled")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (the classification plus lr, torque, at, launch)")
    add_max_memory(p)
    p.set_defaults(func=cmd_classify)

    p = sub.add_parser("plot-motion", help="plot phase portraits and the clapper's velocity",
                       description="Simulate from rest to --at seconds and plot the last "
                                   "--window seconds: phase portraits of bell and clapper, the "
                                   "(phi1, phi2) plane with the impact lines, and w2(t).")
    add_model_options(p)
    p.add_argument("--at", type=_positive, required=True, metavar="S",
                   help="model time at the end of the plotted window, s")
    p.add_argument("--window", type=_positive, default=20.0, metavar="W",
                   help="length of the plotted window, s; default 20")
    p.add_argument("--judge", choices=("settled", "perceived"), default="settled",
                   help="how the scheme in the title is judged; default settled")
    p.add_argument("--sample-rate", type=_positive, default=200.0, metavar="HZ",
                   help="dense samples per second over the plotted window; default 200")
    p.add_argument("--out", type=Path, required=True, metavar="FIG.png",
                   help="output figure (format from the suffix: png, pdf, svg, ...)")
    add_max_memory(p)
    p.set_defaults(func=cmd_plot_motion)


def _run(bell, lr, args, schedule, t_end, sample_rate=None, sample_from=0.0):
    # lazy: import time (a command loads only what it runs)
    from ..sim.simulator import simulate

    start = time.perf_counter()
    res = simulate(bell, lr=lr, torque=args.torque, t_end=t_end, launch=schedule,
                   sample_rate=sample_rate, sample_from=sample_from)
    return res, time.perf_counter() - start


def _warn_incomplete(res) -> int:
    if res.status == "ok":
        return EXIT_OK
    print(f"{PROG}: warning: the simulation stopped early ({res.status}): {res.message}",
          file=sys.stderr)
    return EXIT_INCOMPLETE


def _classify(res, judge):
    """``bellopt.classify.classify`` or None (with a note) if that module is not installed."""
    # lazy: import time (a command loads only what it runs)
    from ..classify import classify

    return classify(res, judge=judge)


def _fmt_state(x) -> str:
    names = ("phi1", "phi2", "w1", "w2")
    units = ("rad", "rad", "rad/s", "rad/s")
    return ", ".join(f"{n} = {float(v):.6g} {u} ({math.degrees(float(v)):.4g} {_DEG[u]})"
                     for n, v, u in zip(names, x, units))


# Text outputs show angles in degrees next to radians.
_DEG = {"rad": "deg", "rad/s": "deg/s"}


def cmd_simulate(args) -> int:
    bell, lr, schedule = _setup(args)
    check_run_memory(args.duration, args.max_memory, "--duration")
    if args.events is not None:
        _prepare_output(args.events, "--events")
    res, wall = _run(bell, lr, args, schedule, args.duration)
    if args.events is not None:
        write_csv(args.events, res.to_pandas())
    if args.json:
        _print_json(res.to_dict())
    else:
        imp = res.impacts.select("impact")
        n_plus = int((imp.side == 1).sum())
        print(f"status: {res.status} ({res.message})")
        print(f"run: {bell.name}, l_r = {lr:g} m, T = {args.torque:g} N m, launch "
              f"{schedule.name}, from rest, 0 to {res.t:g} s")
        print(f"impacts: {len(imp)} (side +1: {n_plus}, side -1: {len(imp) - n_plus}); "
              f"sticks: {res.events.count('stick')}; releases: {res.events.count('release')}")
        if len(imp):
            print(f"last impact: t = {imp.t[-1]:.6g} s, side {int(imp.side[-1]):+d}, "
                  f"energy dissipated {imp.energy_dissipated[-1]:.4g} J")
        print(f"final state: {_fmt_state(res.x)}")
        print(f"wall time: {wall:.3g} s ({res.stats.get('n_steps', 0)} steps)")
        if args.events is not None:
            print(f"event log: {args.events} ({len(res.events)} events)")
    return _warn_incomplete(res)


_FEATURE_UNITS = {"period": "s", "bell_amplitude": "rad", "clapper_amplitude": "rad",
                  "max_energy_dissipated": "J", "transient_time": "s", "window": "s"}


def _fmt_value(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.6g}" if math.isfinite(v) else "-"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt_value(u) for u in v) + "]"
    return str(v)


def cmd_classify(args) -> int:
    bell, lr, schedule = _setup(args)
    check_run_memory(args.at, args.max_memory, "--at")
    # lazy: import time (a command loads only what it runs)
    from ..classify import classify

    res, wall = _run(bell, lr, args, schedule, args.at)
    c = classify(res, judge=args.judge)
    code = _warn_incomplete(res)
    if args.json:
        d = dict(c.to_dict())
        d.update(lr=lr, torque=args.torque, at=args.at, launch=args.launch,
                 simulation_status=res.status)
        _print_json(d)
        return code
    # lazy: import time (a command loads only what it runs)
    from ..classify import SCHEME_NAMES

    print(f"{c.scheme}" + (f"  ({SCHEME_NAMES[c.scheme]})" if c.scheme in SCHEME_NAMES else "")
          + f"  [{c.judge}; l_r = {lr:g} m, T = {args.torque:g} N m, launch {schedule.name}, "
            f"t = {res.t:g} s]")
    for name in ("impacts_per_period", "period", "sides", "courses", "periodicity_error",
                 "bell_amplitude", "clapper_amplitude", "max_energy_dissipated",
                 "transient_time", "window"):
        v = getattr(c, name, None)
        unit = _FEATURE_UNITS.get(name, "")
        text = _fmt_value(v)
        if unit == "rad" and isinstance(v, float) and math.isfinite(v):
            text += f" rad ({math.degrees(v):.4g} deg)"
            unit = ""
        print(f"  {name:<22} {text}{' ' + unit if unit and text != '-' else ''}")
    msg = getattr(c, "message", "")
    if msg:
        print(f"  {'message':<22} {msg}")
    print(f"  {'wall time':<22} {wall:.3g} s")
    return code


def cmd_plot_motion(args) -> int:
    bell, lr, schedule = _setup(args)
    check_run_memory(args.at, args.max_memory, "--at")
    check_samples_memory(min(args.window, args.at), args.sample_rate,
                         BYTES_PER_SAMPLE["plot-motion"], args.max_memory,
                         "--window and --sample-rate")
    supported = figure_formats()
    _prepare_output(args.out, "--out", suffixes=supported)
    # Samples only over the plotted window: the run before it costs no memory.
    res, _ = _run(bell, lr, args, schedule, args.at, sample_rate=args.sample_rate,
                  sample_from=max(0.0, args.at - args.window))
    code = _warn_incomplete(res)
    c = _classify(res, args.judge)
    # lazy: import time (a command loads only what it runs)
    from ..sim.plot import plot_motion

    fig = plot_motion(res, window=min(args.window, res.t), classification=c)
    save_figure(fig, args.out, dpi=150)
    scheme = f", scheme {c.scheme}" if c is not None else ""
    print(f"wrote {args.out} (t = {max(0.0, res.t - args.window):g} to {res.t:g} s{scheme})")
    return code
