"""A run's loads analysed: :func:`analyse_loads` and its :class:`LoadAnalysis`.

One run from rest (as ``bellopt classify``): the peaks over the launch and over
the judged window; when the window is settled, the period, the Fourier
coefficients of ``H`` and ``V`` over exactly one period of the orbit (Gauss
quadrature between its events, the impact impulses as Dirac terms), the motor's
torque, power and energy, and the response of the tower's modes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit

from ..classify import DEFAULT_AT, DEFAULT_WINDOW, ClassifierOptions, classify
from ..params import REFERENCE_TORQUE, ParameterError, heart_of_lodz, renamed_keyword
from ..sim.simulator import Simulator
from .core import Loads, loads, window_peaks

__all__ = ["TowerMode", "Harmonics", "MotorSizing", "TowerResponse", "LoadAnalysis",
           "analyse_loads", "harmonics", "tower_response", "N_HARMONICS", "DIRECTIONS"]

#: Harmonics reported, ``k = 1 .. N_HARMONICS`` times the swing frequency.
N_HARMONICS = 6
#: Directions a tower mode can sway in (driven by ``H`` or by ``V``).
DIRECTIONS = ("horizontal", "vertical")
#: Gauss-Legendre nodes per quadrature panel and the longest panel, s: the
#: loads are smooth between events, so the period's integrals are exact to round-off.
_GAUSS_NODES = 8
_PANEL = 0.02
_SECONDS_PER_HOUR = 3600.0
#: A harmonic below this share of the largest one of its direction is absent (margins skip it).
_PRESENT = 1e-3
#: The period's re-run starts from a copy of the run this long before its end, s.
_LATE = 30.0


def _real(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


@dataclass(frozen=True)
class TowerMode:
    """One mode of the tower at the bell's level.

    Attributes
    ----------
    frequency : float
        Natural frequency, Hz (> 0).
    damping : float
        Damping ratio, dimensionless, in ``[0, 1)``.
    mass : float
        Modal mass, kg (> 0): the stiffness at the bell's level is ``mass (2 pi f)^2``.
    direction : str
        ``"horizontal"`` (driven by ``H``) or ``"vertical"`` (driven by ``V``).
    """

    frequency: float
    damping: float
    mass: float
    direction: str = "horizontal"

    def __post_init__(self):
        f, z, m = self.frequency, self.damping, self.mass
        if not (_real(f) and math.isfinite(f) and f > 0):
            raise ParameterError(f"tower mode frequency must be > 0 Hz, got {f!r}")
        if not (_real(z) and 0 <= z < 1):
            raise ParameterError(f"tower mode damping ratio must be in [0, 1), got {z!r}")
        if not (_real(m) and math.isfinite(m) and m > 0):
            raise ParameterError(f"tower mode modal mass must be > 0 kg, got {m!r}")
        if self.direction not in DIRECTIONS:
            raise ParameterError(f"tower mode direction must be one of {DIRECTIONS}, "
                                 f"got {self.direction!r}")

    @property
    def stiffness(self) -> float:
        """Modal stiffness, N/m."""
        return self.mass * (2 * math.pi * self.frequency) ** 2

    def to_dict(self) -> dict:
        """The mode as a JSON-ready dict (Hz, ratio, kg, direction)."""
        return {"frequency": self.frequency, "damping": self.damping, "mass": self.mass,
                "direction": self.direction}


@dataclass(frozen=True)
class Harmonics:
    """Fourier coefficients of the loads over one period of a settled orbit.

    ``F(t) = mean + Re sum_k C_k exp(i k 2 pi t / period)``, ``t`` from ``t_start``;
    the impulses of the period enter as Dirac terms.

    Attributes
    ----------
    period : float
        s.
    t_start : float
        Start of the period integrated over, s.
    mean_horizontal, mean_vertical : float
        Means over the period, impulses included, N (0 and the weight, by momentum).
    smooth_mean_horizontal, smooth_mean_vertical : float
        Means of the smooth forces alone, N.
    impulse_horizontal, impulse_vertical : float
        Sums of the period's impulses, N s.
    horizontal, vertical : ndarray of complex, shape (6,)
        ``C_k`` for ``k = 1..6``, N.
    """

    period: float
    t_start: float
    mean_horizontal: float
    mean_vertical: float
    smooth_mean_horizontal: float
    smooth_mean_vertical: float
    impulse_horizontal: float
    impulse_vertical: float
    horizontal: np.ndarray
    vertical: np.ndarray

    @property
    def frequency(self) -> float:
        """Swing frequency ``1 / period``, Hz."""
        return 1.0 / self.period


@dataclass(frozen=True)
class MotorSizing:
    """What the motor must deliver.

    Attributes
    ----------
    peak_torque : float
        Largest ``|M_t|`` over the run, N m.
    peak_power : float
        Largest mechanical power ``M_t w1`` over the run, W.
    rms_torque_launch : float
        RMS torque over the launch, N m.
    rms_torque_settled : float
        RMS torque over one settled period (over the judged window if not settled), N m.
    energy_per_hour : float
        Mechanical energy delivered per hour of settled ringing, J (the period's
        mean power times 3600 s).
    """

    peak_torque: float
    peak_power: float
    rms_torque_launch: float
    rms_torque_settled: float
    energy_per_hour: float


@dataclass(frozen=True)
class TowerResponse:
    """One tower mode's answer to the bell.

    Attributes
    ----------
    mode : TowerMode
    steady_sway : float
        Largest displacement over the settled period from harmonics 1..6, mm (NaN if unsettled).
    harmonic_sway : ndarray, shape (6,)
        Amplitude of each harmonic's steady response, mm.
    launch_sway : float
        Largest displacement during the launch (time-domain response from rest), mm.
    frequency_margins : ndarray, shape (6,)
        ``|k f - f_n| / f_n`` for ``k = 1..6``, dimensionless; NaN for a harmonic the
        force does not have (below 1e-3 of its largest: e.g. the even ones of ``H`` of a
        symmetric swing) and if unsettled.
    frequency_margin : float
        The smallest of them.
    """

    mode: TowerMode
    steady_sway: float
    harmonic_sway: np.ndarray
    launch_sway: float
    frequency_margins: np.ndarray
    frequency_margin: float

    def to_dict(self) -> dict:
        """JSON-ready dict (mm, dimensionless margins)."""
        return {**self.mode.to_dict(), "steady_sway_mm": _f(self.steady_sway),
                "harmonic_sway_mm": [_f(v) for v in self.harmonic_sway],
                "launch_sway_mm": _f(self.launch_sway),
                "frequency_margins": [_f(v) for v in self.frequency_margins],
                "frequency_margin": _f(self.frequency_margin)}


def _f(v):
    v = float(v)
    return v if math.isfinite(v) else None


@dataclass(frozen=True)
class LoadAnalysis:
    """What :func:`analyse_loads` returns (forces in N, impulses in N s, times in s).

    Attributes
    ----------
    status, message : str
        ``"ok"``, or the run's status if it stopped early.
    scheme : str
        The settled window's ringing scheme.
    settled : bool
        True if the window is periodic (a period was found).
    weight : float
        ``(M + m) g``, N.
    lr, torque : float
    window, launch_window : tuple of float
        ``(t0, t1)`` of the judged window and of the launch, s.
    peak_horizontal, peak_vertical, min_vertical : float
        Over the window, N.
    launch_peak_horizontal, launch_peak_vertical, launch_min_vertical : float
        Over the launch, N.
    harmonics : Harmonics or None
        None unless settled.
    impulses : ndarray, shape (i, 3)
        ``t, J_H, J_V`` of the impacts of the settled period (of the window if unsettled).
    motor : MotorSizing
    tower : tuple of TowerResponse
    window_loads, launch_loads, period_loads : Loads
        The loads at the samples of the window, of the launch and at the quadrature
        nodes of the period (empty if unsettled), for tables and figures.
    """

    status: str
    message: str
    scheme: str
    settled: bool
    weight: float
    lr: float
    torque: float
    window: tuple
    launch_window: tuple
    peak_horizontal: float
    peak_vertical: float
    min_vertical: float
    launch_peak_horizontal: float
    launch_peak_vertical: float
    launch_min_vertical: float
    harmonics: Harmonics | None
    impulses: np.ndarray
    motor: MotorSizing
    tower: tuple = ()
    window_loads: Loads | None = field(default=None, repr=False)
    launch_loads: Loads | None = field(default=None, repr=False)
    period_loads: Loads | None = field(default=None, repr=False)

    @property
    def horizontal_factor(self) -> float:
        """Peak ``|H|`` over the window divided by the weight."""
        return self.peak_horizontal / self.weight

    @property
    def vertical_factor(self) -> float:
        """Peak ``V`` over the window divided by the weight."""
        return self.peak_vertical / self.weight

    @property
    def period(self) -> float:
        """Swing period, s (NaN if unsettled)."""
        return self.harmonics.period if self.harmonics is not None else math.nan

    def to_dict(self) -> dict:
        """The ``loads.json`` object: forces N, impulses N s, torques N m, power W,
        energy J, sway mm; harmonics are amplitudes ``|C_k|`` at index ``k - 1``."""
        h, w = self.harmonics, self.weight
        d = {"status": self.status, "message": self.message, "scheme": self.scheme,
             "settled": self.settled, "lr": self.lr, "torque": self.torque,
             "window": [float(v) for v in self.window],
             "launch_window": [float(v) for v in self.launch_window],
             "weight": w, "peak_horizontal": _f(self.peak_horizontal),
             "peak_vertical": _f(self.peak_vertical), "min_vertical": _f(self.min_vertical),
             "horizontal_factor": _f(self.horizontal_factor),
             "vertical_factor": _f(self.vertical_factor),
             "min_vertical_factor": _f(self.min_vertical / w),
             "period": _f(self.period),
             "harmonics_horizontal": None if h is None else [float(v) for v in np.abs(h.horizontal)],
             "harmonics_vertical": None if h is None else [float(v) for v in np.abs(h.vertical)],
             "mean_vertical": None if h is None else h.mean_vertical,
             "launch_peak_horizontal": _f(self.launch_peak_horizontal),
             "launch_peak_vertical": _f(self.launch_peak_vertical),
             "launch_min_vertical": _f(self.launch_min_vertical),
             "launch_horizontal_factor": _f(self.launch_peak_horizontal / w),
             "launch_vertical_factor": _f(self.launch_peak_vertical / w),
             "impulses": [{"t": float(a), "horizontal": float(b), "vertical": float(c)}
                          for a, b, c in self.impulses],
             "peak_motor_torque": _f(self.motor.peak_torque),
             "peak_motor_power": _f(self.motor.peak_power),
             "rms_motor_torque_launch": _f(self.motor.rms_torque_launch),
             "rms_motor_torque_settled": _f(self.motor.rms_torque_settled),
             "energy_per_hour": _f(self.motor.energy_per_hour)}
        if self.tower:
            d["tower"] = [r.to_dict() for r in self.tower]
            d["sway"] = _f(max(_nanmax(r.steady_sway, r.launch_sway) for r in self.tower))
            d["frequency_margin"] = _f(min((r.frequency_margin for r in self.tower
                                            if math.isfinite(r.frequency_margin)),
                                           default=math.nan))
        return d

    def to_pandas(self):
        """The window's samples: ``t, horizontal, vertical`` (N)."""
        return self.window_loads.to_pandas()[["t", "horizontal", "vertical"]]


