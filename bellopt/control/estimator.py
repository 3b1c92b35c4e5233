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
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from ..params import Bell, ParameterError
from ..sim.simulator import SimulationOptions, simulate
from .staged import table

__all__ = ["PARAMETERS", "Estimate", "EstimatorSettings", "apply_estimate", "estimate"]

#: Parameters the estimator may learn; ``lr`` is absolute (m), the others relative.
PARAMETERS = ("torque_gain", "D_b", "D_c", "k", "B_b", "lr")
_OPTS = SimulationOptions(record_zero_passages=False, record_turns=False)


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
    restart_cost: float = 10.0

    def __post_init__(self):
        known = set(PARAMETERS) | {f for f in Bell.__dataclass_fields__ if f != "name"}
        bad = [p for p in self.parameters if p not in known]
        if bad:
            raise ParameterError(f"estimator: unknown parameter(s) {bad}; known: torque_gain, "
                                 f"lr and the Bell fields")
        if len(self.prior) != len(self.parameters):
            raise ParameterError("estimator: need one prior spread per parameter")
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
                "restart_cost": self.restart_cost}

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
    """

    bell: Bell
    lr: float
    gain: float
    z: np.ndarray
    values: dict = field(default_factory=dict)
    cost: float = 0.0
    n_samples: int = 0
    out_of_time: bool = False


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


def _residual(z, bell, lr, torque, settings, rows, st, sphi, sw):
    try:
        e = apply_estimate(bell, lr, settings, z)
        e.bell.check_lr(e.lr)
    except ParameterError:
        return np.full(2 * len(st) + len(z), 1e3)
    run = simulate(e.bell, lr=e.lr, torque=e.gain * torque, t_end=float(st[-1]) + 1e-9,
                   schedule=table(rows, e.gain), options=_OPTS,
                   sample_rate=settings.sample_rate, sample_from=float(st[0]))
    n = min(len(run.sample_t), len(st))
    if run.status != "ok" or n < len(st):
        return np.full(2 * len(st) + len(z), 1e3)
    return np.concatenate([(run.sample_x[:n, 0] - sphi) / settings.sigma_phi,
                           (run.sample_x[:n, 2] - sw) / settings.sigma_w, np.asarray(z)])


def estimate(bell: Bell, *, lr: float, torque: float, settings: EstimatorSettings, rows,
             sample_t, sample_phi1, sample_w1, z0=None, restart: bool = True,
             deadline: float = math.inf) -> Estimate:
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
    args = (bell, lr, torque, settings, rows, np.asarray(sample_t), np.asarray(sample_phi1),
            np.asarray(sample_w1))
    best = [math.inf, z0]
    late = [False]

    def fun(z):
        if time.perf_counter() > deadline:
            late[0] = True
            raise _OutOfTime
        r = _residual(z, *args)
        cost = 0.5 * float(r @ r)
        if cost < best[0]:
            best[:] = [cost, np.array(z, float)]
        return r

    def fit(start, nfev):
        try:
            least_squares(fun, start, method="trf", diff_step=1e-6,
                          bounds=(-settings.bound, settings.bound), max_nfev=nfev,
                          x_scale="jac", xtol=1e-10, ftol=1e-10)
        except _OutOfTime:
            pass

    warm = bool(np.any(z0 != 0))
    fit(z0, settings.max_nfev_warm if warm else settings.max_nfev)
    if restart and warm and best[0] > settings.restart_cost:
        fit(np.zeros(npar), settings.max_nfev)
    cost, z = best
    e = apply_estimate(bell, lr, settings, z)
    return Estimate(bell=e.bell, lr=e.lr, gain=e.gain, z=e.z, values=e.values,
                    cost=float(cost), n_samples=len(sample_t), out_of_time=late[0])


class _OutOfTime(Exception):
    """The fit's deadline passed."""
