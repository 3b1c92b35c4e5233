"""A launch for a drive whose only sensor is its zone switch.

The switch is closed while the bell is in the motor zone (``|phi1| <=``
:attr:`~bellopt.params.Bell.motor_zone`), so the drive knows only the times at
which the bell enters and leaves the zone. The time a full crossing takes
measures the bell's speed at the bottom, hence its energy. The launch
(:class:`ZoneSwitchLaunch`) decides each push's amplitude when the push
starts (a zone entry; at rest, ``t = 0``), from the timing of the passes so
far:

``A_k = clip(a_k + gain * T * e + I_k, amin, amax)``,
``e = dz(mean(tau) - mean(tau_nom), deadband) / mean(tau_nom)``

with ``a_k`` the nominal open-loop optimum's amplitude of push ``k`` (``T``
after its last push), ``mean(tau)`` the mean measured duration of the last
``n_average`` full crossings (whole periods, switch timing noise included),
``mean(tau_nom)`` the same crossings' on the nominal bell under the optimum
(after its end: the target orbit's, by parity, since the two directions of
an asymmetric orbit differ), ``dz`` a dead zone (errors within ``deadband``
count as zero, so the timing noise does not push the nominal bell about)
and ``I_k`` an optional integral term (``gain_i``). During the plan the gain
is ``gain_plan``. A bell slower at the bottom than the nominal one at the
same pass gets a harder push. ``n_feedback`` pushes after the plan the drive
holds the mean of the last ``n_hold`` commanded amplitudes for good (a
constant amplitude, so the bell settles strictly periodic despite the noise),
or earlier with ``hold_sigmas``, once neither the amplitudes nor the crossing
times show a trend beyond their scatter (for a noisy switch).

Why a feedback on the crossing time: the motor's work per pass (torque times
zone angle) does not depend on the swing's speed, so under a fixed time table
only the bearing damping pulls a plant that the launch left off its own
orbit back to it, at the orbit's slowest Floquet multiplier (0.98 per period
on the flying clapper). With the push made to depend on the crossing time,
the energy error decays at a rate the gain sets.

A push that starts at a motor reversal inside the zone (a turn the switch
does not see; the motor, whose direction follows the bell's, does) takes the
plan's amplitude during the plan and keeps the current one after it. The
gains are fitted offline by :func:`fit_zone_switch`, a derivative-free search
judged by simulation on selection plants.
"""
from __future__ import annotations

import math
import time
import zlib
from dataclasses import dataclass, field, replace

import numpy as np

from .._io import write_json
from ..classify import classify
from ..params import Bell, ParameterError
from ..robust.evaluate import _local_pool_map
from ..robust.uncertainty import nominal_plant, sample_plants
from ..sim.events import EVENT_KINDS
from ..sim.simulator import SimulationOptions, Simulator, simulate
from .build import push_plan
from .staged import run_staged, table

__all__ = [
    "GAIN_GRID",
    "ZONE_SWITCH_VERSION",
    "ZoneSwitchFit",
    "ZoneSwitchLaunch",
    "ZoneSwitchResult",
    "crossings",
    "fit_zone_switch",
    "fitted_zone_switch",
    "load_zone_switch",
    "noisy_switch",
    "save_zone_switch",
    "zone_switch_from_dict",
    "zone_switch_from_schedule",
    "zone_switch_to_dict",
]

#: Format version of ``zone_switch.json``.
ZONE_SWITCH_VERSION = 1
#: Length of the held row, s (longer than any judged run).
_HOLD_END = 1.0e6
_ENTER, _EXIT = EVENT_KINDS.index("zone_enter"), EVENT_KINDS.index("zone_exit")
_OPTS = SimulationOptions(record_zero_passages=False, record_turns=False)


