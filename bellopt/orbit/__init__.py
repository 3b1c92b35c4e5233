"""Periodic orbits of the driven bell: the layer every orbit user builds on.

* :mod:`.phases` -- a motion as a sequence of smooth phases between events, with each
  phase's vector field, guard and reset (the CasADi model's);
* :mod:`.transcription` -- the shooting transcription (:class:`MultipleShooting`);
* :mod:`.periodic` -- :class:`PeriodicOrbit` (Newton on the Poincaré map, monodromy with
  saltation matrices, Floquet multipliers) and :class:`OrbitNotFound`, the one error for
  "no usable orbit";
* :mod:`.poincare` -- :class:`TargetOrbit`: an orbit at its zone exits by Newton's method
  on the event-driven simulator's Poincaré map (finite differences), with its slowest
  multiplier's left eigenvector: fast enough for the closed-loop controller to re-find
  its landing target while the bell swings.

The finder that falls back on continuation, :func:`bellopt.continuation.find_orbit`,
sits above this layer.
"""
from .periodic import (
    OrbitNotFound,
    PeriodicOrbit,
    flow_jacobian,
    monodromy,
    orbit_from_run,
    period_phases,
    saltation,
)
from .phases import Phase, orbit_scheme, phases_from_events
from .transcription import MultipleShooting, Transcription

__all__ = ["OrbitNotFound", "PeriodicOrbit", "flow_jacobian", "monodromy", "orbit_from_run",
           "period_phases", "saltation", "Phase", "phases_from_events", "MultipleShooting",
           "Transcription", "orbit_scheme"]
