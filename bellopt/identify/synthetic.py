"""Recordings a sensor would make of a model bell: for planning a recording before
going up the tower, for trying :func:`~bellopt.identify.identify` out, and for the
identification benchmark.

A :class:`Sensor` says how the bell's angle is sampled and spoilt (rate, counts,
noise, gaps, where its zero sits) and how well a microphone times the strikes;
:func:`synthetic_recording` simulates a swing-down or a constant-drive start of a
bell and records it through one; :func:`record` puts an angle already simulated
through one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control.staged import audible
from ..params import Bell, ParameterError
from .fit import IdentifyOptions, _start_state, model_angles
from .recording import Recording

__all__ = ["ENCODER", "VIDEO", "Sensor", "record", "synthetic_recording", "true_swing"]

#: Length of each gap a video tracker leaves, s.
GAP_LENGTH = 2.0


@dataclass(frozen=True)
class Sensor:
    """How a recording samples the bell's angle and the strikes.

    Attributes
    ----------
    rate : float
        Samples per second, Hz.
    quantisation : float
        An encoder's count, deg; the angle is rounded to whole counts (0: none).
    noise : float
        Standard deviation of Gaussian angle noise, deg (a camera's tracking).
    gaps : int
        Number of :data:`GAP_LENGTH` gaps at random times (a tracker losing the bell).
    zero : float
        What the sensor reads with the bell at rest, deg (no sensor is mounted
        exactly at rest; :func:`~bellopt.identify.identify` fits it).
    strike_jitter : float or None
        Standard deviation of a microphone's strike times, s; None: no microphone.
    """

    rate: float
    quantisation: float = 0.0
    noise: float = 0.0
    gaps: int = 0
    zero: float = 0.0
    strike_jitter: float | None = None

    def __post_init__(self):
        checks = {"rate": self.rate > 0, "quantisation": self.quantisation >= 0,
                  "noise": self.noise >= 0,
                  "gaps": isinstance(self.gaps, int) and self.gaps >= 0,
                  "zero": math.isfinite(self.zero),
                  "strike_jitter": self.strike_jitter is None or self.strike_jitter >= 0}
        for name, ok in checks.items():
            if not ok:
                raise ParameterError(f"Sensor.{name} = {getattr(self, name)!r} is out of range")


#: An angle encoder on the axle: 0.1 deg counts at 100 Hz, with a microphone timing the
#: strikes to 7 ms (the identification benchmark's).
ENCODER = Sensor(rate=100.0, quantisation=0.1, strike_jitter=0.007)
#: Video tracking: 25 fps, 0.75 deg noise, three 2 s gaps, a microphone at 7 ms.
VIDEO = Sensor(rate=25.0, noise=0.75, gaps=3, strike_jitter=0.007)


def record(t, angle, heard, sensor: Sensor, rng: np.random.Generator,
           source: str = "synthetic") -> Recording:
    """Put a simulated swing through a sensor.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times, s.
    angle : ndarray, shape (n,)
        The bell's true angle at ``t``, rad.
    heard : ndarray, shape (m,)
        True times of the strikes a microphone hears, s (ignored without one).
    sensor : Sensor
    rng : numpy.random.Generator
        Draws the noise, then the gaps, then the strike jitter, in that order.
    source : str
        The recording's name in messages.

    Returns
    -------
    Recording
    """
    deg = np.degrees(np.asarray(angle, float)) + sensor.zero
    if sensor.noise:
        deg = deg + rng.normal(0.0, sensor.noise, len(deg))
    if sensor.quantisation:
        deg = np.round(deg / sensor.quantisation) * sensor.quantisation
    t = np.asarray(t, float)
    keep = np.ones(len(t), bool)
    for _ in range(sensor.gaps):
        a = rng.uniform(5.0, t[-1] - 5.0)
        keep &= ~((t > a) & (t < a + GAP_LENGTH))
    strikes = np.zeros(0)
    if sensor.strike_jitter is not None:
        strikes = heard + rng.normal(0.0, sensor.strike_jitter, len(heard))
    return Recording.from_degrees(t[keep], deg[keep], strikes=strikes, source=source)


def synthetic_recording(bell: Bell, *, duration: float, sensor: Sensor, lr: float = 0.0,
                        torque: float = 0.0, start_deg: float | None = None,
                        phase: float = 0.0, seed=None) -> Recording:
    """What ``sensor`` would record of ``bell`` swinging.

    Parameters
    ----------
    bell : Bell
        The bell as it really is.
    duration : float
        Length of the recording, s.
    sensor : Sensor
    lr : float
        Yoke offset, m.
    torque : float
        Delivered motor amplitude, N m: a constant-drive start from rest (0 with
        ``start_deg``).
    start_deg : float, optional
        A swing-down, motor off: the bell released from rest at this angle, deg, the
        clapper hanging, or resting on the bell's low side beyond the contact angle.
    phase : float
        The sampling clock's offset, s (recorders are not synchronised with the swing).
    seed : int or numpy.random.Generator, optional

    Returns
    -------
    Recording

    Raises
    ------
    ParameterError
        For a swing-down with the motor on, a start angle beyond 90 deg, or a
        duration too short for the sensor's gaps.
    """
    if start_deg is not None and torque:
        raise ParameterError("a swing-down (start_deg) is recorded with the motor off: torque = 0")
    if start_deg is not None and not 0 < abs(start_deg) < 90:
        raise ParameterError(f"start_deg = {start_deg!r} must lie between 0 and 90 deg")
    if not duration > max(10.0, phase):
        raise ParameterError(f"duration = {duration!r} s must exceed 10 s")
    t = phase + np.arange(0.0, duration - phase, 1.0 / sensor.rate)
    ang, heard, _ = true_swing(bell, t, lr=lr, torque=torque, start_deg=start_deg)
    return record(t, ang, heard, sensor, np.random.default_rng(seed))


def true_swing(bell: Bell, t, *, lr: float = 0.0, torque: float = 0.0,
               start_deg: float | None = None):
    """The bell's true swing at the sample times, as :func:`synthetic_recording` records it.

    Parameters
    ----------
    bell : Bell
    t : ndarray, shape (n,)
        Sample times, s.
    lr, torque, start_deg
        As :func:`synthetic_recording`.

    Returns
    -------
    angle : ndarray, shape (n,)
        rad.
    heard : ndarray, shape (m,)
        Times of the strikes loud enough to hear (:attr:`IdentifyOptions.audible_speed`), s.
    x0 : ndarray, shape (4,) or None
        The swing-down's start state (None: from rest).
    """
    # released from rest as identify's model of a swing-down starts it
    x0 = None if start_deg is None else _start_state(bell, math.radians(start_deg))
    ang, res = model_angles(bell, lr=lr, t=t, amplitude=torque, x0=x0)
    return ang, audible(res.impacts, IdentifyOptions().audible_speed), x0