def crossings(events) -> np.ndarray:
    """Durations of the full zone crossings in an event log, s.

    A crossing is a zone entry followed by a zone exit on the other side (a bell
    that turned inside the zone leaves on the side it came in by and is not a
    crossing: its duration says nothing about its speed at the bottom).

    Parameters
    ----------
    events : EventLog
        Any events; only zone entries and exits are read.

    Returns
    -------
    ndarray, shape (n,)
        One duration per crossing, in time order, s.
    """
    mask = (events.kind == _ENTER) | (events.kind == _EXIT)
    t, k, s = events.t[mask], events.kind[mask], events.side[mask]
    out = []
    for i in range(len(t) - 1):
        if k[i] == _ENTER and k[i + 1] == _EXIT and s[i] != s[i + 1]:
            out.append(t[i + 1] - t[i])
    return np.array(out, float)


def _switch_times(events):
    """``(t_enter, t_exit, is_crossing)`` of every stay in the zone, in time order."""
    mask = (events.kind == _ENTER) | (events.kind == _EXIT)
    t, k, s = events.t[mask], events.kind[mask], events.side[mask]
    out = []
    for i in range(len(t) - 1):
        if k[i] == _ENTER and k[i + 1] == _EXIT:
            out.append((float(t[i]), float(t[i + 1]), bool(s[i] != s[i + 1])))
    return out


@dataclass
class ZoneSwitchResult:
    """A zone-switch launch on one plant.

    Attributes
    ----------
    status : str
        ``"ok"`` (settled on the target), ``"not_reached"`` or ``"failed"``.
    message : str
    label : str
        The plant's label.
    schedule : PiecewiseConstant
        What the plant received (gain times commanded; the held amplitude's row last).
    commanded : list of (float, float, float)
        The commanded rows, s, s, N m.
    hold : float
        The held commanded amplitude, N m (NaN: none).
    transient_time : float
        s (NaN if the end of the run is not periodic).
    scheme_2min, scheme_settled : str
    pushes : list of dict
        Per push: ``k``, ``t`` (s), ``commanded`` (N m), ``tau`` (measured crossing, s,
        NaN before the first), ``tau_nom`` (s), ``phase`` (``"plan"``, ``"feedback"``,
        ``"hold"``).
    wall_time : float
        s.
    """

    status: str
    message: str
    label: str
    schedule: object
    commanded: list
    hold: float = math.nan
    transient_time: float = math.nan
    scheme_2min: str = ""
    scheme_settled: str = ""
    pushes: list = field(default_factory=list)
    wall_time: float = 0.0

    def to_dict(self) -> dict:
        """JSON-ready.

        Returns
        -------
        dict
        """
        return {"status": self.status, "message": self.message, "label": self.label,
                "transient_time": self.transient_time, "scheme_2min": self.scheme_2min,
                "scheme_settled": self.scheme_settled, "hold": self.hold,
                "schedule": [list(r) for r in self.schedule.rows],
                "commanded": [list(r) for r in self.commanded], "pushes": self.pushes,
                "wall_time": self.wall_time}

    def to_pandas(self):
        """One row per push.

        Returns
        -------
        pandas.DataFrame
        """
        import pandas as pd

        return pd.DataFrame(self.pushes)