def _nanmax(*v):
    v = [x for x in v if math.isfinite(x)]
    return max(v) if v else math.nan


def _gauss_nodes(edges: np.ndarray):
    """Gauss-Legendre nodes and weights on ``[edges[0], edges[-1]]``, panels between edges."""
    xi, wi = np.polynomial.legendre.leggauss(_GAUSS_NODES)
    a, b = edges[:-1], edges[1:]
    n_sub = np.maximum(1, np.ceil((b - a) / _PANEL).astype(int))
    lo = np.repeat(a, n_sub) + np.concatenate([np.arange(k) for k in n_sub]) * \
        np.repeat((b - a) / n_sub, n_sub)
    half = np.repeat((b - a) / n_sub, n_sub) / 2
    t = (lo + half)[:, None] + half[:, None] * xi[None, :]
    w = half[:, None] * wi[None, :]
    return t.ravel(), w.ravel()


def _period_interval(ev_t: np.ndarray, t1: float, period: float):
    """``(t_a, t_b)``: one period ending in the middle of the widest gap between the last
    period's events, so that no event sits at an end."""
    e = ev_t[(ev_t > t1 - period) & (ev_t <= t1)]
    if len(e) < 2:
        tb = (e[-1] + t1) / 2 if len(e) else t1
    else:
        g = np.argmax(np.diff(e))
        tb = 0.5 * (e[g] + e[g + 1])
    return tb - period, tb


