"""Learning the bell from the encoder: a regularised least-squares fit.

Unknowns ``z`` (dimensionless): for each estimated parameter its offset
from the nominal value in units of its prior spread, relative
(``value = nominal (1 + prior z)``) for ``torque_gain``, ``D_b``, ``D_c``,
``k``, ``B_b``, absolute (``value = nominal + prior z``, m) for ``lr``.
Residuals: the encoder samples of the bell's angle and angular velocity
minus the model's, each divided by its noise level, for the model run from
rest on the same time table (the commanded amplitudes times the estimated
gain), and ``z`` itself (the prior). Solved by ``scipy.optimize.least_squares``
(trust-region reflective, variables scaled by the Jacobian, bounds
``|z| <= bound``), warm-started from the previous push's estimate. The model
run is the generated kernel of the CasADi model.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import least_squares

from .._jacobian import forward_jacobian
from ..params import Bell, ParameterError
from ..sim.simulator import LEAN, simulate
from .staged import audible, table

__all__ = ["PARAMETERS", "Estimate", "EstimatorSettings", "apply_estimate", "estimate", "model_run"]

#: Parameters the estimator may learn; ``lr`` is absolute (m), the others relative.
PARAMETERS = ("torque_gain", "D_b", "D_c", "k", "B_b", "lr")
#: What the estimator can fit to (``EstimatorSettings.sensor``).
SENSORS = ("encoder", "zone-switch")
#: Smallest noise level of a switch time in the fit, s (a noiseless simulated switch).
MIN_SIGMA_SWITCH = 1e-5
_OPTS = LEAN


@dataclass(frozen=True)
class EstimatorSettings:
    """Settings of :func:`estimate`.

    Attributes
    ----------
    parameters : tuple of str
        Which parameters to learn: default :data:`PARAMETERS`; any other
        numeric :class:`~bellopt.params.Bell` field may be added (relative).
    prior : tuple of float
        Prior spread of each (relative; ``lr`` in m).
    bound : float
        Estimates stay within ``bound`` prior spreads of nominal.
    sigma_phi : float
        Encoder angle noise level, rad.
    sigma_w : float
        Angular velocity noise level, rad/s.
    sample_rate : float
        Encoder samples per second used by the fit, 1/s.
    min_samples : int
        Samples needed before the first fit.
    max_nfev : int
        Residual evaluations of a fit from nominal.
    max_nfev_warm : int
        Residual evaluations of a fit warm-started from the last push's estimate
        (one push of new data moves it little).
    restart_cost : float
        A warm-started fit ending above this cost (half the sum of squared
        residuals; about the number of parameters at the truth) is redone
        from the nominal bell, which escapes a basin the early, less
        informative fits led into.
    window : float
        Moving-horizon fit: once the run is longer than this, s, only the
        last ``window`` seconds of samples are fitted, from the measured bell
        state at the window's start and an unknown clapper state there
        (two more unknowns); what the older samples said about the
        parameters enters as an arrival cost (the previous fit's information
        matrix times ``forget``). ``0``: always fit the whole run from rest.
    forget : float
        Weight of the arrival cost, in ``(0, 1]`` (below 1 because windows
        overlap, so the same samples would otherwise count several times).
    sigma_impact : float
        Timing noise of a microphone that hears the clapper strike, s; with
        ``0`` (default) the estimator uses the encoder only. Otherwise every
        heard impact in the fitted span adds a residual: the time to the
        model's nearest heard impact over ``sigma_impact``, capped at
        ``max_impact_shift``.
    audible_speed : float
        An impact is heard when its closing speed ``|w2 - w1|`` is at least this, rad/s.
    max_impact_shift : float
        Cap of an impact's time residual, s (an impact the model lacks).
    sigma_clapper : tuple of float
        Spread of the clapper's relative angle (rad) and rate (rad/s) at the
        window start around the previous fit's prediction.
    sensor : str
        What the drive measures: ``"encoder"`` (default; the samples above) or
        ``"zone-switch"``: only the times at which the motor zone's switch opens
        and closes (:mod:`~bellopt.control.switch_fit`). Then the bell's whole
        state comes from the fitted model run, and the sample settings are unused.
    sigma_switch : float
        With ``sensor = "zone-switch"``: the switch times' noise level in the fit, s
        (each residual is a time difference over it); ``0`` (default): the drive's
        ``switch_noise``, at least :data:`MIN_SIGMA_SWITCH`.
    switch_noise : float
        With ``sensor = "zone-switch"``: the timing noise of the simulated drive's
        switch in replays, s (standard deviation on every opening and closing,
        drawn per plant from its label).
    min_switch_events : int
        With ``sensor = "zone-switch"``: switch events seen before the first fit.
    """

    parameters: tuple = PARAMETERS
    prior: tuple = (0.05, 0.2, 0.2, 0.2, 0.03, 0.01)
    bound: float = 3.0
    sigma_phi: float = 1e-3
    sigma_w: float = 1e-3
    sample_rate: float = 10.0
    min_samples: int = 10
    max_nfev: int = 30
    max_nfev_warm: int = 12
    restart_cost: float = 5.0
    window: float = 8.0
    forget: float = 0.5
    sigma_clapper: tuple = (0.05, 0.5)
    sigma_impact: float = 0.0
    audible_speed: float = 0.05
    max_impact_shift: float = 0.3
    sensor: str = "encoder"
    sigma_switch: float = 0.0
    switch_noise: float = 1e-4
    min_switch_events: int = 6

    def __post_init__(self):
        known = set(PARAMETERS) | {f for f in Bell.__dataclass_fields__ if f != "name"}
        bad = [p for p in self.parameters if p not in known]
        if bad:
            raise ParameterError(f"estimator: unknown parameter(s) {bad}; known: torque_gain, "
                                 f"lr and the Bell fields")
        if len(self.prior) != len(self.parameters):
            raise ParameterError("estimator: need one prior spread per parameter")
        if not (math.isfinite(self.window) and self.window >= 0):
            raise ParameterError(f"estimator: window must be a time >= 0 s, got {self.window!r}")
        if not (math.isfinite(self.sigma_impact) and self.sigma_impact >= 0):
            raise ParameterError("estimator: sigma_impact must be a time >= 0 s (0: no "
                                 f"microphone), got {self.sigma_impact!r}")
        if self.sensor not in SENSORS:
            raise ParameterError(f"estimator: sensor must be one of {', '.join(map(repr, SENSORS))}, "
                                 f"got {self.sensor!r}")
        if not (math.isfinite(self.switch_noise) and self.switch_noise >= 0):
            raise ParameterError(f"estimator: switch_noise must be a time >= 0 s, got "
                                 f"{self.switch_noise!r}")
        if not 0 < self.forget <= 1:
            raise ParameterError(f"estimator: forget must be in (0, 1], got {self.forget!r}")
        if not (math.isfinite(self.sigma_switch) and self.sigma_switch >= 0):
            raise ParameterError(f"estimator: sigma_switch must be a time >= 0 s, got "
                                 f"{self.sigma_switch!r}")
        for name in ("bound", "sigma_phi", "sigma_w", "sample_rate"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(f"estimator: {name} must be a positive number, got {v!r}")

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"parameters": list(self.parameters), "prior": list(self.prior),
                "bound": self.bound, "sigma_phi": self.sigma_phi, "sigma_w": self.sigma_w,
                "sample_rate": self.sample_rate, "min_samples": self.min_samples,
                "max_nfev": self.max_nfev, "max_nfev_warm": self.max_nfev_warm,
                "restart_cost": self.restart_cost, "window": self.window,
                "forget": self.forget, "sigma_clapper": list(self.sigma_clapper),
                "sigma_impact": self.sigma_impact, "audible_speed": self.audible_speed,
                "max_impact_shift": self.max_impact_shift, "sensor": self.sensor,
                "sigma_switch": self.sigma_switch, "switch_noise": self.switch_noise,
                "min_switch_events": self.min_switch_events}

    @classmethod
    def from_dict(cls, d: dict) -> EstimatorSettings:
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        d : dict
            As written by :meth:`to_dict` (e.g. read back from ``controller.json``).

        Returns
        -------
        EstimatorSettings
        """
        d = dict(d)
        d["parameters"] = tuple(d["parameters"])
        d["prior"] = tuple(float(v) for v in d["prior"])
        if "sigma_clapper" in d:
            d["sigma_clapper"] = tuple(float(v) for v in d["sigma_clapper"])
        return cls(**d)