class _Law:
    """The drive's memory during one launch."""

    def __init__(self, zs: ZoneSwitchLaunch, rng):
        self.zs, self.rng = zs, rng
        self.amp = zs.plan[0] if zs.plan else zs.torque
        self.cross = []        # measured crossing durations, s
        self.n_seen = 0        # zone stays already read
        self.done = False
        self.integral = 0.0    # N m
        self.hold = math.nan
        self.log = []

    def _read(self, events):
        stays = _switch_times(events)
        for a, b, full in stays[self.n_seen:]:
            if full:
                sig = self.zs.timing_noise
                na, nb = (self.rng.normal(0.0, sig, 2) if sig > 0 else (0.0, 0.0))
                self.cross.append((b + nb) - (a + na))
        self.n_seen = len(stays)

    def __call__(self, k, meas, rows):
        zs = self.zs
        if self.done:
            return None
        entry = meas.t <= 0.0 or abs(abs(meas.phi1) - zs.bell.motor_zone) < 1e-6
        self._read(meas.events)
        j = len(self.cross) - 1
        tau = self.cross[-1] if self.cross else math.nan
        tau_nom = zs.nominal_crossing(j) if j >= 0 else math.nan
        in_plan = k < len(zs.plan)
        phase = "plan" if in_plan else "feedback"
        if k >= zs.max_pushes:
            self._finish(self.amp)
            self._record(k, meas, None, tau, tau_nom, "hold")
            return None
        if not in_plan and (k >= len(zs.plan) + zs.n_feedback
                            or (entry and self._settled(k, rows))):
            # the mean of the last commanded amplitudes averages out the timing noise
            self._finish(float(np.mean([r[2] for r in rows[-zs.n_hold:]])))
            self._record(k, meas, self.hold, tau, tau_nom, "hold")
            return None
        if entry:
            base = zs.plan[k] if in_plan else zs.torque
            e = 0.0
            m = min(zs.n_average, j + 1 - (j + 1) % 2)
            if m >= 2:  # whole periods: the two directions of an asymmetric orbit differ
                ref = float(np.mean([zs.nominal_crossing(j - i) for i in range(m)]))
                d = float(np.mean(self.cross[j - m + 1:j + 1])) - ref
                e = math.copysign(max(abs(d) - zs.deadband, 0.0), d) / ref
            if in_plan:
                self.amp = base + zs.gain_plan * zs.torque * e
            else:
                self.integral += zs.gain_i * zs.torque * e
                self.amp = base + self.integral + zs.gain * zs.torque * e
            self.amp = float(np.clip(self.amp, zs.amin, zs.amax))
        elif in_plan:  # a reversal inside the zone: the motor, which follows the bell, sees it
            self.amp = float(np.clip(zs.plan[k], zs.amin, zs.amax))
        self._record(k, meas, self.amp, tau, tau_nom, phase)
        return self.amp

    def _settled(self, k, rows):
        """Whether the feedback has done its work: over the last two windows of ``n_hold``
        pushes after the plan, neither the commanded amplitude nor the period-mean
        crossing time moved by more than ``hold_sigmas`` standard errors (their own
        scatter, the timing noise's); ``hold_sigmas = 0``: never (hold by count)."""
        zs, n = self.zs, self.zs.n_hold
        if (zs.hold_sigmas <= 0 or n < 2 or k - len(zs.plan) < 2 * n
                or len(self.cross) < 2 * n):
            return False
        amps = np.array([r[2] for r in rows[-2 * n:]], float)
        # whole periods (pairs of crossings): the two directions of an asymmetric orbit differ
        periods = np.array(self.cross[-2 * n:], float).reshape(-1, 2).mean(axis=1)
        return (_no_trend(amps, zs.hold_sigmas, 1e-9 * zs.torque)
                and _no_trend(periods, zs.hold_sigmas, 1e-12))

    def _finish(self, amp):
        self.done = True
        self.hold = float(np.clip(amp, self.zs.amin, self.zs.amax))

    def _record(self, k, meas, amp, tau, tau_nom, phase):
        self.log.append({"k": k, "t": meas.t, "commanded": amp, "tau": tau,
                         "tau_nom": tau_nom, "phase": phase})


def _no_trend(x, sigmas, floor):
    """Whether the means of the two halves of ``x`` differ by at most ``sigmas`` standard
    errors of that difference (or ``floor``, for a series without scatter)."""
    a, b = np.array_split(np.asarray(x, float), 2)
    se = math.sqrt(np.var(a, ddof=1) / len(a) + np.var(b, ddof=1) / len(b))
    return abs(float(np.mean(b) - np.mean(a))) <= max(sigmas * se, floor)


