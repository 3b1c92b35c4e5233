"""``bellopt diagram``, ``bellopt diagram-1d`` and ``bellopt diagram-diff``.

Registered by :mod:`bellopt.cli` through :func:`register`. Heavy modules
(the simulator, pandas, matplotlib) are imported only when a command runs.

::

    bellopt diagram    [--lr START STOP STEP | --lr LR] [--torque START STOP STEP | --torque T]
                       [--param NAME START STOP STEP] [--at S] [--judge settled|perceived]
                       [--launch constant|quadratic|FILE.csv] [--bell BELL.toml]
                       [--workers N | --scheduler ADDRESS] [--no-early-stop] --out DIR
    bellopt diagram-1d --torque T --lr START STOP STEP [--at S] --out DIR
    bellopt diagram-diff A B --out FIG.png [--csv CHANGED.csv]
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

from .. import _interrupt
from .._io import figure_bytes, figure_formats, save_figure, write_atomic, write_csv
from ._common import (
    EXIT_INCOMPLETE,
    EXIT_OK,
    KEPT_CHUNKS,
    LAUNCH_HELP,
    PROG,
    UsageError,
    _number,
    _positive,
    add_bell,
)

__all__ = ["register"]


def _range_option(values, option: str):
    """``[START, STOP, STEP]`` or ``[VALUE]`` -> ``(start, stop, step)`` or a float."""
    if len(values) == 1:
        return values[0]
    if len(values) != 3:
        raise UsageError(f"{option}: give START STOP STEP (or one value), got "
                         f"{len(values)} numbers")
    return tuple(values)


def _axes(args, defaults):
    """The grid from --lr/--torque/--param: exactly ``n`` ranges, the rest fixed values."""
    # lazy: import time (a command loads only what it runs)
    from ..diagram.grid import Axis, Grid

    lr = _range_option(args.lr, "--lr") if args.lr is not None else None
    torque = _range_option(args.torque, "--torque") if args.torque is not None else None
    params = []
    for name, *vals in args.param or []:
        try:
            nums = [float(v) for v in vals]
        except ValueError:
            raise UsageError(f"--param {name}: START STOP STEP must be numbers, got "
                             f"{' '.join(vals)}") from None
        Axis(name, *nums)  # an unknown name or a bad range fails here, first
        params.append((name, tuple(nums)))
    if params:  # a bell parameter is swept: unset lr / torque are fixed values
        lr = defaults["lr_fixed"] if lr is None else lr
        torque = defaults["torque_fixed"] if torque is None else torque
    else:
        lr = defaults["lr"] if lr is None else lr
        torque = defaults["torque"] if torque is None else torque
    ranges = [("lr", lr), ("torque", torque)] + params
    swept = [(n, r) for n, r in ranges if isinstance(r, tuple)]
    if len(swept) != defaults["n_axes"]:
        names = ", ".join(n for n, _ in swept) or "none"
        raise UsageError(f"this diagram sweeps {defaults['n_axes']} parameter(s); got "
                         f"{len(swept)} ranges ({names}): give the others as one value")
    axes = [Axis(n, *r) for n, r in swept]
    fixed = {n: r for n, r in ranges[:2] if not isinstance(r, tuple)}
    return Grid(x=axes[0], y=axes[1] if len(axes) > 1 else None,
                lr=fixed.get("lr", 0.0), torque=fixed.get("torque", 229.6))


def _common(p, *, at_help):
    p.add_argument("--at", type=_positive, default=None, metavar="S", help=at_help)
    p.add_argument("--judge", choices=("settled", "perceived"), default="settled",
                   help="settled: strictly periodic attractor (120 s window); perceived: what "
                        "a listener calls proper (40 s window); default settled")
    p.add_argument("--launch", default="constant", metavar="LAUNCH",
                   help=LAUNCH_HELP + "; or (diagram, judge perceived) best: each cell "
                        "launched onto its settled scheme")
    add_bell(p)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local worker processes (default: all CPUs; 1 = this process)")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on a Dask cluster: its scheduler address, tcp://host:port "
                        "(needs pip install 'bellopt[distributed]')")
    p.add_argument("--chunk-size", type=int, default=None, metavar="N",
                   help="cells per chunk written to DIR/chunks (default about cells/128, at "
                        "most 128); part of the run's identity for resuming")
    p.add_argument("--overwrite", action="store_true",
                   help="discard the chunks of a different run found in DIR")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(kept=KEPT_CHUNKS)
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="output directory (created); a rerun of the same command there "
                        "resumes a killed run")


def register(sub) -> None:
    """Add the diagram subcommands to ``bellopt``'s subparsers ``sub``."""
    _register_diagram(sub)
    _register_diagram_1d(sub)
    _register_diagram_diff(sub)


