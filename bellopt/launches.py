"""A cheap launch family: pump at full torque, then a computed landing on the target swing.

The launch optimiser (:mod:`bellopt.optimize.launch`) needs 10-25 s of IPOPT
per problem; a diagram needs a launch for every one of thousands of cells in
well under a second each. This module builds launches from forward runs of
the compiled simulator only (a 120 s run costs a few milliseconds):

1. **Pumping.** From rest the motor pushes with ``A_max`` at every pass
   through its zone; the bell's swing amplitude (its turning points, outside
   the zone) grows pass by pass.
2. **Landing.** The pumping is stopped at a turning point ``m`` swings
   before the one at which it would first reach the target amplitude
   ``theta*`` (the bell amplitude of the orbit the cell settles on). The next
   ``m`` pushes use one amplitude ``a`` chosen by a 1-D shooting (bisection
   on ``a`` in ``[0, A_max]``, each step a short simulator run) so that the
   ``m``-th turning point after the switch has amplitude ``f theta*``. From
   then on the drive is ``T`` and the motion is autonomous.

The landing fixes the bell's energy, not the clapper's phase; which basin
the clapper ends up in depends on the swing it is caught on. So the family
is enumerated -- ``m`` in ``LandingOptions.pushes``, ``f`` in
``LandingOptions.factors`` -- and every candidate is *judged* by the caller
(a full run to the judging time and the classifier), the first that lands on
the target scheme wins. :func:`best_launch` tries, in this order: constant
drive (no launch needed), the landing family, pumping alone (``A_max`` up to a
turning point, then ``T``), and the reference quadratic launch.

Every launch is a :class:`~bellopt.sim.schedules.PiecewiseConstant` whose rows
change the amplitude only at the bell's turning points, i.e. with the bell
outside the motor zone, so a replay from rest follows the judged run exactly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .params import ParameterError
from .sim.events import EVENT_CODE
from .sim.schedules import Constant, PiecewiseConstant, QuadraticLaunch, Schedule
from .sim.simulator import NO_PASSAGES, Simulator

__all__ = [
    "LAUNCH_KINDS",
    "AmaxRule",
    "LandingOptions",
    "LaunchChoice",
    "best_launch",
    "landing_launch",
    "pumping_turns",
]

#: Values of :attr:`LaunchChoice.kind`, in the order :func:`best_launch` tries them.
LAUNCH_KINDS = ("constant", "landing", "pumping", "quadratic")
_TURN = EVENT_CODE["bell_turn"]
_ZONE = math.pi / 15  # half-width of the motor zone, rad


@dataclass(frozen=True)
class AmaxRule:
    """The motor's amplitude bound ``A_max`` of a cell, N m.

    Attributes
    ----------
    kind : {"default", "factor", "fixed"}
        ``default``: ``max(value T, peak of the quadratic launch)`` (``value``
        2 unless given); ``factor``: ``value * T``; ``fixed``: ``value`` N m
        (but at least ``T``).
    value : float
        Dimensionless factor or N m.
    """

    kind: str = "default"
    value: float = 2.0

    def __post_init__(self):
        if self.kind not in ("default", "factor", "fixed"):
            raise ParameterError(f"A_max rule must be default[:C], factor:C or fixed:N, got "
                                 f"{self.kind!r}")
        if not (isinstance(self.value, (int, float)) and math.isfinite(self.value)
                and self.value > 0):
            raise ParameterError(f"A_max rule {self.kind}: value must be a positive number, "
                                 f"got {self.value!r}")

    @classmethod
    def parse(cls, text: str) -> AmaxRule:
        """From ``"default"`` (``max(2 T, quadratic peak)``), ``"default:C"``
        (``max(C T, quadratic peak)``), ``"factor:C"`` (``C T``) or ``"fixed:N"`` (N m).

        Parameters
        ----------
        text : str
        """
        kind, _, val = str(text).partition(":")
        if kind == "default" and not val:
            return cls()
        try:
            return cls(kind, float(val))
        except ValueError:
            raise ParameterError(f"A_max rule {text!r}: expected default, factor:C or "
                                 f"fixed:N with a number") from None

    def __call__(self, torque: float, lr: float, bell=None) -> float:
        """``A_max`` of a cell, N m.

        Parameters
        ----------
        torque : float
            Nominal torque ``T``, N m.
        lr : float
            Yoke offset, m.
        bell : Bell, optional
            The bell the quadratic launch is derived for (None: the reference bell).
        """
        T = float(torque)
        if self.kind == "default":
            return max(self.value * T, QuadraticLaunch.for_bell(bell).peak(T, lr))
        if self.kind == "factor":
            return max(T, self.value * T)
        return max(T, float(self.value))

    def __str__(self):
        if self.kind == "default" and self.value == 2.0:
            return "default"
        return f"{self.kind}:{self.value:g}"


@dataclass(frozen=True)
class LandingOptions:
    """The candidates :func:`best_launch` enumerates.

    Attributes
    ----------
    factors : tuple of float
        Landing amplitudes ``f theta*`` tried, as fractions of the target
        amplitude ``theta*`` (dimensionless), in order.
    pushes : tuple of int
        Numbers ``m`` of landing pushes tried, in order.
    bisections : int
        Bisection steps on the landing amplitude (the bracket ``[0, A_max]``
        shrinks by ``2**bisections``).
    pumping_back, pumping_over : int
        Pumping-only candidates: stop pumping at the first turning point
        reaching ``theta*``, at up to ``pumping_back - 1`` earlier ones and at
        up to ``pumping_over`` later ones (overshoot, then decay at ``T``).
    pump_levels : tuple of float
        Pumping amplitudes tried, as fractions of ``A_max`` (at least ``T``),
        in order: a gentler pump catches the clapper on other swings.
    t_pump : float
        Longest pumping run looked at, s.
    quadratic : bool
        Try the reference quadratic launch last.
    """

    factors: tuple = (1.0, 0.98, 1.02, 0.96, 1.04, 0.93, 1.07, 0.9, 1.1, 0.85, 0.8)
    pushes: tuple = (1, 2, 3, 4, 5, 6)
    bisections: int = 10
    pumping_back: int = 2
    pumping_over: int = 2
    pump_levels: tuple = (1.0, 0.7, 0.5)
    t_pump: float = 120.0
    quadratic: bool = True

    def __post_init__(self):
        if not self.factors or any(not (0 < f < 10) for f in self.factors):
            raise ParameterError(f"LandingOptions.factors must be numbers in (0, 10), got "
                                 f"{self.factors!r}")
        if any(int(m) != m or m < 1 for m in self.pushes):
            raise ParameterError(f"LandingOptions.pushes must be integers >= 1, got "
                                 f"{self.pushes!r}")
        if int(self.bisections) != self.bisections or self.bisections < 1:
            raise ParameterError(f"LandingOptions.bisections must be an integer >= 1, got "
                                 f"{self.bisections!r}")
        if not self.pump_levels or any(not (0 < v <= 1) for v in self.pump_levels):
            raise ParameterError(f"LandingOptions.pump_levels must be fractions in (0, 1], "
                                 f"got {self.pump_levels!r}")
        if not (self.t_pump > 0 and math.isfinite(self.t_pump)):
            raise ParameterError(f"LandingOptions.t_pump must be a positive number of "
                                 f"seconds, got {self.t_pump!r}")


@dataclass(frozen=True)
class LaunchChoice:
    """What :func:`best_launch` chose for one cell.

    Attributes
    ----------
    status : {"ok", "missed"}
        ``ok``: the chosen launch is judged on the target scheme; ``missed``:
        no candidate was, and ``schedule`` is the fallback (constant drive).
    message : str
    kind : str
        One of :data:`LAUNCH_KINDS`.
    schedule : Schedule
        The launch (a :class:`~bellopt.sim.schedules.PiecewiseConstant` for
        ``landing`` and ``pumping``).
    launch_time : float
        When the amplitude is ``T`` for good, s (0 for constant drive).
    peak_torque : float
        Largest amplitude of the launch, N m.
    scheme : str
        The judged scheme under ``schedule``.
    target : str
    judged : object
        What the judge returned for ``schedule`` (e.g. a diagram row).
    candidates : int
        Launches judged (full runs).
    shots : int
        Short shooting runs.
    details : dict
        ``amax`` (N m); ``reach_time``: when pumping at ``amax`` from rest first
        swings to the target amplitude, s (inf: not within ``t_pump``; NaN:
        not looked at); for ``landing`` also ``factor``, ``pushes``,
        ``amplitude`` (N m).
    """

    status: str
    message: str
    kind: str
    schedule: Schedule
    launch_time: float
    peak_torque: float
    scheme: str
    target: str
    judged: object = None
    candidates: int = 0
    shots: int = 0
    details: dict = field(default_factory=dict)

    @property
    def rows(self) -> tuple:
        """``(t_start, t_end, amplitude)`` rows (s, s, N m); empty unless piecewise constant."""
        return tuple(self.schedule.rows) if isinstance(self.schedule, PiecewiseConstant) else ()

    def to_dict(self) -> dict:
        """JSON-ready summary (the judged object left out).

        Returns
        -------
        dict
        """
        return {"status": self.status, "message": self.message, "kind": self.kind,
                "launch_time": self.launch_time, "peak_torque": self.peak_torque,
                "scheme": self.scheme, "target": self.target, "candidates": self.candidates,
                "shots": self.shots, "rows": [list(r) for r in self.rows],
                "details": dict(self.details)}


def _turns(bell, lr, torque, schedule, t_end):
    """Times (s) and amplitudes ``|phi1|`` (rad) of the bell's turning points outside the zone."""
    sim = Simulator(bell, lr=lr, torque=torque, launch=schedule, options=NO_PASSAGES)
    sim.advance(t_end)
    ev = sim.events
    m = ev.kind == _TURN
    return ev.t[m], np.abs(ev.x_before[m, 0])


