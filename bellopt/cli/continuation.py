"""``bellopt continue``: follow a scheme's periodic orbit in a parameter (registered by
:mod:`bellopt.cli`).

::

    bellopt continue --lr LR --torque T --scheme S --param NAME --to VALUE [--step H]
                     [--search DT] [--bell B.toml] [--no-check] [--check-offset D]
                     --out DIR [--json]

Writes ``DIR/branch.csv`` (one row per branch point), ``DIR/points.json``
(the located special points, each ``{"kind", "value", ...}``, with the
simulation check of each stability boundary) and ``DIR/branch.png``. Exit
code 0 when the target value is reached, 1 when the branch ended before it
(the reason is the last point in ``points.json`` and on stderr), 2 for user
errors (also: no orbit of the scheme near the start).
"""
from __future__ import annotations

import sys
from pathlib import Path

from .. import _interrupt
from .._io import figure_bytes, write_atomic, write_csv, write_json, write_parquet
from .._units import unit
from ..params import REFERENCE_TORQUE
from ._common import (
    EXIT_INCOMPLETE,
    EXIT_OK,
    UsageError,
    _number,
    _outdir,
    _positive,
    _print_json,
    add_quiet,
)

__all__ = ["register"]

_COLUMNS = ("parameter", "period", "bell_amplitude", "clapper_amplitude", "max_multiplier_modulus",
            "stable", "signature", "scheme", "segment", "residual")