@dataclass(frozen=True)
class ZoneSwitchLaunch:
    """A zone-switch launch for one nominal bell, ``l_r`` and ``T``.

    Attributes
    ----------
    bell : Bell
        Nominal bell.
    lr : float
        Nominal yoke offset, m.
    torque : float
        ``T``, N m.
    target : str
        Target ringing scheme.
    amin, amax : float
        Bounds of every commanded amplitude, N m.
    plan : tuple of float
        The nominal optimum's commanded amplitude per push, N m.
    tau_nom : tuple of float
        Duration of each full crossing of the nominal bell under the plan, s; the
        last two are the target orbit's (one per direction).
    gain_plan : float
        Feedback gain during the plan: amplitude change per relative crossing-time
        error, in units of ``T`` (dimensionless).
    gain : float
        The same after the plan.
    gain_i : float
        Integral gain after the plan: the held correction grows by ``gain_i * T *
        error`` per push, so the bell is brought to the target's crossing time
        (dimensionless).
    n_average : int
        Crossings whose mean duration the law compares (even: whole periods; fewer
        early in the launch).
    deadband : float
        Errors of the period-mean crossing time up to this are taken as zero, s (about
        three times the noise of that mean, so the nominal bell is not pushed about by
        the timing noise).
    n_feedback : int
        Pushes under feedback after the plan; then the amplitude is held.
    n_hold : int
        The held amplitude is the mean of the last ``n_hold`` commanded ones.
    hold_sigmas : float
        Hold earlier, once the feedback has settled: when, over the last ``2 n_hold``
        pushes after the plan, neither the commanded amplitude nor the period-mean
        crossing time has moved between the two halves by more than ``hold_sigmas``
        standard errors of their own scatter (0: hold after ``n_feedback`` pushes only).
    max_pushes : int
        Pushes at most before the amplitude is held anyway.
    timing_noise : float
        Standard deviation of the switch's timing noise on every opening and closing, s
        (a property of the drive, used when the launch is simulated).
    seed : int
        Seed of the timing noise (combined with the plant's label).
    """

    bell: Bell
    lr: float
    torque: float
    target: str
    amin: float
    amax: float
    plan: tuple
    tau_nom: tuple
    gain_plan: float = 0.0
    gain: float = 24.0
    gain_i: float = 0.0
    deadband: float = 3e-4
    n_average: int = 4
    n_feedback: int = 200
    n_hold: int = 30
    hold_sigmas: float = 0.0
    max_pushes: int = 400
    timing_noise: float = 1e-4
    seed: int = 0
    name = "zone_switch"

    def nominal_crossing(self, j: int) -> float:
        """Duration of crossing ``j`` (0-based) of the nominal bell, s.

        Parameters
        ----------
        j : int
            Crossing index; past the stored ones, the orbit's of the same parity.

        Returns
        -------
        float
        """
        n = len(self.tau_nom)
        if j < n:
            return float(self.tau_nom[j])
        return float(self.tau_nom[n - 2 + (j - n) % 2])

    def with_gains(self, **kw) -> ZoneSwitchLaunch:
        """A copy with other settings (``gain_plan``, ``gain``, ``gain_i``, ...).

        Parameters
        ----------
        **kw
            Field values.

        Returns
        -------
        ZoneSwitchLaunch
        """
        return replace(self, **kw)

    def _rng(self, plant):
        label = getattr(plant, "label", "")
        return np.random.default_rng([int(self.seed), zlib.crc32(str(label).encode())])

    def _launch(self, plant):
        g = float(plant.torque_gain)
        sim = Simulator(plant.bell, lr=plant.lr, torque=g * self.torque, options=_OPTS)
        law = _Law(self, self._rng(plant))
        run = run_staged(sim, law, gain=g, max_pushes=self.max_pushes + 1)
        rows = list(run.rows)
        if not law.done:  # the bell stopped coming back (a failed launch): hold what it had
            law._finish(rows[-1][2] if rows else self.torque)
        t_end = rows[-1][1] if rows else 0.0
        rows.append((t_end, _HOLD_END, law.hold))
        return rows, law

    def realise(self, plant, torque):
        """Run the launch on ``plant`` and return what the plant received.

        Parameters
        ----------
        plant : Plant
            ``.bell``, ``.lr`` (m), ``.torque_gain``, ``.label``.
        torque : float
            Commanded ``T``, N m (must be the launch's).

        Returns
        -------
        PiecewiseConstant
            Gain times the commanded amplitudes, the held amplitude's row last.
        """
        self._check_torque(torque)
        rows, _ = self._launch(plant)
        return table(rows, float(plant.torque_gain))

    def _check_torque(self, torque):
        if not math.isclose(float(torque), self.torque, rel_tol=1e-9):
            raise ParameterError(f"the zone-switch launch was made for T = {self.torque:g} N m, "
                                 f"not T = {float(torque):g} N m")

    def run(self, plant, *, t_end: float = 2400.0, t_perceived: float = 120.0):
        """The launch on ``plant`` from rest, judged like any launch.

        Parameters
        ----------
        plant : Plant
        t_end : float
            Length of the run judged settled, s.
        t_perceived : float
            Time of the perceived judgement, s.

        Returns
        -------
        ZoneSwitchResult
        """
        start = time.perf_counter()
        rows, law = self._launch(plant)
        g = float(plant.torque_gain)
        sched = table(rows, g)
        res = simulate(plant.bell, lr=plant.lr, torque=g * self.torque, t_end=t_perceived,
                       launch=sched)
        c2 = classify(res, judge="perceived")
        res = simulate(plant.bell, lr=plant.lr, torque=g * self.torque, t_end=t_end,
                       launch=sched)
        c = classify(res)
        reached = (res.status == "ok" and c.scheme == self.target and c2.scheme == self.target
                   and math.isfinite(c.transient_time))
        status = "ok" if reached else ("failed" if res.status != "ok" else "not_reached")
        n = len(rows) - 1
        msg = (f"{n} pushes, then {law.hold:.4g} N m held; transient {c.transient_time:.4g} s "
               f"onto {c.scheme}" if reached else
               f"target {self.target} not reached: run {res.status}, 2 min {c2.scheme}, "
               f"settled {c.scheme}")
        return ZoneSwitchResult(status=status, message=msg, label=getattr(plant, "label", ""),
                                schedule=sched, commanded=rows, hold=law.hold,
                                transient_time=float(c.transient_time), scheme_2min=c2.scheme,
                                scheme_settled=c.scheme, pushes=law.log,
                                wall_time=time.perf_counter() - start)