def pumping_turns(bell, *, lr: float, torque: float, amax: float, t_end: float = 120.0):
    """Turning points of the bell pumped from rest at ``amax`` throughout.

    Parameters
    ----------
    bell : Bell
    lr : float
        Yoke offset, m.
    torque : float
        Nominal torque ``T``, N m (unused while pumping; kept for the simulator).
    amax : float
        Pumping amplitude, N m.
    t_end : float
        Length of the run, s.

    Returns
    -------
    t, amplitude : ndarray, shape (n,)
        Times (s) and ``|phi1|`` (rad) of the turning points outside the motor zone.
    """
    return _turns(bell, lr, torque, PiecewiseConstant(((0.0, t_end + 1.0, float(amax)),)), t_end)


def _prefix(t0: float, amax: float) -> tuple:
    return ((0.0, t0, float(amax)),) if t0 > 0 else ()


def landing_launch(bell, *, lr: float, torque: float, amax: float, t_switch: float,
                   pushes: int, amplitude: float, bisections: int = 10):
    """Pump at ``amax`` until ``t_switch``, then land with ``pushes`` pushes of one
    amplitude chosen so that the ``pushes``-th turning point after ``t_switch`` has
    amplitude ``amplitude``.

    Parameters
    ----------
    bell : Bell
    lr : float
        Yoke offset, m.
    torque : float
        Nominal torque ``T``, N m (the drive after the landing).
    amax : float
        Pumping amplitude and bound of the landing amplitude, N m.
    t_switch : float
        End of the pumping: a turning point of the pumping run (bell outside
        the zone), s; 0 lands from rest.
    pushes : int
        Landing pushes ``m``.
    amplitude : float
        Wanted swing amplitude after the landing, rad.
    bisections : int
        Bisection steps on the landing amplitude in ``[0, amax]``.

    Returns
    -------
    schedule : PiecewiseConstant or None
        None if even ``amax`` does not reach ``amplitude`` in ``pushes`` pushes
        (or the bell does not swing out of the zone).
    landing_amplitude : float
        N m (NaN with None).
    shots : int
        Short simulator runs used.
    """
    pre = _prefix(t_switch, amax)
    horizon = 10.0 * pushes + 10.0  # s: a swing of the slowest bells takes < 10 s

    def shoot(a):
        t, amp = _turns(bell, lr, torque, PiecewiseConstant(pre + ((t_switch, t_switch + horizon
                                                                     + 1.0, a),)),
                        t_switch + horizon)
        k = np.nonzero(t > t_switch + 1e-9)[0]
        if len(k) < pushes:
            return math.nan, -math.inf
        return float(t[k[pushes - 1]]), float(amp[k[pushes - 1]])

    shots = 1
    t_hi, amp_hi = shoot(amax)
    if not amp_hi >= amplitude:
        return None, math.nan, shots
    lo, hi, t_land = 0.0, float(amax), t_hi
    for _ in range(int(bisections)):
        a = 0.5 * (lo + hi)
        t_a, amp_a = shoot(a)
        shots += 1
        if amp_a >= amplitude:
            hi, t_land = a, t_a
        else:
            lo = a
    # hi reaches the wanted amplitude; t_land is its turning point (bell outside the zone)
    return PiecewiseConstant(pre + ((t_switch, t_land, hi),)), hi, shots


