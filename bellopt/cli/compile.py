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

import sys
import time

from ._common import EXIT_OK

__all__ = ["register", "compile_kernels"]


def _parts():
    # lazy: import time (a command loads only what it runs)
    from .. import classify, simulate
    from ..diagram._cell import _maybe_periodic
    from ..loads import loads

    state = {}

    def sim():
        state["res"] = simulate(t_end=0.5)

    def cls():
        classify(state["res"])
        _maybe_periodic(state["res"].events, 1e-5, 1)

    def lds():
        loads(simulate(t_end=0.5, sample_rate=100.0))

    return [("simulator", sim), ("classifier", cls), ("loads", lds)]


def compile_kernels(*, say=None) -> dict:
    """Compile (or load from numba's cache) every compiled kernel the commands use.

    Parameters
    ----------
    say : callable, optional
        Called with one line per part before and after it (None: silent).

    Returns
    -------
    dict
        Seconds (wall clock) per part: ``simulator``, ``classifier``, ``loads``.
    """
    # lazy: import time (a command loads only what it runs)
    from ..sim.simulator import kernel_cached

    if say is not None:
        say("the simulator is in the cache: loading" if kernel_cached() else
            "compiling the simulator (2.5-4 min of one core, once after installing) ...")
    times = {}
    for name, run in _parts():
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


def cmd_compile(args) -> int:
    def say(line):
        print(line, file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    compile_kernels(say=None if args.quiet else say)
    if not args.quiet:
        print(f"compiled kernels ready ({time.perf_counter() - t0:.1f} s)")
    return EXIT_OK
