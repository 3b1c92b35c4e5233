"""Running the cells of a diagram: chunks, worker processes or Dask, resume.

The cells are cut into chunks (chunk ``k`` of ``K`` holds cells ``k, k + K,
k + 2K, ...``, so every chunk samples the whole grid and costs about the
same). Chunks run in worker processes (local) or on a Dask cluster; each
finished chunk is written to ``out_dir/chunks/chunk-NNNNN.json`` at once
(written to a temporary name, then renamed, so a killed run leaves no half
chunk). ``out_dir/run.json`` describes the run; a second run with the same
description resumes: chunks already on disk are not recomputed. Both a fresh
and a resumed run assemble the final table from the chunk files' decoded
JSON (Python's JSON keeps floats exactly), so the two give identical tables.
"""
from __future__ import annotations

import json
import math
import os
import sys
import time
from concurrent.futures import FIRST_COMPLETED, wait
from dataclasses import dataclass
from pathlib import Path

from .. import _interrupt
from .._io import write_atomic
from .._parallel import local_executor
from ..classify import classify
from ..params import ParameterError
from ..sim.simulator import simulate
from ._cell import _maybe_periodic

__all__ = ["run_cells", "default_chunk_size"]

MANIFEST = "run.json"
#: How long to wait for a Dask scheduler given by address.
CONNECT_TIMEOUT = "10s"


def default_chunk_size(n_cells: int) -> int:
    """About 128 chunks (at most 128 cells each): enough to balance the load over
    the workers (the last chunk to finish keeps one busy alone) and to lose
    little work when a run is killed."""
    return max(1, min(128, math.ceil(n_cells / 128)))


def _chunks(n_cells: int, chunk_size: int) -> list:
    k = math.ceil(n_cells / chunk_size)
    return [list(range(j, n_cells, k)) for j in range(k)]


def _open_out_dir(out_dir: Path, manifest: dict, overwrite: bool) -> Path:
    """Create ``out_dir``/chunks; check a run already there is this run."""
    try:
        (out_dir / "chunks").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(f"cannot create output directory {out_dir} "
                             f"({exc.strerror or exc})") from None
    if not os.access(out_dir, os.W_OK):
        raise ParameterError(f"output directory {out_dir} is not writable")
    path = out_dir / MANIFEST
    if path.exists():
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError):
            old = None
        if old != manifest:
            if not overwrite:
                raise ParameterError(f"{out_dir} holds the chunks of {_other_run(old, manifest, path)}; "
                                     "use another output directory, or overwrite=True "
                                     "(--overwrite) to start afresh")
            for f in (out_dir / "chunks").glob("chunk-*.json"):
                f.unlink()
    write_atomic(path, json.dumps(manifest, indent=1, sort_keys=True))
    for f in (out_dir / "chunks").glob("*.tmp*"):  # left by a killed run
        f.unlink(missing_ok=True)
    return out_dir / "chunks"


def _other_run(old, manifest: dict, path: Path) -> str:
    """What the run already in the folder is, against this one's ``manifest``."""
    if not isinstance(old, dict):  # cut short, or not written by a diagram: its run unknown
        return f"an unknown run ({path.name} is unreadable or not a diagram's manifest)"
    diff = sorted(k for k in set(manifest) | set(old) if old.get(k) != manifest.get(k))
    return f"a different run (it differs in: {', '.join(diff)})"


def _load_done(chunk_dir: Path, n_chunks: int) -> dict:
    done = {}
    for k in range(n_chunks):
        f = chunk_dir / f"chunk-{k:05d}.json"
        if f.exists():
            try:
                done[k] = json.loads(f.read_text())["rows"]
            except (OSError, ValueError, KeyError):
                f.unlink(missing_ok=True)  # unreadable: recompute it
    return done


def _progress(total: int, initial: int, enabled):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm import tqdm

    # "cells: 37%|###   | 2450/6622 [00:31<00:52, 79.0 cells/s]": done, rate, time left
    return tqdm(total=total, initial=initial, unit=" cells", desc="cells", file=sys.stderr,
                smoothing=0.05, dynamic_ncols=True)


def _warm_up():
    """Load the compiled kernel and classifier before forking, so workers inherit them
    (loading them from numba's cache costs each process about 10 ms)."""

    res = simulate(t_end=0.01)
    classify(res)
    _maybe_periodic(res.events, 1e-5, 1)


def _local_executor(workers: int):
    return local_executor(workers, warm_up=_warm_up)


def _submit_local(fn, spec, todo, workers):
    """Start the chunks on local worker processes; ``(iterator of (k, result), stop)``.

    ``stop(finished)`` waits for the workers after a complete run, and
    terminates them at once otherwise (an interrupt must not wait for chunks).
    """
    if workers == 1:
        return ((k, fn(spec, cells)) for k, cells in todo), lambda finished: None
    ex = _local_executor(workers)
    futures = {ex.submit(fn, spec, cells): k for k, cells in todo}

    def results():
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                yield futures[f], f.result()

    def stop(finished):
        if finished:
            ex.shutdown(wait=True)
        else:
            _interrupt.stop_pool(ex)

    return results(), stop


def _submit_dask(fn, spec, todo, client):
    """Start the chunks on a Dask cluster; ``(iterator of (k, result), stop)``."""
    from distributed import as_completed

    futures = client.map(fn, [spec] * len(todo), [cells for _, cells in todo], pure=False)
    index = {f.key: k for f, (k, _) in zip(futures, todo)}

    def results():
        for f in as_completed(futures):
            yield index[f.key], f.result()

    return results(), lambda finished: client.cancel(futures)