def harmonics(period_loads: Loads, weights: np.ndarray, t_start: float, period: float,
              *, settled: bool = True) -> Harmonics:
    """Fourier coefficients of ``H`` and ``V`` over one period.

    Parameters
    ----------
    period_loads : Loads
        Loads at quadrature nodes covering ``[t_start, t_start + period]``, shape (n,),
        with the impulses of that interval.
    weights : ndarray, shape (n,)
        Quadrature weights of the nodes, s.
    t_start, period : float
        s.
    settled : bool
        False raises: harmonics need a periodic window.

    Returns
    -------
    Harmonics

    Raises
    ------
    ParameterError
        If the window is not settled or ``period`` is not a positive number.
    """
    if not settled or not (math.isfinite(period) and period > 0):
        raise ParameterError(f"harmonics need a settled window (a periodic orbit); this one has "
                             f"period {period!r}")
    ld = period_loads
    om = 2 * math.pi / period
    k = np.arange(1, N_HARMONICS + 1)
    ph = np.exp(-1j * om * np.outer(k, ld.t - t_start))
    inside = (ld.impulse_t > t_start) & (ld.impulse_t <= t_start + period)
    ti = ld.impulse_t[inside]
    jh, jv = ld.impulse_horizontal[inside], ld.impulse_vertical[inside]
    phi = np.exp(-1j * om * np.outer(k, ti - t_start))
    ch = (2 / period) * (ph @ (weights * ld.horizontal) + phi @ jh)
    cv = (2 / period) * (ph @ (weights * ld.vertical) + phi @ jv)
    sh, sv = float(weights @ ld.horizontal) / period, float(weights @ ld.vertical) / period
    return Harmonics(period=float(period), t_start=float(t_start),
                     mean_horizontal=sh + float(jh.sum()) / period,
                     mean_vertical=sv + float(jv.sum()) / period,
                     smooth_mean_horizontal=sh, smooth_mean_vertical=sv,
                     impulse_horizontal=float(jh.sum()), impulse_vertical=float(jv.sum()),
                     horizontal=ch, vertical=cv)


