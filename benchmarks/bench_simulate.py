"""Speed of the compiled simulator against a plain scipy solve_ivp implementation.

Both run in this process, on the reference bell from rest, at the same
tolerances (DOP853, rtol 1e-10, atol 1e-12). Prints the times, the speed-up
over scipy, the cost per DOP853 step against a bare step (``bare_step.py``:
the same step without events, guards or logging) timed in the same run, and
how well the two agree on the impact times over the run.

    python benchmarks/bench_simulate.py [--scipy-duration S]

The scipy run of the full 38 minutes takes several seconds; by default it is
run once, the compiled one is timed as the best of 20.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from bare_step import bare_step_seconds  # noqa: E402
from independent_scipy import simulate_scipy  # noqa: E402

import bellopt  # noqa: E402


def best_of(n, fn):
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=2280.0, help="model time, s (38 min)")
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args(argv)
    T = args.duration

    bellopt.simulate(t_end=1.0)  # compile (or load the cache) outside the timing
    full = bellopt.SimulationOptions()
    lean = bellopt.SimulationOptions(record_turns=False, record_zero_passages=False)
    t_lean, r_lean = best_of(args.repeat, lambda: bellopt.simulate(t_end=T, options=lean))
    t_full, r_full = best_of(args.repeat, lambda: bellopt.simulate(t_end=T, options=full))
    t0 = time.perf_counter()
    ref = simulate_scipy(T, rtol=1e-10, atol=1e-12)
    t_scipy = time.perf_counter() - t0
    t_bare = bare_step_seconds()

    n_imp = len(r_lean.impacts)
    print(f"reference bell, {T:g} s of model time from rest, DOP853 rtol 1e-10 atol 1e-12")
    print(f"  bellopt (impacts, zone, motor, sticking events): {t_lean * 1e3:8.1f} ms  "
          f"({len(r_lean.events)} events, {r_lean.stats['n_steps']} steps, {n_imp} impacts)")
    print(f"  bellopt (+ turning points and phi2=0 passages): {t_full * 1e3:8.1f} ms  "
          f"({len(r_full.events)} events)")
    print(f"  scipy solve_ivp, event restarts:                 {t_scipy * 1e3:8.1f} ms  "
          f"({ref['n_segments']} segments, {len(ref['impacts'])} impacts)")
    print(f"  speed-up: {t_scipy / t_lean:6.0f}x (lean), {t_scipy / t_full:6.0f}x (full recording)")
    print(f"  bare DOP853 step (no events, guards, logging): {t_bare * 1e9:6.0f} ns")
    for name, t_run, r in (("lean", t_lean, r_lean), ("full", t_full, r_full)):
        tries = r.stats["n_steps"] + r.stats["n_rejected"]
        per = t_run / tries
        print(f"  per step ({name}): {per * 1e9:6.0f} ns = {per / t_bare:4.2f} bare steps "
              f"({r.stats['n_steps']} accepted + {r.stats['n_rejected']} rejected)")
    ti = np.array([d["t"] for d in ref["impacts"]])
    n = min(len(ti), n_imp)
    if n:
        print(f"  impact times, max |bellopt - scipy| over the run: "
              f"{np.max(np.abs(ti[:n] - r_lean.impacts.t[:n])):.2e} s "
              f"(impact counts {n_imp} vs {len(ti)})")


if __name__ == "__main__":
    main()
