"""Grid specifications of the ringing-scheme diagrams (docs/model.rst, 'Diagrams').

An :class:`Axis` is one swept parameter (``lr``, ``torque`` or any field of
:class:`~bellopt.params.Bell`) over an inclusive range; a :class:`Grid` is two
axes plus the values of ``lr`` and ``torque`` when they are not swept.
Everything is validated when it is built, so a bad range is rejected before
any work starts.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import cached_property

import numpy as np

from .._units import unit
from ..params import REFERENCE_TORQUE, Bell, ParameterError

__all__ = ["Axis", "Grid", "DEFAULT_LR", "DEFAULT_TORQUE", "MODEL_PARAMETERS", "UNITS"]

#: Parameters an axis may sweep: the yoke offset, the motor torque, any bell field.
MODEL_PARAMETERS = ("lr", "torque") + tuple(f.name for f in fields(Bell) if f.name != "name")

#: Units of the parameters (for labels and messages; "" dimensionless).
UNITS = {name: unit(name) or "" for name in MODEL_PARAMETERS}

#: Most cells an axis may have (a guard against a step typed in the wrong unit).
MAX_AXIS_CELLS = 100_000


def _real(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


@dataclass(frozen=True)
class Axis:
    """One swept parameter: ``start, start + step, ...`` up to ``stop`` inclusive.

    Attributes
    ----------
    name : str
        ``"lr"`` (yoke offset, m), ``"torque"`` (motor torque ``T``, N m) or a
        field of :class:`~bellopt.params.Bell` (SI units, see :data:`UNITS`).
    start, stop : float
        First and last value; ``stop`` is included when it lies on the grid
        (within 1e-9 of a step), otherwise the last value is the largest
        grid point below it.
    step : float
        Spacing, > 0. ``start == stop`` gives a one-value axis (any step).

    Raises
    ------
    ParameterError
        Unknown name, non-finite numbers, ``step <= 0``, ``stop < start``.
    """

    name: str
    start: float
    stop: float
    step: float

    def __post_init__(self):
        if self.name not in MODEL_PARAMETERS:
            raise ParameterError(f"cannot sweep {self.name!r}: choose lr, torque or a bell "
                                 f"parameter ({', '.join(MODEL_PARAMETERS[2:])})")
        for what in ("start", "stop", "step"):
            v = getattr(self, what)
            if not _real(v) or not math.isfinite(v):
                raise ParameterError(f"{self.name} range: {what} must be a finite number, "
                                     f"got {v!r}")
            object.__setattr__(self, what, float(v))
        if self.step <= 0:
            raise ParameterError(f"{self.name} range: step must be > 0, got {self.step:g}")
        if self.stop < self.start:
            raise ParameterError(f"{self.name} range is reversed or empty: stop {self.stop:g} "
                                 f"< start {self.start:g} (give START STOP STEP with "
                                 f"START <= STOP and STEP > 0)")
        if len(self) > MAX_AXIS_CELLS:
            raise ParameterError(f"{self.name} range has {len(self):,} values (more than "
                                 f"{MAX_AXIS_CELLS:,}); is the step {self.step:g} in the "
                                 f"right unit ({UNITS[self.name] or 'dimensionless'})?")

    def __len__(self) -> int:
        return int(math.floor((self.stop - self.start) / self.step + 1e-9)) + 1

    @cached_property
    def values(self) -> np.ndarray:
        """The grid values, shape ``(len(self),)``; rounded to 12 significant digits
        so that ``-1.3 + 130 * 0.01`` is ``0.0`` (tables then read ``0``, not ``4e-16``)."""
        v = self.start + self.step * np.arange(len(self))
        return np.array([float(f"{x:.12g}") for x in v])

    @property
    def label(self) -> str:
        """Axis label with the unit, e.g. ``"l_r [m]"``."""
        unit = UNITS[self.name]
        sym = {"lr": "l_r", "torque": "T"}.get(self.name, self.name)
        return f"{sym} [{unit}]" if unit else sym

    def to_dict(self) -> dict:
        """JSON-ready ``{"name", "start", "stop", "step"}``."""
        return {"name": self.name, "start": self.start, "stop": self.stop, "step": self.step}


#: Default ``l_r`` axis of the paper: -1.3 to 0.23 m, step 0.01 (154 values).
DEFAULT_LR = Axis("lr", -1.3, 0.23, 0.01)
#: Default torque axis of the paper: 100 to 625 N m, step 12.5 (43 values).
DEFAULT_TORQUE = Axis("torque", 100.0, 625.0, 12.5)


@dataclass(frozen=True)
class Grid:
    """The cells of a diagram: ``x`` by ``y``, each cell run from rest.

    Attributes
    ----------
    x, y : Axis
        The swept parameters (different names). ``y`` may be None for a
        one-parameter diagram.
    lr : float
        Yoke offset used when ``lr`` is not swept, m.
    torque : float
        Motor torque used when ``torque`` is not swept, N m.

    Cells are numbered ``i = iy * len(x) + ix`` (x varies fastest).
    """

    x: Axis = DEFAULT_LR
    y: Axis | None = DEFAULT_TORQUE
    lr: float = 0.0
    torque: float = REFERENCE_TORQUE

    def __post_init__(self):
        for a in (self.x, self.y):
            if a is not None and not isinstance(a, Axis):
                raise ParameterError(f"grid axes must be Axis objects, got {type(a).__name__}")
        if self.y is not None and self.x.name == self.y.name:
            raise ParameterError(f"both axes sweep {self.x.name}; sweep two different parameters")
        for what in ("lr", "torque"):
            v = getattr(self, what)
            if not _real(v) or not math.isfinite(v):
                raise ParameterError(f"grid {what} must be a finite number, got {v!r}")
            object.__setattr__(self, what, float(v))

    @property
    def axes(self) -> tuple:
        """``(x,)`` or ``(x, y)``: the swept axes."""
        return (self.x,) if self.y is None else (self.x, self.y)

    @property
    def shape(self) -> tuple:
        """``(len(y), len(x))`` (rows are y), or ``(len(x),)`` for one axis."""
        return (len(self.x),) if self.y is None else (len(self.y), len(self.x))

    def __len__(self) -> int:
        return int(np.prod(self.shape))

    @property
    def names(self) -> tuple:
        """Names of the swept parameters."""
        return tuple(a.name for a in self.axes)

    def cell_values(self, i: int) -> dict:
        """``{name: value}`` of the swept parameters of cell ``i``.

        Parameters
        ----------
        i : int
            Cell index, in cell order (x fastest).

        Returns
        -------
        dict
        """
        nx = len(self.x)
        out = {self.x.name: float(self.x.values[i % nx])}
        if self.y is not None:
            out[self.y.name] = float(self.y.values[i // nx])
        return out

    def cell(self, i: int) -> dict:
        """``{"lr", "torque", <swept bell fields>}`` of cell ``i`` (SI units).

        Parameters
        ----------
        i : int
            Cell index, in cell order (x fastest).

        Returns
        -------
        dict
        """
        vals = self.cell_values(i)
        out = {"lr": vals.pop("lr", self.lr), "torque": vals.pop("torque", self.torque)}
        out.update(vals)
        return out

    def columns(self) -> dict:
        """Per-cell parameter arrays for every cell, in cell order:
        ``lr``, ``torque`` and the swept bell fields."""
        xv = self.x.values
        cols = {}
        if self.y is None:
            cols[self.x.name] = xv
        else:
            yv = self.y.values
            cols[self.x.name] = np.tile(xv, len(yv))
            cols[self.y.name] = np.repeat(yv, len(xv))
        n = len(self)
        out = {"lr": cols.pop("lr", np.full(n, self.lr)),
               "torque": cols.pop("torque", np.full(n, self.torque))}
        out.update(cols)
        return out

    def check(self, bell: Bell) -> None:
        """Check that every cell is inside the physical range.

        Parameters
        ----------
        bell : Bell
            The bell of the diagram (swept fields replaced per cell).

        Raises
        ------
        ParameterError
            If a cell has ``l_r >= L`` (the axis through the bell's centre of
            mass), ``T < 0``, or a bell field out of its range
            (:class:`~bellopt.params.Bell`).
        """
        cols = self.columns()
        fields_swept = [n for n in cols if n not in ("lr", "torque")]
        if np.any(cols["torque"] < 0):
            raise ParameterError(f"torque must be >= 0 N m; the range reaches "
                                 f"{cols['torque'].min():g}")
        if not fields_swept:
            bad = cols["lr"] >= bell.L
            if np.any(bad):
                raise ParameterError(
                    f"l_r must be below L = {bell.L:g} m (at l_r = L the axis passes through "
                    f"the bell's centre of mass); the range reaches {cols['lr'].max():g} m")
            return
        # A swept bell field: check every distinct combination with l_r.
        combos = {tuple(cols[n][i] for n in ["lr"] + fields_swept) for i in range(len(self))}
        for combo in sorted(combos):
            changes = dict(zip(fields_swept, combo[1:]))
            try:
                b = bell.replace(**changes)
                b.check_lr(combo[0])
            except ParameterError as exc:
                where = ", ".join(f"{k} = {v:g}" for k, v in changes.items())
                raise ParameterError(f"cell with {where}, l_r = {combo[0]:g}: {exc}") from None

    def to_dict(self) -> dict:
        """JSON-ready description, read back by :meth:`from_dict`."""
        return {"x": self.x.to_dict(), "y": None if self.y is None else self.y.to_dict(),
                "lr": self.lr, "torque": self.torque}

    @classmethod
    def from_dict(cls, d: dict) -> Grid:
        """The grid described by ``d``.

        Parameters
        ----------
        d : dict
            As written by :meth:`to_dict`.

        Returns
        -------
        Grid
        """
        return cls(x=Axis(**d["x"]), y=None if d.get("y") is None else Axis(**d["y"]),
                   lr=d.get("lr", 0.0), torque=d.get("torque", REFERENCE_TORQUE))
