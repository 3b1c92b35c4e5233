"""Launch optimisation: periodic target orbits, the multiple-shooting NLP, validation.

Entry point: :func:`optimize_launch`. Modules: ``orbit`` (target orbit and
Floquet multipliers), ``phases`` (phase sequences), ``transcription``
(multiple shooting), ``nlp`` (NLP builder, IPOPT), ``launch`` (problem and
outer search), ``schedules`` (energy pumping, push tables), ``validate``
(replay by the simulator), ``compare`` (compare-launch), ``bounds``
(lower bound on the launch time). The benchmark's launch problems are the
files ``problems/launch_*.toml``.

Importing this package does not import matplotlib.
"""
from .launch import LaunchResult, default_amax, optimize_launch
from .orbit import PeriodicOrbit, TargetError, find_orbit
from .results import LaunchBound, LaunchComparison, LaunchSettings, Replay, SolverStats, Validation
from .transcription import MultipleShooting

__all__ = ["optimize_launch", "LaunchResult", "default_amax", "find_orbit", "PeriodicOrbit",
           "TargetError", "MultipleShooting", "LaunchBound", "LaunchComparison",
           "LaunchSettings", "Replay", "SolverStats", "Validation"]
