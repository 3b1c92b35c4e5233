"""The slowest Floquet multiplier of each launch problem's target orbit over l_r and T.

For each problems/launch_*.toml the target orbit at the problem's (l_r, T) is
continued (bellopt.continuation.continue_orbit, pseudo-arclength, phase-sequence
changes followed) in l_r by +-DLR m and in T from 0.8 T to 1.4 T; the largest
multiplier modulus along each branch is what a plant left off its own orbit by an
open-loop launch decays at, per period. Writes OUT.json (the curves) and OUT.png.

    python benchmarks/multiplier_study.py [--problem NAME] [--out results/robust/multipliers]
                                          [--replot]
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

from bellopt.continuation import continue_orbit  # noqa: E402
from bellopt.continuation.api import start_orbit  # noqa: E402

DLR = 0.3


def _branch(pb, start, param, to):
    try:
        res = continue_orbit(pb["bell"], lr=pb["lr"], torque=pb["torque"], to=to, param=param,
                             start=start)
    except Exception as exc:  # noqa: BLE001 - a branch that cannot start is reported
        return {"param": param, "to": to, "status": f"error: {exc}", "value": [], "max_modulus": []}
    return {"param": param, "to": to, "status": res.status, "message": res.message,
            "value": [p.value for p in res.points],
            "max_modulus": [p.max_modulus for p in res.points],
            "scheme": [p.scheme for p in res.points]}


def plot(out: dict, path: Path) -> None:
    """The slowest multiplier along each branch, over l_r (left) and T (right); the
    problem's own design is the dot. Unstable stretches (modulus above 1, past a fold or
    a grazing) leave the frame: the axis stops at 1.05."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2, sharey=True)
    for i, (name, d) in enumerate(out.items()):
        for b in d["branches"]:
            ax, x0 = (ax1, d["lr"]) if b["param"] == "lr" else (ax2, d["torque"])
            x = [v - x0 for v in b["value"]] if b["param"] == "lr" else \
                [v / x0 for v in b["value"]]
            ax.plot(x, b["max_modulus"], color=f"C{i}",
                    label=f"{name} ({d['target']})" if b["to"] < x0 else None)
            if b["max_modulus"]:
                ax.plot([x[0]], [b["max_modulus"][0]], "o", color=f"C{i}", ms=4)
    ax1.set_xlabel("l_r - l_r of the problem, m")
    ax2.set_xlabel("T / T of the problem")
    ax1.set_ylabel("slowest Floquet multiplier modulus (per period)")
    ax1.set_ylim(0.3, 1.05)
    ax1.legend(fontsize=8, loc="lower left")
    for ax in (ax1, ax2):
        ax.axhline(1.0, color="0.4", lw=0.8, ls="--")
        ax.grid(alpha=0.3)
    fig.suptitle("How fast a plant left off its orbit returns: slowest multiplier of each "
                 "launch problem's target orbit", fontsize=10)
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default=None)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "robust" / "multipliers")
    ap.add_argument("--replot", action="store_true", help="redraw OUT.png from OUT.json")
    args = ap.parse_args(argv)
    if args.replot:
        plot(json.loads(args.out.with_suffix(".json").read_text()), args.out.with_suffix(".png"))
        return 0
    out = {}
    for pb in launch_problems():
        if args.problem and pb["name"] != args.problem:
            continue
        t0 = time.perf_counter()
        start = start_orbit(pb["bell"], lr=pb["lr"], torque=pb["torque"], scheme=pb["target"])
        lr_hi = min(pb["lr"] + DLR, 0.9 * pb["bell"].L)
        branches = [_branch(pb, start, "lr", pb["lr"] - DLR), _branch(pb, start, "lr", lr_hi),
                    _branch(pb, start, "torque", 0.8 * pb["torque"]),
                    _branch(pb, start, "torque", 1.4 * pb["torque"])]
        out[pb["name"]] = {"lr": pb["lr"], "torque": pb["torque"], "target": pb["target"],
                           "branches": branches, "wall_time": time.perf_counter() - t0}
        for b in branches:
            m = b["max_modulus"]
            rng = f"{min(m):.3f}-{max(m):.3f}" if m else "-"
            print(f"{pb['name']}: {b['param']} -> {b['to']:g}: {b['status']}, "
                  f"{len(m)} points, slowest multiplier {rng}", flush=True)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.with_suffix(".json").write_text(json.dumps(out, indent=1) + "\n")
    plot(out, args.out.with_suffix(".png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
