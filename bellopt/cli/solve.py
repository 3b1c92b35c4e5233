"""``bellopt solve PROBLEM.toml [--report]``: run a design problem (see
:mod:`bellopt.design.solver`); ``bellopt report DIR``: its HTML report (:mod:`bellopt.report`)."""
from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["register"]


def register(sub) -> None:
    p = sub.add_parser("solve", help="run a design problem file and write results/NAME/",
                       description="Run what a design problem needs (diagrams over the design "
                       "range, candidate designs, launch comparison and optimisation, "
                       "validation by simulation) and write the design table, figures and "
                       "summary.json to RESULTS/NAME/. A re-run reuses what is computed.")
    p.add_argument("problem", type=Path, metavar="PROBLEM.toml")
    p.add_argument("--results", type=Path, default=Path("results"), metavar="DIR",
                   help="parent folder of the outputs; default results/")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes for the diagrams; default all CPUs")
    p.add_argument("--time-limit", type=float, default=60.0, metavar="S",
                   help="per launch optimisation, s; default 60")
    p.add_argument("--quiet", action="store_true",
                   help="no progress output (shown only when stderr is a terminal)")
    p.add_argument("--report", action="store_true",
                   help="also write RESULTS/NAME/report.html (as 'bellopt report')")
    p.set_defaults(func=cmd_solve, kept="finished stages are kept in {out} (diagram chunks, "
                   "cache.json; an interrupted stage is not); the same command resumes "
                   "from them")

    p = sub.add_parser("report", help="write DIR/report.html from a solved problem's folder",
                       description="One self-contained HTML page (figures embedded, no "
                       "network) from the files 'bellopt solve' wrote to DIR: the problem and "
                       "the bell, the recommended design and why, the scheme and its margins, "
                       "the launch push by push, robustness, loads, assumptions. Interactive "
                       "figures with the optional extra: pip install 'bellopt[report]'.")
    p.add_argument("folder", type=Path, metavar="DIR", help="e.g. results/reference")
    p.add_argument("--out", type=Path, default=None, metavar="FILE",
                   help="the page to write (default DIR/report.html)")
    p.add_argument("--static", action="store_true", help="PNG figures only, no Plotly")
    p.set_defaults(func=cmd_report)


def cmd_report(args) -> int:
    # lazy: import time (a command loads only what it runs)
    from ..report import write_report

    res = write_report(args.folder, out=args.out, interactive=False if args.static else None)
    print(f"{res.message} in {res.wall_time:.2g} s")
    return 0


def cmd_solve(args) -> int:
    # lazy: import time (a command loads only what it runs)
    from ..design.problem import load_problem
    from ..design.solver import solve
    from ._common import UsageError, _outdir

    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    if not (args.time_limit > 0):
        raise UsageError(f"--time-limit must be > 0 s, got {args.time_limit:g}")
    problem = load_problem(args.problem)  # every check before any work or output
    if args.results.exists() and not args.results.is_dir():
        raise UsageError(f"--results: {args.results} is not a directory")
    args.out = _outdir(args.results / problem.name, "--results")
    show = not args.quiet and sys.stderr.isatty()

    def log(msg):
        if show:
            print(f"[{problem.name}] {msg}", file=sys.stderr)

    if problem.bell_note:
        print(f"note: {problem.bell_note}", file=sys.stderr)
    for note in problem.notes:
        print(f"note: {note}", file=sys.stderr)

    res = solve(problem, results_dir=args.results, workers=args.workers,
                progress=None if not args.quiet else False, time_limit=args.time_limit, log=log)
    if res.status == "limits_not_met":  # the table is written; the limits are the user's
        raise UsageError(f"{args.problem}: {res.message} (table in {res.out_dir}/)")
    print(f"{problem.name}: {res.status}: {res.message}; wrote {res.out_dir}/")
    if args.report:
        # lazy: import time (a command loads only what it runs)
        from ..report import write_report

        rep = write_report(res.out_dir)
        print(f"  {rep.message} in {rep.wall_time:.2g} s")
    if len(res.table):
        best = res.table.frame.iloc[0]
        print(f"  best: l_r = {best['lr']:g} m, T = {best['torque']:g} N m, {best['scheme']}, "
              f"transient {best['transient_constant']:.4g} s (constant), "
              f"{best['transient_quadratic']:.4g} s (quadratic), "
              f"{best['transient_optimised']:.4g} s (optimised)")
        print(f"  recommended launch for sensor {problem.motor.sensor!r}: "
              f"{best['recommended_launch']}: {best['recommended_why']}")
    return 0 if res.status == "ok" else 1
