"""
Optimised and quadratic launches on a bell of your own
======================================================

Define a bell (here the reference bell scaled to 0.6 of its size, the same
numbers as ``problems/bells/small_bell.toml``), find the time-optimal launch
onto its falling clapper with :func:`bellopt.optimize.optimize_launch`, and
compare it with the quadratic reference launch and the constant drive by
simulating each from rest.
"""
import math
import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import bellopt
from bellopt.optimize import optimize_launch

out = Path(os.environ.get("BELLOPT_EXAMPLES_OUT") or tempfile.mkdtemp()) / "compare_launches"
out.mkdir(parents=True, exist_ok=True)

# %%
# A bell of your own: any field of :class:`bellopt.params.Bell` (SI units);
# the rest keep the reference bell's values.
bell = bellopt.Bell(name="Small bell (0.6 scale)", M=568.7, m=12.40, B_b=106.9, B_c=3.511,
                    L=0.1416, l=0.4434, l_c=-0.06, alpha=0.5349, D_c=0.353, D_b=2.075)
lr, torque = 0.06, 20.0          # yoke offset (m) and motor torque (N m)

# %%
# The optimised launch: the shortest amplitude schedule from rest onto the
# periodic orbit of ``falling_2``, replayed by the simulator to validate it.
# (``robustness=False`` skips the +-5 % replays to keep the example short.)
launch = optimize_launch(bell, lr=lr, torque=torque, target="falling_2", robustness=False,
                         time_limit=40.0)
print(launch.status, "-", launch.message)
if launch.ok:
    # t_start, t_end, amplitude (s, s, N m): a launch file for the command line, e.g.
    # bellopt classify --bell small_bell.toml --lr 0.06 --torque 20 --launch FILE --at 2400
    launch.schedule.to_csv(out / "optimised_schedule.csv")
    bellopt.save_bell(bell, out / "small_bell.toml")

# %%
# Simulate the three launches from rest for 40 minutes and measure each one's
# transient time (the time after which the motion stays on its attractor).
launches = {"constant": bellopt.Constant(), "quadratic": bellopt.QuadraticLaunch()}
if launch.ok:
    launches["optimised"] = launch.schedule

rows = {}
for name, schedule in launches.items():
    run = bellopt.simulate(bell, lr=lr, torque=torque, t_end=2400.0, launch=schedule)
    c = bellopt.classify(run, judge="settled")
    rows[name] = (run, c)
    print(f"{name:10s} scheme {c.scheme:10s} transient {c.transient_time:7.1f} s  "
          f"peak amplitude {schedule.peak(torque, lr):6.1f} N m")

# %%
# For a bell this small the quadratic launch is practically the constant
# drive: its boost ``T |l_r| / D1`` is 0.006 here, because ``D1`` and ``D2``
# were chosen for the reference bell. The optimised launch pushes harder
# (up to ``A_max = 2 T``) in the right passes and gets there about three
# times sooner.
#
# The amplitude schedules and the bell's swing (its amplitude at each turning
# point) over the first two minutes; dashed lines mark the transient times.
fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
t = np.linspace(0.0, 120.0, 2401)
for name, (run, c) in rows.items():
    style = "--" if name == "quadratic" else "-"  # it lies on the constant drive here
    (line,) = ax1.plot(t, launches[name].amplitude(t, torque, lr), style, label=name)
    turns = run.events.select("bell_turn", "motor_reverse").window(0.0, 120.0)
    ax2.plot(turns.t, np.abs(turns.x_before[:, 0]), "." if name != "quadratic" else "x", ms=3,
             color=line.get_color(), label=name)
    if math.isfinite(c.transient_time) and c.transient_time < 120:
        for ax in (ax1, ax2):
            ax.axvline(c.transient_time, color=line.get_color(), ls="--", lw=0.8)
ax1.set_ylabel("amplitude A (N m)")
ax1.legend()
ax2.set_ylabel("|phi1| at turns (rad)")
ax2.legend()
ax2.set_xlabel("time (s)")
ax1.set_title(f"{bell.name}: l_r = {lr} m, T = {torque} N m")
fig.tight_layout()
fig.savefig(out / "launches.png")
