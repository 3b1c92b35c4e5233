"""Uncertainty sets of a bell and its motor, and the plants sampled from them.

An :class:`UncertaintySet` gives a symmetric range for any :class:`~bellopt.params.Bell`
field (relative: ``D_b = 0.2`` means ``D_b * (1 +- 0.2)``), for the motor's
delivered torque (``torque_gain``: a relative gain on every commanded
amplitude, ``T`` included) and for the yoke offset ``lr`` (absolute, m). A
:class:`Plant` is one bell that could really be there. :func:`sample_plants`
draws the corners of the most influential parameters plus a scrambled Sobol
sample of the whole box, reproducible from its seed.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, fields

import numpy as np

from ..params import MOTOR_FIELDS, Bell, ParameterError

__all__ = [
    "BELL_KEYS",
    "CORNER_PRIORITY",
    "DEFAULT_RANGES",
    "Plant",
    "UncertaintyError",
    "UncertaintySet",
    "nominal_plant",
    "sample_plants",
]

#: The default set: relative +- for the torque gain and the bell fields, absolute m for lr.
DEFAULT_RANGES = {"torque_gain": 0.05, "D_b": 0.2, "D_c": 0.2, "k": 0.2, "B_b": 0.03, "lr": 0.01}
#: Keys whose corners are sampled first, most influential first: ranked by the optimised
#: launches' worst transient with one key at a time at either end of the default set,
#: over the four benchmark launch problems (the README's robustness section): the bell's
#: damping, the yoke offset and the delivered torque, then the inertia.
CORNER_PRIORITY = ("D_b", "lr", "torque_gain", "B_b", "D_c", "k")
#: Bell fields an uncertainty range may be given for (not the drive's zone and profile).
BELL_KEYS = tuple(f.name for f in fields(Bell) if f.name not in ("name", *MOTOR_FIELDS))
_KEYS = ("torque_gain", "lr") + BELL_KEYS


class UncertaintyError(ParameterError):
    """An uncertainty range that cannot be used (a user error; names the key)."""


#: The most plants a sample may hold. Each plant is a whole bell (2.5 kB, 0.5 ms to draw)
#: and each is replayed over 38 minutes of model time per launch (about 0.3 s): 10^5
#: plants take hours per launch on a few cores and resolve a miss rate of 10^-4; a larger
#: number only runs the machine out of memory or time.
MAX_PLANTS = 100_000


@dataclass(frozen=True)
class Plant:
    """One bell that could really be there.

    Attributes
    ----------
    bell : Bell
        The plant's bell parameters (SI units).
    lr : float
        Its yoke offset, m.
    torque_gain : float
        Delivered over commanded torque (dimensionless): the plant receives
        ``torque_gain * A(t)`` for a commanded ``A(t)``, and ``torque_gain * T`` after the launch.
    label : str
        ``"nominal"``, ``"corner:<key><sign>,..."`` or ``"sobol:<i>"``.
    """

    bell: Bell
    lr: float
    torque_gain: float
    label: str

    def offsets(self, nominal: Bell, lr: float) -> dict:
        """The plant's deviations from the nominal bell: relative for the bell fields and the
        gain, absolute (m) for ``lr``.

        Parameters
        ----------
        nominal : Bell
            The nominal bell.
        lr : float
            The nominal yoke offset, m.

        Returns
        -------
        dict
            ``{key: deviation}`` for every key that differs.
        """
        out = {"torque_gain": self.torque_gain - 1.0, "lr": self.lr - lr}
        for k in BELL_KEYS:
            a, b = getattr(self.bell, k), getattr(nominal, k)
            out[k] = (a - b) / b if b != 0 else a - b
        return {k: float(v) for k, v in out.items() if v != 0}


@dataclass(frozen=True)
class UncertaintySet:
    """Symmetric ranges of the bell, the motor gain and the yoke offset.

    Attributes
    ----------
    ranges : tuple of (str, float)
        ``(key, half-width)`` pairs: relative for ``torque_gain`` and every
        :class:`~bellopt.params.Bell` field, absolute (m) for ``lr``. A dict is
        accepted and stored as sorted pairs. Default :data:`DEFAULT_RANGES`.
    corner_keys : tuple of str or None
        Keys whose 2^n corners are sampled (others at nominal); default the first
        three of :data:`CORNER_PRIORITY` with a nonzero range.
    """

    ranges: tuple = tuple(DEFAULT_RANGES.items())
    corner_keys: tuple | None = None

    def __post_init__(self):
        items = self.ranges.items() if isinstance(self.ranges, dict) else self.ranges
        clean = {}
        for key, value in items:
            if key not in _KEYS:
                raise UncertaintyError(f"uncertainty: unknown key {key!r}; allowed: "
                                       f"{', '.join(_KEYS)}")
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
                raise UncertaintyError(f"uncertainty: {key} must be a number, got {value!r}")
            v = float(value)
            if not (math.isfinite(v) and v >= 0):
                raise UncertaintyError(f"uncertainty: {key} must be a finite number >= 0, "
                                       f"got {value!r}")
            if key != "lr" and v >= 1:
                what = "delivered torque" if key == "torque_gain" else f"Bell.{key}"
                raise UncertaintyError(f"uncertainty: {key} = {v:g} (relative) lets the {what} "
                                       f"reach zero or change sign; it must be below 1")
            clean[key] = v
        object.__setattr__(self, "ranges", tuple(sorted(clean.items(), key=lambda kv:
                                                        _KEYS.index(kv[0]))))
        if self.corner_keys is not None:
            ck = tuple(self.corner_keys)
            for k in ck:
                if k not in clean:
                    raise UncertaintyError(f"uncertainty: corner key {k!r} has no range")
            object.__setattr__(self, "corner_keys", ck)

    @property
    def mapping(self) -> dict:
        """The ranges as a dict ``{key: half-width}``."""
        return dict(self.ranges)

    @property
    def active(self) -> tuple:
        """Keys with a nonzero range, in a fixed order."""
        return tuple(k for k, v in self.ranges if v > 0)

    def corners(self) -> tuple:
        """The keys whose corners :func:`sample_plants` takes (see ``corner_keys``).

        Returns
        -------
        tuple of str
        """
        if self.corner_keys is not None:
            return tuple(k for k in self.corner_keys if self.mapping[k] > 0)
        act = self.active
        return tuple(k for k in CORNER_PRIORITY if k in act)[:3]

    def to_dict(self) -> dict:
        """The set as plain data.

        Returns
        -------
        dict
            ``{"ranges": {key: half-width}, "corner_keys": [...]}`` (JSON-ready).
        """
        return {"ranges": self.mapping, "corner_keys": list(self.corners())}

    @classmethod
    def parse(cls, text: str, *, where: str = "--uncertainty") -> UncertaintySet:
        """From a CLI string ``key=value,key=value`` (e.g. ``torque_gain=0.05,D_b=0.2``).

        Parameters
        ----------
        text : str
            Comma-separated ``key=value`` pairs; ``"none"`` is the empty set.
        where : str
            Named in error messages.

        Returns
        -------
        UncertaintySet
        """
        text = text.strip()
        if text.lower() == "none":
            return cls(ranges=())
        if text.lower().endswith(".toml"):
            return cls.load(text, where=where)
        pairs = {}
        for part in filter(None, (p.strip() for p in text.split(","))):
            key, eq, value = part.partition("=")
            if not eq:
                raise UncertaintyError(f"{where}: {part!r} is not key=value")
            try:
                pairs[key.strip()] = float(value)
            except ValueError:
                raise UncertaintyError(f"{where}: {key.strip()} = {value!r} is not a "
                                       f"number") from None
        if not pairs:
            raise UncertaintyError(f"{where}: give key=value pairs, e.g. torque_gain=0.05,D_b=0.2")
        try:
            return cls(ranges=pairs)
        except UncertaintyError as exc:
            raise UncertaintyError(f"{where}: {exc}") from None

    @classmethod
    def load(cls, path, *, where: str = "--uncertainty") -> UncertaintySet:
        """From a TOML file's ``[uncertainty]`` table (e.g. ``uncertainty.toml`` of ``bellopt identify``).

        Parameters
        ----------
        path : str or path-like
            The file; its ``[uncertainty]`` table holds ``key = half-width`` (``plants``
            and ``seed`` there are ignored: they belong to the problem or the command line).
        where : str
            Named in error messages.

        Returns
        -------
        UncertaintySet
        """
        import tomllib
        from pathlib import Path

        path = Path(path)
        try:
            data = tomllib.loads(path.read_text())
        except FileNotFoundError:
            raise UncertaintyError(f"{where}: {path}: no such file") from None
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise UncertaintyError(f"{where}: {path}: cannot read it ({exc})") from None
        table = data.get("uncertainty")
        if not isinstance(table, dict):
            raise UncertaintyError(f"{where}: {path} has no [uncertainty] table")
        table = {k: v for k, v in table.items() if k not in ("plants", "seed")}
        return cls.from_table(table, where=f"{where}: {path}")

    @classmethod
    def from_table(cls, table: dict, *, where: str = "[uncertainty]") -> UncertaintySet:
        """From a problem file's ``[uncertainty]`` table (keys as in :meth:`parse`).

        Parameters
        ----------
        table : dict
            ``{key: half-width}``.
        where : str
            Named in error messages.

        Returns
        -------
        UncertaintySet
        """
        try:
            return cls(ranges=dict(table))
        except UncertaintyError as exc:
            raise UncertaintyError(f"{where}: {exc}") from None

    def check(self, bell: Bell, lr: float) -> None:
        """Refuse a set that contains an impossible plant, before any work.

        Every constraint on a bell (positive masses and inertias, ``k`` in [0, 1],
        ``B_b >= M L^2``, ``l_r < L``) is monotone in each parameter, so checking
        the corners of the box is enough.

        Parameters
        ----------
        bell : Bell
            The nominal bell.
        lr : float
            The nominal yoke offset, m.

        Raises
        ------
        UncertaintyError
            Naming the key (or keys, for a combination) that makes a plant impossible.
        """
        bell_keys = [k for k in self.active if k in BELL_KEYS]
        for k in self.active:  # one key at a time first: the message names exactly it
            if k == "torque_gain":
                continue
            for s in (-1.0, 1.0):
                self._plant_or_error(bell, lr, {k: s}, (k,))
        # Few keys interact (B_b with M and L; lr with L), so corners of the rest are skipped.
        joint = [k for k in bell_keys if k in ("B_b", "M", "L")] + (
            ["lr"] if "lr" in self.active and "L" in self.active else [])
        for signs in itertools.product((-1.0, 1.0), repeat=len(joint)):
            self._plant_or_error(bell, lr, dict(zip(joint, signs)), tuple(joint))

    def _plant_or_error(self, bell, lr, unit: dict, keys):
        try:
            return make_plant(self, bell, lr, unit, "check")
        except ParameterError as exc:
            r = self.mapping
            desc = ", ".join(f"{k} = {'+' if unit[k] > 0 else '-'}{r[k]:g}" for k in keys)
            raise UncertaintyError(f"uncertainty: {desc} gives an impossible plant "
                                   f"({exc})") from None


def make_plant(uset: UncertaintySet, bell: Bell, lr: float, unit: dict, label: str) -> Plant:
    """The plant at unit coordinates ``unit`` (``{key: u}``, ``u`` in [-1, 1]) of the box.

    Parameters
    ----------
    uset : UncertaintySet
    bell : Bell
        Nominal bell.
    lr : float
        Nominal yoke offset, m.
    unit : dict
        Coordinates in [-1, 1] per key; missing keys are at nominal.
    label : str
        The plant's label.

    Returns
    -------
    Plant

    Raises
    ------
    ParameterError
        The plant is impossible (a bell field out of its range, or ``l_r >= L``).
    """
    r = uset.mapping
    changes = {k: getattr(bell, k) * (1.0 + u * r[k]) for k, u in unit.items() if k in BELL_KEYS}
    b = bell.replace(**changes) if changes else bell
    lr_p = lr + unit.get("lr", 0.0) * r.get("lr", 0.0)
    b.check_lr(lr_p, where="l_r of the plant")
    gain = 1.0 + unit.get("torque_gain", 0.0) * r.get("torque_gain", 0.0)
    return Plant(bell=b, lr=float(lr_p), torque_gain=float(gain), label=label)


def nominal_plant(bell: Bell, lr: float) -> Plant:
    """The nominal plant: the bell as given, gain 1.

    Parameters
    ----------
    bell : Bell
    lr : float
        Yoke offset, m.

    Returns
    -------
    Plant
    """
    return Plant(bell=bell, lr=float(bell.check_lr(lr)), torque_gain=1.0, label="nominal")


def sample_plants(uset: UncertaintySet, bell: Bell, lr: float, *, n: int = 64,
                  seed: int = 0) -> tuple:
    """Plants of the set: corners of the most influential keys, then a Sobol sample.

    The first ``2^c`` plants are the corners of :meth:`UncertaintySet.corners`
    (the other keys at nominal); the rest are the first points of a scrambled
    Sobol sequence (``scipy.stats.qmc.Sobol``, seeded) over the whole box, each
    key uniform in its range. The nominal plant is not among them
    (:func:`nominal_plant`).

    Parameters
    ----------
    uset : UncertaintySet
    bell : Bell
        Nominal bell.
    lr : float
        Nominal yoke offset, m.
    n : int
        Number of plants (1 to :data:`MAX_PLANTS`); fewer than ``2^c`` keeps the first
        ``n`` corners.
    seed : int
        Seed of the scrambling; the same seed gives the same plants.

    Returns
    -------
    tuple of Plant

    Raises
    ------
    UncertaintyError
        The set holds an impossible plant (see :meth:`UncertaintySet.check`), or ``n < 1``.
    """
    from scipy.stats import qmc

    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_PLANTS:
        raise UncertaintyError(f"number of plants must be an integer from 1 to {MAX_PLANTS}, "
                               f"got {n!r}")
    lr = bell.check_lr(lr)
    uset.check(bell, lr)
    act = uset.active
    if not act:  # an empty set is the nominal plant alone
        return (Plant(bell, lr, 1.0, "nominal"),)
    plants = []
    ck = uset.corners()
    for signs in itertools.product((-1.0, 1.0), repeat=len(ck)):
        if len(plants) == n:
            break
        unit = dict(zip(ck, signs))
        label = "corner:" + ",".join(f"{k}{'+' if s > 0 else '-'}" for k, s in unit.items())
        plants.append(make_plant(uset, bell, lr, unit, label))
    rest = n - len(plants)
    if rest > 0:
        m = max(0, math.ceil(math.log2(rest)))
        u = qmc.Sobol(d=len(act), scramble=True, seed=int(seed)).random_base2(m)[:rest]
        for i, row in enumerate(2.0 * u - 1.0):
            plants.append(make_plant(uset, bell, lr, dict(zip(act, row)), f"sobol:{i}"))
    return tuple(plants)
