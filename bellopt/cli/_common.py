"""What the command modules share: exit codes, the error type, option types and
declarations, and output helpers.

A user error raises :class:`UsageError` (or :class:`bellopt.ParameterError`);
:func:`bellopt.cli.main` prints it as one line ``bellopt: error: ...`` and
returns 2. This module imports nothing from the command modules.
"""
from __future__ import annotations

import argparse
import errno
import json
import math
import os
import shlex
import sys
from pathlib import Path

from .._io import json_safe
from ..params import REFERENCE_TORQUE, ParameterError

__all__ = ["PROG", "EXIT_OK", "EXIT_INCOMPLETE", "EXIT_USAGE", "UsageError", "add_bell",
           "add_launch", "add_lr", "add_model_options", "add_torque", "bell_option",
           "add_quiet", "interrupted_line", "write_error", "KEPT_NOTHING", "KEPT_CHUNKS",
           "add_max_memory", "check_run_memory", "check_samples_memory", "run_memory",
           "BYTES_PER_SAMPLE"]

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


TORQUE_HELP = (f"motor torque T, N m: the amplitude of every push in the motor zone with "
               f"the constant drive, and after any launch; a launch pushes harder while it "
               f"runs (the quadratic launch peaks above T, optimised launches go up to "
               f"max(2 T, that peak) by default); default {REFERENCE_TORQUE}")
LAUNCH_HELP = ("torque amplitude schedule: 'constant' (A = T, default), 'quadratic' (the "
               "reference launch, see the model reference) or a CSV file with columns "
               "t_start,t_end,amplitude (s, s, N m)")


def add_lr(p, *, help: str | None = None) -> None:
    """Add ``--lr LR`` (yoke offset, m; checked against the bell later by :func:`_setup`)."""
    p.add_argument("--lr", type=_number, default=0.0, metavar="LR",
                   help=help or "yoke offset l_r, m (< L; 0 = reference yoke, < 0 lowers the "
                                "bell's centre of gravity); default 0")


def add_torque(p, *, help: str | None = None, positive: bool = False) -> None:
    """Add ``--torque T`` (N m), the one declaration every single-design command shares.

    ``positive``: refuse ``T = 0`` too (a launch must end on a driven orbit);
    otherwise ``T >= 0`` (a run without motor is a valid simulation).
    """
    p.add_argument("--torque", type=_positive if positive else _nonnegative,
                   default=REFERENCE_TORQUE, metavar="T",
                   help=help or TORQUE_HELP)


def add_launch(p) -> None:
    """Add ``--launch LAUNCH`` (constant, quadratic or a schedule CSV)."""
    p.add_argument("--launch", default="constant", metavar="LAUNCH", help=LAUNCH_HELP)


def add_bell(p) -> None:
    """Add ``--bell BELL.toml`` (read by :func:`bell_option`)."""
    p.add_argument("--bell", type=Path, default=None, metavar="BELL.toml",
                   help="bell parameters (TOML, SI units; every field, or base = \"reference\" "
                        "or scale_from = \"reference\" to borrow the missing ones); default: "
                        "the reference bell, The Heart of Lodz")


def add_model_options(p: argparse.ArgumentParser) -> None:
    """Add the model options of a single run: ``--lr``, ``--torque``, ``--launch``, ``--bell``."""
    g = p.add_argument_group("model")
    add_lr(g)
    add_torque(g)
    add_launch(g)
    add_bell(g)
    g.add_argument("--cell", type=int, default=None, metavar="N",
                   help="with --launch DIR/launches.csv of 'bellopt diagram --launch best': "
                        "replay cell N's launch (give that cell's --lr and --torque)")


# -- helpers ---------------------------------------------------------------
def bell_option(path):
    """The bell of a ``--bell BELL.toml`` option (None: the reference bell).

    What the file borrowed from the reference bell is said on stderr.
    """
    # lazy: import time (a command loads only what it runs)
    from ..params import heart_of_lodz

    return heart_of_lodz() if path is None else bell_file_option(path).bell


def bell_file_option(path):
    """The :class:`~bellopt.params.BellFile` of a ``--bell BELL.toml`` option (its bell
    and where each value came from); what it borrowed is said on stderr."""
    # lazy: import time (a command loads only what it runs)
    from ..params import read_bell

    try:
        src = read_bell(path)
    except ParameterError as exc:
        raise UsageError(f"--bell: {exc}") from None
    if src.note:
        print(f"note: {src.note}", file=sys.stderr)
    return src


def _setup(args):
    """Bell, yoke offset and schedule from the common options (validated)."""
    # lazy: import time (a command loads only what it runs)
    from ..sim.schedules import PiecewiseConstant, as_schedule

    bell = bell_option(args.bell)
    lr = bell.check_lr(args.lr, where="--lr")
    launch = args.launch
    if launch not in ("constant", "quadratic") and not Path(launch).is_file():
        raise UsageError(f"--launch: expected 'constant', 'quadratic' or a CSV file; "
                         f"{launch}: no such file")
    cell = getattr(args, "cell", None)
    try:
        if cell is not None:
            if launch in ("constant", "quadratic"):
                raise ParameterError("--cell needs a launches.csv file")
            schedule = PiecewiseConstant.from_csv(launch, cell=cell)
        else:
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