@njit(cache=True)
def _foh_response(F, Phi, Ga, Gb, dt, kick_step, kick_z, out):
    """Displacements of a mode under piecewise-linear forcing ``F`` at uniform steps, from
    rest; ``kick_z[j]`` (2,) is added to the state at step ``kick_step[j]``."""
    z0, z1 = 0.0, 0.0
    out[0] = 0.0
    j = 0
    nk = kick_step.shape[0]
    for n in range(F.shape[0] - 1):
        fd = (F[n + 1] - F[n]) / dt
        a = Phi[0, 0] * z0 + Phi[0, 1] * z1 + Ga[0] * F[n] + Gb[0] * fd
        b = Phi[1, 0] * z0 + Phi[1, 1] * z1 + Ga[1] * F[n] + Gb[1] * fd
        while j < nk and kick_step[j] == n + 1:
            a += kick_z[j, 0]
            b += kick_z[j, 1]
            j += 1
        z0, z1 = a, b
        out[n + 1] = z0


def _mode_matrices(mode: TowerMode, dt: float):
    from scipy.linalg import expm

    wn = 2 * math.pi * mode.frequency
    A = np.array([[0.0, 1.0], [-wn * wn, -2 * mode.damping * wn]])
    big = np.zeros((4, 4))
    big[:2, :2] = A
    big[1, 2] = 1.0 / mode.mass
    big[2, 3] = 1.0
    E = expm(big * dt)
    return A, E[:2, :2], E[:2, 2].copy(), E[:2, 3].copy()


