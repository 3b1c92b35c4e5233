"""Identification of a bell from a recorded swing: :func:`identify`.

The unknowns are relative offsets ``z`` of the fitted parameters from the
prior (``value = prior (1 + z)``; ``lr`` absolute, ``lr = prior + 0.01 z`` m),
as in the closed-loop estimator, whose mapping (``apply_estimate``) and strike
residual are reused, plus the unknown start state of a swing-down (nuisances).
The residuals are the recorded angles minus the model's (the compiled
simulator of the CasADi model, sampled at the recording's own times) over
their noise level, and, with strikes, the time from each heard strike to the
model's nearest audible impact over the timing noise. The noise levels are
estimated from the residuals (two reweighting passes), so the Gauss-Newton
covariance ``(J^T J)^-1`` of the weighted residuals is scaled by the residual
variance of each group.

A good start matters more than the optimiser: a 30 % error in the inertia
puts the model's swing out of phase with the recording within a few periods,
and least squares on angles then sits in a local minimum. So the start is
taken from the physics first: the median half-period of the recorded swing
fixes the inertia (the period goes as the square root of the inertia over the
gravity moment), the decay of the swing's peaks the bearing damping
(relative to the inertia), and the first peaks of a driven start the motor's
gain. The least squares then runs on growing spans of the recording (its
first quarter, half, then all of it), each started from the last.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, fields

import numpy as np
from scipy.stats import t as student_t

from .. import _progress
from .._io import json_safe
from ..control.estimator import EstimatorSettings, _impact_residual, apply_estimate
from ..control.staged import audible
from ..params import MOTOR_FIELDS, Bell, ParameterError
from ..sim.simulator import SimulationOptions, Simulator
from .lsq import bootstrap_spread, covariance, least_squares_fit, profile_interval
from .recording import Recording

__all__ = ["FITTABLE", "IdentifyOptions", "IdentifyResult", "WHICH_RECORDING", "identify",
           "model_angles", "noise_floor", "tied_bell"]

#: Parameters :func:`identify` can fit: ``torque_gain`` (delivered over commanded torque),
#: ``lr`` (m) and the numeric Bell fields except ``g`` and the drive's (its zone and profile
#: are the drive maker's data, not a swing's).
FITTABLE = ("torque_gain", "lr") + tuple(f.name for f in fields(Bell) if f.name not in
                                          ("name", "g", *MOTOR_FIELDS))
#: Which recording determines each parameter (named in the error when a recording cannot).
WHICH_RECORDING = {
    "torque_gain": "a constant-drive start from rest with the commanded torque given (--torque T)",
    "D_b": "a free swing-down with the motor off (--motor-off) over at least ten swings, best "
           "with the clapper tied",
    "B_b": "any swing over several periods: the period fixes the inertia over the gravity moment "
           "(give M and L from the founder's data)",
    "D_c": "a recording with the clapper free and its strikes heard (a constant-drive start from "
           "rest with a microphone), or a pendulum test of the clapper",
    "k": "a recording with the clapper free and its strikes heard (a constant-drive start from "
         "rest with a microphone)",
    "lr": "the yoke's drawing, or a swing's period with the inertia B_b known",
}
_DEFAULT_FIT = {"drive": ("torque_gain", "D_b", "B_b", "D_c", "k"),
                "swing_down": ("D_b", "B_b", "D_c", "k")}
_OPTS = SimulationOptions(record_turns=False, record_zero_passages=False)
#: Parameters that act on the bell's swing only through the clapper's strikes.
_CLAPPER = ("D_c", "k", "B_c", "l", "alpha")
_LR_SPREAD = 0.01   # m per unit of lr's offset
_BAD = 1e3          # residual of a parameter set the model cannot run
_ZERO_SPAN = 0.1    # rad: the recording's zero is fitted within +-5.7 deg of the bell's rest


#: The kinds of 95 % interval :func:`identify` reports (``IdentifyOptions.intervals``).
INTERVAL_KINDS = ("linear", "bootstrap", "wider", "profile")


@dataclass(frozen=True)
class IdentifyOptions:
    """Numerical options of :func:`identify` (all have defaults).

    Attributes
    ----------
    clapper : str
        ``"free"`` or ``"tied"`` (tied to the bell in its rest position: the
        pair swings as one body, and the clapper's parameters are not determined).
    start : str
        Swing-down start state: ``"rest"`` (the bell released from rest at the
        first sample's angle, the clapper hanging or resting on the bell; the
        start angle is fitted) or ``"moving"`` (start angle, rate and the
        clapper's relative angle and rate fitted).
    drive_start : float or None
        Time the constant drive starts from rest, s, to start the fit from (default: the
        first sample); the fit finds it within +-2 s of this.
    sigma_angle : float or None
        Angle noise, rad; default estimated from the residuals.
    fit_zero : bool
        Fit the recording's zero: an angle offset, rad, between the sensor's 0 and
        the bell's rest, added to the model's angle (default). No sensor's zero sits
        exactly at rest: an encoder zeroed at rest reads 0 anywhere within half a
        count of it, an inclinometer or a camera is off by its mounting. Held at 0
        the estimates take up the offset (on the benchmark's encoder drive of the
        1.4 bell, its encoder mounted within half a 0.1 deg count of rest, ``k``'s
        95 % intervals then held the truth in 11 of 50 trials, against 50 with the
        zero fitted). ``False`` holds it at 0.
    sigma_strike : float
        Strike-time noise used for the first fit, s (then estimated).
    audible_speed : float
        A model impact is heard when its closing speed ``|w2 - w1|`` is at least this, rad/s.
    max_strike_shift : float
        Cap of a strike's time residual, s (a strike the model lacks).
    max_rel_se : float
        A parameter whose relative standard error exceeds this is not
        determined by the recording (kept at its prior, or an error when asked for).
    max_condition : float
        Largest condition number of the column-normalised Jacobian of the
        fitted parameters; beyond it the weakest combination's main parameter
        is not determined.
    max_nfev : int
        Residual evaluations per least-squares span.
    horizons : tuple of float
        Fractions of the recording fitted in turn.
    poor_fit : float
        A fit whose angle RMS exceeds this many times the recording's own noise
        (estimated from local quadratic fits) and 0.01 deg is retried, then
        reported as not converged.
    max_strike_rms : float
        So is a fit whose strike times are further than this RMS from the model's, s
        (a microphone's timing noise is a few ms).
    intervals : str
        ``"wider"`` (default): on each side the wider end of the linearised and the
        bootstrap interval of the same fit (the bootstrap's cost: ``n_bootstrap``
        refits); ``"linear"``: estimate +- 1.96 standard errors, no refits;
        ``"bootstrap"``: estimate +- Student's t quantile times the spread of refits on
        recordings simulated from the fit; ``"profile"``: each 95 % interval is where
        the parameter's profile likelihood (the cost with it held and every other
        unknown refitted) rises by ``chi2_1(0.95) / 2`` (see :mod:`bellopt.identify.lsq`):
        lopsided where the model is not linear in the parameter, 2-4 refits per
        parameter. On the identification benchmark (600 identifications, 2700
        intervals) they hold the truth in 96.3 % (``wider``), 94.8 % (bootstrap) and
        93.3 % (linearised and profile) of the trials.
    profile_nfev : int
        Residual evaluations per profile point.
    n_bootstrap : int
        With ``intervals="bootstrap"`` or ``"wider"``: recordings simulated from the fit (its angles
        and heard strikes plus Gaussian noise at the fit's estimated levels) and
        refitted from it; the interval is the estimate +- Student's t quantile
        (``n_bootstrap - 1`` degrees of freedom) times the refits' standard deviation.
    seed : int
        Seed of the bootstrap's noise.
    """

    start: str = "rest"
    clapper: str = "free"
    drive_start: float | None = None
    sigma_angle: float | None = None
    fit_zero: bool = True
    sigma_strike: float = 0.01
    audible_speed: float = 0.05
    max_strike_shift: float = 0.3
    max_rel_se: float = 0.5
    max_condition: float = 1e4
    max_nfev: int = 60
    horizons: tuple = (0.25, 0.5, 1.0)
    poor_fit: float = 1.5
    max_strike_rms: float = 0.05
    intervals: str = "wider"
    profile_nfev: int = 30
    n_bootstrap: int = 20
    seed: int = 0

    def __post_init__(self):
        if self.clapper not in ("free", "tied"):
            raise ParameterError(f"identify: clapper must be 'free' or 'tied', got {self.clapper!r}")
        if self.intervals not in INTERVAL_KINDS:
            raise ParameterError("identify: intervals must be one of "
                                 f"{', '.join(map(repr, INTERVAL_KINDS))}, got {self.intervals!r}")
        if not (isinstance(self.n_bootstrap, int) and self.n_bootstrap >= 5):
            raise ParameterError(f"identify: n_bootstrap must be an integer >= 5, got "
                                 f"{self.n_bootstrap!r}")
        if self.start not in ("rest", "moving"):
            raise ParameterError(f"identify: start must be 'rest' or 'moving', got {self.start!r}")
        for name in ("sigma_strike", "audible_speed", "max_strike_shift", "max_rel_se",
                     "max_condition", "poor_fit", "max_strike_rms"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ParameterError(f"identify: {name} must be a positive number, got {v!r}")
        if self.sigma_angle is not None and not (math.isfinite(self.sigma_angle)
                                                 and self.sigma_angle > 0):
            raise ParameterError(f"identify: sigma_angle must be > 0 rad, got {self.sigma_angle!r}")
        h = tuple(float(v) for v in self.horizons)
        if not h or h[-1] != 1.0 or any(not 0 < v <= 1 for v in h):
            raise ParameterError(f"identify: horizons must be fractions ending with 1, got {h}")
        object.__setattr__(self, "horizons", h)


@dataclass(frozen=True)
class IdentifyResult:
    """What :func:`identify` returns.

    Attributes
    ----------
    status : str
        ``"ok"`` or ``"not_converged"`` (the message says what was tried).
    message : str
    bell : Bell
        The identified bell (fitted fields replaced, the rest as the prior).
    lr : float
        Yoke offset, m (fitted or as given).
    torque_gain : float or None
        Delivered over commanded torque (None for a motor-off recording).
    experiment : str
        ``"drive"`` or ``"swing_down"``.
    fitted : tuple of str
        Parameters fitted.
    estimates, prior, std_errors : dict
        ``{parameter: value}`` in the Bell's units (``lr`` m, ``torque_gain`` plain).
    intervals : dict
        ``{parameter: (low, high)}``: 95 % confidence intervals of the kind the options
        ask (by default ``"wider"``: the wider side of the linearised and the bootstrap
        interval); a fit that did not converge gets the linearised ones.
    correlations : dict
        ``{parameter: {parameter: correlation}}`` of the fitted parameters.
    kept : dict
        ``{parameter: why}`` for parameters left at their prior.
    nuisance : dict
        The fitted start state of a swing-down (rad, rad/s) or a drive's start time
        (s), and the recording's zero ``zero`` (rad; ``zero_deg``): what the sensor
        reads with the bell at rest.
    residual : dict
        ``angle_rms`` (rad), ``angle_rms_deg``, ``strike_rms`` (s), ``n_samples``,
        ``n_strikes``, ``noise_floor`` (rad: the recording's own noise estimate), ``cost``.
    model_t, model_angle : ndarray, shape (n,)
        The identified model's angle (rad) at the recording's times (s), as the
        sensor reads it (its fitted zero added).
    model_strikes : ndarray, shape (m,)
        The identified model's audible impacts, s.
    recording : Recording
    tried : tuple of str
        What the fit did, in order (for the message of a fit that fails).
    stats : dict
        ``wall_time`` (s), ``n_runs`` (model runs), ``interval_fits`` (refits made for
        the profile, bootstrap or wider intervals).
    intervals_linear : dict
        ``{parameter: (low, high)}``: estimate +- 1.96 standard errors.
    """

    status: str
    message: str
    bell: Bell
    lr: float
    torque_gain: float | None
    experiment: str
    fitted: tuple
    estimates: dict
    prior: dict
    std_errors: dict
    intervals: dict
    correlations: dict
    kept: dict
    nuisance: dict
    residual: dict
    model_t: np.ndarray
    model_angle: np.ndarray
    model_strikes: np.ndarray
    recording: Recording
    tried: tuple = ()
    stats: dict = field(default_factory=dict)
    intervals_linear: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True if the fit converged."""
        return self.status == "ok"

    def uncertainty_ranges(self) -> dict:
        """The 95 % intervals as an ``[uncertainty]`` table: ``{key: half-width}``.

        Relative half-widths for ``torque_gain`` and the Bell fields, absolute
        (m) for ``lr``, as :class:`~bellopt.robust.UncertaintySet` reads them.

        Returns
        -------
        dict
        """
        out = {}
        for p in self.fitted:
            # the wider side of an interval that need not be symmetric
            lo, hi = self.intervals[p]
            hw = max(hi - self.estimates[p], self.estimates[p] - lo)
            out[p] = float(hw if p == "lr" else hw / abs(self.estimates[p]))
        return out

    def to_dict(self) -> dict:
        """JSON-ready report (without the sample arrays)."""
        return {"status": self.status, "message": self.message, "experiment": self.experiment,
                "source": self.recording.source, "lr": self.lr, "torque_gain": self.torque_gain,
                "fitted": list(self.fitted), "estimates": self.estimates, "prior": self.prior,
                "std_errors": self.std_errors,
                "relative_std_errors": {p: (self.std_errors[p] / abs(self.estimates[p])
                                            if p != "lr" else None) for p in self.fitted},
                "intervals_95": {p: list(v) for p, v in self.intervals.items()},
                "intervals_95_linear": {p: list(v) for p, v in self.intervals_linear.items()},
                "correlations": self.correlations, "kept_at_prior": self.kept,
                "nuisance": self.nuisance, "residual": self.residual,
                "uncertainty": self.uncertainty_ranges(), "tried": list(self.tried),
                "bell": json_safe(self.bell),
                "stats": self.stats}

    def to_pandas(self):
        """One row per parameter: ``parameter, status, prior, estimate, std_error, low, high``."""
        import pandas as pd

        rows = []
        for p in self.fitted:
            lo, hi = self.intervals[p]
            rows.append({"parameter": p, "status": "fitted", "prior": self.prior[p],
                         "estimate": self.estimates[p], "std_error": self.std_errors[p],
                         "low": lo, "high": hi, "note": ""})
        for p, why in self.kept.items():
            rows.append({"parameter": p, "status": "prior", "prior": self.prior.get(p),
                         "estimate": self.prior.get(p), "std_error": None, "low": None,
                         "high": None, "note": why})
        return pd.DataFrame(rows)


# -- the model run --------------------------------------------------------------------------
def _start_state(bell: Bell, phi0: float, w0: float = 0.0, r0=None, dr0: float = 0.0):
    """A swing-down's start: the clapper hanging (or resting on the bell) unless ``r0`` is given."""
    a = bell.alpha * (1.0 - 1e-6)
    r = float(np.clip(-phi0, -a, a)) if r0 is None else float(np.clip(r0, -a, a))
    return np.array([phi0, phi0 + r, w0, w0 + dr0])


def model_angles(bell: Bell, *, lr: float, t, amplitude: float, x0=None, t0: float = 0.0):
    """The model's bell angle at times ``t`` and its simulation result.

    Parameters
    ----------
    bell : Bell
    lr : float
        Yoke offset, m.
    t : ndarray, shape (n,)
        Sample times, s, increasing; before ``t0`` the bell is taken at rest at ``x0``.
    amplitude : float
        Delivered motor amplitude, N m (0: motor off).
    x0 : array_like, shape (4,), optional
        State at ``t0`` (default rest).
    t0 : float
        Model start time, s.

    Returns
    -------
    angle : ndarray, shape (n,)
        rad.
    result : SimulationResult
    """
    t = np.asarray(t, float)
    j = int(np.searchsorted(t, t0))
    x0 = np.zeros(4) if x0 is None else np.asarray(x0, float)
    sim = Simulator(bell, lr=lr, torque=amplitude, x0=x0, sample_t=t[j:] - t0, options=_OPTS)
    sim.advance(float(t[-1] - t0) + 1e-9)
    res = sim.result()
    out = np.full(len(t), x0[0])
    n = len(res.sample_t)
    out[j:j + n] = res.sample_x[:, 0]
    if n < len(t) - j:
        out[j + n:] = np.nan
    return out, res


def tied_bell(bell: Bell, lr: float) -> Bell:
    """The bell with its clapper tied in its rest position (one rigid body), for the simulator.

    The clapper's mass, gravity moment and inertia about the bell's axis are
    added to the bell's (for the yoke offset ``lr``: the model's transform is
    undone so that the merged bell on that yoke is exactly the tied pair), and
    the clapper left in the model is a copy 1e9 times lighter, which moves the
    bell by nothing measurable.

    Parameters
    ----------
    bell : Bell
    lr : float
        Yoke offset, m.

    Returns
    -------
    Bell
    """
    m, l, B_c = bell.m, bell.l, bell.B_c
    L_r, l_cr = bell.L - lr, bell.l_c - lr
    B_br = bell.B_b - bell.M * bell.L ** 2 + bell.M * L_r ** 2
    inertia = B_br + B_c + m * l_cr ** 2 + 2 * m * l_cr * l    # about o1, clapper at r = 0
    M2 = bell.M + m
    L2_r = (bell.M * L_r + m * (l_cr + l)) / M2
    L2 = L2_r + lr
    B_b2 = inertia + M2 * L2 ** 2 - M2 * L2_r ** 2
    eps = 1e-9
    return bell.replace(M=M2, L=L2, B_b=B_b2, m=m * eps, B_c=B_c * eps, D_c=bell.D_c * eps, k=0.0)


# -- signal features for the physics start ------------------------------------------------------
def _crossings(t, a, level):
    """Zero-crossing times of ``a``, with hysteresis: the sign counts as changed only once
    ``|a|`` exceeds ``level`` on the other side (noise near zero makes no crossings)."""
    big = np.nonzero(np.abs(a) > level)[0]
    if len(big) < 2:
        return np.zeros(0)
    sb = np.sign(a[big])
    out = []
    for j in np.nonzero(sb[:-1] * sb[1:] < 0)[0]:
        i0, i1 = big[j], big[j + 1]
        seg = a[i0:i1 + 1]
        k = i0 + int(np.nonzero(np.sign(seg[:-1]) * np.sign(seg[1:]) <= 0)[0][-1])
        if a[k + 1] == a[k]:
            out.append(t[k])
        else:
            out.append(t[k] - a[k] * (t[k + 1] - t[k]) / (a[k + 1] - a[k]))
    return np.array(out)


def _half_period(t, a, level):
    c = _crossings(t, a, level)
    if len(c) < 3:
        return math.nan
    d = np.diff(c)
    return float(np.median(d))


def _peaks(t, a, level=0.0):
    """The largest |a| between consecutive zero crossings: (times, sizes)."""
    c = _crossings(t, a, level)
    pt, pa = [], []
    for c0, c1 in zip(c[:-1], c[1:]):
        m = (t > c0) & (t < c1)
        if m.sum() < 3:
            continue
        k = int(np.argmax(np.abs(a[m])))
        pt.append(t[m][k])
        pa.append(abs(a[m][k]))
    return np.array(pt), np.array(pa)


def _decay_rate(t, a, level=0.0):
    """Slope of log peak size against time, 1/s (negative: decaying)."""
    pt, pa = _peaks(t, a, level)
    keep = pa > 0.02 * (pa.max() if len(pa) else 1.0)
    if keep.sum() < 4:
        return math.nan
    return float(np.polyfit(pt[keep], np.log(pa[keep]), 1)[0])


def noise_floor(t, a) -> float:
    """The recording's own angle noise, rad: residual of local quadratic fits on 5 samples.

    Parameters
    ----------
    t, a : ndarray, shape (n,)
        s, rad.

    Returns
    -------
    float
        rad (the central residual's spread corrected for the fit's leverage).
    """
    res = []
    for i in range(2, len(t) - 2, 2):
        tt, aa = t[i - 2:i + 3] - t[i], a[i - 2:i + 3]
        if tt[-1] - tt[0] > 0.3:
            continue
        c = np.polyfit(tt, aa, 2)
        res.append(aa[2] - np.polyval(c, 0.0))
    if len(res) < 10:
        return math.nan
    # The centre's leverage in a quadratic fit on 5 equally spaced points is 17/35.
    return float(np.sqrt(np.mean(np.square(res)) / (1 - 17 / 35)))


# -- the fit ------------------------------------------------------------------------------------
class _Problem:
    """The recording, the fixed choices and the residual function."""

    def __init__(self, rec, prior, lr, torque, params, opts, gain0):
        self.rec, self.prior, self.lr0, self.torque, self.opts = rec, prior, lr, torque, opts
        self.params = tuple(params)
        self.gain0 = gain0
        self.drive = torque is not None
        self.t0 = (rec.t[0] if opts.drive_start is None else opts.drive_start) if self.drive \
            else rec.t[0]
        moving = ("phi0", "w0") if opts.clapper == "tied" else ("phi0", "w0", "r0", "dr0")
        # A drive's start is known only to the recorder's clock: its offset is fitted.
        # A drive's start, or the release of a bell held still, is known only to the
        # recorder's clock: its time is fitted (an offset from the first sample).
        self.nuis = ("t_start",) if self.drive else (("phi0", "t_start") if opts.start == "rest"
                                                     else moving)
        self.nuis += ("zero",) if opts.fit_zero else ()
        if opts.clapper == "tied" and len(rec.strikes):
            raise ParameterError(f"{rec.source}: strikes are given but the clapper was tied")
        self.sigma_a = opts.sigma_angle or math.radians(0.5)
        self.sigma_s = opts.sigma_strike
        self.log = _Tried(None)  # identify() gives it its progress bar
        self.n_runs = 0
        self.floor = noise_floor(rec.t, rec.angle)
        self.sigma_a_rms = math.inf
        self.sigma_s_rms = 0.0

    def settings(self, params=None):
        params = self.params if params is None else params
        return EstimatorSettings(parameters=tuple(params) or ("D_b",),
                                 prior=tuple(_LR_SPREAD if p == "lr" else 1.0 for p in params)
                                 or (1.0,),
                                 sigma_impact=self.sigma_s, audible_speed=self.opts.audible_speed,
                                 max_impact_shift=self.opts.max_strike_shift)

    def bounds(self):
        lo, hi = [], []
        b = self.prior
        for p in self.params:
            if p == "lr":
                lo.append(-50.0)
                hi.append(((b.L - self.lr0) / _LR_SPREAD) * 0.9)
            elif p == "k":
                lo.append(-0.99)
                hi.append(min(4.0, 1.0 / max(b.k, 1e-9) - 1.0))
            elif p == "B_b":
                lo.append(max(-0.9, b.M * b.L ** 2 / b.B_b - 1.0 + 1e-6))
                hi.append(4.0)
            else:
                lo.append(-0.95)
                hi.append(4.0)
        for n in self.nuis:
            w = {"phi0": 0.3, "w0": 3.0, "r0": 2 * b.alpha, "dr0": 5.0, "t_start": 2.0,
                 "zero": _ZERO_SPAN}[n]
            lo.append(-w if n != "r0" else -b.alpha)
            hi.append(w if n != "r0" else b.alpha)
        return np.array(lo), np.array(hi)

    def start(self, theta) -> float:
        """Model start time, s: a drive's or a release's fitted start, or the first sample."""
        if "t_start" in self.nuis:
            return float(self.t0 + theta[len(self.params) + self.nuis.index("t_start")])
        return float(self.t0)

    def zero(self, theta) -> float:
        """The recording's zero, rad: its reading of the bell at rest (0 if not fitted)."""
        return float(theta[len(self.params) + self.nuis.index("zero")]) if "zero" in self.nuis \
            else 0.0

    def unpack(self, theta):
        n = len(self.params)
        est = apply_estimate(self.prior, self.lr0, self.settings(), theta[:n]) if n else None
        bell = est.bell if est else self.prior
        lr = est.lr if est else self.lr0
        gain = self.gain0 * (est.gain if est else 1.0)
        x0 = None
        if self.nuis and not self.drive:
            v = dict(zip(self.nuis, theta[n:]))
            phi0 = self.rec.angle[0] + v["phi0"]
            x0 = _start_state(bell, phi0, v.get("w0", 0.0), v.get("r0"), v.get("dr0", 0.0))
        return bell, lr, gain, x0

    def run(self, theta, t_end=None):
        bell, lr, gain, x0 = self.unpack(theta)
        bell.check_lr(lr)
        if self.opts.clapper == "tied":
            bell = tied_bell(bell, lr)
            if x0 is not None:
                x0 = np.array([x0[0], x0[0], x0[2], x0[2]])
        t = self.rec.t if t_end is None else self.rec.t[self.rec.t <= t_end]
        amp = gain * self.torque if self.drive else 0.0
        self.n_runs += 1
        return model_angles(bell, lr=lr, t=t, amplitude=amp, x0=x0, t0=self.start(theta))

    def residual(self, theta, t_end=None):
        rec = self.rec
        n_a = int(np.sum(rec.t <= (t_end if t_end is not None else np.inf)))
        strikes = rec.strikes if t_end is None else rec.strikes[rec.strikes <= t_end]
        try:
            ang, res = self.run(theta, t_end)
        except ParameterError:
            return np.full(n_a + len(strikes), _BAD)
        if res.status != "ok" or not np.all(np.isfinite(ang)):
            return np.full(n_a + len(strikes), _BAD)
        parts = [(ang + self.zero(theta) - rec.angle[:n_a]) / self.sigma_a]
        if len(strikes):
            s = self.settings()
            parts.append(_impact_residual(res, self.start(theta), strikes, s))
        return np.concatenate(parts)


def _lsq(prob, theta, t_end, nfev):
    return least_squares_fit(lambda th: prob.residual(th, t_end), theta, prob.bounds(),
                             nfev=nfev)


def _physics_start(prob, theta, tried):
    """Inertia from the period, bearing damping from the decay, gain from the first peaks."""
    theta = np.array(theta, float)
    level = 3 * prob.sigma_a
    hp_rec = _half_period(prob.rec.t, prob.rec.angle, level)

    def model():
        ang, _ = prob.run(theta)
        return ang

    names = prob.params
    if "B_b" in names and math.isfinite(hp_rec):
        _match_period(prob, theta, names.index("B_b"), hp_rec, level, model, tried)
    if "D_b" in names and not prob.drive:
        _match_decay(prob, theta, names.index("D_b"), level, model, tried)
    if "torque_gain" in names and prob.drive:
        _match_first_swings(prob, theta, names.index("torque_gain"), hp_rec, model, tried)
    return theta


def _match_period(prob, theta, i, hp_rec, level, model, tried) -> None:
    # the period goes as the square root of the inertia
    lo, hi = prob.bounds()
    for _ in range(4):
        hp = _half_period(prob.rec.t, model(), level)
        if not math.isfinite(hp):
            break
        ratio = (hp_rec / hp) ** 2
        theta[i] = float(np.clip((1 + theta[i]) * ratio - 1, lo[i], hi[i]))
        if abs(ratio - 1) < 1e-3:
            break
    tried.append(f"period match: B_b x{1 + theta[i]:.4g} of the prior")


def _match_decay(prob, theta, i, level, model, tried) -> None:
    t = prob.rec.t
    lam_rec = _decay_rate(t, prob.rec.angle, level)
    if not (math.isfinite(lam_rec) and lam_rec < 0):
        return
    for _ in range(3):
        lam = _decay_rate(t, model(), level)
        if not (math.isfinite(lam) and lam < 0):
            break
        ratio = lam_rec / lam
        theta[i] = float(np.clip((1 + theta[i]) * ratio - 1, -0.95, 4.0))
        if abs(ratio - 1) < 1e-3:
            break
    tried.append(f"decay match: D_b x{1 + theta[i]:.4g} of the prior")


def _match_first_swings(prob, theta, i, hp_rec, model, tried) -> None:
    # The first swings grow by the impulse of each push: their size is near
    # proportional to the delivered torque while the damping is small.
    t, a = prob.rec.t, prob.rec.angle
    t_early = prob.t0 + 4 * (hp_rec if math.isfinite(hp_rec) else 1.5)
    m = t <= t_early
    if m.sum() <= 5:
        return
    for _ in range(3):
        ratio = np.max(np.abs(a[m])) / max(np.max(np.abs(model()[m])), 1e-9)
        theta[i] = float(np.clip((1 + theta[i]) * ratio - 1, -0.95, 4.0))
        if abs(ratio - 1) < 1e-3:
            break
    tried.append(f"first-swing match: torque gain {prob.gain0 * (1 + theta[i]):.4g}")


def _which(p: str) -> str:
    return WHICH_RECORDING.get(p, "a recording in which it changes the swing (see the "
                                  "identification guide)")


def identify(recording: Recording, *, prior: Bell, lr: float = 0.0, torque: float | None = None,
             motor_off: bool = False, fit=None, prior_gain: float = 1.0,
             options: IdentifyOptions | None = None) -> IdentifyResult:
    """Identify a bell's parameters from a recorded swing.

    Parameters
    ----------
    recording : Recording
        The bell's angle against time (and optionally strike times).
    prior : Bell
        What is known of the bell; its values start the fit and hold every
        parameter not fitted.
    lr : float
        The yoke offset of the recorded bell, m (fitted only if ``fit`` names ``lr``).
    torque : float or None
        Commanded motor torque of a constant-drive start from rest, N m.
    motor_off : bool
        The recording is a swing-down with the motor off (give this or ``torque``).
    fit : sequence of str or None
        Parameters to fit (from :data:`FITTABLE`). Each must be determined by
        the recording, else :class:`ParameterError` says which recording would.
        Default: those the recording type can determine (``torque_gain, D_b, B_b,
        D_c, k`` for a drive, ``D_b, B_b, D_c, k`` for a swing-down); any of
        them the data do not determine is kept at the prior and reported.
    prior_gain : float
        Prior delivered-over-commanded torque gain.
    options : IdentifyOptions, optional

    Returns
    -------
    IdentifyResult

    Raises
    ------
    ParameterError
        Bad input (both or neither of ``torque`` and ``motor_off``, an unknown
        parameter, a parameter this recording cannot determine).
    """
    t_wall = time.perf_counter()
    opts = IdentifyOptions() if options is None else options
    if not isinstance(recording, Recording):
        raise ParameterError(f"recording must be a Recording, got {type(recording).__name__}")
    if not isinstance(prior, Bell):
        raise ParameterError(f"prior must be a Bell, got {type(prior).__name__}")
    if (torque is None) == (not motor_off):
        raise ParameterError("identify: give the commanded torque of a constant-drive start "
                             "(torque=T) or say the motor was off (motor_off=True), not both "
                             "or neither")
    if torque is not None and not (math.isfinite(float(torque)) and float(torque) > 0):
        raise ParameterError(f"identify: torque must be a positive number of N m, got {torque!r}")
    lr = prior.check_lr(lr, where="lr")
    experiment = "drive" if torque is not None else "swing_down"
    explicit = fit is not None
    params, kept = _parameters(fit, experiment, explicit, opts)
    prob = _Problem(recording, prior, lr, torque, params, opts, float(prior_gain))
    with _progress.bar("identify", unit=" step") as shown:
        tried = prob.log = _Tried(shown)
        theta = np.zeros(len(params) + len(prob.nuis))
        theta = _physics_start(prob, theta, tried)
        f = _Fit(prob, theta, explicit, kept, tried)
        _bell_first(f, opts)
        r = _fit_determined(f, opts)
        return _result(prob, f.theta, r, kept, tried, experiment, t_wall, explicit)


class _Tried(list):
    """The log of what the fit tried (the report's ``tried``); each step it logs is also
    shown on the progress bar (``shown``; None: none), which :meth:`show` can tell of a
    step not logged."""

    def __init__(self, shown):
        super().__init__()
        self.shown = shown

    def append(self, step: str) -> None:
        super().append(step)
        self.show(step)

    def show(self, step: str) -> None:
        if self.shown is not None:
            self.shown.set_description_str(f"identify: {step}")
            self.shown.update(1)


def _parameters(fit, experiment: str, explicit: bool, opts: IdentifyOptions):
    """``(params, kept)``: the parameters to fit, and those kept at the prior by the
    experiment (a tied clapper, a motor-off recording) with why."""
    params = tuple(_DEFAULT_FIT[experiment] if fit is None else
                   (fit.split(",") if isinstance(fit, str) else fit))
    params = tuple(p.strip() for p in params if p.strip())
    bad = [p for p in params if p not in FITTABLE]
    if bad:
        raise ParameterError(f"identify: cannot fit {', '.join(bad)}; fittable: "
                             f"{', '.join(FITTABLE)}")
    if len(set(params)) != len(params):
        raise ParameterError(f"identify: a parameter is named twice in {', '.join(params)}")
    kept = {}
    if opts.clapper == "tied":
        cl = [p for p in params if p in _CLAPPER]
        if cl and explicit:
            raise ParameterError(f"identify: {', '.join(cl)} cannot be determined with the "
                                 f"clapper tied; record {_which(cl[0])}")
        for p in cl:
            kept[p] = "the clapper was tied"
        params = tuple(p for p in params if p not in _CLAPPER)
    if "torque_gain" in params and experiment != "drive":
        if explicit:
            raise ParameterError("identify: torque_gain cannot be determined from a motor-off "
                                 f"recording; record {_which('torque_gain')}")
        params = tuple(p for p in params if p != "torque_gain")
    return params, kept


@dataclass
class _Fit:
    """The fit's state shared by the steps of :func:`identify`: the problem (whose fitted
    parameters shrink as undetermined ones are kept at the prior), the offsets ``theta``
    (fitted parameters, then nuisances), the start a poor fit is retried from, the spans of
    the next passes, what was kept at the prior and the log of what was tried."""

    prob: _Problem
    theta: np.ndarray
    explicit: bool
    kept: dict
    tried: list
    theta_start: np.ndarray | None = None
    horizons: tuple = ()


def _bell_first(f: _Fit, opts: IdentifyOptions) -> None:
    """Fit the bell's parameters with the clapper's at the prior (when both are fitted);
    the spans of the next passes."""
    # The clapper's parameters change the swing only through the strikes, a small and
    # discontinuous effect: fitted first, they can trade against D_b into a wrong basin.
    prob = f.prob
    full = prob.params
    clapper = [i for i, p in enumerate(full) if p in _CLAPPER]
    if not (clapper and len(clapper) < len(full)):
        f.horizons = opts.horizons
        return
    bell_idx = [i for i in range(len(full)) if i not in clapper]
    prob.params = tuple(full[i] for i in bell_idx)
    sub = np.r_[f.theta[bell_idx], f.theta[len(full):]]
    f.tried.append(f"first {', '.join(prob.params)} with {', '.join(full[i] for i in clapper)}"
                   " at the prior")
    _, sub = _passes(prob, sub, opts.horizons, opts, f.tried)
    f.theta[bell_idx] = sub[:len(bell_idx)]
    f.theta[len(full):] = sub[len(bell_idx):]
    prob.params = full
    f.horizons = (1.0,)


def _fit_determined(f: _Fit, opts: IdentifyOptions):
    """Growing spans, then two reweighting passes over the whole recording, until every
    fitted parameter is determined; a poor fit is retried once from the physics start on
    finer spans. The last least-squares result."""
    f.theta_start = f.theta.copy()
    r, retried = None, False
    while True:
        r, f.theta = _passes(f.prob, f.theta, f.horizons, opts, f.tried)
        if _poor(f.prob) and not retried:
            retried = True
            _retry_finer(f, opts)
            continue
        if _poor(f.prob):
            break  # reported as not converged; nothing is dropped on a fit that failed
        drop = _undetermined(f.prob, r.jac, f.theta, opts)
        if not drop:
            break
        _keep_at_prior(f, drop)
    return r


def _retry_finer(f: _Fit, opts: IdentifyOptions) -> None:
    """Back to the physics start, with the first noise levels, on finer spans."""
    prob = f.prob
    prob.sigma_a = opts.sigma_angle or math.radians(0.5)
    prob.sigma_s = opts.sigma_strike
    f.theta = f.theta_start[:len(f.theta)] if len(f.theta) == len(f.theta_start) else f.theta
    f.horizons = (0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0)
    f.tried.append("poor fit: again from the physics start on finer spans")


def _keep_at_prior(f: _Fit, drop: dict) -> None:
    """Stop fitting the undetermined parameters ``drop`` (refused if they were asked for)."""
    prob = f.prob
    for p, why in drop.items():
        if f.explicit:
            raise ParameterError(f"identify: {p} is not determined by this recording "
                                 f"({why}); record {_which(p)}")
        f.kept[p] = why
    keep_idx = [i for i, p in enumerate(prob.params) if p not in drop]
    f.theta = np.r_[f.theta[keep_idx], f.theta[len(prob.params):]]
    f.theta_start = np.r_[f.theta_start[keep_idx], f.theta_start[len(prob.params):]]
    prob.params = tuple(prob.params[i] for i in keep_idx)
    f.tried.append(f"kept at the prior: {', '.join(drop)}")
    f.horizons = (1.0,)

def _passes(prob, theta, horizons, opts, tried):
    span = prob.rec.t[-1] - prob.t0
    r = None
    for h in horizons:
        t_end = prob.t0 + h * span if h < 1 else None
        r = _lsq(prob, theta, t_end, opts.max_nfev)
        theta = r.x
        tried.append(f"least squares on {h * span:.3g} s ({r.nfev} evaluations, cost "
                     f"{r.cost:.4g})")
    for _ in range(2):
        _reweight(prob, theta, opts)
        r = _lsq(prob, theta, None, opts.max_nfev)
        theta = r.x
    tried.append(f"reweighted: angle noise {math.degrees(prob.sigma_a):.3g} deg"
                 + (f", strike noise {prob.sigma_s * 1e3:.3g} ms" if len(prob.rec.strikes)
                    else "") + f"; cost {r.cost:.4g}")
    return r, theta


def _poor(prob) -> bool:
    """The angle residual is well above the recording's own noise (a local minimum)."""
    return _poor_fit(prob.opts, prob.sigma_a_rms, prob.floor, prob.sigma_s_rms)


def _poor_fit(opts, angle_rms: float, floor: float, strike_rms: float) -> bool:
    """The angle RMS over ``opts.poor_fit`` times the recording's noise floor and 0.01 deg
    (rad), or the strikes' RMS over ``opts.max_strike_rms`` (s)."""
    return bool((math.isfinite(floor) and angle_rms > opts.poor_fit * floor
                 and angle_rms > math.radians(0.01)) or strike_rms > opts.max_strike_rms)


def _reweight(prob, theta, opts):
    """Noise levels from the residuals (each group's RMS), so the weights are the data's."""
    res = prob.residual(theta)
    n_a = len(prob.rec.t)
    ra = res[:n_a] * prob.sigma_a
    prob.sigma_a_rms = float(np.sqrt(np.mean(ra ** 2)))
    if opts.sigma_angle is None:
        prob.sigma_a = max(prob.sigma_a_rms, 1e-6)
    if len(prob.rec.strikes):
        rs = res[n_a:] * prob.sigma_s
        prob.sigma_s_rms = float(np.sqrt(np.mean(rs ** 2)))
        prob.sigma_s = max(prob.sigma_s_rms, 1e-4)


def _undetermined(prob, J, theta, opts) -> dict:
    """Fitted parameters the data do not determine, with the reason."""
    n = len(prob.params)
    if n == 0:
        return {}
    J = np.asarray(J)
    cov = covariance(J)
    out = {}
    norms = np.linalg.norm(J[:, :n], axis=0)
    scale = np.max(norms) if np.max(norms) > 0 else 1.0
    for i, p in enumerate(prob.params):
        if norms[i] <= 1e-8 * scale or not math.isfinite(norms[i]):
            out[p] = "it does not change the recorded swing"
    if out:
        return out
    se = np.sqrt(np.maximum(np.diag(cov)[:n], 0))
    # Relative to the estimate (value = prior (1 + z)); lr in m.
    rel = np.array([se[i] * _LR_SPREAD if p == "lr" else se[i] / max(1 + theta[i], 1e-9)
                    for i, p in enumerate(prob.params)])
    for i, p in enumerate(prob.params):
        rel_i = rel[i]
        limit = opts.max_rel_se if p != "lr" else 0.05
        if not math.isfinite(rel_i) or rel_i > limit:
            what = f"+-{rel_i:.3g} m" if p == "lr" else f"+-{100 * rel_i:.3g} %"
            out[p] = f"the recording determines it only to {what} (1 standard error)"
    if out:
        # Drop the worst one only: the others may be determined once it is fixed.
        worst = max(out, key=lambda p: rel[prob.params.index(p)])
        return {worst: out[worst]}
    Jn = J[:, :n] / norms
    s, vt = np.linalg.svd(Jn, full_matrices=False)[1:]
    if s[-1] <= 0 or s[0] / s[-1] > opts.max_condition:
        i = int(np.argmax(np.abs(vt[-1])))
        p = prob.params[i]
        others = [prob.params[j] for j in np.argsort(-np.abs(vt[-1]))[1:3]
                  if abs(vt[-1][j]) > 0.2]
        return {p: "it cannot be told apart from " + (", ".join(others) or "the others")
                   + f" (condition number {s[0] / max(s[-1], 1e-300):.3g})"}
    return {}


def _result(prob, theta, r, kept, tried, experiment, t_wall, explicit) -> IdentifyResult:
    rec = prob.rec
    bell, lr, gain, x0 = prob.unpack(theta)
    ang, res = prob.run(theta)
    ang = ang + prob.zero(theta)  # as the sensor reads it
    cov = covariance(np.asarray(r.jac))
    z_se = np.sqrt(np.maximum(np.diag(cov), 0))
    values, prior_v, se = _values(prob, bell, lr, gain, z_se, kept)
    linear = {p: (values[p] - 1.959964 * se[p], values[p] + 1.959964 * se[p])
              for p in prob.params}
    strikes_m = _audible(res, prob, prob.start(theta))
    residual = _residual_summary(prob, theta, r, ang, res)
    status, message = _verdict(prob, res, residual, z_se, kept, tried)
    # a fit that did not converge keeps its linearised intervals: no refits around it
    intervals, n_refits = ((linear, 0) if status != "ok" or prob.opts.intervals == "linear"
                           else _intervals(prob, theta, r, z_se, values, ang, strikes_m))
    if prob.opts.intervals == "wider" and n_refits:
        intervals = {p: (min(lo, linear[p][0]), max(hi, linear[p][1]))
                     for p, (lo, hi) in intervals.items()}
    return IdentifyResult(
        status=status, message=message, bell=bell, lr=float(lr),
        torque_gain=float(gain) if prob.drive else None, experiment=experiment,
        fitted=prob.params, estimates={k: float(v) for k, v in values.items()},
        prior={k: float(v) for k, v in prior_v.items()},
        std_errors={k: float(v) for k, v in se.items()},
        intervals={k: (float(a), float(b)) for k, (a, b) in intervals.items()},
        correlations=_correlations(cov, prob.params), kept=dict(kept),
        nuisance=_nuisance(prob, theta, x0), residual=residual,
        model_t=rec.t.copy(), model_angle=ang, model_strikes=strikes_m, recording=rec,
        intervals_linear={k: (float(a), float(b)) for k, (a, b) in linear.items()},
        tried=tuple(tried), stats={"wall_time": time.perf_counter() - t_wall,
                                   "n_runs": prob.n_runs, "explicit_fit": explicit,
                                   "interval_fits": n_refits})


def _values(prob, bell, lr, gain, z_se, kept):
    """``(values, prior, se)``: each fitted parameter's estimate, prior and standard
    error in its own units, and the prior of each one ``kept``."""
    values, prior_v, se = {}, {}, {}
    for i, p in enumerate(prob.params):
        if p == "torque_gain":
            values[p], prior_v[p] = gain, prob.gain0
        elif p == "lr":
            values[p], prior_v[p] = lr, prob.lr0
        else:
            values[p], prior_v[p] = getattr(bell, p), getattr(prob.prior, p)
        se[p] = _slope(prob, p) * z_se[i]
    for p in kept:
        prior_v[p] = prob.gain0 if p == "torque_gain" else (
            prob.lr0 if p == "lr" else getattr(prob.prior, p))
    return values, prior_v, se


def _correlations(cov, params) -> dict:
    n = len(params)
    d = np.sqrt(np.maximum(np.diag(cov)[:n], 1e-300))
    corr = cov[:n, :n] / np.outer(d, d)
    return {p: {q: float(corr[i, j]) for j, q in enumerate(params)}
            for i, p in enumerate(params)}


def _nuisance(prob, theta, x0) -> dict:
    """The fitted start (a drive's time, a swing-down's state) and the recording's zero."""
    nuis = {}
    if prob.drive:
        nuis = {"drive_start": prob.start(theta), "fitted": list(prob.nuis)}
    elif prob.nuis:
        nuis = {"start_time": prob.start(theta), "phi0": float(x0[0]), "w0": float(x0[2]),
                "r0": float(x0[1] - x0[0]), "dr0": float(x0[3] - x0[2]),
                "fitted": list(prob.nuis)}
    if "zero" in prob.nuis:
        nuis.update(zero=prob.zero(theta), zero_deg=math.degrees(prob.zero(theta)))
    return nuis


def _residual_summary(prob, theta, r, ang, res) -> dict:
    """RMS angle (rad, deg) and strike (s) residuals of the fit, beside the noise floor."""
    rec = prob.rec
    ra = ang - rec.angle
    rs = _impact_residual(res, prob.start(theta), rec.strikes, prob.settings()) * prob.sigma_s \
        if len(rec.strikes) else np.zeros(0)
    floor = prob.floor  # the recording's own, computed once
    angle_rms = float(np.sqrt(np.mean(ra ** 2)))
    return {"angle_rms": angle_rms, "angle_rms_deg": math.degrees(angle_rms),
            "strike_rms": float(np.sqrt(np.mean(rs ** 2))) if len(rs) else None,
            "n_samples": len(rec.t), "n_strikes": len(rec.strikes),
            "noise_floor": floor, "noise_floor_deg": math.degrees(floor) if
            math.isfinite(floor) else None, "cost": float(r.cost)}


def _verdict(prob, res, residual, z_se, kept, tried):
    """``(status, message)``: ``"ok"``, or ``"not_converged"`` with why and what was tried."""
    rec = prob.rec
    angle_rms, floor = residual["angle_rms"], residual["noise_floor"]
    strike_rms = residual["strike_rms"] or 0.0
    if (res.status == "ok" and not _poor_fit(prob.opts, angle_rms, floor, strike_rms)
            and np.all(np.isfinite(z_se))):
        return "ok", (f"fitted {', '.join(prob.params) or 'nothing'} to {len(rec.t)} samples"
                      + (f" and {len(rec.strikes)} strikes" if len(rec.strikes) else "")
                      + f"; angle residual {math.degrees(angle_rms):.3g} deg RMS")
    why = ("the model run failed: " + res.message) if res.status != "ok" else (
        f"the strikes are {1e3 * strike_rms:.3g} ms RMS from the model's (over "
        f"{1e3 * prob.opts.max_strike_rms:g} ms)" if strike_rms > prob.opts.max_strike_rms
        else f"the angle residual {math.degrees(angle_rms):.3g} deg RMS is over "
        f"{prob.opts.poor_fit:g}x the recording's noise ({math.degrees(floor):.3g} deg)")
    why += (" (a local minimum, or a parameter kept at a wrong prior: "
            + ", ".join(kept) + ")") if kept else " (a local minimum)"
    return "not_converged", f"the fit did not converge: {why}; tried: " + "; ".join(tried)


def _slope(prob, p):
    # value = a + slope z: the offsets map affinely onto the parameter
    return (prob.gain0 if p == "torque_gain" else _LR_SPREAD if p == "lr"
            else getattr(prob.prior, p))


def _intervals(prob, theta, r, z_se, values, ang, heard):
    """The profile-likelihood or bootstrap 95 % intervals of a converged fit ``r`` (at
    ``theta``, with the model's angles ``ang`` and heard strikes ``heard``)."""
    if prob.opts.intervals in ("bootstrap", "wider"):
        return _bootstrap_intervals(prob, theta, values, ang, heard)
    out, n_fits = {}, 0
    cost0 = float(r.cost)  # r.x is theta, at the noise levels the residuals use now
    for i, p in enumerate(prob.params):
        prob.log.show(f"profile likelihood of {p}")
        slope = _slope(prob, p)
        lo, hi, n = profile_interval(prob.residual, theta, prob.bounds(), i, z_se[i], cost0,
                                     nfev=prob.opts.profile_nfev)
        n_fits += n
        out[p] = (values[p] + slope * (lo - theta[i]), values[p] + slope * (hi - theta[i]))
    return out, n_fits


def _bootstrap_intervals(prob, theta, values, ang, heard):
    """Estimate +- t quantile times the spread of refits on recordings simulated from the
    fit (its angles and heard strikes, plus Gaussian noise at the fit's own levels)."""
    rec, rng = prob.rec, np.random.default_rng(prob.opts.seed)

    def synthetic():
        for i in range(prob.opts.n_bootstrap):
            prob.log.show(f"bootstrap refit {i + 1} of {prob.opts.n_bootstrap}")
            strikes = (np.sort(heard + rng.normal(0.0, prob.sigma_s, len(heard)))
                       if len(rec.strikes) else np.zeros(0))
            prob.rec = Recording(t=rec.t, angle=ang + rng.normal(0.0, prob.sigma_a, len(ang)),
                                 strikes=strikes, source="bootstrap")
            yield prob.residual

    try:
        sd, n_draws = bootstrap_spread(synthetic(), theta, prob.bounds(),
                                       nfev=prob.opts.max_nfev)
    finally:
        prob.rec = rec
    # the spread is itself estimated from n_draws refits: Student's t, not the normal 1.96
    q = float(student_t.ppf(0.975, n_draws - 1))
    return {p: (values[p] - q * _slope(prob, p) * sd[i], values[p] + q * _slope(prob, p) * sd[i])
            for i, p in enumerate(prob.params)}, n_draws


def _audible(res, prob, t0):
    return audible(res.impacts, prob.opts.audible_speed) + t0