def noisy_switch(noise: float | None = None, *, hold_settled: bool = False) -> dict:
    """:class:`ZoneSwitchLaunch` settings for a drive's switch.

    Parameters
    ----------
    noise : float or None
        Timing noise on every opening and closing, s; the dead band is three times it
        (None: the launch's defaults).
    hold_settled : bool
        Hold once the feedback has settled (``hold_sigmas = 2``, ``n_hold = 10``: the
        settings measured on a 1 ms switch) instead of after ``n_feedback`` pushes.

    Returns
    -------
    dict
        Keyword arguments of :func:`zone_switch_from_schedule`.
    """
    out = {}
    if noise is not None:
        out.update(timing_noise=float(noise), deadband=3.0 * float(noise))
    if hold_settled:
        out.update(hold_sigmas=2.0, n_hold=10)
    return out


def zone_switch_from_schedule(bell, *, lr: float, torque: float, target: str, schedule,
                              amin: float, amax: float, **settings) -> ZoneSwitchLaunch:
    """A :class:`ZoneSwitchLaunch` around the nominal open-loop optimum ``schedule``.

    Parameters
    ----------
    bell : Bell
    lr : float
        m.
    torque : float
        ``T``, N m.
    target : str
        The schedule's replay must settle in it.
    schedule : PiecewiseConstant
        The nominal optimum (``bellopt optimize``'s ``schedule.csv``).
    amin, amax : float
        Amplitude bounds, N m.
    **settings
        Other fields of :class:`ZoneSwitchLaunch` (gains, ``timing_noise``, ...).

    Returns
    -------
    ZoneSwitchLaunch

    Raises
    ------
    ParameterError
        If the replay does not settle in ``target`` or leaves the bounds.
    """
    t_last = schedule.rows[-1][1] if schedule.rows else 0.0
    run = simulate(bell, lr=lr, torque=torque, t_end=max(600.0, t_last + 300.0),
                   launch=schedule)
    c = classify(run)
    if c.scheme != target:
        raise ParameterError(f"the nominal launch settles in {c.scheme}, not {target}")
    tau = crossings(run.events)
    if len(tau) < 2:
        raise ParameterError("the nominal launch does not cross the motor zone twice")
    plan = push_plan(bell, lr=lr, torque=torque, schedule=schedule)
    if not all(amin - 1e-9 <= a <= amax + 1e-9 for a in plan):
        raise ParameterError(f"the nominal launch leaves the bounds [{amin:g}, {amax:g}] N m")
    plan = tuple(float(np.clip(a, amin, amax)) for a in plan)
    return ZoneSwitchLaunch(bell=bell, lr=float(lr), torque=float(torque), target=target,
                            amin=float(amin), amax=float(amax), plan=plan,
                            tau_nom=_nominal_taus(run.events, tau, t_last), **settings)