@dataclass
class _Chunks:
    """The chunks of a :func:`run_cells` run: the cells of each, the folder their files go
    to (None: in memory), and the rows of those done, found on disk or computed now."""

    n_cells: int
    cells: list  # cells[k]: the cells of chunk k
    folder: Path | None
    done: dict  # {k: rows}
    resumed: int  # cells of the chunks found on disk
    compute: float = 0.0  # s, summed over the chunks computed now

    def todo(self) -> list:
        """``[(k, cells)]`` of the chunks not done."""
        return [(k, cells) for k, cells in enumerate(self.cells) if k not in self.done]

    def record(self, k: int, rows: list, wall: float) -> None:
        """Keep chunk ``k``'s rows as its file holds them (decoded JSON: see the module)."""
        text = json.dumps({"chunk": k, "cells": self.cells[k], "rows": rows})
        if self.folder is not None:
            write_atomic(self.folder / f"chunk-{k:05d}.json", text)
        self.done[k] = json.loads(text)["rows"]
        self.compute += wall

    def rows(self) -> list:
        """One row per cell, in cell order."""
        rows = [None] * self.n_cells
        for k, cells in enumerate(self.cells):
            for i, row in zip(cells, self.done[k]):
                rows[i] = row
        return rows


def run_cells(fn, spec, n_cells: int, *, manifest: dict, out_dir=None, workers=None,
              client=None, scheduler=None, chunk_size=None, progress=None, overwrite=False):
    """Run ``fn(spec, cells) -> (rows, wall)`` over all cells, chunk by chunk.

    Parameters
    ----------
    fn : callable
        Picklable (a module-level function); rows are JSON-ready dicts.
    spec : object
        Passed to every call (picklable).
    n_cells : int
    manifest : dict
        JSON-ready description of the run; a run in ``out_dir`` resumes only
        if its manifest is equal.
    out_dir : path, optional
        Where chunks go (None: keep everything in memory, no resume).
    workers : int, optional
        Local worker processes (default: the number of CPUs; 1 runs in this
        process). Ignored with ``client``/``scheduler``.
    client : dask.distributed.Client, optional
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:port``); a client is opened
        and closed here.
    chunk_size : int, optional
        Cells per chunk (default :func:`default_chunk_size`).
    progress : bool, optional
        tqdm progress bar on stderr (default: if stderr is a terminal).
    overwrite : bool
        Discard the chunks of a different run found in ``out_dir``.

    Returns
    -------
    rows : list of dict
        One per cell, in cell order.
    stats : dict
        ``wall`` (s), ``compute`` (s summed over chunks computed now),
        ``cells_computed``, ``cells_resumed``, ``chunks``.
    """
    start = time.perf_counter()
    chunk_size = _chunk_size(n_cells, chunk_size)
    workers = _workers(workers)
    ch = _plan(n_cells, chunk_size, manifest, out_dir, overwrite)
    own_client = None
    if client is None and scheduler is not None:
        own_client = client = _connect(scheduler)
    try:
        _compute(fn, spec, ch, client, workers, progress)
    finally:
        if own_client is not None:
            own_client.close()
    stats = {"wall": time.perf_counter() - start, "compute": ch.compute,
             "cells_computed": n_cells - ch.resumed, "cells_resumed": ch.resumed,
             "chunks": len(ch.cells)}
    return ch.rows(), stats


def _chunk_size(n_cells: int, chunk_size) -> int:
    chunk_size = default_chunk_size(n_cells) if chunk_size is None else int(chunk_size)
    if chunk_size < 1:
        raise ParameterError(f"chunk_size must be >= 1, got {chunk_size}")
    return chunk_size


def _workers(workers) -> int:
    if workers is not None and (isinstance(workers, bool) or int(workers) != workers
                                or workers < 1):
        raise ParameterError(f"workers must be an integer >= 1, got {workers!r}")
    return int(workers) if workers is not None else (os.cpu_count() or 1)


def _plan(n_cells: int, chunk_size: int, manifest: dict, out_dir, overwrite: bool) -> _Chunks:
    """The chunks, with those a run with the same manifest left in ``out_dir`` done."""
    chunks = _chunks(n_cells, chunk_size)
    manifest = dict(manifest, chunk_size=chunk_size, n_chunks=len(chunks))
    folder, done = None, {}
    if out_dir is not None:
        folder = _open_out_dir(Path(out_dir), manifest, overwrite)
        done = _load_done(folder, len(chunks))
    return _Chunks(n_cells, chunks, folder, done, resumed=sum(len(chunks[k]) for k in done))


def _connect(scheduler: str):
    """A Dask client of the scheduler at ``scheduler``."""
    try:
        from distributed import Client
    except ImportError:
        raise ParameterError("running on a Dask scheduler needs dask.distributed: "
                             "pip install 'bellopt[distributed]'") from None
    try:
        return Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ParameterError(f"cannot connect to the Dask scheduler at {scheduler} "
                             f"({exc})") from None


def _compute(fn, spec, ch: _Chunks, client, workers: int, progress) -> None:
    """Compute the chunks not done, on ``client`` or local workers, recording each at once."""
    todo = ch.todo()
    bar, stop, finished = None, (lambda finished: None), False
    try:
        it, stop = (_submit_dask(fn, spec, todo, client) if client is not None
                    else _submit_local(fn, spec, todo, min(workers, max(1, len(todo)))))
        bar = _progress(ch.n_cells, ch.resumed, progress)  # after the fork: tqdm starts a thread
        for k, (rows, wall) in it:
            ch.record(k, rows, wall)
            if bar is not None:
                bar.update(len(rows))
        finished = True
    finally:
        stop(finished)
        if bar is not None:
            bar.close()
