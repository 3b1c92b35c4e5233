"""Motor amplitude schedules ``A(t)`` used by the simulator.

A schedule maps the nominal torque ``T`` (N m) and the yoke offset ``l_r`` (m)
to a piecewise polynomial in time (quadratic at most), which the compiled
simulator evaluates exactly and whose breakpoints it treats as time events.
After the last breakpoint the amplitude is ``T``.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._io import write_atomic, write_units_sidecar
from ..params import ParameterError, bell_scale

__all__ = ["Schedule", "Constant", "QuadraticLaunch", "PiecewiseConstant", "as_schedule"]


class Schedule:
    """Base class: subclasses implement :meth:`pieces`."""

    name = "schedule"

    def pieces(self, torque: float, lr: float) -> tuple[np.ndarray, np.ndarray]:
        """Breakpoints and polynomial coefficients.

        Parameters
        ----------
        torque : float
            Nominal motor torque ``T``, N m (the amplitude after the last breakpoint).
        lr : float
            Yoke offset ``l_r``, m (the quadratic launch depends on it).

        Returns
        -------
        breaks : ndarray, shape (n+1,)
            ``breaks[0] = 0``; interval ``i`` is ``[breaks[i], breaks[i+1])``, s.
        coefs : ndarray, shape (n+1, 3)
            ``A(t) = c0 + c1 t + c2 t^2`` (N m, t in s) on interval ``i``;
            row ``n`` holds from ``breaks[n]`` on and is ``(T, 0, 0)``.
        """
        raise NotImplementedError

    def amplitude(self, t, torque: float, lr: float = 0.0) -> np.ndarray:
        """``A(t)`` in N m at times ``t`` (s), any shape.

        Parameters
        ----------
        t : float or array_like
            Times, s.
        torque : float
            Nominal motor torque ``T``, N m.
        lr : float
            Yoke offset ``l_r``, m.

        Returns
        -------
        ndarray
            Amplitudes, N m, of the shape of ``t``.
        """
        breaks, coefs = self.pieces(torque, lr)
        t = np.asarray(t, dtype=float)
        idx = np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, len(breaks) - 1)
        c = coefs[idx]
        return c[..., 0] + t * (c[..., 1] + t * c[..., 2])

    def peak(self, torque: float, lr: float = 0.0) -> float:
        """Largest ``|A(t)|`` over all time, N m (quadratics peak at ends or vertex).

        Parameters
        ----------
        torque : float
            Nominal motor torque ``T``, N m.
        lr : float
            Yoke offset ``l_r``, m.

        Returns
        -------
        float
        """
        breaks, coefs = self.pieces(torque, lr)
        cand = [abs(torque)]
        for i in range(len(breaks) - 1):
            a, b = breaks[i], breaks[i + 1]
            ts = [a, b]
            c0, c1, c2 = coefs[i]
            if c2 != 0 and a < -c1 / (2 * c2) < b:
                ts.append(-c1 / (2 * c2))
            cand += [abs(c0 + t * (c1 + t * c2)) for t in ts]
        return float(max(cand))


@dataclass(frozen=True)
class Constant(Schedule):
    """``A = T`` at all times."""

    name = "constant"

    def pieces(self, torque, lr):
        return np.array([0.0]), np.array([[float(torque), 0.0, 0.0]])


@dataclass(frozen=True)
class QuadraticLaunch(Schedule):
    """The reference launch of docs/model.rst, 'Launch procedures' (quadratic decrease to ``T``).

    ``A(t) = T (1 + (T |l_r| / D1 - T |l_r| t / D2)^2)`` for ``t <= D2 / D1``
    (120 s with the defaults), then ``T``; continuous at the switch. The defaults
    are the reference bell's; :meth:`for_bell` derives them for another bell.

    Attributes
    ----------
    D1 : float
        N m^2 (default 200).
    D2 : float
        N m^2 s (default 24000).
    """

    D1: float = 200.0
    D2: float = 24000.0
    name = "quadratic"

    def __post_init__(self):
        for k in ("D1", "D2"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v > 0):
                raise ParameterError(f"QuadraticLaunch.{k} must be a positive number, got {v!r}")

    @classmethod
    def for_bell(cls, bell) -> QuadraticLaunch:
        """The quadratic launch scaled to ``bell`` (the paper's 200 / 24000 for the reference).

        ``D1`` is a torque times a length, ``D2 / D1`` a time; with the ratios of
        :func:`~bellopt.params.bell_scale`: ``D1 = 200 torque length`` N m^2 and
        ``D2 = D1 * 120 time`` N m^2 s. A bell similar to the reference by ``s``
        gets the launch similar to the reference's: the same boost ``T |l_r| /
        D1`` at torques ``x s^4`` and offsets ``x s``, over ``120 sqrt(s)`` s (the
        same number of swings).

        Parameters
        ----------
        bell : Bell or None
            None: the reference bell.

        Returns
        -------
        QuadraticLaunch
        """
        if bell is None:
            return cls()

        sc = bell_scale(bell)
        d1 = cls.D1 * sc.torque * sc.length
        return cls(D1=d1, D2=d1 * (cls.D2 / cls.D1) * sc.time)

    def pieces(self, torque, lr):
        T = float(torque)
        a = T * abs(lr) / self.D1
        b = T * abs(lr) / self.D2
        t_switch = self.D2 / self.D1
        return (np.array([0.0, t_switch]),
                np.array([[T * (1 + a * a), -2 * T * a * b, T * b * b], [T, 0.0, 0.0]]))


@dataclass(frozen=True)
class PiecewiseConstant(Schedule):
    """Amplitude table: rows ``(t_start, t_end, amplitude)``; ``T`` elsewhere.

    Gaps between rows and the time after the last row run at ``T``.

    Attributes
    ----------
    rows : tuple of (float, float, float)
        ``(t_start, t_end, amplitude)`` in s, s, N m; in time order, not overlapping.
    """

    rows: tuple[tuple[float, float, float], ...]
    name = "table"

    def __post_init__(self):
        prev = 0.0
        for i, (a, b, amp) in enumerate(self.rows):
            if not all(math.isfinite(v) for v in (a, b, amp)):
                raise ParameterError(f"schedule row {i + 1}: values must be finite")
            if a < prev - 1e-12 or b <= a:
                raise ParameterError(
                    f"schedule row {i + 1}: need {prev:g} <= t_start < t_end, got {a:g}, {b:g}")
            prev = b

    @classmethod
    def from_csv(cls, path, *, cell: int | None = None) -> PiecewiseConstant:
        """Read a CSV with header ``t_start,t_end,amplitude`` (s, s, N m).

        A table of many cells' launches (a ``cell`` column, as the
        ``launches.csv`` of a best-launch diagram) needs ``cell``: only its
        rows are read (none: constant drive).

        Parameters
        ----------
        path : str or path-like
            The CSV file.
        cell : int or None, optional
            The cell whose rows to read, for a table with a ``cell`` column.

        Returns
        -------
        PiecewiseConstant

        Raises
        ------
        ParameterError
            If the file is missing, lacks a column, holds a non-number or overlapping rows,
            or has a ``cell`` column and no ``cell`` is given.
        """
        path = Path(path)
        try:
            with path.open(newline="") as fh:
                reader = csv.DictReader(fh)
                need = {"t_start", "t_end", "amplitude"}
                if reader.fieldnames is None or not need <= set(reader.fieldnames):
                    raise ParameterError(f"{path}: header must contain t_start,t_end,amplitude, "
                                         f"got {reader.fieldnames}")
                by_cell = "cell" in reader.fieldnames
                if by_cell and cell is None:
                    raise ParameterError(f"{path}: holds the launches of many cells (a 'cell' "
                                         f"column); choose one with --cell N")
                if cell is not None and not by_cell:
                    raise ParameterError(f"{path}: --cell given but the file has no 'cell' "
                                         f"column")
                rows = []
                for n, row in enumerate(reader, start=2):
                    if by_cell and row["cell"].strip() != str(int(cell)):
                        continue
                    try:
                        rows.append((float(row["t_start"]), float(row["t_end"]),
                                     float(row["amplitude"])))
                    except (TypeError, ValueError):
                        raise ParameterError(f"{path}:{n}: not a number in {row}") from None
        except FileNotFoundError:
            raise ParameterError(f"{path}: no such schedule file") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise ParameterError(f"{path}: cannot read schedule ({exc})") from None
        try:
            return cls(tuple(rows))
        except ParameterError as exc:
            raise ParameterError(f"{path}: {exc}") from None

    def to_csv(self, path) -> None:
        """Write the rows as a CSV readable by :meth:`from_csv`.

        Parameters
        ----------
        path : str or path-like
            The file to write (overwritten).
        """
        import io

        # csv writes floats by repr: the shortest text that reads back exactly
        buf = io.StringIO(newline="")
        w = csv.writer(buf)
        w.writerow(["t_start", "t_end", "amplitude"])
        w.writerows(self.rows)
        write_atomic(Path(path), buf.getvalue())
        write_units_sidecar(Path(path), ["t_start", "t_end", "amplitude"])

    def pieces(self, torque, lr):
        T = float(torque)
        breaks, coefs = [0.0], []
        for a, b, amp in self.rows:
            if a > breaks[-1]:
                coefs.append([T, 0.0, 0.0])
                breaks.append(a)
            coefs.append([amp, 0.0, 0.0])
            breaks.append(b)
        coefs.append([T, 0.0, 0.0])
        return np.array(breaks), np.array(coefs)


def as_schedule(spec, *, bell=None) -> Schedule:
    """A :class:`Schedule` from ``None``/``"constant"``, ``"quadratic"``, a CSV path or a Schedule.

    Parameters
    ----------
    spec : None, str, path-like or Schedule
        ``None`` or ``"constant"``: :class:`Constant`; ``"quadratic"``:
        :class:`QuadraticLaunch` for ``bell`` (:meth:`QuadraticLaunch.for_bell`);
        another string or a path: a CSV file read by
        :meth:`PiecewiseConstant.from_csv`; a :class:`Schedule` is returned as is.
    bell : Bell, optional
        The bell a ``"quadratic"`` launch is derived for (None: the reference bell).

    Returns
    -------
    Schedule

    Raises
    ------
    ParameterError
        For anything else, or an unreadable CSV file.
    """
    if spec is None or spec == "constant":
        return Constant()
    if isinstance(spec, Schedule):
        return spec
    if spec == "quadratic":
        return QuadraticLaunch.for_bell(bell)
    if isinstance(spec, (str, Path)):
        return PiecewiseConstant.from_csv(spec)
    raise ParameterError(f"launch must be 'constant', 'quadratic' or a CSV file, got {spec!r}")

