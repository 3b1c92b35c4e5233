"""
Identify a bell from a recorded swing
=====================================

The bell file ``problems/bells/bell_800kg.toml`` is what the founder's and the
bell-hanger's data give; the bell in the tower differs from it. Fit its
inertia, bearing and clapper damping and restitution to a recorded swing-down
(``examples/data/swing_down_800kg.csv``: an angle encoder and a microphone)
with :func:`bellopt.identify.identify`, draw the fit with
:func:`bellopt.identify.plot.plot_fit`, write the identified bell and its
uncertainty with :func:`bellopt.identify.io.write_identification`, and see
whether the design's ringing scheme still holds for the bell as identified.
"""
import os
import tempfile
from pathlib import Path

import bellopt
from bellopt.identify import identify, read_recording
from bellopt.identify.io import write_identification
from bellopt.identify.plot import plot_fit

out = Path(os.environ.get("BELLOPT_EXAMPLES_OUT") or tempfile.mkdtemp()) / "identify"
out.mkdir(parents=True, exist_ok=True)

# The files sit in the repository; a script elsewhere would give its own paths.
here = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()
prior = bellopt.load_bell(here.parent / "problems" / "bells" / "bell_800kg.toml")
rec = read_recording(here / "data" / "swing_down_800kg.csv")
print(f"{len(rec.t)} angle samples over {rec.t[-1]:.0f} s, {len(rec.strikes)} strikes heard")

# %%
# A swing-down with the motor off determines the inertia over the gravity
# moment (the period), the bearing damping (the decay of the swing) and, from
# the strikes, the clapper's damping and the restitution. The sensor's zero and
# the moment the bell was let go are fitted too.
res = identify(rec, prior=prior, motor_off=True)
print(res.status, "-", res.message)
print(res.to_pandas().to_string(index=False))

# %%
# The recording against the identified model, and the residuals: an angle
# residual at the encoder's own quantisation noise (0.1 deg counts) means
# the model explains the swing.
import matplotlib.pyplot as plt  # noqa: E402

fig = plot_fit(res, fig=plt.figure(figsize=(9, 6), layout="constrained"))
fig.savefig(out / "fit.png", dpi=100)
for what, path in write_identification(res, out).items():
    print(f"{what}: {path.name}")

# %%
# The design made for the bell file, checked on the bell as identified: the
# scheme it settles in at the drive's torque (80 N m commanded; the drive's
# gain is found from a drive start, see the identification guide).
for name, bell in (("bell file", prior), ("identified", res.bell)):
    run = bellopt.simulate(bell, lr=0.0, torque=80.0, t_end=2400.0)
    c = bellopt.classify(run, judge="settled")
    print(f"{name:10s}: {c.scheme}, transient {c.transient_time:.0f} s")