def _launch_sway(mode: TowerMode, ld: Loads, weight: float) -> float:
    """Largest displacement (mm) of ``mode`` over the uniform samples of ``ld``, from rest."""
    from scipy.linalg import expm

    t = ld.t
    if len(t) < 2:
        return math.nan
    dt = float(t[1] - t[0])
    F = ld.horizontal if mode.direction == "horizontal" else ld.vertical - weight
    A, Phi, Ga, Gb = _mode_matrices(mode, dt)
    J = ld.impulse_horizontal if mode.direction == "horizontal" else ld.impulse_vertical
    inside = (ld.impulse_t > t[0]) & (ld.impulse_t <= t[-1])
    ti, J = ld.impulse_t[inside], J[inside]
    step = np.searchsorted(t, ti, "left").astype(np.int64)
    kick = np.array([expm(A * (t[s] - tj)) @ np.array([0.0, j / mode.mass])
                     for s, tj, j in zip(step, ti, J)]).reshape(-1, 2)
    out = np.empty(len(t))
    _foh_response(np.ascontiguousarray(F), Phi, Ga, Gb, dt, step, kick, out)
    return float(np.abs(out).max() * 1e3)


def tower_response(mode: TowerMode, harm: Harmonics | None, launch: Loads | None,
                   weight: float) -> TowerResponse:
    """Steady and launch sway of one tower mode, and its frequency margins.

    Parameters
    ----------
    mode : TowerMode
    harm : Harmonics or None
        The settled period's coefficients (None: no steady figures).
    launch : Loads or None
        Loads at uniform samples over the launch (None: no launch sway).
    weight : float
        ``(M + m) g``, N (subtracted from ``V`` for a vertical mode).

    Returns
    -------
    TowerResponse
    """
    nan6 = np.full(N_HARMONICS, math.nan)
    steady, per_k, margins = math.nan, nan6, nan6
    if harm is not None:
        k = np.arange(1, N_HARMONICS + 1)
        r = k * harm.frequency / mode.frequency
        C = harm.horizontal if mode.direction == "horizontal" else harm.vertical
        X = C / mode.stiffness / (1 - r ** 2 + 2j * mode.damping * r)
        tt = np.linspace(0.0, 1.0, 2048, endpoint=False)
        x = np.real(X @ np.exp(2j * math.pi * np.outer(k, tt)))
        steady = float(np.abs(x).max() * 1e3)
        per_k = np.abs(X) * 1e3
        # Only the harmonics the force has: a swing symmetric about the vertical puts odd
        # multiples into H and even ones into V; the others vanish to round-off.
        present = np.abs(C) >= _PRESENT * np.abs(C).max()
        margins = np.where(present, np.abs(r - 1.0), math.nan)
    launch_sway = _launch_sway(mode, launch, weight) if launch is not None else math.nan
    return TowerResponse(mode=mode, steady_sway=steady, harmonic_sway=per_k,
                         launch_sway=launch_sway, frequency_margins=margins,
                         frequency_margin=float(np.nanmin(margins)) if harm is not None
                         else math.nan)


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(v * v))) if len(v) else math.nan