def _nominal_taus(events, tau, t_last, tail=60.0):
    """The crossings up to ``tail`` s after the plan, then the run's last two (the orbit's)."""
    stays = [s for s in _switch_times(events) if s[2]]
    keep = [d for (a, _, _), d in zip(stays, tau) if a <= t_last + tail]
    n = len(keep)
    if n % 2 != len(tau) % 2:  # the last two keep their parity: crossing j follows j - 2
        keep = keep[:-1] if n else keep
    return tuple(float(v) for v in keep) + tuple(float(v) for v in tau[-2:])


_KIND = "bellopt zone-switch launch"
_SETTINGS = ("gain_plan", "gain", "gain_i", "deadband", "n_average", "n_feedback", "n_hold",
             "hold_sigmas", "max_pushes", "timing_noise", "seed")


def zone_switch_to_dict(zs: ZoneSwitchLaunch) -> dict:
    """JSON-ready description of a zone-switch launch (with the format version).

    Parameters
    ----------
    zs : ZoneSwitchLaunch

    Returns
    -------
    dict
    """
    import dataclasses

    bell = {f.name: getattr(zs.bell, f.name) for f in dataclasses.fields(zs.bell)}
    return {"kind": _KIND, "version": ZONE_SWITCH_VERSION, "name": zs.name, "bell": bell,
            "lr": zs.lr, "torque": zs.torque, "target": zs.target, "amin": zs.amin,
            "amax": zs.amax, "plan": list(zs.plan), "tau_nom": list(zs.tau_nom),
            "law": "A_k = clip(a_k + gain * T * (tau - tau_nom) / tau_nom, amin, amax)",
            "settings": {k: getattr(zs, k) for k in _SETTINGS}}