@dataclass(frozen=True)
class Estimate:
    """The bell as the controller believes it to be.

    Attributes
    ----------
    bell : Bell
    lr : float
        m.
    gain : float
        Delivered torque per commanded torque.
    z : ndarray
        Dimensionless offsets (see the module docstring).
    values : dict
        ``{parameter: value}`` (``lr`` in m, the others in the Bell's units; ``torque_gain`` plain).
    cost : float
        Half the sum of squared residuals.
    n_samples : int
    out_of_time : bool
        The fit stopped at its deadline.
    t0 : float
        Start of the fitted model run, s (0: from rest).
    x0 : ndarray, shape (4,), or None
        State at ``t0`` (``None``: rest).
    info : ndarray, shape (n, n), or None
        Information matrix of the fit on ``z`` (Gauss-Newton, the window's
        clapper state marginalised out); the next window's arrival cost.
    """

    bell: Bell
    lr: float
    gain: float
    z: np.ndarray
    values: dict = field(default_factory=dict)
    cost: float = 0.0
    n_samples: int = 0
    out_of_time: bool = False
    t0: float = 0.0
    x0: np.ndarray | None = None
    info: np.ndarray | None = None


def apply_estimate(bell: Bell, lr: float, settings: EstimatorSettings, z) -> Estimate:
    """The bell, ``lr`` and gain for offsets ``z``.

    Parameters
    ----------
    bell : Bell
        Nominal bell.
    lr : float
        Nominal yoke offset, m.
    settings : EstimatorSettings
    z : array_like
        Offsets in prior spreads, one per estimated parameter.
    """
    changes, gain, lr_e = {}, 1.0, float(lr)
    values = {}
    for name, s, zi in zip(settings.parameters, settings.prior, z):
        if name == "torque_gain":
            gain = 1.0 + s * zi
            values[name] = gain
        elif name == "lr":
            lr_e = float(lr) + s * zi
            values[name] = lr_e
        else:
            changes[name] = getattr(bell, name) * (1.0 + s * zi)
            values[name] = changes[name]
    if "k" in changes:
        changes["k"] = min(max(changes["k"], 0.0), 1.0)
    return Estimate(bell=bell.replace(**changes), lr=lr_e, gain=gain, z=np.asarray(z, float),
                    values=values)