def analyse_loads(bell=None, *, lr: float = 0.0, torque: float = REFERENCE_TORQUE,
                  launch=None, x0=None, at: float | None = None, window: float | None = None,
                  sample_rate: float = 100.0, launch_end: float | None = None, tower=(),
                  options=None, classifier_options: ClassifierOptions | None = None,
                  schedule=None) -> LoadAnalysis:
    """Loads of a run from rest: peaks over the launch and the judged window, the
    settled period's harmonics, motor sizing and the tower's response.

    Parameters
    ----------
    bell : Bell, optional
        Default: the reference bell.
    lr : float
        Yoke offset, m.
    torque : float
        Nominal motor torque, N m.
    launch : Schedule or str, optional
        The launch (default constant ``torque``).
    x0 : array_like, shape (4,), optional
        Initial state (default rest).
    at : float, optional
        End of the run, s (default 2400, as ``classify``'s settled judge).
    window : float, optional
        Length of the judged window ending at ``at``, s (default 120).
    sample_rate : float
        Uniform samples per second over the whole run (peaks, launch sway, CSV).
    launch_end : float, optional
        End of the launch, s. Default: the schedule's last breakpoint if it has
        one after 0, else the transient time of the settled orbit, else the start
        of the window.
    tower : sequence of TowerMode
        Modes of the tower (may be empty).
    options : SimulationOptions, optional
    classifier_options : ClassifierOptions, optional
        Its ``window`` is replaced by ``window``.
    schedule : Schedule or str, optional
        Deprecated name of ``launch``.

    Returns
    -------
    LoadAnalysis

    Raises
    ------
    ParameterError
        On a bad value (sample rate, times, a tower mode that is not a :class:`TowerMode`).
    """
    bell = heart_of_lodz() if bell is None else bell
    at = DEFAULT_AT["settled"] if at is None else at
    launch = renamed_keyword(launch, schedule, where="analyse_loads", name="launch", old="schedule")
    window = DEFAULT_WINDOW["settled"] if window is None else window
    for name, v in (("at", at), ("window", window), ("sample_rate", sample_rate)):
        if not (_real(v) and math.isfinite(v) and v > 0):
            raise ParameterError(f"{name} must be a positive number, got {v!r}")
    tower = tuple(tower)
    for m in tower:
        if not isinstance(m, TowerMode):
            raise ParameterError(f"tower modes must be TowerMode, got {type(m).__name__}")
    run = _simulate(bell, lr, torque, launch, x0, at, window, sample_rate, options,
                    classifier_options)
    res, ld, t0, per = run.res, run.ld, run.t0, run.period
    harm = None if per is None else per.harmonics
    t_launch = _launch_end(run, launch_end, torque, lr)
    lau = window_peaks(ld, 0.0, t_launch)
    launch_ld = _slice(ld, 0.0, t_launch)
    resp = tuple(tower_response(m, harm, launch_ld, ld.weight) for m in tower)
    return LoadAnalysis(status=res.status, message=res.message,
                        scheme=run.cls.scheme, settled=bool(run.settled and harm is not None),
                        weight=ld.weight, lr=float(lr), torque=float(torque), window=(t0, float(at)),
                        launch_window=(0.0, t_launch), launch_peak_horizontal=lau["peak_horizontal"],
                        launch_peak_vertical=lau["peak_vertical"],
                        launch_min_vertical=lau["min_vertical"], harmonics=harm,
                        impulses=_impulses(run), motor=_motor(run, t_launch), tower=resp,
                        window_loads=_slice(ld, t0, at), launch_loads=launch_ld,
                        period_loads=None if per is None else per.loads, **_window_peaks(run))


@dataclass(frozen=True)
class _Period:
    """The settled period re-run at quadrature nodes: its loads there, the nodes' weights
    and its harmonics."""

    loads: Loads
    weights: np.ndarray
    harmonics: Harmonics


@dataclass(frozen=True)
class _Run:
    """The run :func:`analyse_loads` reads: the simulation, its classification and loads,
    the judged window ``[t0, at]`` and its settled period (None if unsettled, or if no copy
    of the run starts before it)."""

    res: object  # SimulationResult
    cls: object  # Classification
    ld: Loads
    t0: float
    at: float
    settled: bool
    period: _Period | None


def _simulate(bell, lr, torque, schedule, x0, at, window, sample_rate, options,
              classifier_options) -> _Run:
    """Run from rest (or ``x0``) to ``at``, sampled, and classify the window."""
    t0 = max(0.0, at - window)
    n = int(math.floor(at * sample_rate + 1e-9)) + 1
    sim = Simulator(bell, lr=lr, torque=torque, launch=schedule, x0=x0,
                    sample_t=np.arange(n) / sample_rate, options=options)
    # Copies of the run to re-run the period with quadrature nodes: one near the end (cheap,
    # periods up to _LATE / 2 s), one at the window's start for longer ones.
    sim.advance(t0)
    probes = [sim.fork()]
    if at - _LATE > t0:
        sim.advance(at - _LATE)
        probes.append(sim.fork())
    sim.advance(at)
    sim._compact()
    res = sim.result()
    copts = ClassifierOptions() if classifier_options is None else classifier_options
    cls = classify(res, options=replace(copts, window=window))
    settled = res.ok and math.isfinite(cls.period)
    period = _period(res, cls.period, probes) if settled else None
    return _Run(res, cls, loads(res), t0, at, settled, period)