def zone_switch_from_dict(d: dict, *, where: str = "zone_switch") -> ZoneSwitchLaunch:
    """Inverse of :func:`zone_switch_to_dict`.

    Parameters
    ----------
    d : dict
    where : str
        Names the source in error messages.

    Returns
    -------
    ZoneSwitchLaunch

    Raises
    ------
    ParameterError
        On a missing key, another version or an invalid value.
    """
    if not isinstance(d, dict) or d.get("kind") != _KIND:
        raise ParameterError(f"{where}: not a bellopt zone-switch launch file")
    if d.get("version") != ZONE_SWITCH_VERSION:
        raise ParameterError(f"{where}: zone-switch file version {d.get('version')!r}; this "
                             f"bellopt reads version {ZONE_SWITCH_VERSION}")
    try:
        s = d["settings"]
        unknown = set(s) - set(_SETTINGS)
        if unknown:
            raise ParameterError(f"{where}: unknown setting(s) {', '.join(sorted(unknown))}")
        zs = ZoneSwitchLaunch(bell=Bell(**d["bell"]), lr=float(d["lr"]),
                              torque=float(d["torque"]), target=str(d["target"]),
                              amin=float(d["amin"]), amax=float(d["amax"]),
                              plan=tuple(float(a) for a in d["plan"]),
                              tau_nom=tuple(float(a) for a in d["tau_nom"]), **s)
    except KeyError as exc:
        raise ParameterError(f"{where}: missing key {exc}") from None
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{where}: {exc}") from None
    if len(zs.tau_nom) < 2 or min(zs.tau_nom) <= 0 or zs.timing_noise < 0 or zs.n_hold < 1:
        raise ParameterError(f"{where}: need >= 2 positive tau_nom, timing_noise >= 0, "
                             f"n_hold >= 1")
    return zs


def save_zone_switch(zs: ZoneSwitchLaunch, path) -> None:
    """Write a zone-switch launch as JSON (atomically).

    Parameters
    ----------
    zs : ZoneSwitchLaunch
    path : str or Path
    """
    # every digit: the drive reads the law back and must act exactly as computed
    write_json(path, zone_switch_to_dict(zs), digits=None)