def _choice(status, kind, schedule, judged, scheme, target, n_judged, shots, details,
            message, torque, lr):
    if isinstance(schedule, PiecewiseConstant) and schedule.rows:
        t_launch = float(schedule.rows[-1][1])
    elif isinstance(schedule, QuadraticLaunch):
        t_launch = float(schedule.D2 / schedule.D1)
    else:
        t_launch = 0.0
    return LaunchChoice(status=status, message=message, kind=kind, schedule=schedule,
                        launch_time=t_launch, peak_torque=float(schedule.peak(torque, lr)),
                        scheme=scheme, target=target, judged=judged, candidates=n_judged,
                        shots=shots, details=details)


def _family(bell, lr, torque, apump, theta, options):
    """Yield ``(kind, schedule, details, shots)``: landings and pumping at ``apump`` N m."""
    t, amp = pumping_turns(bell, lr=lr, torque=torque, amax=apump, t_end=options.t_pump)
    reach = np.nonzero(amp >= theta)[0]
    yield "reach", None, {"reach_time": float(t[reach[0]]) if len(reach) else math.inf}, 1
    for f in options.factors:
        hit = np.nonzero(amp >= f * theta)[0]
        if not len(hit):
            continue
        j = int(hit[0])
        for m in options.pushes:
            js = j - int(m)  # last pumped turning point (-1: land from rest)
            if js < -1 or (js >= 0 and amp[js] <= _ZONE):
                continue
            t0 = float(t[js]) if js >= 0 else 0.0
            sched, a, shots = landing_launch(bell, lr=lr, torque=torque, amax=apump,
                                             t_switch=t0, pushes=int(m), amplitude=f * theta,
                                             bisections=options.bisections)
            details = {"factor": f, "pushes": int(m), "amplitude": a, "pump": apump}
            yield ("landing", sched, details, shots) if sched is not None else \
                (None, None, {}, shots)
    if len(reach):
        for back in range(-int(options.pumping_over), int(options.pumping_back)):
            js = int(reach[0]) - back
            if 0 <= js < len(t):
                yield "pumping", PiecewiseConstant(((0.0, float(t[js]), float(apump)),)), \
                    {"pump": apump}, 0


