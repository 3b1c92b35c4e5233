"""The ``bellopt`` command line.

Subcommands::

    bellopt simulate    --lr LR --torque T --duration S [--launch L] [--bell B.toml]
                        [--events OUT.csv] [--json]
    bellopt classify    --lr LR --torque T --at S [--judge settled|perceived]
                        [--launch L] [--bell B.toml] [--json]
    bellopt plot-motion --lr LR --torque T --at S [--window W] [--judge J]
                        [--launch L] [--bell B.toml] [--sample-rate HZ] --out FIG.png

Defaults: the reference bell ("The Heart of Lodz"), ``--lr 0`` (m),
``--torque 229.6`` (N m), constant drive, start from rest.

Exit codes:

* 0 -- success;
* 1 -- the simulation stopped before the requested time (status other than
  ``ok``): the output is still written and the reason goes to stderr; also
  ``classify`` when ``bellopt.classify`` is not installed;
* 2 -- a user error (bad option value, unreadable bell or launch file,
  unwritable output path): one line ``bellopt: error: ...`` on stderr, no
  traceback.

:func:`main` takes ``argv`` (default ``sys.argv[1:]``) and *returns* the exit
code, so the CLI can be driven in-process (``bellopt.cli.main([...])``).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

from .params import REFERENCE_TORQUE, ParameterError

__all__ = ["main", "build_parser"]

PROG = "bellopt"
EXIT_OK, EXIT_INCOMPLETE, EXIT_USAGE = 0, 1, 2


class UsageError(Exception):
    """A user error; its message is printed as ``bellopt: error: <message>``."""


class _Parser(argparse.ArgumentParser):
    """argparse, but errors raise :class:`UsageError` (one line, no usage dump)."""

    def error(self, message):
        cmd = self.prog.split(None, 1)[1] if " " in self.prog else ""
        hint = f" (see 'bellopt {cmd} --help')" if cmd else " (see 'bellopt --help')"
        raise UsageError(message + hint)


# -- option types ----------------------------------------------------------
def _number(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return v


def _nonnegative(text: str) -> float:
    v = _number(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return v


def _positive(text: str) -> float:
    v = _number(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return v


# -- parser ----------------------------------------------------------------
def _add_model_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("model")
    g.add_argument("--lr", type=_number, default=0.0, metavar="LR",
                   help="yoke offset l_r, m (< L; 0 = reference yoke, < 0 lowers the bell's "
                        "centre of gravity); default 0")
    g.add_argument("--torque", type=_nonnegative, default=REFERENCE_TORQUE, metavar="T",
                   help=f"maximum motor torque T, N m; default {REFERENCE_TORQUE}")
    g.add_argument("--launch", default="constant", metavar="LAUNCH",
                   help="torque amplitude schedule: 'constant' (A = T, default), 'quadratic' "
                        "(the reference launch, SPEC section 4) or a CSV file with columns "
                        "t_start,t_end,amplitude (s, s, N m)")
    g.add_argument("--bell", type=Path, default=None, metavar="BELL.toml",
                   help="bell parameters (TOML, SI units; missing keys take the reference "
                        "bell's values); default: the reference bell, The Heart of Lodz")


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = _Parser(prog=PROG, description="Church-bell dynamics: simulate the yoke-bell-clapper "
                     "model, classify its ringing scheme, plot its motion. Every run starts "
                     "from rest.",
                     epilog="Exit codes: 0 success, 1 simulation stopped early, 2 user error.")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("simulate", help="simulate and summarise impacts and sticks",
                       description="Simulate from rest for --duration seconds; print the impacts "
                                   "(or a human summary) and optionally write the event log.")
    _add_model_options(p)
    p.add_argument("--duration", type=_positive, required=True, metavar="S",
                   help="model time to simulate, s")
    p.add_argument("--events", type=Path, default=None, metavar="OUT.csv",
                   help="write the full event log (one row per event) as CSV")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (status, impacts, sticks, final_state, ...)")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("classify", help="simulate to a time and classify the ringing scheme",
                       description="Simulate from rest to --at seconds and classify the "
                                   "ringing scheme over the last part of the run.")
    _add_model_options(p)
    p.add_argument("--at", type=_positive, required=True, metavar="S",
                   help="model time at which the scheme is judged, s (e.g. 2400 = 38 min of "
                        "transient + the 120 s settled window; 120 for the 2-minute perceived diagrams)")
    p.add_argument("--judge", choices=("settled", "perceived"), default="settled",
                   help="settled: strictly periodic attractor (window 120 s); perceived: what "
                        "a listener would call proper (window 40 s); default settled")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (the classification plus lr, torque, at, launch)")
    p.set_defaults(func=cmd_classify)

    p = sub.add_parser("plot-motion", help="plot phase portraits and the clapper's velocity",
                       description="Simulate from rest to --at seconds and plot the last "
                                   "--window seconds: phase portraits of bell and clapper, the "
                                   "(phi1, phi2) plane with the impact lines, and w2(t).")
    _add_model_options(p)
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
    p.set_defaults(func=cmd_plot_motion)
    # The larger tasks' commands live in their own modules (heavy imports lazy).
    from . import cli_continue, cli_diagram, cli_optimize, cli_solve

    for mod in (cli_diagram, cli_optimize, cli_solve, cli_continue):
        mod.register(sub)
    return parser


# -- helpers ---------------------------------------------------------------
def bell_option(path):
    """The bell of a ``--bell BELL.toml`` option (None: the reference bell)."""
    from .params import heart_of_lodz, load_bell

    try:
        return heart_of_lodz() if path is None else load_bell(path)
    except ParameterError as exc:
        raise UsageError(f"--bell: {exc}") from None


def _setup(args):
    """Bell, yoke offset and schedule from the common options (validated)."""
    from .schedules import as_schedule

    bell = bell_option(args.bell)
    lr = bell.check_lr(args.lr, where="--lr")
    launch = args.launch
    if launch not in ("constant", "quadratic") and not Path(launch).is_file():
        raise UsageError(f"--launch: expected 'constant', 'quadratic' or a CSV file; "
                         f"{launch}: no such file")
    try:
        schedule = as_schedule(launch)
    except ParameterError as exc:
        raise UsageError(f"--launch: {exc}") from None
    return bell, lr, schedule


def _prepare_output(path: Path, option: str, *, suffixes=None) -> Path:
    """Create the parent directory and check ``path`` can be written, before any long run."""
    if path.is_dir():
        raise UsageError(f"{option}: {path} is a directory")
    if suffixes is not None and path.suffix.lower().lstrip(".") not in suffixes:
        raise UsageError(f"{option}: cannot tell the figure format from {path.name!r}; "
                         f"use one of: {', '.join('.' + s for s in sorted(suffixes))}")
    parent = path.parent
    existing = parent
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise UsageError(f"{option}: cannot write {path}: {existing} is not a directory")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{option}: cannot create directory {parent} "
                         f"({exc.strerror or exc})") from None
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"{option}: directory {parent} is not writable")
    return path


def _json_safe(obj):
    """Replace non-finite floats by None and numpy scalars/arrays by Python objects."""
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):
        return _json_safe(obj.tolist())
    if isinstance(obj, bool) or obj is None or isinstance(obj, (int, str)):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    try:
        v = float(obj)
    except (TypeError, ValueError):
        return str(obj)
    return v if math.isfinite(v) else None


def _print_json(obj) -> None:
    sys.stdout.write(json.dumps(_json_safe(obj), allow_nan=False) + "\n")


def _run(bell, lr, args, schedule, t_end, sample_rate=None, sample_from=0.0):
    from .simulate import simulate

    start = time.perf_counter()
    res = simulate(bell, lr=lr, torque=args.torque, t_end=t_end, schedule=schedule,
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
    try:
        from .classify import classify
    except ModuleNotFoundError as exc:
        if exc.name not in ("bellopt.classify",):
            raise
        return None
    return classify(res, judge=judge)


def _fmt_state(x) -> str:
    names = ("phi1", "phi2", "w1", "w2")
    units = ("rad", "rad", "rad/s", "rad/s")
    return ", ".join(f"{n} = {float(v):.6g} {u}" for n, v, u in zip(names, x, units))


# -- commands --------------------------------------------------------------
def cmd_simulate(args) -> int:
    bell, lr, schedule = _setup(args)
    if args.events is not None:
        _prepare_output(args.events, "--events")
    res, wall = _run(bell, lr, args, schedule, args.duration)
    if args.events is not None:
        try:
            res.to_pandas().to_csv(args.events, index=False)
        except OSError as exc:
            raise UsageError(f"--events: cannot write {args.events} ({exc.strerror or exc})") from None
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
    try:
        from .classify import classify
    except ModuleNotFoundError as exc:
        if exc.name != "bellopt.classify":
            raise
        print(f"{PROG}: error: classification is not available in this installation "
              "(bellopt.classify is missing)", file=sys.stderr)
        return EXIT_INCOMPLETE
    res, wall = _run(bell, lr, args, schedule, args.at)
    c = classify(res, judge=args.judge)
    code = _warn_incomplete(res)
    if args.json:
        d = dict(c.to_dict())
        d.update(lr=lr, torque=args.torque, at=args.at, launch=args.launch,
                 simulation_status=res.status)
        _print_json(d)
        return code
    from .plotting import SCHEME_NAMES

    print(f"{c.scheme}" + (f"  ({SCHEME_NAMES[c.scheme]})" if c.scheme in SCHEME_NAMES else "")
          + f"  [{c.judge}; l_r = {lr:g} m, T = {args.torque:g} N m, launch {schedule.name}, "
            f"t = {res.t:g} s]")
    for name in ("impacts_per_period", "period", "sides", "courses", "periodicity_error",
                 "bell_amplitude", "clapper_amplitude", "max_energy_dissipated",
                 "transient_time", "window"):
        v = getattr(c, name, None)
        unit = _FEATURE_UNITS.get(name, "")
        text = _fmt_value(v)
        print(f"  {name:<22} {text}{' ' + unit if unit and text != '-' else ''}")
    msg = getattr(c, "message", "")
    if msg:
        print(f"  {'message':<22} {msg}")
    print(f"  {'wall time':<22} {wall:.3g} s")
    return code


def cmd_plot_motion(args) -> int:
    bell, lr, schedule = _setup(args)
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    supported = set(FigureCanvasAgg.get_supported_filetypes())
    _prepare_output(args.out, "--out", suffixes=supported)
    # Samples only over the plotted window: the run before it costs no memory.
    res, _ = _run(bell, lr, args, schedule, args.at, sample_rate=args.sample_rate,
                  sample_from=max(0.0, args.at - args.window))
    code = _warn_incomplete(res)
    c = _classify(res, args.judge)
    from .plotting import plot_motion

    fig = plot_motion(res, window=min(args.window, res.t), classification=c)
    try:
        fig.savefig(args.out, dpi=150)
    except OSError as exc:
        raise UsageError(f"--out: cannot write {args.out} ({exc.strerror or exc})") from None
    scheme = f", scheme {c.scheme}" if c is not None else ""
    print(f"wrote {args.out} (t = {max(0.0, res.t - args.window):g} to {res.t:g} s{scheme})")
    return code


# -- entry point -----------------------------------------------------------
def main(argv=None) -> int:
    """Run the CLI with ``argv`` (default ``sys.argv[1:]``); return the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except SystemExit as exc:  # --help, --version
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else EXIT_USAGE)
    except (UsageError, ParameterError) as exc:
        msg = " ".join(str(exc).split())  # one line
        print(f"{PROG}: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # e.g. piped into head
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