def model_run(est: Estimate, torque: float, rows, t_end: float, *, sample_rate=None,
              sample_from: float = 0.0):
    """The estimated bell's run from its start state ``(est.t0, est.x0)`` to ``t_end``.

    Parameters
    ----------
    est : Estimate
    torque : float
        Commanded ``T``, N m (the estimated gain is applied to it and to ``rows``).
    rows : list of (float, float, float)
        Commanded time table, s, s, N m (absolute times).
    t_end : float
        Absolute time to reach, s.
    sample_rate : float, optional
        Samples per second, 1/s.
    sample_from : float
        Absolute time of the first sample, s.

    Returns
    -------
    SimulationResult
        Times in it count from ``est.t0``.
    """
    t0 = est.t0
    shifted = [(max(a - t0, 0.0), b - t0, amp) for a, b, amp in rows if b > t0]
    kw = {} if sample_rate is None else {"sample_rate": sample_rate,
                                          "sample_from": max(sample_from - t0, 0.0)}
    return simulate(est.bell, lr=est.lr, torque=est.gain * torque, t_end=t_end - t0,
                    launch=table(shifted, est.gain), x0=est.x0, options=_OPTS, **kw)


@dataclass(frozen=True)
class _Window:
    """A moving-horizon fit's start: measured bell state, clapper guess, arrival cost."""

    t0: float
    phi1: float
    w1: float
    z_arrival: np.ndarray
    chol_arrival: np.ndarray
    clapper_guess: np.ndarray


def _start(e: Estimate, win, c) -> Estimate:
    if win is None:
        return e
    return replace(e, t0=win.t0, x0=np.array([win.phi1, win.phi1 + c[0], win.w1, win.w1 + c[1]]))


def nearest_offset(model_t, t) -> np.ndarray:
    """Signed time from each of ``t`` to the nearest of the sorted, non-empty ``model_t``, s."""
    i = np.searchsorted(model_t, t)
    before = model_t[np.clip(i - 1, 0, len(model_t) - 1)] - t
    after = model_t[np.clip(i, 0, len(model_t) - 1)] - t
    return np.where(np.abs(before) <= np.abs(after), before, after)


def _impact_residual(run, t0, heard, settings):
    """Signed time from each heard impact to the model's nearest heard one, in noise units."""
    cap = settings.max_impact_shift
    model = audible(run.impacts, settings.audible_speed) + t0
    if not len(model):
        return np.full(len(heard), cap / settings.sigma_impact)
    return np.clip(nearest_offset(model, heard), -cap, cap) / settings.sigma_impact