def _landing_candidates(bell, lr, torque, amax, theta, options):
    """The family at every pumping level, strongest first (the first ``reach`` is at ``amax``)."""
    done = set()
    for k, level in enumerate(options.pump_levels):
        apump = max(float(torque), float(level) * float(amax))
        if apump in done:
            continue
        done.add(apump)
        for kind, sched, details, shots in _family(bell, lr, torque, apump, theta, options):
            if kind == "reach" and k > 0:
                kind = None
            yield kind, sched, details, shots


def best_launch(judge, *, bell, lr: float, torque: float, target: str, target_amplitude: float,
                amax: float, options: LandingOptions | None = None) -> LaunchChoice:
    """The first launch of the family (see the module notes) judged on ``target``.

    Parameters
    ----------
    judge : callable
        ``judge(schedule) -> (scheme, judged)``: runs the cell from rest with
        ``schedule`` and classifies it (e.g. a diagram cell's run at 2 minutes).
    bell : Bell
    lr : float
        Yoke offset, m.
    torque : float
        Nominal torque ``T``, N m.
    target : str
        The scheme to land on.
    target_amplitude : float
        Bell amplitude of the target motion, rad (NaN: only constant and
        quadratic are tried).
    amax : float
        Amplitude bound of the launch, N m.
    options : LandingOptions, optional

    Returns
    -------
    LaunchChoice
        ``status`` ``ok`` with the first launch on target, else ``missed`` with
        constant drive.
    """
    options = LandingOptions() if options is None else options
    n_judged, shots = 1, 0
    const = Constant()
    scheme0, judged0 = judge(const)
    common = {"target": target, "torque": torque, "lr": lr}
    if scheme0 == target:
        return _choice("ok", "constant", const, judged0, scheme0, n_judged=1, shots=0,
                       details={"amax": amax}, message="constant drive reaches the target",
                       **common)
    info = {"amax": amax, "reach_time": math.nan}
    if math.isfinite(target_amplitude) and target_amplitude > _ZONE:
        for kind, sched, details, s in _landing_candidates(bell, lr, torque, amax,
                                                           float(target_amplitude), options):
            shots += s
            if kind == "reach":
                info.update(details)
            if sched is None:
                continue
            n_judged += 1
            scheme, judged = judge(sched)
            if scheme == target:
                return _choice("ok", kind, sched, judged, scheme, n_judged=n_judged,
                               shots=shots, details=dict(info, **details),
                               message=f"{kind} launch {n_judged - 1} of the family",
                               **common)
    quad = QuadraticLaunch.for_bell(bell)
    if options.quadratic and quad.peak(torque, lr) <= amax * (1 + 1e-12):
        n_judged += 1
        scheme, judged = judge(quad)
        if scheme == target:
            return _choice("ok", "quadratic", quad, judged, scheme, n_judged=n_judged,
                           shots=shots, details=info,
                           message="only the quadratic launch reaches the target", **common)
    return _choice("missed", "constant", const, judged0, scheme0, n_judged=n_judged, shots=shots,
                   details=info, message=f"no launch of the family reached {target} "
                   f"({n_judged} judged); constant drive kept", **common)
