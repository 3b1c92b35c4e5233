"""Per-design stability figures for design tables: exact stability margins, basin stability,
and launches that select one of several coexisting schemes.

* :func:`stability_margin`: continue the design's orbit in ``torque`` (or ``lr``)
  both ways to the first point where it loses stability, stops existing or
  stops being the design's scheme; the margin is the nearer distance.
* :func:`design_stability`: both margins and the basin stability.
* :func:`selecting_launch`: a launch from rest that lands on a given scheme at
  ``(l_r, T)``: the constant drive, the quadratic launch, or a *hold* launch
  (the constant torque ``T'`` of a nearby cell where the scheme is reached
  from rest, held until it has settled there, then ``T``), validated by
  simulation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..classify import classify
from ..orbit.periodic import OrbitNotFound
from ..params import Bell, renamed_keyword
from ..sim.schedules import PiecewiseConstant
from ..sim.simulator import simulate
from .api import StartOrbit, continue_orbit, start_orbit
from .basin import BasinSummary, basin_stability
from .result import ContinuationOptions

__all__ = ["DesignStability", "MarginBoundary", "SelectingLaunch", "StabilityMargin",
           "design_stability", "selecting_launch", "stability_margin"]


@dataclass(frozen=True)
class MarginBoundary:
    """Where a continued orbit stops being a stable orbit of the design's scheme.

    Attributes
    ----------
    value : float
        Parameter value there (N m for ``torque``, m for ``lr``).
    kind : str
        What happens there: a special point's kind (``fold``, ``period_doubling``,
        ``grazing``, ...), ``stop: <reason>``, ``unstable`` or ``scheme changes to <scheme>``.
    """

    value: float
    kind: str

    def to_dict(self) -> dict:
        """``{"value", "kind"}``."""
        return {"value": self.value, "kind": self.kind}

    @classmethod
    def from_dict(cls, d: dict | None) -> MarginBoundary | None:
        """The boundary of a :meth:`to_dict` (None stays None).

        Parameters
        ----------
        d : dict or None

        Returns
        -------
        MarginBoundary or None
        """
        return None if d is None else cls(value=d["value"], kind=d["kind"])


@dataclass(frozen=True)
class StabilityMargin:
    """What :func:`stability_margin` returns.

    Attributes
    ----------
    status : str
        ``"ok"`` (a boundary within reach on the nearer side) or ``"lower_bound"``
        (none: the margin is the reach).
    message : str
    margin : float
        Distance from the design to the nearer boundary, parameter units (N m or m).
    lower_bound : bool
        True if no boundary was met within the reach on the nearer side.
    below, above : MarginBoundary or None
        Each side's boundary (None if none within reach).
    """

    status: str
    message: str
    margin: float
    lower_bound: bool
    below: MarginBoundary | None = None
    above: MarginBoundary | None = None

    def to_dict(self) -> dict:
        """``margin``, ``lower_bound``, ``below``, ``above`` (``{"value", "kind"}`` or None)."""
        return {"margin": self.margin, "lower_bound": self.lower_bound,
                "below": None if self.below is None else self.below.to_dict(),
                "above": None if self.above is None else self.above.to_dict()}

    @classmethod
    def from_dict(cls, d: dict) -> StabilityMargin:
        """The margin of a :meth:`to_dict` (e.g. read back from a cache).

        Parameters
        ----------
        d : dict

        Returns
        -------
        StabilityMargin
        """
        lower = bool(d["lower_bound"])
        return cls(status="lower_bound" if lower else "ok", message=_margin_message(d["margin"],
                                                                                   lower),
                   margin=d["margin"], lower_bound=d["lower_bound"],
                   below=MarginBoundary.from_dict(d.get("below")),
                   above=MarginBoundary.from_dict(d.get("above")))


def _margin_message(margin, lower: bool) -> str:
    return (f"no boundary within {margin:g} on the nearer side" if lower
            else f"nearer boundary at distance {margin:g}")


@dataclass(frozen=True)
class DesignStability:
    """What :func:`design_stability` returns.

    Attributes
    ----------
    status : str
        ``"ok"``, or ``"no_orbit"`` when no orbit of the scheme was found at the design
        (the figures are then NaN).
    message : str
        Empty, or why there is no orbit.
    stability_margin_torque : float
        Margin in the torque, N m.
    stability_margin_lr : float
        Margin in ``lr``, m.
    stability_margin_is_lower_bound : bool
        Either margin met no boundary within its reach.
    basin_stability : float
        Share of sampled disturbances that returned to the scheme.
    margin_torque, margin_lr : StabilityMargin or None
        The details of each margin (None with no orbit).
    basin : BasinSummary or None
        The basin stability's summary (per kind; no per-sample rows), None with no orbit.
    """

    status: str
    message: str
    stability_margin_torque: float
    stability_margin_lr: float
    stability_margin_is_lower_bound: bool
    basin_stability: float
    margin_torque: StabilityMargin | None = None
    margin_lr: StabilityMargin | None = None
    basin: BasinSummary | None = None

    def to_dict(self) -> dict:
        """The figures and details (with no orbit: the figures and ``error``)."""
        d = {"stability_margin_torque": self.stability_margin_torque,
             "stability_margin_lr": self.stability_margin_lr,
             "stability_margin_is_lower_bound": self.stability_margin_is_lower_bound,
             "basin_stability": self.basin_stability}
        if self.status != "ok":
            return dict(d, error=self.message)
        return dict(d, margin_torque=self.margin_torque.to_dict(),
                    margin_lr=self.margin_lr.to_dict(),
                    basin=None if self.basin is None else self.basin.to_dict())

    @classmethod
    def from_dict(cls, d: dict) -> DesignStability:
        """The result of a :meth:`to_dict` (e.g. read back from a cache).

        Parameters
        ----------
        d : dict

        Returns
        -------
        DesignStability
        """
        fig = dict(stability_margin_torque=d.get("stability_margin_torque"),
                   stability_margin_lr=d.get("stability_margin_lr"),
                   stability_margin_is_lower_bound=d.get("stability_margin_is_lower_bound",
                                                         False),
                   basin_stability=d.get("basin_stability"))
        if "error" in d:
            return cls(status="no_orbit", message=d["error"], **fig)
        return cls(status="ok", message="", **fig,
                   margin_torque=StabilityMargin.from_dict(d["margin_torque"]),
                   margin_lr=StabilityMargin.from_dict(d["margin_lr"]),
                   basin=None if d.get("basin") is None else BasinSummary.from_dict(d["basin"]))


@dataclass(frozen=True)
class SelectingLaunch:
    """What :func:`selecting_launch` returns.

    Attributes
    ----------
    status : str
        ``"ok"`` (a validated launch) or ``"not_found"``.
    message : str
    launch : str or None
        ``constant``, ``quadratic``, ``hold``, or None.
    hold_torque : float
        Torque held first by a hold launch, N m (NaN otherwise).
    hold_time : float
        How long it is held, s (NaN otherwise).
    validated : bool
        The run after the launch settled in the scheme.
    """

    status: str
    message: str
    launch: str | None
    hold_torque: float
    hold_time: float
    validated: bool

    def to_dict(self) -> dict:
        """``launch``, ``hold_torque``, ``hold_time``, ``validated``."""
        return {"launch": self.launch, "hold_torque": self.hold_torque,
                "hold_time": self.hold_time, "validated": self.validated}

    @classmethod
    def from_dict(cls, d: dict) -> SelectingLaunch:
        """The launch of a :meth:`to_dict` (e.g. read back from a cache).

        Parameters
        ----------
        d : dict

        Returns
        -------
        SelectingLaunch
        """
        return _selecting(d["launch"], d["hold_torque"], d["hold_time"], d["validated"])


def _selecting(launch, hold_torque, hold_time, validated) -> SelectingLaunch:
    ok = bool(validated)
    return SelectingLaunch(status="ok" if ok else "not_found",
                           message=f"{launch} launch, validated" if ok
                           else "no validated launch found",
                           launch=launch, hold_torque=hold_torque, hold_time=hold_time,
                           validated=validated)


def _first_boundary(res, scheme: str):
    """Parameter value where the branch stops being a stable orbit of ``scheme`` and what
    happens there; ``(None, None)`` if it never does within the branch."""
    found = []
    bounds = res.boundaries()
    for s in res.special:
        if s in bounds or s.kind == "stop":
            kind = s.kind if s.kind != "stop" else "stop: " + s.detail.get("reason", "")
            found.append((s.index, 0, s.value, kind))
            break
    for i, p in enumerate(res.points):
        if p.scheme != scheme or not p.stable:
            found.append((i, 1, p.value, f"scheme changes to {p.scheme}" if p.scheme != scheme
                          else "unstable"))
            break
    if not found:
        return None, None
    _, _, value, kind = min(found)
    return value, kind


def stability_margin(bell: Bell, *, lr: float, torque: float, scheme: str, param: str,
                     reach: float, step: float,
                     start: StartOrbit | None = None) -> StabilityMargin:
    """Distance in ``param`` from the design to where its orbit stops being a stable ``scheme``.

    Parameters
    ----------
    bell : Bell
    lr : float
        m.
    torque : float
        N m.
    scheme : str
    param : {"torque", "lr"}
    reach : float
        How far to continue each way (parameter units).
    step : float
        Largest continuation step.
    start : StartOrbit, optional
        The design's orbit (default: searched).

    Returns
    -------
    StabilityMargin
        ``margin`` (parameter units), ``lower_bound`` (True if no boundary was met within
        ``reach`` on the nearer side), ``below``/``above``: each side's boundary (None if
        none within reach); ``to_dict()`` gives them as ``{"value", "kind"}``.
    """
    start = start_orbit(bell, lr=lr, torque=torque, scheme=scheme) if start is None else start
    v0 = lr if param == "lr" else torque
    out, dist = {}, {}
    for side, sign in (("below", -1.0), ("above", 1.0)):
        to = v0 + sign * reach
        if param == "lr":
            to = min(to, bell.L - 1e-3)
        if param == "torque":
            to = max(to, 1.0)
        res = continue_orbit(bell, lr=lr, torque=torque, to=to, param=param, start=start,
                             options=ContinuationOptions(step=step))
        value, kind = _first_boundary(res, scheme)
        out[side] = None if value is None else MarginBoundary(value=float(value), kind=kind)
        dist[side] = abs(value - v0) if value is not None else abs(to - v0)
    near = min(dist, key=dist.get)
    lower = out[near] is None
    return StabilityMargin(status="lower_bound" if lower else "ok",
                           message=_margin_message(float(dist[near]), lower),
                           margin=float(dist[near]), lower_bound=lower, **out)


def design_stability(bell: Bell, *, lr: float, torque: float, scheme: str,
                     reach_torque: float | None = None, reach_lr: float = 0.3,
                     n_basin: int = 200, seed: int = 0, reach_T=None) -> DesignStability:
    """Stability margins in ``torque`` and ``lr`` and the basin stability of one design.

    Parameters
    ----------
    bell : Bell
    lr, torque : float
        The design, m and N m.
    scheme : str
    reach_torque, reach_lr : float
        Continuation range each way, N m (default 150) and m.
    n_basin : int
        Sampled disturbances.
    seed : int
    reach_T : float, optional
        Deprecated name of ``reach_torque``.

    Returns
    -------
    DesignStability
        ``stability_margin_torque`` (N m), ``stability_margin_lr`` (m),
        ``stability_margin_is_lower_bound``, ``basin_stability`` (share), and the
        details: ``margin_torque``, ``margin_lr``, ``basin`` (per kind).
        With no orbit of ``scheme`` at the design: status ``no_orbit``, NaNs, and the
        reason as the message (``error`` in ``to_dict()``).
    """
    reach_torque = renamed_keyword(reach_torque, reach_T, where="design_stability",
                                   name="reach_torque", old="reach_T")
    reach_torque = 150.0 if reach_torque is None else reach_torque
    try:
        st = start_orbit(bell, lr=lr, torque=torque, scheme=scheme)
    except OrbitNotFound as exc:
        return DesignStability(status="no_orbit", message=str(exc),
                               stability_margin_torque=math.nan, stability_margin_lr=math.nan,
                               stability_margin_is_lower_bound=False, basin_stability=math.nan)
    mT = stability_margin(bell, lr=lr, torque=torque, scheme=scheme, param="torque",
                          reach=reach_torque, step=2.0, start=st)
    mL = stability_margin(bell, lr=lr, torque=torque, scheme=scheme, param="lr",
                          reach=reach_lr, step=0.005, start=st)
    basin = basin_stability(bell, lr=lr, torque=torque, scheme=scheme, n=n_basin, seed=seed,
                            orbit=st)
    return DesignStability(status="ok", message="", stability_margin_torque=mT.margin,
                           stability_margin_lr=mL.margin,
                           stability_margin_is_lower_bound=bool(mT.lower_bound
                                                                or mL.lower_bound),
                           basin_stability=basin.share, margin_torque=mT, margin_lr=mL,
                           basin=basin.summary())


def _reaches(bell, lr, torque, schedule, scheme, t_end):
    run = simulate(bell, lr=lr, torque=torque, t_end=t_end, launch=schedule)
    return run.ok and classify(run).scheme == scheme


def selecting_launch(bell: Bell, *, lr: float, torque: float, scheme: str,
                     t_settle: float = 2400.0, search: float = 60.0,
                     step: float = 5.0) -> SelectingLaunch:
    """A launch from rest onto ``scheme`` at ``(lr, torque)``, validated by simulation.

    Tries the constant drive, the quadratic launch, then *hold* launches: the
    torque ``T' = torque +- k step`` (nearest first, within ``search``) at
    which the scheme is reached from rest, held until that run has settled
    (its transient time + 30 s), then ``torque``. Validated: the run of
    ``t_settle`` s after the switch settles in ``scheme``.

    Parameters
    ----------
    bell : Bell
    lr, torque : float
        m, N m.
    scheme : str
    t_settle : float
        s.
    search, step : float
        N m.

    Returns
    -------
    SelectingLaunch
        ``launch`` (``constant``, ``quadratic``, ``hold``, or None), ``hold_torque``
        (N m), ``hold_time`` (s), ``validated``.
    """
    for name in ("constant", "quadratic"):
        if _reaches(bell, lr, torque, name, scheme, t_settle):
            return _selecting(name, math.nan, math.nan, True)
    n = math.floor(search / step + 1e-9)
    for d in [s * k * step for k in range(1, n + 1) for s in (-1, 1)]:
        T1 = torque + d
        if T1 <= 0:
            continue
        run = simulate(bell, lr=lr, torque=T1, t_end=t_settle)
        c = classify(run)
        if not (run.ok and c.scheme == scheme and math.isfinite(c.transient_time)):
            continue
        hold = float(c.transient_time) + 30.0
        sched = PiecewiseConstant(((0.0, hold, T1),))
        if _reaches(bell, lr, torque, sched, scheme, hold + t_settle):
            return _selecting("hold", float(T1), hold, True)
    return _selecting(None, math.nan, math.nan, False)