def _residual(p, bell, lr, torque, settings, rows, st, sphi, sw, win=None, heard=()):
    npar = len(settings.parameters)
    n_out = 2 * len(st) + len(p) + (0 if win is None else npar) + len(heard)
    z = np.asarray(p[:npar])
    try:
        e = apply_estimate(bell, lr, settings, z)
        e.bell.check_lr(e.lr)
    except ParameterError:
        return np.full(n_out, 1e3)
    e = _start(e, win, p[npar:])
    run = model_run(e, torque, rows, float(st[-1]) + 1e-9, sample_rate=settings.sample_rate,
                    sample_from=float(st[0]))
    n = min(len(run.sample_t), len(st))
    if run.status != "ok" or n < len(st):
        return np.full(n_out, 1e3)
    parts = [(run.sample_x[:n, 0] - sphi) / settings.sigma_phi,
             (run.sample_x[:n, 2] - sw) / settings.sigma_w, z]
    if len(heard):
        parts.append(_impact_residual(run, e.t0, heard, settings))
    if win is not None:
        parts += [win.chol_arrival.T @ (z - win.z_arrival),
                  (np.asarray(p[npar:]) - win.clapper_guess) / np.asarray(settings.sigma_clapper)]
    return np.concatenate(parts)


def _information(jac, npar: int) -> np.ndarray:
    """Gauss-Newton information on the parameters, extra unknowns marginalised out."""
    h = jac.T @ jac
    if h.shape[0] == npar:
        return h
    hzc, hcc = h[:npar, npar:], h[npar:, npar:]
    return h[:npar, :npar] - hzc @ np.linalg.solve(hcc, hzc.T)


def _window(settings, torque, rows, st, sphi, sw, prev):
    """The moving-horizon start for this fit, or None for a fit from rest."""
    if settings.window <= 0 or prev is None or prev.info is None:
        return None
    j = int(np.searchsorted(st, st[-1] - settings.window))
    if j <= 0 or st[j] < prev.t0 or len(st) - j - 1 < settings.min_samples:
        return None
    x = model_run(prev, torque, rows, float(st[j])).x
    try:
        chol = np.linalg.cholesky(settings.forget * prev.info + 1e-9 * np.eye(len(prev.z)))
    except np.linalg.LinAlgError:
        return None
    return _Window(t0=float(st[j]), phi1=float(sphi[j]), w1=float(sw[j]), z_arrival=prev.z,
                   chol_arrival=chol, clapper_guess=np.array([x[1] - x[0], x[3] - x[2]]))


def estimate(bell: Bell, *, lr: float, torque: float, settings: EstimatorSettings, rows,
             sample_t, sample_phi1, sample_w1, z0=None, prev: Estimate | None = None,
             impact_t=None, restart: bool = True, deadline: float = math.inf) -> Estimate:
    """Fit the bell to the encoder samples seen so far.

    Parameters
    ----------
    bell : Bell
        Nominal bell.
    lr : float
        Nominal yoke offset, m.
    torque : float
        Commanded ``T``, N m (the amplitude outside the rows).
    settings : EstimatorSettings
    rows : list of (float, float, float)
        Commanded time table so far, s, s, N m.
    sample_t : ndarray, shape (n,)
        Encoder sample times, s, on the grid ``i / sample_rate``.
    sample_phi1, sample_w1 : ndarray, shape (n,)
        Measured angle (rad) and angular velocity (rad/s).
    z0 : array_like, optional
        Warm start (default: nominal, ``z = 0``).
    impact_t : ndarray, shape (m,), optional
        Times of the heard impacts (used when ``settings.sigma_impact > 0``), s.
    prev : Estimate, optional
        The previous fit: with ``settings.window > 0`` its model run gives the
        clapper guess at the window start and its information the arrival cost.
    restart : bool
        Allow the refit from nominal (see ``EstimatorSettings.restart_cost``).
    deadline : float
        ``time.perf_counter()`` value at which the fit stops with the best
        point evaluated so far (bounds the decision time).

    Returns
    -------
    Estimate
    """
    npar = len(settings.parameters)
    z0 = np.zeros(npar) if z0 is None else np.clip(np.asarray(z0, float), -settings.bound,
                                                   settings.bound)
    if len(sample_t) < settings.min_samples:
        return apply_estimate(bell, lr, settings, z0)
    data = (np.asarray(sample_t), np.asarray(sample_phi1), np.asarray(sample_w1))
    heard = np.zeros(0) if impact_t is None or settings.sigma_impact <= 0 else \
        np.asarray(impact_t, float)
    fit = _Fit(bell, lr, torque, settings, rows, data, deadline, heard[heard <= data[0][-1]])
    windowed = prev is not None and prev.t0 > 0.0
    win = _window(settings, torque, rows, *data, prev) if windowed else None
    if win is None:
        fit.from_rest(z0, restart)
        if fit.cost > settings.restart_cost and not fit.late:
            # The run from rest no longer explains the samples (a stick or
            # an impact the model puts on the other side): fit a window.
            win = _window(settings, torque, rows, *data, prev)
    if win is not None:
        fit.window(win, prev.z, restart)
    p = fit.p if fit.p is not None else z0
    e = _start(apply_estimate(bell, lr, settings, p[:npar]), fit.win, p[npar:])
    return replace(e, cost=float(fit.cost), n_samples=len(sample_t), out_of_time=fit.late,
                   info=fit.info)


