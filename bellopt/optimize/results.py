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
from typing import TYPE_CHECKING

from .._io import json_safe
from ..replay import Replay  # noqa: F401 - re-exported by bellopt.optimize

if TYPE_CHECKING:
    from ..robust.evaluate import LaunchRobustness

__all__ = ["Validation", "RobustnessEntry", "LaunchBound", "SolverStats", "LaunchSettings",
           "RobustSearch", "LaunchComparison"]


@dataclass(frozen=True)
class RobustnessEntry:
    """One launch's evaluation on the sampled plants, as a report holds it
    (:func:`~bellopt.optimize.validate.robustness_entry`).

    Attributes
    ----------
    status : str
        The evaluation's status (``"ok"``; ``"incomplete"`` when a replay raised).
    message : str
        The verdict in words.
    summary : LaunchRobustness
        The launch's summary over the plants (transients in s, shares, the verdict).
    uncertainty : dict
        The uncertainty set's description with the plant count and seed.
    criterion : dict
        ``ratio_to_nominal`` and ``limit_s`` (s) of the "robust" verdict.
    plants : tuple of dict
        The launch's per-plant rows (the nominal plant included).
    """

    status: str
    message: str
    summary: LaunchRobustness
    uncertainty: dict = field(default_factory=dict)
    criterion: dict = field(default_factory=dict)
    plants: tuple = ()

    @property
    def robust(self) -> bool:
        """The robust verdict."""
        return self.summary.robust

    def to_dict(self) -> dict:
        """The summary's fields, ``uncertainty``, ``criterion`` and ``plants`` (the rows)."""
        return dict(self.summary.to_dict(), uncertainty=self.uncertainty,
                    criterion=self.criterion, plants=list(self.plants))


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
    robustness : RobustnessEntry or None
        The launch's evaluation on the sampled plants
        (:func:`~bellopt.optimize.validate.robustness_entry`), None if not run.
    robust : bool or None
        The robust verdict (None if not evaluated).
    """

    passed: bool
    transient_time: float
    scheme_2min: str
    scheme_settled: str
    reasons: tuple = ()
    robustness: RobustnessEntry | None = None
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

    def with_robustness(self, entry: RobustnessEntry) -> Validation:
        """This verdict with the robustness evaluation ``entry`` (and its verdict).

        Parameters
        ----------
        entry : RobustnessEntry
            As :func:`~bellopt.optimize.validate.robustness_entry` returns.

        Returns
        -------
        Validation
        """
        return replace(self, robustness=entry, robust=entry.robust)

    def to_dict(self) -> dict:
        """JSON-ready dict (``report.json``'s ``validation``)."""
        return {"passed": self.passed, "transient_time": self.transient_time,
                "scheme_2min": self.scheme_2min, "scheme_settled": self.scheme_settled,
                "reasons": list(self.reasons),
                "robustness": {} if self.robustness is None else self.robustness.to_dict(),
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
        Further settings of a composite launch (``robust``: a :class:`RobustSearch`).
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
                "time_limit": self.time_limit, "max_horizontal_kN": cap,
                **{k: v.to_dict() if hasattr(v, "to_dict") else v for k, v in self.extra.items()}}


@dataclass(frozen=True)
class RobustSearch:
    """How the robust open-loop schedule was searched
    (:func:`~bellopt.optimize.robust.optimize_robust_launch`; ``settings.extra["robust"]``).

    Attributes
    ----------
    status : str
        ``"ok"`` (a candidate was kept).
    message : str
    objective : str
        What the multi-scenario solves minimise, in words.
    scenarios : tuple of str
        Labels of the scenario plants solved for (the nominal one first).
    dropped_scenarios : tuple of str
        Scenario plants left out, each with why.
    selection_plants : tuple of str
        Labels of the plants the candidates were judged on by simulation.
    solves : tuple of dict
        One per multi-scenario IPOPT solve (``passes``, ``status``, ``iterations``,
        ``wall_time`` s, ``estimated_worst`` s, ``scenarios``, ...), and the polish's entry
        (``polish``: the polished candidate, with :meth:`PolishInfo.to_dict
        <bellopt.robust.polish.PolishInfo.to_dict>`).
    candidates : tuple of dict
        One per candidate: ``candidate``, ``selection_worst``, ``selection_p95`` (s, over
        the selection plants), ``nominal`` (s), ``missed`` (plants).
    kept : str
        The candidate kept.
    k_periods : int
        Periods of the linearised Poincaré map applied to each scenario's miss.
    """

    status: str
    message: str
    objective: str
    scenarios: tuple
    dropped_scenarios: tuple
    selection_plants: tuple
    solves: tuple
    candidates: tuple
    kept: str
    k_periods: int

    def to_dict(self) -> dict:
        """JSON-ready dict (``report.json``'s ``settings.robust``; no status or message)."""
        return {"objective": self.objective, "scenarios": list(self.scenarios),
                "dropped_scenarios": list(self.dropped_scenarios),
                "selection_plants": list(self.selection_plants), "solves": list(self.solves),
                "candidates": list(self.candidates), "kept": self.kept,
                "k_periods": self.k_periods}

    def to_pandas(self):
        """The candidates, one row each.

        Returns
        -------
        pandas.DataFrame
            ``candidate``, ``selection_worst``, ``selection_p95``, ``nominal`` (s), ``missed``.
        """
        import pandas as pd

        return pd.DataFrame(list(self.candidates),
                            columns=["candidate", "selection_worst", "selection_p95", "nominal",
                                     "missed"])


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
