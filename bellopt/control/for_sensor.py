"""The launches a drive's sensor can run, each built around a nominal open-loop launch.

One place decides which kinds a sensor gets and how each is built, for ``solve``
and ``compare-launch`` alike:

- a zone switch (``"zone-switch"``): the zone-switch law
  (:mod:`bellopt.control.zone_switch`, its gains fitted on the uncertainty set's
  corners) and the closed loop that learns the bell from the switch's times
  (``switch_closed_loop``);
- an encoder (``"encoder"``, ``"encoder+microphone"``): the zone-switch law too
  (an encoder sees the zone) and the encoder closed loop (``closed_loop``; with a
  microphone its estimator also fits the strike times).
"""
from __future__ import annotations

from dataclasses import dataclass

from ..params import Bell, ParameterError
from .build import controller_from_schedule
from .estimator import EstimatorSettings
from .io import save_controller
from .zone_switch import fitted_zone_switch, save_zone_switch

__all__ = ["MICROPHONE_SIGMA", "SENSOR_KINDS", "SUFFIX", "SensorLaunch", "sensor_launches",
           "estimator_settings", "prior_spreads"]

#: Timing noise of a microphone that hears the clapper's strikes, s (``sensor =
#: "encoder+microphone"``).
MICROPHONE_SIGMA = 0.003
#: The launch kinds each sensor adds to the open-loop ones, in the order they are built.
SENSOR_KINDS = {"none": (), "zone-switch": ("zone_switch", "switch_closed_loop"),
                "encoder": ("zone_switch", "closed_loop"),
                "encoder+microphone": ("zone_switch", "closed_loop")}
#: How the file of each kind's launch is named (after a design's stem, or alone without
#: the leading ``_``).
SUFFIX = {"zone_switch": "_zone_switch.json", "switch_closed_loop": "_switch_controller.json",
          "closed_loop": "_controller.json"}


@dataclass(frozen=True)
class SensorLaunch:
    """One launch kind of a sensor: the launch, or why it could not be built.

    Attributes
    ----------
    kind : str
        ``"zone_switch"``, ``"switch_closed_loop"`` or ``"closed_loop"`` (a launch
        kind of :data:`bellopt.design.recommend.LAUNCH_KINDS`).
    launch : ZoneSwitchLaunch, ClosedLoopLaunch or None
        None when it could not be built.
    message : str
        How its gains were fitted (the zone-switch law), or why it is missing.
    """

    kind: str
    launch: object | None
    message: str = ""

    @property
    def suffix(self) -> str:
        """How its file's name ends after a design's stem (:data:`SUFFIX`)."""
        return SUFFIX[self.kind]

    @property
    def file_name(self) -> str:
        """Its file's name on its own (``zone_switch.json``, ``controller.json``...)."""
        return self.suffix.lstrip("_")

    def save(self, path) -> None:
        """Write the launch as JSON (the format ``bellopt launch`` reads)."""
        if self.kind == "zone_switch":
            save_zone_switch(self.launch, path)
        else:
            save_controller(self.launch, path)