class _Fit:
    """One decision's least-squares fits; keeps the best point evaluated."""

    def __init__(self, bell, lr, torque, settings, rows, data, deadline, heard):
        self.fixed = (bell, lr, torque, settings, rows)
        self.heard = heard
        self.data, self.deadline, self.s = data, deadline, settings
        self.cost, self.p, self.info, self.late, self.win = math.inf, None, None, False, None

    def _run(self, start, lo, hi, win, nfev):
        """Least squares from ``start``; the result replaces the current one if better."""
        j = 0 if win is None else int(np.searchsorted(self.data[0], win.t0)) + 1
        heard = self.heard if win is None else self.heard[self.heard > win.t0]
        args = (*self.fixed, *(d[j:] for d in self.data), win, heard)
        best = [math.inf, None]
        last = [None, None]

        def fun(p):
            if time.perf_counter() > self.deadline:
                self.late = True
                raise _OutOfTime
            r = _residual(p, *args)
            cost = 0.5 * float(r @ r)
            if cost < best[0]:
                best[:] = [cost, np.array(p, float)]
            last[:] = [np.array(p, float), r]
            return r

        def jac(p):
            r0 = last[1] if last[0] is not None and np.array_equal(last[0], p) else fun(p)
            J = forward_jacobian(fun, p, r0, hi)
            last[:] = [np.array(p, float), r0]
            return J

        info = None
        try:
            r = least_squares(fun, np.clip(start, lo, hi), jac=jac, method="trf",
                              bounds=(lo, hi), max_nfev=nfev, x_scale="jac", xtol=1e-10,
                              ftol=1e-10)
            info = _information(r.jac, len(self.s.parameters))
        except _OutOfTime:
            pass
        # A window's cost and a run from rest's are over different samples:
        # a window always replaces a run from rest.
        if best[1] is not None and (best[0] < self.cost or (win is not None) != (self.win is not None)):
            self.cost, self.p, self.info, self.win = best[0], best[1], info, win

    def from_rest(self, z0, restart):
        s = self.s
        lo, hi = np.full(len(z0), -s.bound), np.full(len(z0), s.bound)
        warm = bool(np.any(z0 != 0))
        self._run(z0, lo, hi, None, s.max_nfev_warm if warm else s.max_nfev)
        if restart and warm and self.cost > s.restart_cost and not self.late:
            self._run(np.zeros(len(z0)), lo, hi, None, s.max_nfev)

    def window(self, win, z_prev, restart):
        s = self.s
        a = self.fixed[0].alpha - 1e-9
        lo = np.r_[np.full(len(z_prev), -s.bound), -a, -20.0]
        hi = np.r_[np.full(len(z_prev), s.bound), a, 20.0]
        self._run(np.r_[z_prev, win.clapper_guess], lo, hi, win, s.max_nfev)
        # A clapper guess on the wrong side of an impact or a stick ends in a
        # local minimum: retry from guesses moved by the prior spread.
        sc = np.asarray(s.sigma_clapper)
        for d in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            if not restart or self.cost <= s.restart_cost or self.late:
                break
            self._run(np.r_[z_prev, win.clapper_guess + sc * d], lo, hi, win, s.max_nfev)


class _OutOfTime(Exception):
    """The fit's deadline passed."""