def _register_diagram(sub) -> None:
    p = sub.add_parser(
        "diagram", help="two-parameter ringing-scheme diagram (l_r by T by default)",
        description="Classify the ringing scheme of every cell of a grid, each run from rest; "
                    "write DIR/diagram.csv (one row per cell), DIR/diagram.png and "
                    "DIR/diagram.json. Defaults: l_r -1.3..0.23 step 0.01 by T 100..625 step "
                    "12.5 (6622 cells). Settled after 38 minutes: --at 2400 (default); "
                    "perceived after 2 minutes: --judge perceived (--at 120 by default).")
    p.add_argument("--lr", type=_number, nargs="+", default=None, metavar="X",
                   help="yoke offset l_r, m: START STOP STEP (swept) or one value (fixed); "
                        "default -1.3 0.23 0.01")
    p.add_argument("--torque", type=_number, nargs="+", default=None, metavar="X",
                   help="motor torque T, N m: START STOP STEP or one value; default "
                        "100 625 12.5")
    p.add_argument("--param", nargs=4, action="append", default=None,
                   metavar=("NAME", "START", "STOP", "STEP"),
                   help="sweep a bell parameter (a field of bellopt.Bell, e.g. k, D_b, m) "
                        "instead of l_r or T; then --lr defaults to 0 and --torque to 229.6, "
                        "and one of them may be a range")
    _common(p, at_help="judging time, s: the scheme is judged on the window before it "
                       "(default 2400 for settled = 38 min + 120 s, 120 for perceived)")
    p.add_argument("--loads", action="store_true",
                   help="also each cell's bearing loads over the judged window (columns "
                        "peak_horizontal, peak_vertical in N, horizontal_factor, vertical_factor) "
                        "and the load maps diagram_loads.png")
    p.add_argument("--no-early-stop", action="store_true",
                   help="run every cell to --at (default: a settled cell stops once its "
                        "motion is periodic to 1e-5)")
    p.add_argument("--amax-rule", default="default", metavar="RULE",
                   help="--launch best: amplitude bound per cell: default = max(2 T, peak of "
                        "the quadratic launch), default:C = max(C T, that peak), factor:C = "
                        "C T, fixed:N = N N m")
    p.add_argument("--target-from", type=Path, default=None, metavar="DIR",
                   help="--launch best: take each cell's target (settled scheme, bell "
                        "amplitude) from this settled diagram instead of computing it")
    # lazy: import time (a command loads only what it runs)
    from .continuation import add_coexistence_option

    add_coexistence_option(p)
    p.set_defaults(func=cmd_diagram)


def _register_diagram_1d(sub) -> None:
    p = sub.add_parser(
        "diagram-1d", help="one-parameter diagram: scheme and indicators against l_r",
        description="Run each l_r from rest to --at (default 2400 s) and record, over the "
                    "last window (120 s settled), |w2| at phi2 = 0, w2 after each impact and "
                    "the energy dissipated at each impact; write DIR/diagram_1d.csv (one row "
                    "per cell), DIR/diagram_1d_indicators.csv (one row per value) and "
                    "DIR/diagram_1d.png.")
    p.add_argument("--torque", type=_number, nargs="+", default=None, metavar="X",
                   help="motor torque T, N m (default 412.5), or START STOP STEP to sweep T "
                        "at a fixed --lr")
    p.add_argument("--lr", type=_number, nargs="+", default=None, metavar="X",
                   help="l_r, m: START STOP STEP (default -1.3 0.23 0.01) or one value")
    p.add_argument("--param", nargs=4, action="append", default=None,
                   metavar=("NAME", "START", "STOP", "STEP"),
                   help="sweep a bell parameter instead")
    _common(p, at_help="end of each run, s (default 2400 settled, 120 perceived); the "
                       "indicators are recorded over the window before it")
    p.add_argument("--early-stop", action="store_true",
                   help="stop a cell once settled (default: every cell runs to --at)")
    p.set_defaults(func=cmd_diagram_1d)


def _register_diagram_diff(sub) -> None:
    p = sub.add_parser(
        "diagram-diff", help="which cells changed between two diagrams",
        description="Compare two diagrams on the same grid (e.g. 2 minutes vs 38 minutes, or "
                    "with vs without a launch): a figure of both and of the changed cells, "
                    "and optionally a CSV of every cell with both schemes.")
    p.add_argument("a", type=Path, metavar="A", help="first diagram (its directory or CSV)")
    p.add_argument("b", type=Path, metavar="B", help="second diagram")
    p.add_argument("--out", type=Path, required=True, metavar="FIG.png", help="output figure")
    p.add_argument("--csv", type=Path, default=None, metavar="CHANGES.csv",
                   help="write cell, parameters, scheme_a, scheme_b, changed")
    p.add_argument("--label-a", default=None, help="title of A (default: its judge and time)")
    p.add_argument("--label-b", default=None, help="title of B")
    p.set_defaults(func=cmd_diagram_diff)