def sensor_launches(bell: Bell, *, lr: float, torque: float, target: str, schedule,
                    amin: float, amax: float, sensor: str, uncertainty, seed: int = 0,
                    switch_noise: float | None = None, hold_settled: bool = False,
                    prior: tuple | None = None) -> tuple[SensorLaunch, ...]:
    """The launches a drive with ``sensor`` runs, around the open-loop ``schedule``.

    Parameters
    ----------
    bell : Bell
    lr, torque : float
        Yoke offset, m, and motor torque, N m.
    target : str
        The scheme the launch reaches.
    schedule : PiecewiseConstant
        The nominal open-loop launch (amplitude per zone pass, N m).
    amin, amax : float
        Its amplitude bounds, N m.
    sensor : str
        ``"none"`` (no launch), ``"zone-switch"``, ``"encoder"`` or
        ``"encoder+microphone"``.
    uncertainty : UncertaintySet
        The zone-switch law's gains are fitted on its corners.
    seed : int
        Of that fit.
    switch_noise : float or None
        The zone switch's timing noise, s (None: each launch's default).
    hold_settled : bool
        The zone-switch law holds its last push once the swing has settled.
    prior : tuple of float or None
        The closed loops' estimator prior spreads (None: their defaults).

    Returns
    -------
    tuple of SensorLaunch
        The kinds of :data:`SENSOR_KINDS`, in that order; empty for ``"none"``.

    Raises
    ------
    ValueError
        For a sensor not in :data:`SENSOR_KINDS`.
    """
    if sensor not in SENSOR_KINDS:
        raise ValueError(f"unknown sensor {sensor!r}; one of {', '.join(SENSOR_KINDS)}")
    out = []
    for kind in SENSOR_KINDS[sensor]:
        if kind == "zone_switch":
            out.append(_zone_switch(bell, lr, torque, target, schedule, amin, amax,
                                    uncertainty, seed, switch_noise, hold_settled))
            continue
        mic = MICROPHONE_SIGMA if sensor.endswith("microphone") else 0.0
        est = estimator_settings(kind, microphone=mic, switch_noise=switch_noise, prior=prior)
        out.append(_controller(bell, lr, torque, target, schedule, amin, amax, est, kind))
    return tuple(out)


def estimator_settings(kind: str, *, microphone: float = 0.0, switch_noise: float | None = None,
                       prior=None) -> EstimatorSettings:
    """The estimator of a closed loop: ``"closed_loop"`` (an encoder) or
    ``"switch_closed_loop"`` (it learns the bell from a zone switch's times).

    Parameters
    ----------
    kind : str
        ``"closed_loop"`` or ``"switch_closed_loop"``.
    microphone : float, optional
        The strike times' timing noise, s (0: no microphone); encoder loop only.
    switch_noise : float or None, optional
        The zone switch's timing noise, s (None: the estimator's default); switch loop only.
    prior : tuple of float or None, optional
        The prior spreads (None: the estimator's defaults; see :func:`prior_spreads`).
    """
    spreads = {} if prior is None else {"prior": tuple(prior)}
    if kind == "switch_closed_loop":
        noise = EstimatorSettings().switch_noise if switch_noise is None else switch_noise
        return EstimatorSettings(sensor="zone-switch", switch_noise=noise, **spreads)
    if kind != "closed_loop":
        raise ValueError(f"not a closed loop: {kind!r}")
    return EstimatorSettings(sigma_impact=microphone, **spreads)


def prior_spreads(uset) -> tuple:
    """A closed loop's prior spreads: the uncertainty set's ranges where they are wider
    than the estimator's defaults, never narrower.

    An identification's intervals hold only if its held parameters were right: a
    controller started from a bell identified with ``k`` held 30 % low (``D_c`` 50 % high,
    its interval +-0.4 %) refused the true bell with those intervals as spreads, and
    launched it in 31.57 s (optimum 31.56 s) with the defaults, learning ``D_c`` to 1 %.
    """
    base = EstimatorSettings()
    return tuple(max(uset.mapping.get(p, 0.0), s) for p, s in zip(base.parameters, base.prior))


def _zone_switch(bell, lr, torque, target, schedule, amin, amax, uncertainty, seed, noise,
                 hold_settled) -> SensorLaunch:
    try:
        fit = fitted_zone_switch(bell, lr=lr, torque=torque, target=target, schedule=schedule,
                                 amin=amin, amax=amax, uncertainty=uncertainty, seed=seed,
                                 noise=noise, hold_settled=hold_settled)
    except Exception as exc:  # noqa: BLE001 - a launch that cannot be built is a note
        return SensorLaunch("zone_switch", None, f"{type(exc).__name__}: {exc}")
    return SensorLaunch("zone_switch", fit.launch, fit.message)


def _controller(bell, lr, torque, target, schedule, amin, amax, est, kind) -> SensorLaunch:
    try:
        ctl = controller_from_schedule(bell, lr=lr, torque=torque, target=target,
                                       schedule=schedule, amin=amin, amax=amax, estimator=est)
    except ParameterError as exc:
        return SensorLaunch(kind, None, str(exc))
    return SensorLaunch(kind, ctl)