def register(sub) -> None:
    """Add the ``continue`` subcommand.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        ``bellopt``'s subparsers.
    """
    p = sub.add_parser("continue", help="continue a scheme's periodic orbit in T, l_r or a bell field",
                       description="Start from the periodic orbit of SCHEME at (LR, T), found from "
                       "rest or by continuation from a nearby torque where it is reached, and "
                       "follow it in NAME to VALUE with its Floquet multipliers, locating folds, "
                       "period doublings, tori, grazings and phase-sequence changes.")
    p.add_argument("--lr", type=_number, default=0.0, metavar="LR", help="yoke offset, m (default 0)")
    p.add_argument("--torque", type=_positive, default=REFERENCE_TORQUE, metavar="T",
                   help=f"torque amplitude at the start, N m (default {REFERENCE_TORQUE})")
    p.add_argument("--scheme", default=None, metavar="S",
                   help="scheme whose orbit is continued (default: the one reached from rest)")
    p.add_argument("--param", default="torque", metavar="NAME",
                   help="torque, lr or a Bell field (default torque)")
    p.add_argument("--to", type=_number, required=True, metavar="VALUE",
                   help="end value of the parameter (its unit)")
    p.add_argument("--step", type=_positive, default=None, metavar="H",
                   help="largest step in the parameter (default: range / 50)")
    p.add_argument("--search", type=_positive, default=60.0, metavar="DT",
                   help="if SCHEME is not reached from rest at T: look for it from rest within "
                        "T +- DT (N m, steps of 5) and continue from there (default 60)")
    p.add_argument("--bell", type=Path, default=None, metavar="BELL.toml",
                   help="bell parameters (TOML); default the reference bell")
    p.add_argument("--no-check", action="store_true",
                   help="do not check the stability boundaries by simulation")
    p.add_argument("--check-offset", type=_positive, default=None, metavar="D",
                   help="distance from a boundary of the checking runs (default: step / 2, "
                        "at most 0.5 for the torque)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="output directory: branch.csv, points.json, branch.png")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    add_quiet(p)
    p.set_defaults(func=cmd_continue)


def _write_branch(path: Path, res, param: str) -> None:
    import pandas as pd

    rows = [[p.value, p.period, p.bell_amplitude, p.clapper_amplitude, p.max_modulus,
             str(p.stable).lower(), p.signature, p.scheme, p.segment, p.residual]
            for p in res.points]
    write_csv(path, pd.DataFrame(rows, columns=list(_COLUMNS)),
              unit_of={"parameter": unit(param) or "1"})


def cmd_continue(args) -> int:
    """Run ``bellopt continue``; returns the exit code.

    Parameters
    ----------
    args : argparse.Namespace
    """
    # lazy: import time (a command loads only what it runs)
    from ..continuation import ContinuationOptions, continue_orbit, start_orbit

    bell = _checked_bell(args)
    out = _outdir(args.out)
    quiet = args.json or args.quiet or not sys.stderr.isatty()

    def progress(p):
        if not quiet:
            print(f"\r{args.param} = {p.value:.6g}  |mu|max = {p.max_modulus:.4f}  {p.scheme}   ",
                  end="", file=sys.stderr, flush=True)

    start = start_orbit(bell, lr=args.lr, torque=args.torque, scheme=args.scheme,
                        search=args.search, search_step=min(5.0, args.search))
    res = continue_orbit(bell, lr=args.lr, torque=args.torque, to=args.to, param=args.param,
                         scheme=args.scheme, options=ContinuationOptions(step=args.step),
                         start=start, progress=progress)
    if not quiet:
        print(file=sys.stderr)
    points = _special_points(args, res)
    # lazy: import time (a command loads only what it runs)
    from ..continuation.plot import plot_branch

    png = figure_bytes(plot_branch(res), dpi=130)
    with _interrupt.deferred():  # the three files of one branch go together
        _write_branch(out / "branch.csv", res, args.param)
        write_json(out / "points.json", points)
        write_atomic(out / "branch.png", png)
    if args.json:
        _print_json({**{k: v for k, v in res.to_dict().items() if k != "points"},
                     "special": points})
    else:
        _print_branch(args, res, points, out)
    if res.status != "ok":
        print(f"bellopt: continuation ended before {args.param} = {args.to:g}: {res.message}",
              file=sys.stderr)
        return EXIT_INCOMPLETE
    return EXIT_OK


def _checked_bell(args):
    """The bell of ``--bell``, with ``--lr``, ``--to``, ``--scheme`` and ``--param`` checked."""
    # lazy: import time (a command loads only what it runs)
    from ..classify import SCHEMES
    from ..continuation.api import PARAMETERS
    from ._common import bell_option

    bell = bell_option(args.bell)
    bell.check_lr(args.lr, where="--lr")
    if args.scheme is not None and args.scheme not in SCHEMES:
        raise UsageError(f"--scheme: unknown scheme {args.scheme!r}; one of {', '.join(SCHEMES)}")
    if args.param not in PARAMETERS:
        raise UsageError(f"--param: unknown parameter {args.param!r}; one of {', '.join(PARAMETERS)}")
    if args.param == "lr":
        bell.check_lr(args.to, where="--to")
    return bell


def _special_points(args, res) -> list:
    """The branch's special points as dicts, each boundary with its simulation check
    (unless ``--no-check``)."""
    # lazy: import time (a command loads only what it runs)
    from ..continuation.verify import check_boundary

    points = [s.to_dict() for s in res.special]
    if not args.no_check:
        h = args.step if args.step is not None else abs(res.target - res.start) / 50
        offset = args.check_offset or (min(h / 2, 0.5) if args.param == "torque" else h / 2)
        for s, d in zip(res.special, points):
            if s in res.boundaries():
                d["simulation_check"] = check_boundary(res, s, offset=offset).to_dict()
    return points


def _print_branch(args, res, points, out) -> None:
    print(f"{res.scheme} orbit from {args.param} = {res.start:g} ({res.start_info}): "
          f"{res.status}: {res.message}; {len(res.points)} points in {res.wall_time:.3g} s")
    for d in points:
        if d["kind"] in ("end",):
            continue
        chk = d.get("simulation_check")
        note = ""
        if chk is not None:
            note = "; simulation: " + ("confirmed" if chk.get("confirmed") else "NOT confirmed")
        print(f"  {d['kind']} at {args.param} = {d['value']:.6g}{note}")
    print(f"wrote {out}/branch.csv, {out}/points.json, {out}/branch.png")


def add_coexistence_option(p) -> None:
    """Add the ``--coexistence`` option to ``bellopt diagram``'s parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
    """
    p.add_argument("--coexistence", action="store_true",
                   help="also find every stable scheme per cell (quadratic launch diagram in "
                        "DIR/quadratic/, hysteresis sweeps along both axes): adds "
                        "stable_schemes and n_stable to DIR/diagram.csv, writes "
                        "DIR/coexistence.png and DIR/coexistence.json (settled judge, "
                        "constant drive)")
    p.add_argument("--boundary-columns", type=int, default=0, metavar="K",
                   help="with --coexistence: also locate each scheme's stability boundaries in "
                        "T by continuation at every K-th l_r column (DIR/boundaries.csv, drawn "
                        "on coexistence.png); default 0 = none")


def check_coexistence(args) -> None:
    """Refuse ``--coexistence`` with options it does not support (before any work).

    Parameters
    ----------
    args : argparse.Namespace
        ``bellopt diagram``'s options.
    """
    if getattr(args, "coexistence", False):
        if args.judge != "settled":
            raise UsageError("--coexistence needs --judge settled")
        if args.boundary_columns < 0:
            raise UsageError(f"--boundary-columns must be >= 0, got {args.boundary_columns}")
        if args.launch != "constant":
            raise UsageError("--coexistence needs the constant drive (--launch constant): the "
                             "map adds the quadratic launch itself")


def run_coexistence(args, diagram) -> None:
    """Add the multistability map to a computed from-rest diagram (``--coexistence``).

    Parameters
    ----------
    args : argparse.Namespace
        ``bellopt diagram``'s options.
    diagram : Diagram
        The from-rest diagram just computed (written to ``args.out``).
    """
    import time

    # lazy: import time (a command loads only what it runs)
    from ..continuation.coexistence import coexistence_map
    from ..continuation.plot import plot_coexistence
    from ..diagram import compute_diagram

    start = time.perf_counter()
    quad = compute_diagram(diagram.grid, judge="settled", at=args.at, launch="quadratic",
                           bell=diagram.bell, early_stop=not args.no_early_stop,
                           workers=args.workers, out_dir=args.out / "quadratic",
                           chunk_size=args.chunk_size, progress=False if args.quiet else None,
                           overwrite=args.overwrite)
    show = not args.quiet and sys.stderr.isatty()

    def progress(done, total):
        if show:
            print(f"\rsweeps: {done}/{total} lines", end="", file=sys.stderr, flush=True)

    m = coexistence_map(diagram, quadratic=quad, workers=args.workers, progress=progress)
    if show:
        print(file=sys.stderr)

    write_csv(args.out / "diagram.csv", m.table)
    if (args.out / "diagram.parquet").exists():  # keep the two copies of the table alike
        write_parquet(args.out / "diagram.parquet", m.table)
    bounds = None
    if args.boundary_columns and m.grid.x.name == "lr" and m.grid.y.name == "torque":
        # lazy: import time (a command loads only what it runs)
        from ..continuation.coexistence import exact_boundaries

        bounds = exact_boundaries(m, bell=diagram.bell,
                                  lr_values=m.grid.x.values[::args.boundary_columns])
    summary = {**m.to_dict(), "wall_with_quadratic": time.perf_counter() - start}
    png = figure_bytes(plot_coexistence(m, diagram, boundaries=bounds), dpi=150)
    with _interrupt.deferred():
        if bounds is not None:
            write_csv(args.out / "boundaries.csv", bounds)
        write_json(args.out / "coexistence.json", summary, indent=1)
        write_atomic(args.out / "coexistence.png", png)
    pairs = ", ".join(f"{k} {v}" for k, v in list(summary["coexisting"].items())[:6])
    print(f"multistability map: {int((m.table['n_stable'] >= 2).sum())} of {len(m.table)} cells "
          f"with 2+ stable schemes ({pairs}); {summary['wall_with_quadratic']:.1f} s")
    print(f"wrote {args.out / 'coexistence.png'}, {args.out / 'coexistence.json'}")
