"""What a continuation returns: the branch points, the special points, options."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "SPECIAL_KINDS",
    "STABILITY_KINDS",
    "BranchPoint",
    "ContinuationOptions",
    "ContinuationResult",
    "SpecialPoint",
]

#: Kinds of special point where the orbit's stability changes.
STABILITY_KINDS = ("fold", "branch_point", "period_doubling", "torus")
#: Every kind of special point (``end``: the target value was reached; ``stop``: why it stopped).
SPECIAL_KINDS = STABILITY_KINDS + ("grazing", "sequence_change", "end", "stop")


@dataclass(frozen=True)
class ContinuationOptions:
    """Numerical options of :func:`~bellopt.continuation.continue_orbit`.

    Attributes
    ----------
    step : float or None
        Largest step along the branch, in parameter units (N m for the torque,
        m for ``l_r``, the field's unit for a bell field); a step is measured in
        the parameter when the branch is not turning. Default: 1/50 of the range.
    min_step_fraction : float
        A step that fails is halved; below ``step * min_step_fraction`` the
        continuation stops (reason in the result).
    max_points : int
        Most branch points (the loop always ends).
    tol : float
        Max-norm of the orbit equations' residual at a converged point.
    max_newton : int
        Newton iterations per corrector.
    locate_tol : float or None
        Parameter accuracy of located special points; default ``step * 1e-3``.
    pseudo_arclength : bool
        Pseudo-arclength continuation (passes folds); False: natural parameter
        (fixed parameter per point, stops at a fold).
    max_sequence_changes : int
        Most phase-sequence changes followed on one branch.
    """

    step: float | None = None
    min_step_fraction: float = 1.0 / 256
    max_points: int = 2000
    tol: float = 1e-10
    max_newton: int = 10
    locate_tol: float | None = None
    pseudo_arclength: bool = True
    max_sequence_changes: int = 10

    def __post_init__(self):
        if self.step is not None and not (math.isfinite(self.step) and self.step > 0):
            raise ValueError(f"step must be a positive number, got {self.step!r}")
        if not 0 < self.min_step_fraction <= 1:
            raise ValueError(f"min_step_fraction must lie in (0, 1], got {self.min_step_fraction!r}")
        if int(self.max_points) < 2:
            raise ValueError(f"max_points must be >= 2, got {self.max_points!r}")
        if self.locate_tol is not None and not self.locate_tol > 0:
            raise ValueError(f"locate_tol must be > 0, got {self.locate_tol!r}")


@dataclass(frozen=True)
class BranchPoint:
    """One orbit on the branch.

    Attributes
    ----------
    value : float
        The continuation parameter.
    period : float
        s.
    bell_amplitude, clapper_amplitude : float
        Largest ``|phi1|``, ``|phi2|`` on the orbit, rad.
    multipliers : tuple of complex
        Floquet multipliers, by decreasing modulus.
    stable : bool
        All multipliers of modulus below 1.
    signature : str
        Phase sequence (see :func:`~bellopt.continuation.system.signature`).
    scheme : str
        Ringing scheme of the orbit's impacts.
    residual : float
        Max-norm of the orbit equations at the point.
    segment : int
        Index of the phase sequence (0, then +1 at each followed sequence change).
    z : ndarray
        The solution vector (states, durations) in its segment's system.
    """

    value: float
    period: float
    bell_amplitude: float
    clapper_amplitude: float
    multipliers: tuple
    stable: bool
    signature: str
    scheme: str
    residual: float
    segment: int = 0
    z: np.ndarray = field(default=None, repr=False, compare=False)

    @property
    def max_modulus(self) -> float:
        """Largest multiplier modulus."""
        return float(max(abs(m) for m in self.multipliers))

    def to_dict(self) -> dict:
        """Plain-type summary (no solution vector)."""
        return {"value": self.value, "period": self.period, "bell_amplitude": self.bell_amplitude,
                "clapper_amplitude": self.clapper_amplitude,
                "multipliers": [[float(m.real), float(m.imag)] for m in self.multipliers],
                "max_modulus": self.max_modulus, "stable": bool(self.stable),
                "signature": self.signature, "scheme": self.scheme, "residual": self.residual,
                "segment": self.segment}


@dataclass(frozen=True)
class SpecialPoint:
    """A located special point (or why the continuation ended).

    Attributes
    ----------
    kind : str
        One of :data:`SPECIAL_KINDS`.
    value : float
        Parameter value where it is located.
    index : int
        Index of the branch point at it (special points are also branch points).
    detail : dict
        Kind-specific facts: the critical multiplier(s), which test, the stable
        side, the sequences before and after, the reason for a stop, a
        simulation check.
    """

    kind: str
    value: float
    index: int
    detail: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """``{"kind", "value", "index", **detail}`` (plain types)."""
        return {"kind": self.kind, "value": self.value, "index": self.index, **self.detail}


@dataclass(frozen=True)
class ContinuationResult:
    """What :func:`~bellopt.continuation.continue_orbit` returns.

    Attributes
    ----------
    status : str
        ``"ok"`` (reached the target value), ``"stopped"`` (ended before it;
        the reason is the last special point, kind ``stop``).
    message : str
    param : str
        Continuation parameter (``torque``, ``lr`` or a bell field).
    start, target : float
        Parameter at the start and the requested end.
    scheme : str
        Scheme of the starting orbit.
    start_info : str
        How the starting orbit was found.
    points : tuple of BranchPoint
    special : tuple of SpecialPoint
    systems : tuple
        The phase-sequence system of each segment (to rebuild an orbit).
    base : dict
        ``bell``, ``lr``, ``torque``: the fixed parameters (the continued one at its start value).
    wall_time : float
        s.
    """

    status: str
    message: str
    param: str
    start: float
    target: float
    scheme: str
    start_info: str
    points: tuple
    special: tuple
    systems: tuple = field(repr=False, default=())
    base: dict = field(repr=False, default_factory=dict)
    wall_time: float = math.nan

    def to_dict(self) -> dict:
        """Summary with every branch point and special point (plain types)."""
        return {"status": self.status, "message": self.message, "param": self.param,
                "start": self.start, "target": self.target, "scheme": self.scheme,
                "start_info": self.start_info, "n_points": len(self.points),
                "points": [p.to_dict() for p in self.points],
                "special": [s.to_dict() for s in self.special], "wall_time": self.wall_time}

    def to_pandas(self):
        """One row per branch point: ``param`` (the value), ``period``, ``bell_amplitude``,
        ``clapper_amplitude``, ``max_modulus``, ``stable``, ``signature``, ``scheme``,
        ``segment``, ``residual``."""
        import pandas as pd

        return pd.DataFrame({
            self.param: [p.value for p in self.points],
            "period": [p.period for p in self.points],
            "bell_amplitude": [p.bell_amplitude for p in self.points],
            "clapper_amplitude": [p.clapper_amplitude for p in self.points],
            "max_modulus": [p.max_modulus for p in self.points],
            "stable": [p.stable for p in self.points],
            "signature": [p.signature for p in self.points],
            "scheme": [p.scheme for p in self.points],
            "segment": [p.segment for p in self.points],
            "residual": [p.residual for p in self.points],
        })

    def boundaries(self) -> list:
        """The special points where the orbit's stability changes or it stops existing as
        this scheme (stability kinds, and grazing/sequence changes not followed)."""
        return [s for s in self.special if s.kind in STABILITY_KINDS
                or (s.kind in ("grazing", "sequence_change") and not s.detail.get("continued"))]
