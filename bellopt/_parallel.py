"""The local process pool shared by the chunked diagram runner and the robustness replays.

Imports only :mod:`bellopt._interrupt` (workers ignore SIGINT: the parent decides when
they stop). Callers pass their own ``warm_up`` (load the compiled
kernel before forking, so the workers inherit it).
"""
from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

from ._interrupt import Interrupted, deferred, stop_pool, worker_init

__all__ = ["local_executor"]


def local_executor(workers: int, warm_up=None) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes, forked where the platform can (else spawned).

    Parameters
    ----------
    workers : int
        Number of worker processes.
    warm_up : callable, optional
        Called once before forking (not before spawning: spawned workers inherit nothing).

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor
    """
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    if warm_up is not None and ctx.get_start_method() == "fork":
        warm_up()
    ex = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=worker_init)
    # A signal that comes while the workers are forked is raised inside the at-fork hooks
    # (logging's lock release), which swallow it and let the run go on as if nothing came:
    # fork them all now (a fork pool starts every worker at its first submit), with the
    # signal held until they are.
    try:
        with deferred():
            ex.submit(int)
    except Interrupted:
        stop_pool(ex)
        raise
    return ex