def _print_json(obj) -> None:
    sys.stdout.write(json.dumps(json_safe(obj), allow_nan=False) + "\n")


def _outdir(path: Path, option: str = "--out") -> Path:
    """Create the output directory ``path`` (or refuse it) before any long run."""
    if path.exists() and not path.is_dir():
        raise UsageError(f"{option}: {path} exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{option}: cannot create {path} ({exc.strerror or exc})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise UsageError(f"{option}: directory {path} is not writable")
    return path



# -- interrupts and failed writes ------------------------------------------
#: What an interrupted command keeps (``kept`` default of a subparser; ``{out}`` is its --out).
KEPT_NOTHING = "nothing was written (files already there are unchanged)"
KEPT_CHUNKS = ("the finished chunks in {out}/chunks are kept (nothing else was written); "
               "the same command resumes from them")


def add_quiet(p) -> None:
    """Add ``--quiet`` (no progress display; progress shows only on a terminal anyway)."""
    p.add_argument("--quiet", action="store_true",
                   help="no progress display (shown only when stderr is a terminal)")


def interrupted_line(exc, args, argv) -> str:
    """The one line printed when a command is stopped by a signal: what was kept, how to resume."""
    kept = getattr(args, "kept", None) or KEPT_NOTHING
    out = getattr(args, "out", None) or getattr(args, "results", None) or ""
    try:
        kept = kept.format(out=out, args=args)
    except (AttributeError, KeyError, IndexError):
        pass
    again = f"{PROG} {shlex.join(argv)}" if argv else PROG
    return f"{PROG}: interrupted ({exc.name}): {kept}; to run it again: {again}"


_WRITE_ERRNOS = {errno.EROFS, errno.EACCES, errno.EPERM, errno.ENOSPC, errno.EFBIG,
                 errno.EDQUOT}


def write_error(exc: OSError) -> str:
    """One line for an :class:`OSError` met while writing: the path and the reason."""
    path = exc.filename or "an output file"
    why = exc.strerror or str(exc)
    if exc.errno in _WRITE_ERRNOS:
        # the temporary name of an atomic write is not what the user asked for
        name = os.path.basename(str(path))
        if name.startswith(".") and name.endswith(".tmp"):
            path = os.path.join(os.path.dirname(str(path)), name[1:].rsplit(".", 2)[0])
        return f"cannot write {path} ({why})"
    return f"{path}: {why}"


# -- resource limits -------------------------------------------------------
#: Event-log rows per second of model time assumed by the memory estimate: an
#: upper estimate (the reference bell logs 4.5 per second with turning points
#: and phi2 = 0 passages, the default).
EVENTS_PER_SECOND = 12.0
#: Bytes per logged event (time, kind, side, state before and after, energy: 96),
#: times 5 for the log's fourfold growth (old and new buffer held at once).
BYTES_PER_EVENT = 96 * 5
#: Default of ``--max-memory``, GB.
DEFAULT_MAX_MEMORY = 2.0
#: Peak bytes per uniform sample, measured and rounded up: ``plot-motion`` holds the
#: samples and the figure drawn from them (220 B), ``loads`` the states and the forces at
#: each sample (180 B).
BYTES_PER_SAMPLE = {"plot-motion": 250, "loads": 200}


def add_max_memory(p) -> None:
    """Add ``--max-memory GB``: the largest event log a run may build (checked up front)."""
    p.add_argument("--max-memory", type=_positive, default=DEFAULT_MAX_MEMORY, metavar="GB",
                   help=f"refuse a run whose event log is estimated above GB gigabytes "
                        f"({EVENTS_PER_SECOND:g} events per second of model time, "
                        f"{BYTES_PER_EVENT} bytes each at the peak); default "
                        f"{DEFAULT_MAX_MEMORY:g}")


def run_memory(duration: float) -> float:
    """Estimated peak memory of one run's event log, bytes, for ``duration`` s of model time."""
    return EVENTS_PER_SECOND * duration * BYTES_PER_EVENT


def check_run_memory(duration: float, max_gb: float, option: str) -> None:
    """Refuse (before any work) a run whose estimated event log exceeds ``max_gb`` GB."""
    need = run_memory(duration)
    if need > max_gb * 1e9:
        limit_s = max_gb * 1e9 / (EVENTS_PER_SECOND * BYTES_PER_EVENT)
        raise UsageError(f"{option} {duration:g} s: the event log would need about "
                         f"{need / 1e9:.3g} GB (limit {max_gb:g} GB, i.e. up to "
                         f"{limit_s:.3g} s of model time); raise it with --max-memory GB")


def check_samples_memory(seconds: float, rate: float, bytes_per_sample: float,
                         max_gb: float, what: str) -> None:
    """Refuse (before any work) ``seconds`` of uniform samples at ``rate`` Hz whose
    estimated peak memory exceeds ``max_gb`` GB; ``what`` names the options behind it."""
    n = seconds * rate
    need = n * bytes_per_sample
    if need > max_gb * 1e9:
        raise UsageError(f"{what}: {n:.3g} samples ({seconds:g} s at {rate:g} Hz) would need "
                         f"about {need / 1e9:.3g} GB (limit {max_gb:g} GB, i.e. up to "
                         f"{max_gb * 1e9 / bytes_per_sample:.3g} samples); lower --sample-rate "
                         "or raise --max-memory GB")
