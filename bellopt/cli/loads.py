"""``bellopt loads``: the forces on the bearings and the tower, the motor, the tower's sway.

::

    bellopt loads --lr LR --torque T [--bell B.toml] [--launch L] [--at S] [--window W]
                  [--sample-rate HZ] [--tower F,ZETA,MASS[,h|v] ...] --out DIR [--json]

Writes ``DIR/loads.csv`` (``t,horizontal,vertical`` in N over the judged window),
``DIR/loads.json`` (see :meth:`bellopt.loads.LoadAnalysis.to_dict`) and ``DIR/loads.png``.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

from .. import _interrupt
from .._io import figure_bytes, write_atomic, write_csv, write_json
from ..params import ParameterError
from ._common import (
    BYTES_PER_SAMPLE,
    EXIT_INCOMPLETE,
    EXIT_OK,
    PROG,
    UsageError,
    _outdir,
    _positive,
    _setup,
    add_max_memory,
    add_model_options,
    check_run_memory,
    check_samples_memory,
)

__all__ = ["register", "parse_tower"]


def parse_tower(text: str):
    """A ``--tower F,ZETA,MASS[,h|v]`` value as a :class:`~bellopt.loads.TowerMode`.

    Parameters
    ----------
    text : str
        Frequency (Hz), damping ratio, modal mass (kg), optionally ``h``/``v``
        (direction, default horizontal).

    Returns
    -------
    TowerMode
    """
    # lazy: import time (a command loads only what it runs)
    from ..loads import TowerMode

    parts = [s.strip() for s in text.split(",")]
    if len(parts) not in (3, 4):
        raise UsageError(f"--tower: expected F,ZETA,MASS[,h|v], got {text!r}")
    try:
        f, z, m = (float(v) for v in parts[:3])
    except ValueError:
        raise UsageError(f"--tower: F, ZETA and MASS must be numbers, got {text!r}") from None
    direction = {"h": "horizontal", "v": "vertical", "horizontal": "horizontal",
                 "vertical": "vertical"}.get(parts[3].lower() if len(parts) == 4 else "h")
    if direction is None:
        raise UsageError(f"--tower: the direction must be h or v, got {parts[3]!r}")
    try:
        return TowerMode(frequency=f, damping=z, mass=m, direction=direction)
    except ParameterError as exc:
        raise UsageError(f"--tower {text}: {exc}") from None


def register(sub) -> None:
    """Add ``loads`` to the subparsers ``sub``."""
    p = sub.add_parser("loads", help="bearing and tower loads, motor sizing, tower sway",
                       description="Simulate from rest to --at seconds; the forces of the "
                                   "bearings on the tower over the launch and the settled "
                                   "window, their harmonics, the motor's torque and power, "
                                   "and the sway of the given tower modes.")
    add_model_options(p)
    p.add_argument("--at", type=_positive, default=None, metavar="S",
                   help="end of the run, s; default 2400 (as classify's settled judge)")
    p.add_argument("--window", type=_positive, default=None, metavar="W",
                   help="length of the judged window ending at --at, s; default 120")
    p.add_argument("--sample-rate", type=_positive, default=100.0, metavar="HZ",
                   help="uniform samples per second (peaks, launch sway, CSV); default 100")
    p.add_argument("--tower", action="append", default=[], metavar="F,ZETA,MASS[,h|v]",
                   help="a tower mode: frequency Hz, damping ratio, modal mass kg, direction "
                        "h (horizontal, default) or v; repeatable")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="output directory (loads.csv, loads.json, loads.png)")
    p.add_argument("--json", action="store_true", help="print the loads.json object")
    add_max_memory(p)
    p.set_defaults(func=cmd_loads)


def cmd_loads(args) -> int:
    # lazy: import time (a command loads only what it runs)
    from ..classify import DEFAULT_AT
    from ..loads import analyse_loads

    bell, lr, schedule = _setup(args)
    tower = [parse_tower(t) for t in args.tower]
    at = DEFAULT_AT["settled"] if args.at is None else args.at
    check_run_memory(at, args.max_memory, "--at")
    # the run is sampled uniformly from its start to --at
    check_samples_memory(at, args.sample_rate, BYTES_PER_SAMPLE["loads"], args.max_memory,
                         "--at and --sample-rate")
    out = _outdir(args.out)
    a = analyse_loads(bell, lr=lr, torque=args.torque, launch=schedule, at=args.at,
                      window=args.window, sample_rate=args.sample_rate, tower=tower)
    if tower and not a.settled:
        raise ParameterError(f"--tower: the steady sway needs the harmonics of a settled window, "
                             f"but the window {a.window[0]:g}..{a.window[1]:g} s is not periodic "
                             f"({a.scheme})")
    d = a.to_dict()
    # lazy: matplotlib (figures only)
    from ..loads.plot import plot_loads

    png = figure_bytes(plot_loads(a), dpi=120)
    with _interrupt.deferred():  # the three files of one analysis go together
        write_csv(out / "loads.csv", a.to_pandas())
        write_json(out / "loads.json", d)
        write_atomic(out / "loads.png", png)
    if args.json:
        sys.stdout.write((out / "loads.json").read_text())  # the object as written
    else:
        _print_loads(a, d, bell, lr, args.torque, schedule, out)
    if a.status != "ok":
        print(f"{PROG}: warning: the simulation stopped early ({a.status}): {a.message}",
              file=sys.stderr)
        return EXIT_INCOMPLETE
    return EXIT_OK


def _print_loads(a, d: dict, bell, lr: float, torque: float, schedule, out) -> None:
    """The terminal summary of a loads analysis (``d``: its ``to_dict()``)."""
    W = a.weight
    print(f"run: {bell.name}, l_r = {lr:g} m, T = {torque:g} N m, launch {schedule.name}; "
          f"scheme {a.scheme}, window {a.window[0]:g}..{a.window[1]:g} s")
    print(f"weight: {W / 1e3:.4g} kN; peak |H| {a.peak_horizontal / 1e3:.4g} kN "
          f"({a.horizontal_factor:.3g} x), V {a.min_vertical / 1e3:.4g}..{a.peak_vertical / 1e3:.4g}"
          f" kN ({a.min_vertical / W:.3g}..{a.vertical_factor:.3g} x)")
    print(f"launch 0..{a.launch_window[1]:.4g} s: peak |H| {a.launch_peak_horizontal / 1e3:.4g} "
          f"kN, peak V {a.launch_peak_vertical / 1e3:.4g} kN")
    if a.settled:
        print(f"period {a.period:.6g} s; |H_k| (kN) "
              + ", ".join(f"{v / 1e3:.3g}" for v in d["harmonics_horizontal"])
              + "; |V_k| (kN) " + ", ".join(f"{v / 1e3:.3g}" for v in d["harmonics_vertical"]))
    m = a.motor
    print(f"motor: peak torque {m.peak_torque:.4g} N m, peak power {m.peak_power:.4g} W, RMS "
          f"torque launch {m.rms_torque_launch:.4g} / settled {m.rms_torque_settled:.4g} N m, "
          f"{m.energy_per_hour / 3.6e6:.4g} kWh per hour")
    for r in a.tower:
        sway = r.steady_sway if math.isfinite(r.steady_sway) else float("nan")
        print(f"tower {r.mode.direction} {r.mode.frequency:g} Hz: steady sway {sway:.3g} mm, "
              f"launch sway {r.launch_sway:.3g} mm, frequency margin {r.frequency_margin:.3g}")
    print(f"wrote {out / 'loads.csv'}, {out / 'loads.json'}, {out / 'loads.png'}")