def _period(res, period: float, probes) -> _Period | None:
    """The last whole period of ``res`` re-run from the latest copy before it, at Gauss
    nodes between its events."""
    ta, tb = _period_interval(res.events.t, res.t, period)
    ev = res.events.window(ta, tb).t
    edges = np.concatenate([[ta], ev[(ev > ta) & (ev < tb)], [tb]])
    tq, wq = _gauss_nodes(edges)
    usable = [pr for pr in probes if pr.t <= ta]
    if not usable:
        return None
    p2 = usable[-1].fork(sample_t=tq)
    p2.advance(tb)
    period_ld = loads(p2.result())
    return _Period(period_ld, wq, harmonics(period_ld, wq, ta, period))


def _launch_end(run: _Run, launch_end, torque, lr) -> float:
    """The launch's end: given, else the schedule's last breakpoint, else the transient
    time of the settled orbit, else the window's start; within ``[0, at]``."""
    t_launch = launch_end
    if t_launch is None:
        brk = run.res.schedule.pieces(torque, lr)[0]
        if len(brk) > 1 and brk[-1] > 0:
            t_launch = float(brk[-1])
        elif run.settled and math.isfinite(run.cls.transient_time) and run.cls.transient_time > 0:
            t_launch = float(run.cls.transient_time)
        else:
            t_launch = run.t0
    return min(max(float(t_launch), 0.0), run.at)


def _window_peaks(run: _Run) -> dict:
    """Peaks over the window's samples and, when settled, the period's quadrature nodes."""
    win = window_peaks(run.ld, run.t0, run.at)
    if run.period is None:
        return win
    pp = window_peaks(run.period.loads, -math.inf, math.inf)
    return {"peak_horizontal": max(win["peak_horizontal"], pp["peak_horizontal"]),
            "peak_vertical": max(win["peak_vertical"], pp["peak_vertical"]),
            "min_vertical": min(win["min_vertical"], pp["min_vertical"])}


def _impulses(run: _Run) -> np.ndarray:
    """``t, J_H, J_V`` of the impacts of the settled period, or of the window."""
    ld = run.ld
    iw = (ld.impulse_t >= run.t0) & (ld.impulse_t <= run.at)
    if run.period is not None:
        harm = run.period.harmonics
        iw = (ld.impulse_t > harm.t_start) & (ld.impulse_t <= harm.t_start + harm.period)
    return np.column_stack([ld.impulse_t[iw], ld.impulse_horizontal[iw], ld.impulse_vertical[iw]])


def _motor(run: _Run, t_launch: float) -> MotorSizing:
    """Peak torque and power over the run, RMS torques, energy per hour of settled ringing."""
    ld, per = run.ld, run.period
    il = ld.t <= t_launch
    wl = (ld.t >= run.t0)
    if per is not None:
        rms_set = math.sqrt(float(per.weights @ per.loads.motor_torque ** 2) / per.harmonics.period)
        e_hour = float(per.weights @ per.loads.power) / per.harmonics.period * _SECONDS_PER_HOUR
    else:
        rms_set = _rms(ld.motor_torque[wl])
        e_hour = float(np.mean(ld.power[wl])) * _SECONDS_PER_HOUR if wl.any() else math.nan
    return MotorSizing(peak_torque=float(np.abs(ld.motor_torque).max()) if len(ld.t) else math.nan,
                       peak_power=float(ld.power.max()) if len(ld.t) else math.nan,
                       rms_torque_launch=_rms(ld.motor_torque[il]),
                       rms_torque_settled=rms_set, energy_per_hour=e_hour)

def _slice(ld: Loads, t0: float, t1: float) -> Loads:
    """The samples, events and impulses of ``ld`` within ``[t0, t1]``."""
    i = (ld.t >= t0) & (ld.t <= t1)
    j = (ld.event_t >= t0) & (ld.event_t <= t1)
    k = (ld.impulse_t >= t0) & (ld.impulse_t <= t1)
    return replace(ld, t=ld.t[i], horizontal=ld.horizontal[i], vertical=ld.vertical[i],
                   motor_torque=ld.motor_torque[i], power=ld.power[i], event_t=ld.event_t[j],
                   event_kind=ld.event_kind[j], horizontal_before=ld.horizontal_before[j],
                   horizontal_after=ld.horizontal_after[j], vertical_before=ld.vertical_before[j],
                   vertical_after=ld.vertical_after[j], impulse_t=ld.impulse_t[k],
                   impulse_horizontal=ld.impulse_horizontal[k],
                   impulse_vertical=ld.impulse_vertical[k])