def _setup(args):
    # lazy: import time (a command loads only what it runs)
    from ._common import _setup as model_setup

    class _A:  # the model part of bellopt.cli's options
        bell, lr = args.bell, 0.0
        launch = "constant" if args.launch == "best" else args.launch

    bell, _, schedule = model_setup(_A)
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    if args.chunk_size is not None and args.chunk_size < 1:
        raise UsageError(f"--chunk-size must be >= 1, got {args.chunk_size}")
    return bell, schedule


def _check_out(out: Path):
    # lazy: import time (a command loads only what it runs)
    from ._common import _prepare_output

    if out.exists() and not out.is_dir():
        raise UsageError(f"--out: {out} exists and is not a directory")
    _prepare_output(out / "diagram.csv", "--out")


def _summary(d, wall):
    n = len(d)
    done = d.stats.get("cells_computed", n)
    rate = done / wall if wall > 0 else math.inf
    counts = ", ".join(f"{k} {v}" for k, v in d.counts().items() if v)
    print(f"{n} cells ({d.stats.get('cells_resumed', 0)} resumed from earlier chunks), "
          f"{wall:.1f} s, {rate:.0f} cells/s; stopped early: {int(d.table.stopped_early.sum())}")
    print(f"schemes: {counts}")


def _failed(d) -> int:
    if d.status == "ok":
        return EXIT_OK
    print(f"{PROG}: warning: {d.message}", file=sys.stderr)
    return EXIT_INCOMPLETE


def cmd_diagram(args) -> int:
    bell, schedule = _setup(args)
    grid = _axes(args, {"lr": (-1.3, 0.23, 0.01), "torque": (100.0, 625.0, 12.5),
                        "lr_fixed": 0.0, "torque_fixed": 229.6, "n_axes": 2})
    _check_out(args.out)
    if args.launch == "best":
        args.bell_obj = bell
        return cmd_diagram_best(args, grid)
    # lazy: import time (a command loads only what it runs)
    from ..diagram.compute import compute_diagram
    from ..diagram.plot import plot_diagram
    from .continuation import check_coexistence, run_coexistence

    check_coexistence(args)

    start = time.perf_counter()
    d = compute_diagram(grid, judge=args.judge, at=args.at, launch=schedule, bell=bell,
                        early_stop=not args.no_early_stop, workers=args.workers,
                        scheduler=args.scheduler, out_dir=args.out, chunk_size=args.chunk_size,
                        progress=False if args.quiet else None, overwrite=args.overwrite,
                        loads=getattr(args, "loads", False))
    wall = time.perf_counter() - start
    save_figure(plot_diagram(d), args.out / "diagram.png", dpi=150)
    if getattr(args, "loads", False):
        # lazy: matplotlib (figures only)
        from ..diagram.plot import plot_load_map

        save_figure(plot_load_map(d), args.out / "diagram_loads.png", dpi=150)
    _summary(d, wall)
    print(f"wrote {args.out / 'diagram.csv'}, {args.out / 'diagram.png'}")
    if args.coexistence:
        run_coexistence(args, d)
    return _failed(d)


def cmd_diagram_1d(args) -> int:
    if args.launch == "best":
        raise UsageError("--launch best is for the two-parameter 'bellopt diagram'")
    bell, schedule = _setup(args)
    grid = _axes(args, {"lr": (-1.3, 0.23, 0.01), "torque": 412.5, "lr_fixed": 0.0,
                        "torque_fixed": 412.5, "n_axes": 1})
    _check_out(args.out)
    # lazy: import time (a command loads only what it runs)
    from ..diagram.compute import compute_diagram_1d
    from ..diagram.plot import plot_diagram_1d

    start = time.perf_counter()
    d = compute_diagram_1d(grid.x, torque=grid.torque, lr=grid.lr, judge=args.judge, at=args.at,
                           launch=schedule, bell=bell, early_stop=args.early_stop or None,
                           workers=args.workers, scheduler=args.scheduler, out_dir=args.out,
                           chunk_size=args.chunk_size, progress=False if args.quiet else None,
                           overwrite=args.overwrite)
    wall = time.perf_counter() - start
    save_figure(plot_diagram_1d(d), args.out / "diagram_1d.png", dpi=150)
    _summary(d, wall)
    print(f"wrote {args.out / 'diagram_1d.csv'}, {args.out / 'diagram_1d_indicators.csv'}, "
          f"{args.out / 'diagram_1d.png'}")
    return _failed(d)


