"""A recorded swing: the bell's angle over time, optionally the clapper's strikes.

A :class:`Recording` is checked when it is made: enough samples, time
increasing, an angle that moves and whose size fits its unit. Sampling may be
irregular and have gaps (video tracking that loses the bell for a while).
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._io import write_atomic
from ..params import ParameterError

__all__ = ["MIN_SAMPLES", "MIN_SWING", "Recording", "read_recording"]

#: Fewest angle samples a recording may have.
MIN_SAMPLES = 20
#: Smallest peak-to-peak swing, rad (0.5 degrees), below which a recording shows no motion.
MIN_SWING = math.radians(0.5)
#: An angle given in radians larger than this (rad) is taken for degrees: a bell in this
#: model never swings past the horizontal by more than a few degrees.
_MAX_RAD = math.pi
#: Angles given in degrees whose largest magnitude is below this (deg) look like radians.
_MIN_DEG = math.pi


@dataclass(frozen=True)
class Recording:
    """The bell's angle against time and, optionally, the times of the clapper's strikes.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times, s, strictly increasing (irregular steps and gaps allowed).
    angle : ndarray, shape (n,)
        The bell's angle from the downward vertical, rad.
    strikes : ndarray, shape (m,)
        Times of the strikes heard (a microphone), s, sorted; may be empty.
    source : str
        Where the recording came from (a file name), for messages.
    """

    t: np.ndarray
    angle: np.ndarray
    strikes: np.ndarray = field(default_factory=lambda: np.zeros(0))
    source: str = "recording"

    def __post_init__(self):
        where = self.source
        try:
            t = np.asarray(self.t, dtype=float).reshape(-1)
            a = np.asarray(self.angle, dtype=float).reshape(-1)
            s = np.sort(np.asarray(self.strikes, dtype=float).reshape(-1))
        except (TypeError, ValueError):
            raise ParameterError(f"{where}: t, angle and strikes must be numbers") from None
        if t.shape != a.shape:
            raise ParameterError(f"{where}: {len(t)} times but {len(a)} angles")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(a)) and np.all(np.isfinite(s))):
            raise ParameterError(f"{where}: times, angles and strike times must be finite")
        if len(t) < MIN_SAMPLES:
            raise ParameterError(f"{where}: too few samples ({len(t)}; at least {MIN_SAMPLES} "
                                 f"angle samples are needed)")
        dt = np.diff(t)
        if np.any(dt <= 0):
            i = int(np.argmax(dt <= 0))
            raise ParameterError(f"{where}: time is not increasing at sample {i + 1} "
                                 f"(t = {t[i]:.6g} s, then {t[i + 1]:.6g} s)")
        peak = float(np.max(np.abs(a)))
        if peak > _MAX_RAD:
            raise ParameterError(f"{where}: angles up to {peak:.4g} rad look like degrees given "
                                 f"as radians (use the column angle_deg)")
        if float(np.ptp(a)) < MIN_SWING:
            raise ParameterError(f"{where}: no motion (the angle spans {math.degrees(np.ptp(a)):.3g}"
                                 f" deg; at least {math.degrees(MIN_SWING):g} deg is needed)")
        if len(s) and (s[0] < t[0] - 1.0 or s[-1] > t[-1] + 1.0):
            raise ParameterError(f"{where}: strike times must lie within the recording "
                                 f"({t[0]:.6g} to {t[-1]:.6g} s)")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "angle", a)
        object.__setattr__(self, "strikes", s)

    def to_csv(self, path) -> None:
        """Write the recording as :func:`read_recording` reads it.

        Columns ``t`` (s), ``angle_deg`` and ``event``: a row per angle sample,
        then a row per strike (``event`` = ``strike``, the angle blank). Values
        to 9 significant digits. Written through a temporary file, so an
        interrupted write leaves no part-written recording.

        Parameters
        ----------
        path : str or path-like
        """
        rows = ["t,angle_deg,event"]
        rows += [f"{t:.9g},{a:.9g}," for t, a in zip(self.t, np.degrees(self.angle))]
        rows += [f"{s:.9g},,strike" for s in self.strikes]
        write_atomic(Path(path), "\n".join(rows) + "\n")

    @classmethod
    def from_degrees(cls, t, angle_deg, strikes=(), source: str = "recording") -> Recording:
        """A recording whose angles are in degrees.

        Parameters
        ----------
        t : array_like, shape (n,)
            s.
        angle_deg : array_like, shape (n,)
            The bell's angle, degrees.
        strikes : array_like, shape (m,)
            Strike times, s.
        source : str

        Returns
        -------
        Recording

        Raises
        ------
        ParameterError
            If the angles look like radians given as degrees, or as :class:`Recording`.
        """
        a = np.asarray(angle_deg, dtype=float)
        tt = np.asarray(t, dtype=float)
        # After the checks of the sample count and the time axis, which come first.
        if a.size >= MIN_SAMPLES and tt.shape == a.shape and np.all(np.diff(tt) > 0) \
                and np.all(np.isfinite(a)) and float(np.max(np.abs(a))) <= _MIN_DEG \
                and float(np.ptp(a)) > 0:
            raise ParameterError(f"{source}: angles of at most {np.max(np.abs(a)):.4g} deg look "
                                 f"like radians given as degrees (use the column angle)")
        return cls(t=t, angle=np.radians(a), strikes=strikes, source=source)

    @property
    def duration(self) -> float:
        """Time from the first to the last sample, s."""
        return float(self.t[-1] - self.t[0])

    def to_pandas(self):
        """The samples as a DataFrame: columns ``t`` (s), ``angle`` (rad), ``angle_deg``."""
        import pandas as pd

        return pd.DataFrame({"t": self.t, "angle": self.angle, "angle_deg": np.degrees(self.angle)})


def _float(text: str, where: str):
    text = text.strip()
    if not text:
        return None
    try:
        return float(text)
    except ValueError:
        raise ParameterError(f"{where}: {text!r} is not a number") from None


def read_recording(path) -> Recording:
    """Read a recording CSV.

    Columns: ``t`` (s) and ``angle`` (rad) or ``angle_deg`` (degrees); strikes
    either as a column ``strike`` of strike times (s; blank where there is
    none) or as rows whose ``event`` column says ``strike`` (their ``t`` is the
    strike time and their angle is blank). Other columns are ignored.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    Recording

    Raises
    ------
    ParameterError
        If the file is missing or unreadable, lacks the columns, or fails the
        checks of :class:`Recording`.
    """
    path = Path(path)
    try:
        with path.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
            header = [h.strip() for h in (rows[0].keys() if rows else [])]
    except FileNotFoundError:
        raise ParameterError(f"{path}: no such recording file") from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ParameterError(f"{path}: cannot read the recording ({exc})") from None
    if not rows:
        raise ParameterError(f"{path}: too few samples (the file has no data rows)")
    rows = [{(k or "").strip(): (v or "") for k, v in r.items()} for r in rows]
    if "t" not in header:
        raise ParameterError(f"{path}: no column 't' (time, s); columns: {', '.join(header)}")
    if ("angle" in header) == ("angle_deg" in header):
        raise ParameterError(f"{path}: give the angle as exactly one of the columns 'angle' "
                             f"(rad) or 'angle_deg' (degrees); columns: {', '.join(header)}")
    col = "angle" if "angle" in header else "angle_deg"
    t, a, strikes = [], [], []
    for i, r in enumerate(rows, start=2):
        where = f"{path}, line {i}"
        ti = _float(r["t"], f"{where}, t")
        if r.get("event", "").strip().lower() == "strike":
            if ti is None:
                raise ParameterError(f"{where}: a strike row needs its time in column t")
            strikes.append(ti)
            continue
        s = _float(r.get("strike", ""), f"{where}, strike")
        if s is not None:
            strikes.append(s)
        ai = _float(r[col], f"{where}, {col}")
        if ai is None:
            continue  # a gap: the tracker lost the bell
        if ti is None:
            raise ParameterError(f"{where}: an angle without a time")
        t.append(ti)
        a.append(ai)
    if col == "angle_deg":
        return Recording.from_degrees(t, a, strikes, source=str(path))
    return Recording(t=t, angle=a, strikes=strikes, source=str(path))
