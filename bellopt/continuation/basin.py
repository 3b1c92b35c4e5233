"""Basin stability of a design: how often a disturbed bell returns to its ringing scheme.

A reproducible sample (``numpy.random.default_rng(seed)``) of disturbances
of stated size, split evenly over six kinds:

* ``bell_velocity``: the state on the orbit at a uniformly random time of
  the period, ``w1`` changed by ``U(-1, 1) * bell_velocity`` rad/s;
* ``clapper``: the same, with ``phi2`` changed by ``U(-1, 1) * clapper_angle``
  rad (kept off the contact) and ``w2`` by ``U(-1, 1) * clapper_velocity`` rad/s;
* ``missed_push``, ``missed_two_pushes``: the motor gives nothing during
  the next one or two pushes after a random time of the period;
* ``double_push``: one push at twice the amplitude;
* ``power_dip``: from a random time, the amplitude drops to ``U(0, 0.5) T``
  for ``U(dip_min, dip_max)`` seconds.

Each disturbed run goes on at constant ``T``. It has *returned* when its
state at three successive crossings of the orbit's section (zone exit on the
same edge) is within ``return_tol`` (max-norm, rad and rad/s) of the orbit
there or of its mirror image; otherwise after ``t_max`` seconds it is
classified (settled judge) and counted where it went (the same scheme
counts as returned: the classifier has checked it is periodic).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ..classify import classify
from ..params import Bell, ParameterError, bell_scale, heart_of_lodz
from ..sim.schedules import PiecewiseConstant
from ..sim.simulator import LEAN, Simulator
from .api import StartOrbit, start_orbit
from .orbits import start_offset, start_state

__all__ = ["DISTURBANCES", "BasinOptions", "BasinResult", "BasinSummary", "basin_stability"]

#: Disturbance kinds, in sampling order.
DISTURBANCES = ("bell_velocity", "clapper", "missed_push", "missed_two_pushes", "double_push",
                "power_dip")


@dataclass(frozen=True)
class BasinOptions:
    """Sizes of the disturbances and the return test.

    The sizes are the reference bell's; with ``scale_with_bell`` (default)
    :func:`basin_stability` scales them to its bell
    (:func:`bellopt.params.bell_scale`): velocities times the ratio of the
    small-swing frequencies ``omega0 / omega0_ref``, dip durations by its inverse,
    angles unchanged -- the same disturbance relative to the bell's swing. The
    result holds the scaled sizes.

    Attributes
    ----------
    bell_velocity : float
        Largest change of ``w1``, rad/s.
    clapper_angle : float
        Largest change of ``phi2``, rad.
    clapper_velocity : float
        Largest change of ``w2``, rad/s.
    dip_min, dip_max : float
        Duration range of a power dip, s.
    return_tol : float
        Distance to the orbit at the section that counts as returned (rad, rad/s).
    t_max : float
        Longest run after a disturbance, s (>= 240: the classifier's window is 120 s).
    check_every : float
        Model time between return checks, s.
    scale_with_bell : bool
        Scale the sizes to the bell (see above).
    """

    bell_velocity: float = 0.3
    clapper_angle: float = 0.15
    clapper_velocity: float = 0.5
    dip_min: float = 2.0
    dip_max: float = 5.0
    return_tol: float = 1e-3
    t_max: float = 600.0
    check_every: float = 30.0
    scale_with_bell: bool = True

    def __post_init__(self):
        for name in ("bell_velocity", "clapper_angle", "clapper_velocity", "return_tol",
                     "check_every"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(f"BasinOptions.{name} must be a positive number, got {v!r}")
        if not 0 < self.dip_min <= self.dip_max:
            raise ParameterError("BasinOptions needs 0 < dip_min <= dip_max")
        if not self.t_max >= 240:
            raise ParameterError(f"BasinOptions.t_max must be >= 240 s, got {self.t_max!r}")

    def for_bell(self, bell: Bell) -> BasinOptions:
        """The sizes scaled to ``bell`` (unchanged without ``scale_with_bell``).

        Parameters
        ----------
        bell : Bell

        Returns
        -------
        BasinOptions
            With ``scale_with_bell = False`` (the sizes are final).
        """
        if not self.scale_with_bell:
            return self
        sc = bell_scale(bell)
        return replace(self, bell_velocity=self.bell_velocity * sc.velocity,
                       clapper_velocity=self.clapper_velocity * sc.velocity,
                       dip_min=self.dip_min * sc.time, dip_max=self.dip_max * sc.time,
                       scale_with_bell=False)


@dataclass(frozen=True)
class BasinResult:
    """What :func:`basin_stability` returns.

    Attributes
    ----------
    status : str
        ``"ok"``.
    message : str
    scheme : str
    lr, torque : float
        m, N m.
    n : int
        Disturbances sampled.
    seed : int
    share : float
        Share of all disturbances that returned to the scheme.
    per_kind : dict
        ``{kind: {"n", "returned", "share", "goes_to": {scheme: count}}}``.
    samples : tuple of dict
        One per disturbance: ``kind``, ``t_disturb`` (s into the period),
        ``size`` (kind-specific), ``returned``, ``scheme`` (where it went), ``t_return`` (s).
    options : BasinOptions
    wall_time : float
        s.
    """

    status: str
    message: str
    scheme: str
    lr: float
    torque: float
    n: int
    seed: int
    share: float
    per_kind: dict
    samples: tuple = field(repr=False, default=())
    options: BasinOptions = field(default_factory=BasinOptions)
    wall_time: float = math.nan

    def to_dict(self) -> dict:
        """Summary (no per-sample rows): :meth:`BasinSummary.to_dict` of :meth:`summary`."""
        return self.summary().to_dict()

    def summary(self) -> BasinSummary:
        """The result without its per-sample rows.

        Returns
        -------
        BasinSummary
        """
        return BasinSummary(**{f.name: getattr(self, f.name) for f in fields(BasinSummary)
                               if f.name != "options"}, options=dict(self.options.__dict__))

    def to_pandas(self):
        """One row per sampled disturbance."""
        import pandas as pd

        return pd.DataFrame(list(self.samples))


@dataclass(frozen=True)
class BasinSummary:
    """A :class:`BasinResult` without its per-sample rows: what a design's stability
    figures keep (:class:`~bellopt.continuation.design.DesignStability`, caches,
    ``summary.json``).

    Attributes
    ----------
    status, message, scheme : str
    lr, torque : float
        m, N m.
    n, seed : int
    share : float
    per_kind : dict
        As :attr:`BasinResult.per_kind`.
    options : dict
        The :class:`BasinOptions` fields the disturbances were sampled with, as stored.
    wall_time : float
        s.
    """

    status: str
    message: str
    scheme: str
    lr: float
    torque: float
    n: int
    seed: int
    share: float
    per_kind: dict
    options: dict
    wall_time: float

    def to_dict(self) -> dict:
        """``status``, ``message``, ``scheme``, ``lr``, ``torque``, ``n``, ``seed``, ``share``,
        ``per_kind``, ``options``, ``wall_time``."""
        return {f.name: dict(self.options) if f.name == "options" else getattr(self, f.name)
                for f in fields(self)}

    @classmethod
    def from_dict(cls, d: dict) -> BasinSummary:
        """The summary of a :meth:`to_dict` (e.g. read back from a cache).

        Parameters
        ----------
        d : dict

        Returns
        -------
        BasinSummary
            Its :meth:`to_dict` gives ``d`` again.
        """
        return cls(**{f.name: dict(d["options"]) if f.name == "options" else d[f.name]
                      for f in fields(cls)})


def _pushes(orbit: StartOrbit, t_from: float, horizon: float) -> list:
    """``(t_start, t_end)`` of the orbit's pushes after ``t_from`` (s, from the run's start)."""
    _, D = orbit.system.unpack(orbit.z)
    t0 = -start_offset(orbit.system, orbit.z)
    out, t, cur = [], t0, None
    P = float(D.sum())
    for _ in range(math.ceil((horizon + t_from) / P) + 2):
        for ph, d in zip(orbit.system.phases, D):
            if ph.zone and cur is None:
                cur = t
            if not ph.zone and cur is not None:
                out.append((cur, t))
                cur = None
            t += float(d)
    return [(a, b) for a, b in out if a >= t_from]


def _sample(kind, rng, orbit, opts, T):
    """``(x0, schedule, t_disturb, size)`` of one disturbance."""
    sys, z = orbit.system, orbit.z
    _, D = sys.unpack(z)
    P = float(D.sum())
    traj = sys.trajectory(z, orbit.q)
    u = rng.uniform(0, P)
    if kind in ("bell_velocity", "clapper"):
        # the orbit's state at an interior trajectory sample nearest to time u of the period
        # (interior: a start exactly on a guard would leave the discrete state ambiguous)
        ts, xs, t = [], [], 0.0
        for X, d, k in zip(traj, D, sys.n_calls):
            for j in range(1, k):
                ts.append(t + d * j / k)
                xs.append(X[j])
            t += float(d)
        x = np.array(xs[int(np.argmin(np.abs(np.array(ts) - u)))], dtype=float)
        alpha = float(orbit.q[7])
        if kind == "bell_velocity":
            size = rng.uniform(-1, 1) * opts.bell_velocity
            x[2] += size
        else:
            da, dw = rng.uniform(-1, 1) * opts.clapper_angle, rng.uniform(-1, 1) * opts.clapper_velocity
            r = x[1] - x[0] + da
            x[1] = x[0] + float(np.clip(r, -0.95 * alpha, 0.95 * alpha))
            x[3] += dw
            size = (float(da), float(dw))
        return x, None, float(u), size

    x0 = start_state(sys, z, orbit.q)
    if kind == "power_dip":
        dur, level = rng.uniform(opts.dip_min, opts.dip_max), rng.uniform(0, 0.5)
        return x0, PiecewiseConstant(((u, u + dur, level * T),)), float(u), (float(dur), float(level))
    pushes = _pushes(orbit, u, 3 * P)
    k = {"missed_push": 1, "missed_two_pushes": 2, "double_push": 1}[kind]
    amp = 0.0 if kind.startswith("missed") else 2 * T
    rows = tuple((a - 1e-3, b + 1e-3, amp) for a, b in pushes[:k])
    return x0, PiecewiseConstant(rows), float(u), k


def _returned(events, refs, side, tol, t_from):
    ex = events.select("zone_exit").window(t_from)
    keep = ex.side == side
    xa = ex.x_after[keep]
    if len(xa) < 3:
        return False
    d = np.min([np.max(np.abs(xa[-3:] - r), axis=1) for r in refs], axis=0)
    return bool(np.all(d < tol))


def _run_one(bell, lr, T, x0, schedule, refs, side, opts, t_after):
    sim = Simulator(bell, lr=lr, torque=T, launch=schedule, x0=x0, options=LEAN)
    t = t_after
    while t <= opts.t_max + 1e-9:
        sim.advance(t)
        if sim.status != "ok":
            return False, f"({sim.status})", math.nan
        if _returned(sim.events_since(max(0.0, t - opts.check_every)), refs, side,
                     opts.return_tol, t_after):
            return True, None, float(t)
        t += opts.check_every
    return False, classify(sim.result()).scheme, math.nan


def basin_stability(bell: Bell | None = None, *, lr: float, torque: float,
                    scheme: str | None = None, n: int = 200, seed: int = 0,
                    options: BasinOptions | None = None,
                    orbit: StartOrbit | None = None) -> BasinResult:
    """Share of sampled disturbances after which the bell returns to ``scheme``.

    Parameters
    ----------
    bell : Bell, optional
    lr : float
        Yoke offset, m.
    torque : float
        ``T``, N m.
    scheme : str, optional
        The scheme (its orbit found by :func:`~bellopt.continuation.start_orbit`);
        default: the one reached from rest.
    n : int
        Number of disturbances (split evenly over :data:`DISTURBANCES`).
    seed : int
        Seed of the sample.
    options : BasinOptions, optional
    orbit : StartOrbit, optional
        Use this orbit instead of searching.

    Returns
    -------
    BasinResult
    """
    start = time.perf_counter()
    bell = heart_of_lodz() if bell is None else bell
    opts = (BasinOptions() if options is None else options).for_bell(bell)
    if int(n) < 1:
        raise ParameterError(f"n must be >= 1, got {n!r}")
    orbit = start_orbit(bell, lr=lr, torque=torque, scheme=scheme) if orbit is None else orbit
    sys, z = orbit.system, orbit.z
    Y, D = sys.unpack(z)
    side = sys.phases[-1].end_side
    # the mirror image is the same scheme (an asymmetric orbit has two)
    mirror_exit = next((Y[(i + 1) % sys.n] for i, ph in enumerate(sys.phases)
                        if ph.end == "zone_exit" and ph.end_side == -side), None)
    refs = [Y[0]] + ([-mirror_exit] if mirror_exit is not None else [])
    rng = np.random.default_rng(seed)
    samples = []
    for i in range(int(n)):
        kind = DISTURBANCES[i % len(DISTURBANCES)]
        x0, sched, u, size = _sample(kind, rng, orbit, opts, torque)
        t_after = u + opts.dip_max + 3 * float(D.sum())
        ok, where, t_ret = _run_one(bell, lr, torque, x0, sched, refs, side, opts, t_after)
        samples.append({"kind": kind, "t_disturb": u, "size": size,
                        "returned": bool(ok or where == orbit.scheme),
                        "scheme": orbit.scheme if ok else where, "t_return": t_ret})
    per_kind = {}
    for kind in DISTURBANCES:
        rows = [s for s in samples if s["kind"] == kind]
        if not rows:
            continue
        ret = sum(s["returned"] for s in rows)
        goes = {}
        for s in rows:
            if not s["returned"]:
                goes[s["scheme"]] = goes.get(s["scheme"], 0) + 1
        per_kind[kind] = {"n": len(rows), "returned": int(ret), "share": ret / len(rows),
                          "goes_to": goes}
    share = sum(s["returned"] for s in samples) / len(samples)
    return BasinResult(status="ok", message=f"{share:.1%} of {len(samples)} disturbances return to "
                       f"{orbit.scheme}", scheme=orbit.scheme, lr=float(lr), torque=float(torque),
                       n=len(samples), seed=int(seed), share=float(share), per_kind=per_kind,
                       samples=tuple(samples), options=opts, wall_time=time.perf_counter() - start)
