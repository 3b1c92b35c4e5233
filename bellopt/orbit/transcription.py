"""Transcriptions: how a phase's motion becomes NLP variables and constraints.

The launch problem (:mod:`bellopt.optimize.nlp`) is stated phase by phase:
a start state, a duration, a motor amplitude, the phase's dynamics. A
transcription turns one phase into decision variables (the states at its
shooting nodes) and continuity constraints; the problem never sees how.
Swap the object (more nodes, another integrator) without touching the
problem definition.

:class:`MultipleShooting` is the one provided: the phase is cut into
``K = ceil(duration_guess / node_dt)`` equal intervals, each integrated by a
fixed-step explicit Runge-Kutta scheme with ``substeps`` steps, the interval
length being ``duration / K`` (the duration is a decision variable).
"""
from __future__ import annotations

import functools
import math
import shutil
from dataclasses import dataclass

import casadi as ca

from ..params import PARAM_ORDER
from ..sim.model import build_model

__all__ = ["MultipleShooting", "Transcription"]

# Butcher tableaus of the offered fixed-step schemes.
_TABLEAUS = {
    "rk4": ((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)),
    "euler": ((),),
}
_WEIGHTS = {"rk4": (1 / 6, 1 / 3, 1 / 3, 1 / 6), "euler": (1.0,)}


class Transcription:
    """Interface: what the problem needs from a transcription."""

    def n_intervals(self, duration_guess: float) -> int:  # pragma: no cover - interface
        """Number of intervals for a phase.

        Parameters
        ----------
        duration_guess : float
            The phase's (guessed) duration, s.

        Returns
        -------
        int
        """
        raise NotImplementedError

    def interval_function(self, mode: str) -> ca.Function:  # pragma: no cover - interface
        """The CasADi function of one interval.

        Parameters
        ----------
        mode : {"free", "stuck"}
            Free flight or clapper resting on the bell.

        Returns
        -------
        casadi.Function
        """
        raise NotImplementedError

    def describe(self) -> dict:  # pragma: no cover - interface
        """JSON-ready settings of the transcription."""
        raise NotImplementedError


@functools.cache
def _interval_function(mode: str, method: str, substeps: int, jit: bool) -> ca.Function:
    """``(x[4], p[15], u, sigma, h) -> (x_next[4], r_sub[substeps-1])``: ``substeps`` steps
    over length ``h``; ``r_sub`` is ``phi2 - phi1`` after each inner step (so the
    impact guards can be kept between the nodes too)."""
    m = build_model()
    x = ca.SX.sym("x", 4)
    p = ca.SX.sym("p", len(PARAM_ORDER))
    u = ca.SX.sym("u")
    sigma = ca.SX.sym("sigma")
    h = ca.SX.sym("h")

    def f(z):
        return m.free_rhs(z, p, u) if mode == "free" else m.stuck_rhs(z, p, u, sigma)[0]

    A, b = _TABLEAUS[method], _WEIGHTS[method]
    dt = h / substeps
    z = x
    r_sub = []
    for i in range(substeps):
        if i:
            r_sub.append(z[1] - z[0])
        ks = []
        for row in A:
            zi = z
            for a, kk in zip(row, ks):
                if a:
                    zi = zi + dt * a * kk
            ks.append(f(zi))
        z = z + dt * sum(bi * ki for bi, ki in zip(b, ks))
    opts = {}
    if jit and shutil.which("gcc"):
        opts = {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O1"], "verbose": False}}
    return ca.Function(f"interval_{mode}_{method}_{substeps}", [x, p, u, sigma, h],
                       [z, ca.vertcat(*r_sub) if r_sub else ca.SX(0, 1)],
                       ["x", "p", "u", "sigma", "h"], ["x_next", "r_sub"], opts)


@dataclass(frozen=True)
class MultipleShooting(Transcription):
    """Multiple shooting with a fixed-step Runge-Kutta integrator per interval.

    Attributes
    ----------
    node_dt : float
        Target length of a shooting interval, s: a phase whose guessed duration
        is ``d`` gets ``ceil(d / node_dt)`` intervals (at least ``min_intervals``).
    substeps : int
        Integrator steps per interval.
    method : str
        ``"rk4"`` (classical 4th order) or ``"euler"`` (tests only).
    min_intervals : int
        Fewest intervals per phase.
    jit : bool
        Compile the interval function with the C compiler (falls back to the
        interpreter when no compiler is found). Off by default: the NLPs here
        are small, and a jit-compiled function costs seconds to build.
    """

    node_dt: float = 0.25
    substeps: int = 6
    method: str = "rk4"
    min_intervals: int = 1
    jit: bool = False

    def __post_init__(self):
        if not (self.node_dt > 0 and math.isfinite(self.node_dt)):
            raise ValueError(f"node_dt must be a positive number of seconds, got {self.node_dt!r}")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"substeps must be a positive integer, got {self.substeps!r}")
        if self.method not in _TABLEAUS:
            raise ValueError(f"method must be one of {sorted(_TABLEAUS)}, got {self.method!r}")

    def n_intervals(self, duration_guess: float) -> int:
        """Number of shooting intervals for a phase.

        Parameters
        ----------
        duration_guess : float
            The phase's (guessed) duration, s.

        Returns
        -------
        int
        """
        return max(int(self.min_intervals), int(math.ceil(duration_guess / self.node_dt - 1e-9)))

    def interval_function(self, mode: str) -> ca.Function:
        """The CasADi function of one shooting interval.

        Parameters
        ----------
        mode : {"free", "stuck"}
            Free flight or clapper resting on the bell.

        Returns
        -------
        casadi.Function
            ``(x[4], p[15], u, sigma, h) -> (x_next[4], r_sub)``; ``r_sub`` is the
            relative angle after each inner step, rad.
        """
        try:
            return _interval_function(mode, self.method, int(self.substeps), bool(self.jit))
        except Exception:  # noqa: BLE001 - jit may fail (no compiler, headers): interpret
            if not self.jit:
                raise
            return _interval_function(mode, self.method, int(self.substeps), False)

    def describe(self) -> dict:
        """JSON-ready settings (``settings.transcription`` of ``report.json``)."""
        return {"kind": "multiple_shooting", "node_dt": self.node_dt, "substeps": int(self.substeps),
                "method": self.method, "min_intervals": int(self.min_intervals), "jit": self.jit}