def cmd_diagram_diff(args) -> int:
    # lazy: import time (a command loads only what it runs)
    from ._common import _prepare_output

    _prepare_output(args.out, "--out", suffixes=figure_formats())
    if args.csv is not None:
        _prepare_output(args.csv, "--csv")
    # lazy: import time (a command loads only what it runs)
    from ..diagram.compute import compare_diagrams, read_diagram
    from ..diagram.plot import plot_difference

    diff = compare_diagrams(read_diagram(args.a), read_diagram(args.b))
    save_figure(plot_difference(diff, label_a=args.label_a, label_b=args.label_b), args.out,
                dpi=150)
    if args.csv is not None:
        diff.to_csv(args.csv)
    n = len(diff.table)
    print(f"{diff.n_changed} of {n} cells changed ({100 * diff.n_changed / n:.1f} %)")
    for (a, b), k in sorted(diff.transitions().items(), key=lambda kv: -kv[1])[:8]:
        print(f"  {a} -> {b}: {k}")
    print(f"wrote {args.out}" + (f", {args.csv}" if args.csv is not None else ""))
    return EXIT_OK


def _quadratic_view(d):
    """The same cells' 2-minute diagram under the quadratic launch (from the run's table)."""
    # lazy: import time (a command loads only what it runs)
    from ..diagram import Diagram

    t = d.table.copy()
    t["scheme"] = t["scheme_quadratic"]
    return Diagram(table=t, grid=d.grid, judge=d.judge, at=d.at, window=d.window,
                   launch="QuadraticLaunch()", bell=d.bell, early_stop=None)


def cmd_diagram_best(args, grid) -> int:
    """``--launch best``: run the best-launch diagram for the parsed ``args`` on ``grid``.

    Writes, besides the diagram's files, ``launches.csv`` (every cell's schedule),
    ``comparison.csv``/``comparison.png`` (cells on their settled proper scheme at 2 minutes
    with constant drive, the quadratic launch and the best launch) and
    ``diff_vs_quadratic.png``/``.csv`` (the difference view against the quadratic-launch
    diagram of the same cells).

    Parameters
    ----------
    args : argparse.Namespace
        ``bellopt diagram``'s options.
    grid : Grid

    Returns
    -------
    int
    """
    # lazy: import time (a command loads only what it runs)
    from ..diagram import compare_diagrams
    from ..diagram.best import compute_best_diagram, launch_comparison
    from ..diagram.plot import plot_diagram, plot_difference
    from ..diagram.plot_best import plot_launch_comparison
    from ..launches import AmaxRule
    from ..params import ParameterError

    if args.judge != "perceived":
        raise UsageError("--launch best judges the cells at 2 minutes: use --judge perceived")
    try:
        rule = AmaxRule.parse(args.amax_rule)
    except ParameterError as exc:
        raise UsageError(f"--amax-rule: {exc}") from None
    if args.target_from is not None and not args.target_from.exists():
        raise UsageError(f"--target-from: {args.target_from}: no such diagram")
    start = time.perf_counter()
    d = compute_best_diagram(grid, at=args.at, bell=args.bell_obj, target_from=args.target_from,
                             amax_rule=rule, workers=args.workers, scheduler=args.scheduler,
                             out_dir=args.out, chunk_size=args.chunk_size,
                             progress=False if args.quiet else None, overwrite=args.overwrite)
    wall = time.perf_counter() - start
    comp = launch_comparison(d)
    diff = compare_diagrams(_quadratic_view(d), d)
    pngs = {"diagram.png": figure_bytes(plot_diagram(d), dpi=150),
            "comparison.png": figure_bytes(plot_launch_comparison(d, comp), dpi=150),
            "diff_vs_quadratic.png": figure_bytes(plot_difference(
                diff, label_a="perceived after 2 min, quadratic launch",
                label_b="perceived after 2 min, best launch"), dpi=150)}
    with _interrupt.deferred():  # the files of the finished run go together
        write_csv(args.out / "comparison.csv", comp)
        diff.to_csv(args.out / "diff_vs_quadratic.csv")
        for name, png in pngs.items():
            write_atomic(args.out / name, png)
    n = len(d)
    cpu = d.stats.get("cpu_per_cell", float("nan"))
    print(f"{n} cells ({d.stats.get('cells_resumed', 0)} resumed), {wall:.1f} s wall, "
          f"{cpu:.3f} s CPU per cell; A_max rule {rule}; targets {d.targets}")
    print(comp.to_string(index=False, float_format=lambda v: f"{v:.1f}"))
    names = ("diagram.csv", "launches.csv", "comparison.csv", "comparison.png",
             "diff_vs_quadratic.png")
    print("wrote " + ", ".join(str(args.out / f) for f in names))
    return _failed(d)
