"""``bellopt identify``: a bell's parameters from a recorded swing (registered by :mod:`bellopt.cli`).

::

    bellopt identify RECORDING.csv --bell PRIOR.toml [--lr LR] (--torque T | --motor-off)
                     [--fit D_b,D_c,k,...] [--start rest|moving] [--clapper-tied]
                     [--torque-gain G] --out DIR [--json]

Writes ``DIR/bell.toml`` (the identified bell), ``DIR/uncertainty.toml`` (an
``[uncertainty]`` table from the 95 % intervals, for ``--uncertainty`` of
``optimize``/``compare-launch`` and ``[uncertainty] file`` of a problem
file), ``DIR/fit.png`` and ``DIR/report.json``. Exit code 1 when the fit does
not converge (the outputs are written and the message says what was tried),
2 for user errors.
"""
from __future__ import annotations

from pathlib import Path

from .._io import save_figure
from ._common import (
    EXIT_INCOMPLETE,
    EXIT_OK,
    UsageError,
    _number,
    _outdir,
    _positive,
    _print_json,
    bell_file_option,
)

__all__ = ["register"]


def register(sub) -> None:
    """Add ``identify`` to the subparsers ``sub``."""
    p = sub.add_parser("identify", help="identify a bell's parameters from a recorded swing",
                       description="Fit the bell model to a recording (t, angle or angle_deg, "
                                   "optional strike times) and write the identified bell, its "
                                   "uncertainty table, a figure and a report.")
    p.add_argument("recording", type=Path, metavar="RECORDING.csv")
    p.add_argument("--bell", type=Path, required=True, metavar="PRIOR.toml",
                   help="what is known of the bell (its values start the fit and hold the "
                        "parameters not fitted)")
    p.add_argument("--lr", type=_number, default=0.0, metavar="LR",
                   help="yoke offset l_r of the recorded bell, m; default 0")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--torque", type=_positive, default=None, metavar="T",
                   help="the recording is a constant-drive start from rest at commanded torque "
                        "T, N m")
    g.add_argument("--motor-off", action="store_true",
                   help="the recording is a swing-down with the motor off")
    p.add_argument("--fit", default=None, metavar="P,P,...",
                   help="parameters to fit (e.g. D_b,B_b); each must be determined by the "
                        "recording; default: those the recording type determines, the rest "
                        "kept at the prior and reported")
    p.add_argument("--start", choices=("rest", "moving"), default="rest",
                   help="with --motor-off: the bell released from rest at the first sample "
                        "(default) or already swinging (its start state fitted)")
    p.add_argument("--clapper-tied", action="store_true",
                   help="the clapper was tied to the bell in its rest position (the pair swings "
                        "as one body; D_c and k are not fitted)")
    p.add_argument("--zero-at-rest", action="store_true",
                   help="the recording's 0 is exactly the bell's rest (by default the "
                        "sensor's reading at rest is fitted: an encoder zeroed at rest is off "
                        "by up to half a count, an inclinometer or camera by its mounting)")
    p.add_argument("--torque-gain", type=_positive, default=1.0, metavar="G",
                   help="prior delivered over commanded torque (default 1)")
    # the kinds of bellopt.identify.fit.INTERVAL_KINDS and IdentifyOptions' default (a test
    # keeps them equal), written out so that building the parser does not import the fit
    p.add_argument("--intervals", choices=("linear", "bootstrap", "wider", "profile"),
                   default="wider",
                   help="95 %% intervals: estimate +- 1.96 standard errors (linear); from "
                        "20 refits on recordings simulated from the fit (bootstrap); on each "
                        "side the wider of those two (wider, the default); or where the profile "
                        "likelihood rises by chi2_1(0.95)/2 (profile)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    p.set_defaults(func=cmd_identify)


def cmd_identify(args) -> int:
    # lazy: import time (a command loads only what it runs)
    from ..identify import IdentifyOptions, identify, read_recording
    from ..identify.io import write_identification
    from ..params import ParameterError

    prior_file = bell_file_option(args.bell)
    prior = prior_file.bell
    lr = prior.check_lr(args.lr, where="--lr")
    try:
        rec = read_recording(args.recording)
    except ParameterError as exc:
        raise UsageError(str(exc)) from None
    if args.start != "rest" and not args.motor_off:
        raise UsageError("--start applies to --motor-off recordings only (a drive starts from "
                         "rest)")
    out = _outdir(args.out)
    res = identify(rec, prior=prior, lr=lr, torque=args.torque, motor_off=args.motor_off,
                   fit=args.fit, prior_gain=args.torque_gain,
                   options=IdentifyOptions(start=args.start,
                                           clapper="tied" if args.clapper_tied else "free",
                                           intervals=args.intervals,
                                           fit_zero=not args.zero_at_rest))
    paths = write_identification(res, out, prior_sources=prior_file.sources)
    # lazy: matplotlib (figures only)
    from ..identify.plot import plot_fit

    save_figure(plot_fit(res), out / "fit.png", dpi=120)
    if args.json:
        _print_json(res.to_dict())
    else:
        print(f"status: {res.status} ({res.message})")
        for p in res.fitted:
            lo, hi = res.intervals[p]
            print(f"  {p:12s} {res.estimates[p]:.6g}  (prior {res.prior[p]:.6g}; 95 % "
                  f"[{lo:.6g}, {hi:.6g}])")
        if "zero" in res.nuisance:
            print(f"  {'zero':12s} {res.nuisance['zero_deg']:.3g} deg ({res.nuisance['zero']:.3g} "
                  "rad): the recording's reading of the bell at rest")
        for p, why in res.kept.items():
            print(f"  {p:12s} kept at the prior: {why}")
        print(f"wrote {paths['bell']}, {paths['uncertainty']}, {out / 'fit.png'}, "
              f"{paths['report']}")
    if not res.ok:
        import sys

        print(f"bellopt: {res.message}", file=sys.stderr)
    return EXIT_OK if res.ok else EXIT_INCOMPLETE
