"""Time to the first answer of a fresh install: ``bellopt compile``, then ``bellopt classify --at 2400``.

Runs the README's quick start in fresh processes with numba's cache pointed at an
empty temporary folder (``NUMBA_CACHE_DIR``; the package's own cache is not touched),
as on a fresh install: ``bellopt compile`` (the install step that compiles the
kernels), then the first command, ``bellopt classify --at 2400``, then that command
again. With ``--cold-classify`` it also times the first command on another empty
cache without the compile step (it compiles what it needs itself). Prints for each
the wall time and the CPU time (user + system) of the process, the answer, and as a
yardstick the plain scipy implementation (``tests/independent_scipy.py``:
``solve_ivp`` DOP853 with event restarts) simulating the same 2400 s in this process.

    python benchmarks/bench_first_run.py [--at S] [--cold-classify] [--no-scipy]

The machine may be shared: CPU time is the figure that depends least on what else runs.
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def timed_run(cmd, env):
    """Run ``cmd``; return (wall s, CPU s of the child, its stdout)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, out.stdout


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--at", type=float, default=2400.0, help="model time, s (the README's 2400)")
    ap.add_argument("--cold-classify", action="store_true",
                    help="also time the first command on an empty cache without the compile step")
    ap.add_argument("--no-scipy", action="store_true", help="skip the scipy yardstick")
    args = ap.parse_args(argv)
    cmd = [sys.executable, "-m", "bellopt", "classify", "--at", f"{args.at:g}"]
    compile_cmd = [sys.executable, "-m", "bellopt", "compile", "--quiet"]

    def fresh_env(cache):
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
        return env

    with tempfile.TemporaryDirectory(prefix="bellopt-cold-cache-") as cache:
        env = fresh_env(cache)
        w_comp, c_comp, _ = timed_run(compile_cmd, env)
        w_first, c_first, out = timed_run(cmd, env)
        w_warm, c_warm, _ = timed_run(cmd, env)
    answer = out.splitlines()[0] if out else "(no output)"
    print(f"bellopt classify --at {args.at:g} (reference bell, from rest)")
    print(f"  answer: {answer}")
    print(f"  bellopt compile, empty cache:        wall {w_comp:7.1f} s   CPU {c_comp:7.1f} s")
    print(f"  first command after it:             wall {w_first:7.1f} s   CPU {c_first:7.1f} s")
    print(f"  the same again:                     wall {w_warm:7.1f} s   CPU {c_warm:7.1f} s")
    c_cold = c_comp + c_first
    if args.cold_classify:
        with tempfile.TemporaryDirectory(prefix="bellopt-cold-cache-") as cache:
            w_cold, c_cold, _ = timed_run(cmd, fresh_env(cache))
        print(f"  first command on an empty cache:    wall {w_cold:7.1f} s   CPU {c_cold:7.1f} s")
    if not args.no_scipy:
        sys.path.insert(0, str(ROOT / "tests"))
        from independent_scipy import simulate_scipy

        t0 = time.perf_counter()
        c0 = time.process_time()
        simulate_scipy(args.at, rtol=1e-10, atol=1e-12)
        w_sp, c_sp = time.perf_counter() - t0, time.process_time() - c0
        print(f"  scipy solve_ivp, the same {args.at:g} s in this process: wall {w_sp:.1f} s, "
              f"CPU {c_sp:.1f} s")
        print(f"  compile + first / scipy = {c_cold / c_sp:.1f}x, cached / scipy = "
              f"{c_warm / c_sp:.2f}x (CPU; the cached run includes Python's start and imports)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
