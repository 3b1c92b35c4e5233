"""Make the example recordings of the catalogue's 800 kg bell.

The bell file ``problems/bells/bell_800kg.toml`` is what its founder's and
bell-hanger's data give. The bell in the tower differs from it, as real bells
do: its inertia is 8 % larger than the standard profile says, its bearings
damp 40 % more and the clapper's joint 20 % less than assumed, its strikes
are harder (restitution 0.08, not 0.05), and its motor delivers 0.92 of the
torque it is commanded. This script records that bell through an angle encoder
on the axle (0.1 deg counts at 100 Hz, zeroed at rest to 0.03 deg) and a
microphone (strike times to 7 ms):

- ``swing_down_800kg.csv``: motor off, the bell released from rest at 40 deg,
  60 s;
- ``drive_800kg.csv``: a constant-drive start from rest, commanded 80 N m, 90 s.

``bellopt identify`` on them, with the bell file as the prior, should find the
tower's bell (the identification guide shows it doing so)::

    python examples/data/make_recordings.py [OUT_DIR]
"""
from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

from bellopt.identify import ENCODER, synthetic_recording
from bellopt.params import load_bell

HERE = Path(__file__).resolve().parent
PRIOR = HERE.parents[1] / "problems" / "bells" / "bell_800kg.toml"
#: The tower's bell, as factors on the bell file's values (restitution: the value).
TRUTH = dict(B_b=1.08, D_b=1.4, D_c=0.8)
TRUE_K = 0.08
TRUE_GAIN = 0.92
COMMANDED = 80.0  # N m
SENSOR = dataclasses.replace(ENCODER, zero=0.03)


def tower_bell():
    """The bell really in the tower."""
    prior = load_bell(PRIOR)
    return prior.replace(**{p: getattr(prior, p) * f for p, f in TRUTH.items()}, k=TRUE_K,
                         name="Parish bell (800 kg), as in the tower")


def main(out: Path = HERE) -> None:
    bell = tower_bell()
    synthetic_recording(bell, duration=60.0, sensor=SENSOR, start_deg=40.0,
                        seed=800).to_csv(out / "swing_down_800kg.csv")
    synthetic_recording(bell, duration=90.0, sensor=SENSOR, torque=TRUE_GAIN * COMMANDED,
                        seed=801).to_csv(out / "drive_800kg.csv")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
