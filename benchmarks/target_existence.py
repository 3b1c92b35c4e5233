"""On which sampled plants does a launch problem's target have a stable orbit at all?

For one launch problem (default: the double kiss, problems/launch_double_kiss.toml)
and the default uncertainty set (64 plants, seed 0, as bench_robust.py), continues
the nominal orbit of the target to every plant's parameters
(bellopt.robust.existence.target_orbit_on_plant: along the straight line from the
nominal parameters to the plant's, every parameter at once; Floquet multipliers at the
plant; a simulation started on the continued orbit and one started on the
nominal orbit's state) and prints the verdict per plant. A plant without a
stable target orbit cannot be brought onto the target by any launch.

    python benchmarks/target_existence.py [--problem NAME] [--plants N] [--json OUT.json]
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_optimize import launch_problems  # noqa: E402

from bellopt.continuation import start_orbit  # noqa: E402
from bellopt.robust import UncertaintySet, sample_plants  # noqa: E402
from bellopt.robust.existence import target_orbit_on_plant  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="double_kiss")
    ap.add_argument("--plants", type=int, default=64)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    pb = next(p for p in launch_problems() if p["name"] == args.problem)
    t0 = time.perf_counter()
    start = start_orbit(pb["bell"], lr=pb["lr"], torque=pb["torque"], scheme=pb["target"])
    out = []
    for p in sample_plants(UncertaintySet(), pb["bell"], pb["lr"], n=args.plants,
                           seed=args.seed):
        v = target_orbit_on_plant(p, start=start, bell=pb["bell"], lr=pb["lr"],
                                  torque=pb["torque"])
        out.append(v.to_dict())
        if v.status != "stable":
            print(f"{p.label}: {v.status}: {v.message}; from the nominal orbit's state the "
                  f"plant settles in {v.from_nominal_state}")
    n = sum(v["status"] == "stable" for v in out)
    print(f"{args.problem}: stable {pb['target']} orbit on {n} of {len(out)} plants "
          f"({time.perf_counter() - t0:.0f} s, machine shared)")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
