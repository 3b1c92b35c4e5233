"""``bellopt compile``: compile the simulator, the classifier and the load kernels ahead.

::

    bellopt compile [--quiet]

bellopt's simulator, its classifier and its load evaluation are compiled by
numba the first time they run and cached next to the package; later processes
load them in milliseconds. Compiling takes 2.5 to 4 minutes of one
core (the simulator's event-driven DOP853 kernel is nearly all of it). This
command does it once, right after installing (the README's quick start runs it),
so that no later command waits; run again, it finds the cache and returns in a
second or two. Commands that find the cache cold compile it themselves and say
so once on a terminal.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time

from ._common import EXIT_OK

__all__ = ["register", "compile_kernels", "PARTS"]


def _synthetic_run():
    """A made-up run (a falling-clapper-like log: impacts on alternate sides, zone
    crossings, 100 Hz samples) in the simulator's array types, so that the classifier's
    and the loads' kernels compile without the simulator's."""
    import numpy as np

    # lazy: import time (a command loads only what it runs)
    from ..params import heart_of_lodz
    from ..sim.events import EVENT_CODE, EventLog
    from ..sim.schedules import Constant
    from ..sim.simulator import SimulationOptions, SimulationResult

    n, period = 40, 1.5
    t = np.arange(1, n + 1) * (period / 4)
    kinds = np.array([EVENT_CODE[k] for k in ("zone_enter", "zone_exit", "impact", "impact")]
                     * (n // 4), dtype=np.int64)
    side = np.tile(np.array([1, 1, 1, -1], dtype=np.int64), n // 4)
    phase = 2 * np.pi * t / period
    xb = np.ascontiguousarray(np.c_[0.8 * np.sin(phase), 0.8 * np.sin(phase) + 0.3,
                                    np.cos(phase), np.cos(phase) + 0.5])
    xa = xb.copy()
    xa[kinds == EVENT_CODE["impact"], 3] *= -0.2
    events = EventLog(t, kinds, side, xb, xa, np.zeros(n))
    st = np.arange(0.0, t[-1], 0.01)
    sx = np.ascontiguousarray(np.c_[0.8 * np.sin(2 * np.pi * st / period), np.zeros((len(st), 3))])
    return SimulationResult("ok", "", float(t[-1]), xa[-1].copy(), events, st, sx,
                            heart_of_lodz(), 0.0, 229.6, Constant(), np.zeros(4),
                            SimulationOptions())


def _parts():
    # lazy: import time (a command loads only what it runs)
    from .. import classify, simulate
    from ..diagram._cell import _maybe_periodic
    from ..loads import loads

    def sim():
        simulate(t_end=0.5)

    def cls():
        res = _synthetic_run()
        classify(res)
        _maybe_periodic(res.events, 1e-5, 1)

    def lds():
        loads(_synthetic_run())

    return [("simulator", sim), ("classifier", cls), ("loads", lds)]


#: The parts :func:`compile_kernels` compiles, in its order. Each compiles on its own (the
#: classifier and the loads on a made-up run, not the simulator's), so that separate
#: processes can compile them at the same time.
PARTS = ("simulator", "classifier", "loads")


def compile_kernels(*, say=None, parts=PARTS) -> dict:
    """Compile (or load from numba's cache) every compiled kernel the commands use.

    Parameters
    ----------
    say : callable, optional
        Called with one line per part before and after it (None: silent).
    parts : sequence of str, optional
        Which of :data:`PARTS` (default: all).

    Returns
    -------
    dict
        Seconds (wall clock) per part: ``simulator``, ``classifier``, ``loads``.
    """
    # lazy: import time (a command loads only what it runs)
    from ..sim.simulator import kernel_cached

    unknown = set(parts) - set(PARTS)
    if unknown:
        raise ValueError(f"compile_kernels: unknown part(s) {sorted(unknown)}; parts: {PARTS}")
    if say is not None and "simulator" in parts:
        say("the simulator is in the cache: loading" if kernel_cached() else
            "compiling the simulator (2.5-4 min of one core, once after installing) ...")
    times = {}
    for name, run in _parts():
        if name not in parts:
            continue
        t0 = time.perf_counter()
        run()
        times[name] = time.perf_counter() - t0
        if say is not None:
            say(f"  {name}: {times[name]:.1f} s")
    return times


def register(sub) -> None:
    p = sub.add_parser(
        "compile", help="compile the simulator, classifier and load kernels once, ahead",
        description="Compile bellopt's numba kernels (simulator, classifier, loads) into the "
        "cache next to the package, so that no later command waits for it. Takes about "
        "2.5-4 min of one core on a fresh install and a second or two once cached.")
    p.add_argument("--quiet", action="store_true", help="print nothing")
    p.set_defaults(func=cmd_compile)


_HELPER = ("from bellopt.cli.compile import compile_kernels\n"
           "compile_kernels(parts=('classifier', 'loads'))\n")


def _start_helper():
    """On a cold cache and more than one core, a second process compiles the classifier
    and the loads while this one compiles the simulator (about 45 s less to wait). It
    runs in its own session, so a Ctrl-C reaches only this process, which stops it."""
    # lazy: import time (a command loads only what it runs)
    from ..sim.simulator import kernel_cached

    if kernel_cached() or (os.cpu_count() or 1) < 2:
        return None
    return subprocess.Popen([sys.executable, "-c", _HELPER], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)


def cmd_compile(args) -> int:
    def say(line):
        print(line, file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    helper = _start_helper()
    try:
        if helper is not None and not args.quiet:
            say("compiling the classifier and the loads alongside, in a second process")
        compile_kernels(say=None if args.quiet else say, parts=("simulator",))
        if helper is not None:
            helper.wait()  # its failure is not fatal: the next line compiles what is missing
        compile_kernels(say=None if args.quiet else say, parts=("classifier", "loads"))
    finally:
        if helper is not None and helper.poll() is None:
            helper.kill()
            helper.wait()
    if not args.quiet:
        print(f"compiled kernels ready ({time.perf_counter() - t0:.1f} s)")
    return EXIT_OK
