"""Typed results of the launch optimiser's steps (frozen; ``to_dict()`` for reports).

:class:`Replay` and :class:`Validation` come from :mod:`.validate`,
:class:`LaunchBound` from :mod:`.bounds`, :class:`SolverStats` and
:class:`LaunchSettings` describe a solve in :class:`~bellopt.optimize.LaunchResult`,
and :class:`LaunchComparison` is what :func:`~bellopt.optimize.compare.compare_launches`
returns. Their ``to_dict()`` give the JSON of ``report.json`` and ``comparison.json``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from .._io import json_safe
from ..replay import Replay  # noqa: F401 - re-exported by bellopt.optimize

__all__ = ["Validation", "LaunchBound", "SolverStats", "LaunchSettings",
           "LaunchComparison"]


@dataclass(frozen=True)
class Validation:
    """Verdict of a launch replayed from rest against its target.

    Attributes
    ----------
    passed : bool
        On the target at 2 minutes and settled, with a transient time.
    transient_time : float
        s.
    scheme_2min, scheme_settled : str
    reasons : tuple of str
        Why it failed (empty if it passed).
    robustness : dict
        The launch's evaluation on the sampled plants
        (:func:`~bellopt.optimize.validate.robustness_entry`), empty if not run.
    robust : bool or None
        The robust verdict (None if not evaluated).
    """

    passed: bool
    transient_time: float
    scheme_2min: str
    scheme_settled: str
    reasons: tuple = ()
    robustness: dict = field(default_factory=dict)
    robust: bool | None = None

    def failed(self, reason: str) -> Validation:
        """This verdict, failed for one more ``reason``.

        Parameters
        ----------
        reason : str

        Returns
        -------
        Validation
        """
        return replace(self, passed=False, reasons=self.reasons + (reason,))

    def with_robustness(self, entry: dict) -> Validation:
        """This verdict with the robustness evaluation ``entry`` (and its verdict).

        Parameters
        ----------
        entry : dict
            As :func:`~bellopt.optimize.validate.robustness_entry` returns.

        Returns
        -------
        Validation
        """
        return replace(self, robustness=entry, robust=entry.get("robust"))

    def to_dict(self) -> dict:
        """JSON-ready dict (``report.json``'s ``validation``)."""
        return {"passed": self.passed, "transient_time": self.transient_time,
                "scheme_2min": self.scheme_2min, "scheme_settled": self.scheme_settled,
                "reasons": list(self.reasons), "robustness": self.robustness,
                "robust": self.robust}


@dataclass(frozen=True)
class LaunchBound:
    """Lower bound on the launch time from rest to the target orbit.

    Attributes
    ----------
    time : float
        ``passes * half_period``, s.
    passes : int
        Motor passes the energy needs at least.
    half_period : float
        Shortest time between passes, s.
    energy_needed, energy_per_pass : float
        J.
    ratio : float
        A launch's transient time over :attr:`time` (NaN until set).
    """

    time: float
    passes: int
    half_period: float
    energy_needed: float
    energy_per_pass: float
    ratio: float = math.nan

    def with_ratio(self, transient_time: float) -> LaunchBound:
        """This bound with ``ratio = transient_time / time``.

        Parameters
        ----------
        transient_time : float
            s.

        Returns
        -------
        LaunchBound
        """
        return replace(self, ratio=transient_time / self.time if self.time > 0 else math.nan)

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {"time": self.time, "passes": self.passes, "half_period": self.half_period,
                "energy_needed": self.energy_needed, "energy_per_pass": self.energy_per_pass,
                "ratio": self.ratio}


@dataclass(frozen=True)
class SolverStats:
    """IPOPT's statistics of the accepted solve, and every solve tried.

    Attributes
    ----------
    status : str
        IPOPT's return status (``"not_run"`` if no solve was accepted).
    iterations, n_variables, n_constraints : int
    wall_time : float
        s.
    g_violation : float
        Largest constraint violation.
    attempts : tuple of dict
        One entry per solve tried (passes, guess, status, ...).
    extra : dict
        Further solves of a composite launch (e.g. the robust schedule's scenarios).
    """

    status: str = "not_run"
    iterations: int = 0
    wall_time: float = math.nan
    n_variables: int = 0
    n_constraints: int = 0
    g_violation: float = math.nan
    attempts: tuple = ()
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-ready dict (``report.json``'s ``solver``)."""
        d = {"attempts": list(self.attempts)}
        if self.status != "not_run":
            d.update(status=self.status, iterations=self.iterations, wall_time=self.wall_time,
                     n_variables=self.n_variables, n_constraints=self.n_constraints,
                     g_violation=self.g_violation)
        d.update(self.extra)
        return d


@dataclass(frozen=True)
class LaunchSettings:
    """The options a launch was computed with.

    Attributes
    ----------
    amax, amin : float
        Amplitude bounds per push, N m.
    braking : bool
    free_lr : tuple of float or None
        ``(lo, hi)`` m when ``l_r`` was a design variable.
    transcription : dict
        :meth:`~bellopt.orbit.transcription.Transcription.describe`.
    time_limit : float
        s.
    extra : dict
        Further settings of a composite launch (e.g. ``robust``).
    max_horizontal : float or None
        Cap on the launch's peak ``|H|``, N (None: no cap); ``to_dict`` gives it in kN
        as ``max_horizontal_kN``.
    """

    amax: float
    amin: float
    braking: bool = False
    free_lr: tuple | None = None
    transcription: dict = field(default_factory=dict)
    time_limit: float = math.nan
    extra: dict = field(default_factory=dict)
    max_horizontal: float | None = None

    def to_dict(self) -> dict:
        """JSON-ready dict (``report.json``'s ``settings``)."""
        cap = None if self.max_horizontal is None else self.max_horizontal / 1e3
        return {"amax": self.amax, "amin": self.amin, "braking": self.braking,
                "free_lr": self.free_lr, "transcription": self.transcription,
                "time_limit": self.time_limit, "max_horizontal_kN": cap, **self.extra}


@dataclass(frozen=True)
class LaunchComparison:
    """The launches of one design compared (:func:`~bellopt.optimize.compare.compare_launches`).

    Attributes
    ----------
    lr, torque : float
        m, N m.
    target : str
    amax : float
        N m.
    rows : tuple of dict
        One per launch: ``launch``, ``transient_time`` (s), ``scheme_2min``,
        ``scheme_settled``, ``reaches_target``, ``peak_torque`` (N m),
        ``motor_energy`` (J), the robustness columns, ``schedule`` and the bell's
        turning points ``turn_t``, ``turn_amplitude`` (for the figure).
    optimisation : LaunchResult
        The optimised launch.
    ratios : dict
        ``optimised_over_quadratic``, ``optimised_over_energy_pumping``,
        ``optimised_over_bound``.
    bound : LaunchBound or None
    robustness : RobustnessResult or None
        Every launch on the sampled plants.
    """

    lr: float
    torque: float
    target: str
    amax: float
    rows: tuple
    optimisation: object
    ratios: dict
    bound: LaunchBound | None = None
    robustness: object = None

    @property
    def status(self) -> str:
        """The optimised launch's status."""
        return self.optimisation.status

    @property
    def message(self) -> str:
        """The optimised launch's message."""
        return self.optimisation.message

    def to_pandas(self, columns=None):
        """The launches as a DataFrame, one row each (the table columns only).

        Parameters
        ----------
        columns : sequence of str, optional
            Default: every scalar column.

        Returns
        -------
        pandas.DataFrame
        """
        import pandas as pd

        skip = {"schedule", "turn_t", "turn_amplitude"}
        cols = columns or [k for k in self.rows[0] if k not in skip]
        return pd.DataFrame([{k: r.get(k) for k in cols} for r in self.rows], columns=list(cols))

    def to_dict(self) -> dict:
        """JSON-ready dict (``comparison.json`` without the per-plant rows)."""
        return json_safe({"lr": self.lr, "torque": self.torque, "target": self.target,
                          "amax": self.amax, "launches": self.to_pandas().to_dict("records"),
                          "ratios": self.ratios,
                          "bound": None if self.bound is None else self.bound.to_dict(),
                          "optimisation_status": self.optimisation.status,
                          "optimisation_message": self.optimisation.message})