def load_zone_switch(path) -> ZoneSwitchLaunch:
    """Read a file written by :func:`save_zone_switch`.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    ZoneSwitchLaunch

    Raises
    ------
    ParameterError
        Unreadable, not JSON, or not a zone-switch file.
    """
    import json
    from pathlib import Path

    path = Path(path)
    try:
        d = json.loads(path.read_text())
    except FileNotFoundError:
        raise ParameterError(f"{path}: no such zone-switch file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ParameterError(f"{path}: cannot read zone-switch file ({exc})") from None
    return zone_switch_from_dict(d, where=str(path))


#: Gains tried by :func:`fit_zone_switch`: ``(gain_plan, gain)`` in units of ``T``. The
#: last, feedback during the plan only and then ``T``, lets each plant settle on its own
#: orbit at ``T``: where schemes coexist (the double kiss) the feedback after the plan,
#: which brings every plant to the nominal bell's crossing time, sends some into another.
GAIN_GRID = ((0.0, 12.0), (0.0, 24.0), (0.0, 48.0), (12.0, 24.0), (12.0, 0.0))


@dataclass(frozen=True)
class ZoneSwitchFit:
    """What :func:`fit_zone_switch` returns.

    Attributes
    ----------
    status : str
        ``"ok"``, or ``"missed"`` when every tried gain misses a selection plant.
    message : str
    launch : ZoneSwitchLaunch
        With the kept gains.
    trials : tuple of dict
        Per tried gain pair: ``gain_plan, gain, worst, nominal, missed, score`` (s).
    wall_time : float
        s.
    """

    status: str
    message: str
    launch: ZoneSwitchLaunch
    trials: tuple
    wall_time: float

    def to_dict(self) -> dict:
        """JSON-ready (the launch as :func:`zone_switch_to_dict`).

        Returns
        -------
        dict
        """
        return {"status": self.status, "message": self.message,
                "launch": zone_switch_to_dict(self.launch), "trials": list(self.trials),
                "wall_time": self.wall_time}

    def to_pandas(self):
        """One row per tried gain pair.

        Returns
        -------
        pandas.DataFrame
        """
        import pandas as pd

        return pd.DataFrame(list(self.trials))


def _judge_one(task):
    zs, plant, t_end = task
    try:
        r = zs.run(plant, t_end=t_end)
    except Exception:  # noqa: BLE001 - a failing plant counts as missed
        return math.inf
    return r.transient_time if r.status == "ok" else math.inf


def fit_zone_switch(zs: ZoneSwitchLaunch, plants, *, grid=GAIN_GRID, t_end: float = 900.0,
                    workers: int = 1, nominal_weight: float = 0.1) -> ZoneSwitchFit:
    """Choose the gains by simulation: the smallest worst transient over ``plants``.

    Every gain pair of ``grid`` is run on the nominal plant and on every plant
    (with the launch's switch timing noise); the pair with the fewest missed
    plants is kept, then the one with the smallest score: the worst transient
    over the plants it reaches plus ``nominal_weight`` times the nominal one. A
    derivative-free search: the transient time is a step function of the gains.

    Parameters
    ----------
    zs : ZoneSwitchLaunch
        From :func:`zone_switch_from_schedule`; its other settings are kept.
    plants : sequence of Plant
        Selection plants, e.g. the uncertainty set's corners.
    grid : sequence of (float, float)
        ``(gain_plan, gain)`` pairs, units of ``T``.
    t_end : float
        Length of each judged run, s.
    workers : int
        Worker processes.
    nominal_weight : float
        Weight of the nominal transient in the score.

    Returns
    -------
    ZoneSwitchFit
    """
    start = time.perf_counter()
    everyone = [nominal_plant(zs.bell, zs.lr)] + list(plants)
    cands = [zs.with_gains(gain_plan=float(gp), gain=float(g)) for gp, g in grid]
    tasks = [(c, p, float(t_end)) for c in cands for p in everyone]
    times = _local_pool_map(_judge_one, tasks, workers)
    trials, best = [], None
    for i, c in enumerate(cands):
        t = np.array(times[i * len(everyone):(i + 1) * len(everyone)], float)
        worst = float(np.max(t))
        missed = int(np.count_nonzero(~np.isfinite(t)))
        reached = t[np.isfinite(t)]
        score = (float(np.max(reached)) if len(reached) else math.inf) \
            + nominal_weight * (float(t[0]) if math.isfinite(t[0]) else 1e3)
        trials.append({"gain_plan": c.gain_plan, "gain": c.gain, "nominal": float(t[0]),
                       "worst": worst, "missed": missed, "score": score})
        if best is None or (missed, score) < best[0]:
            best = ((missed, score), c, trials[-1])
    _, kept, row = best
    ok = math.isfinite(row["worst"])
    msg = (f"gains {kept.gain_plan:g} / {kept.gain:g} T: worst {row['worst']:.4g} s, nominal "
           f"{row['nominal']:.4g} s over {len(everyone)} plants" if ok else
           f"every gain pair misses a plant (best misses {row['missed']})")
    return ZoneSwitchFit(status="ok" if ok else "missed", message=msg, launch=kept,
                         trials=tuple(trials), wall_time=time.perf_counter() - start)


def fitted_zone_switch(bell, *, lr: float, torque: float, target: str, schedule, amin: float,
                       amax: float, uncertainty, seed: int = 0, noise: float | None = None,
                       hold_settled: bool = False, workers: int = 2) -> ZoneSwitchFit:
    """The zone-switch launch around ``schedule`` for a drive's switch, its gains fitted on
    the uncertainty set's corners: what ``optimize --zone-switch`` and ``solve`` write.

    Parameters
    ----------
    bell, lr, torque, target, schedule, amin, amax
        As for :func:`zone_switch_from_schedule` (m, N m).
    uncertainty : UncertaintySet
        Its corners are the selection plants.
    seed : int
        Seed of the plant sample.
    noise, hold_settled
        The switch (:func:`noisy_switch`).
    workers : int
        Worker processes of the fit.

    Returns
    -------
    ZoneSwitchFit
        ``.launch`` is the fitted launch.
    """
    zs = zone_switch_from_schedule(bell, lr=lr, torque=torque, target=target, schedule=schedule,
                                   amin=amin, amax=amax,
                                   **noisy_switch(noise, hold_settled=hold_settled))
    corners = sample_plants(uncertainty, bell, lr, n=2 ** len(uncertainty.corners()), seed=seed)
    return fit_zone_switch(zs, corners, workers=workers)
