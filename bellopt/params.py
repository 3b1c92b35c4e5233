"""Bell parameters: a frozen dataclass in SI units, validation, TOML I/O.

The yoke offset ``l_r`` and the motor torque are *not* part of :class:`Bell`:
they are design choices passed to the model and the simulator, so that one
bell can be studied over a whole (``l_r``, ``T``) grid.
"""
from __future__ import annotations

import dataclasses
import json
import math
import tomllib
import warnings
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from ._io import json_safe, write_atomic

__all__ = ["Bell", "heart_of_lodz", "ParameterError", "PARAM_ORDER", "MOTOR_ZONE",
           "MOTOR_WAVENUMBER", "MOTOR_PROFILES", "motor_wavenumber", "motor_zone_from_degrees",
           "ZONE_INDEX", "WAVENUMBER_INDEX", "MOTOR_KEYS", "motor_fields", "MOTOR_FIELDS",
           "REFERENCE_TORQUE", "load_bell", "save_bell", "BellFile", "read_bell",
           "bell_from_table", "alpha_in_radians", "scale_bell", "REQUIRED_FIELDS",
           "PROVENANCE_FIELDS", "DAMPING_EXPONENT",
           "BellScale", "bell_scale"]

#: Maximum motor torque of the reference bell, N m.
REFERENCE_TORQUE = 229.6


class ParameterError(ValueError):
    """An impossible or unreadable parameter value (a user error)."""


#: The reference drive's motor zone: half-width, rad (12 degrees).
MOTOR_ZONE = math.pi / 15
#: The reference drive's torque profile is ``cos(MOTOR_WAVENUMBER * phi1)``, 1/rad: it
#: vanishes at the zone's edges.
MOTOR_WAVENUMBER = 7.5
#: The motor's torque profiles over its zone, by name (:func:`motor_wavenumber`).
MOTOR_PROFILES = ("cos", "flat")


def renamed_keyword(value, old_value, *, where: str, name: str, old: str, stacklevel: int = 3):
    """``value``, or what a keyword's deprecated name gave in its place.

    A keyword renamed for the package's one vocabulary (``launch`` for the launch a
    user chooses, ``torque`` for ``T``) still works under its old name, with a
    :class:`DeprecationWarning`; giving both names is an error.

    Parameters
    ----------
    value, old_value : object or None
        What the caller received under the new and the old name (None: not given).
    where : str
        The function's name, for the messages.
    name, old : str
        The new and the old keyword.
    stacklevel : int
        Passed to :func:`warnings.warn` (3: the caller of the function that calls this).
    """
    if old_value is None:
        return value
    if value is not None:
        raise ParameterError(f"{where}: give {name}= only ({old}= is its deprecated name)")
    warnings.warn(f"{where}({old}=...) is deprecated; use {name}=", DeprecationWarning,
                  stacklevel=stacklevel)
    return old_value


def motor_zone_from_degrees(zone_deg: float) -> float:
    """A motor zone's half-width in rad from degrees (12 degrees: :data:`MOTOR_ZONE` exactly,
    so that a file that states the reference drive computes what the default does).

    Parameters
    ----------
    zone_deg : float
        Half-width, degrees.

    Returns
    -------
    float
        rad.
    """
    return MOTOR_ZONE if zone_deg == 12 else math.radians(zone_deg)


def motor_wavenumber(zone: float, profile: str = "cos") -> float:
    """The wavenumber of a torque profile over a zone of half-width ``zone`` (rad).

    Parameters
    ----------
    zone : float
        Half-width of the motor zone, rad.
    profile : {"cos", "flat"}
        ``"cos"``: the push ``cos(pi phi1 / (2 zone))`` vanishes at the zone's edges (the
        reference drive's); ``"flat"``: the full amplitude across the zone.

    Returns
    -------
    float
        1/rad (7.5 for the reference's 12-degree cos profile).

    Raises
    ------
    ParameterError
        For an unknown profile.
    """
    if profile == "flat":
        return 0.0
    if profile != "cos":
        raise ParameterError(f"motor profile must be one of {', '.join(MOTOR_PROFILES)}, got "
                             f"{profile!r}")
    return MOTOR_WAVENUMBER if zone == MOTOR_ZONE else math.pi / (2.0 * zone)


@dataclass(frozen=True)
class Bell:
    """Yoke-bell-clapper parameters; defaults: "The Heart of Lodz".

    The model and its parameters are described in docs/model.rst, 'The model'.

    Attributes
    ----------
    M : float
        Mass of the bell with its yoke, kg.
    m : float
        Mass of the clapper, kg.
    B_b : float
        Bell's moment of inertia about its axis o1, kg m^2.
    B_c : float
        Clapper's moment of inertia about its axis o2, kg m^2.
    L : float
        Distance from o1 to the bell's centre of gravity, m.
    l : float
        Distance from o2 to the clapper's centre of gravity, m.
    l_c : float
        Signed distance from o1 to o2, m (negative: o2 above o1).
    alpha : float
        Clapper-bell contact angle, rad, in (0, pi/2).
    D_c : float
        Viscous damping in the clapper's joint, N m s.
    D_b : float
        Viscous damping in the bell's bearing, N m s.
    k : float
        Coefficient of energy restitution of the relative motion, in [0, 1].
    g : float
        Gravitational acceleration, m/s^2.
    name : str
        A label, not used in any computation.
    motor_zone : float
        Half-width of the motor zone, rad: the motor pushes while ``|phi1|`` is at most
        this (the reference drive's 12 degrees, ``pi / 15``).
    motor_wavenumber : float
        The motor's torque profile over the zone is ``cos(motor_wavenumber * phi1)``,
        1/rad: ``pi / (2 motor_zone)`` (7.5 for the reference drive) for a push that
        vanishes at the zone's edges (``profile = "cos"``), 0 for a constant one
        (``profile = "flat"``); see :func:`motor_wavenumber`.
    """

    M: float = 2633.0
    m: float = 57.4
    B_b: float = 1375.0
    B_c: float = 45.15
    L: float = 0.236
    l: float = 0.739
    l_c: float = -0.1
    alpha: float = math.radians(30.65)
    D_c: float = 4.539
    D_b: float = 26.68
    k: float = 0.05
    g: float = 9.81
    name: str = "Heart of Lodz"
    # the drive's fields are left out of repr and of json_safe where they are the reference
    # drive's, so results keyed on a bell (solve's cache, diagram manifests) stay valid
    motor_zone: float = field(default=MOTOR_ZONE, metadata={"omit_default": True})
    motor_wavenumber: float = field(default=MOTOR_WAVENUMBER, metadata={"omit_default": True})

    def __repr__(self) -> str:
        parts = (f"{f.name}={getattr(self, f.name)!r}" for f in fields(self)
                 if not (f.metadata.get("omit_default") and getattr(self, f.name) == f.default))
        return f"Bell({', '.join(parts)})"

    def __post_init__(self):
        for f in fields(self):
            if f.name == "name":
                if not isinstance(self.name, str):
                    raise ParameterError(f"Bell.name must be a string, got {self.name!r}")
                continue
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ParameterError(f"Bell.{f.name} must be a number, got {v!r}")
            if not math.isfinite(v):
                raise ParameterError(f"Bell.{f.name} must be finite, got {v!r}")
            object.__setattr__(self, f.name, float(v))
        for name in ("M", "m", "B_b", "B_c", "l", "g"):
            if getattr(self, name) <= 0:
                raise ParameterError(f"Bell.{name} must be positive, got {getattr(self, name)!r}")
        for name in ("D_c", "D_b"):
            if getattr(self, name) < 0:
                raise ParameterError(f"Bell.{name} (damping) must be >= 0, got {getattr(self, name)!r}")
        if not 0 < self.alpha < math.pi / 2:
            raise ParameterError(f"Bell.alpha must lie in (0, pi/2) rad, got {self.alpha!r}")
        if not 0 <= self.k <= 1:
            raise ParameterError(f"Bell.k must lie in [0, 1], got {self.k!r}")
        if not 0 < self.motor_zone < math.pi / 2:
            raise ParameterError(f"Bell.motor_zone must lie in (0, pi/2) rad (a half-width), got "
                                 f"{self.motor_zone!r}")
        if not 0 <= self.motor_wavenumber * self.motor_zone <= math.pi / 2 * (1 + 1e-12):
            raise ParameterError(
                f"Bell.motor_wavenumber must lie in [0, pi / (2 motor_zone)] = [0, "
                f"{math.pi / 2 / self.motor_zone:.6g}] 1/rad (the push must not reverse inside "
                f"the zone), got {self.motor_wavenumber!r}")
        if self.B_b - self.M * self.L ** 2 < 0:
            raise ParameterError(
                f"Bell.B_b={self.B_b} is below M L^2={self.M * self.L ** 2:.6g}: "
                "the inertia about the centre of mass would be negative")

    # -- yoke offset -------------------------------------------------------
    def check_lr(self, lr: float, *, where: str = "l_r") -> float:
        """Return ``lr`` as a float or raise :class:`ParameterError`.

        ``lr`` (m) must be finite and below ``L``: at ``lr = L`` the axis passes
        through the bell's centre of mass and the bell has no restoring torque.

        Parameters
        ----------
        lr : float
            Yoke offset ``l_r`` to check, m.
        where : str
            How the value is named in the error message (e.g. a file and key).

        Returns
        -------
        float

        Raises
        ------
        ParameterError
            If ``lr`` is not a finite number below ``L``.
        """
        try:
            lr = float(lr)
        except (TypeError, ValueError):
            raise ParameterError(f"{where} must be a number, got {lr!r}") from None
        if not math.isfinite(lr):
            raise ParameterError(f"{where} must be finite, got {lr!r}")
        if lr >= self.L:
            raise ParameterError(
                f"{where}={lr} m must be below L={self.L} m (at l_r = L the axis "
                "passes through the bell's centre of mass)")
        return lr

    def with_yoke(self, lr: float) -> Bell:
        """The equivalent bell on the reference yoke for yoke offset ``lr`` (m).

        The transform of docs/model.rst, 'The model': ``L_r = L - l_r``, ``l_cr = l_c - l_r``,
        ``B_br = (B_b - M L^2) + M L_r^2``. The model applies the same
        transform symbolically; this method is for reporting only.

        Parameters
        ----------
        lr : float
            Yoke offset ``l_r``, m (below ``L``).

        Returns
        -------
        Bell
            A bell with ``L``, ``l_c`` and ``B_b`` replaced by ``L_r``, ``l_cr``, ``B_br``.
        """
        lr = self.check_lr(lr)
        L_r = self.L - lr
        return dataclasses.replace(self, L=L_r, l_c=self.l_c - lr,
                                   B_b=self.B_b - self.M * self.L ** 2 + self.M * L_r ** 2)

    def vector(self, lr: float = 0.0) -> np.ndarray:
        """Parameter vector in the model's order :data:`PARAM_ORDER`, shape (15,).

        Parameters
        ----------
        lr : float
            Yoke offset ``l_r``, m; the last entry of the vector.

        Returns
        -------
        ndarray, shape (15,)
        """
        lr = self.check_lr(lr)
        return np.array([getattr(self, n) for n in PARAM_ORDER[:-1]] + [lr], dtype=float)

    @property
    def cos_profile(self) -> bool:
        """True when the push follows the cos profile over its zone, vanishing at the
        zone's edges (the wavenumber :func:`motor_wavenumber` gives the zone); a flat or
        other drive is False."""
        return self.motor_wavenumber == motor_wavenumber(self.motor_zone, "cos")

    def replace(self, **changes) -> Bell:
        """A copy with some fields changed (validated).

        A new ``motor_zone`` without a new ``motor_wavenumber`` keeps the drive's
        torque profile: a cos push still vanishes at the new zone's edges (its
        wavenumber follows the zone, :func:`motor_wavenumber`), a flat one stays flat.
        So a diagram may sweep the zone of a cos drive past the reference's 12 degrees.

        Parameters
        ----------
        **changes
            New values of :class:`Bell` fields, SI units (e.g. ``k=0.1``).

        Returns
        -------
        Bell

        Raises
        ------
        ParameterError
            For an unknown field or an impossible value.
        """
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ParameterError(f"unknown bell parameter(s): {', '.join(sorted(unknown))}")
        if "motor_zone" in changes and "motor_wavenumber" not in changes and self.cos_profile:
            zone = changes["motor_zone"]
            if isinstance(zone, (int, float)) and zone > 0:  # else __post_init__ says why
                changes["motor_wavenumber"] = motor_wavenumber(float(zone), "cos")
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class BellScale:
    """How big a bell is relative to the reference bell (all 1 for the reference).

    The rules (docs/model.rst, 'Scaling a bell'), exact ratios of the bells' own
    parameters at ``l_r = 0``: ``length = (M / M_ref)^(1/3)`` (the size of a bell
    of the same alloy), ``torque = M L / (M L)_ref`` (the gravity torque), ``time =
    omega0_ref / omega0`` with ``omega0 = sqrt(M g L / B_b)`` (the small-swing
    frequency). For a bell scaled by ``s`` they are ``s``, ``s^4`` and ``s^0.5``.

    Attributes
    ----------
    length, torque, time : float
        Ratios, 1.
    """

    length: float
    torque: float
    time: float

    @property
    def velocity(self) -> float:
        """Ratio of angular velocities, ``1 / time``."""
        return 1.0 / self.time


def bell_scale(bell: Bell) -> BellScale:
    """The :class:`BellScale` of ``bell`` against the reference bell.

    Parameters
    ----------
    bell : Bell

    Returns
    -------
    BellScale
    """
    ref = heart_of_lodz()

    def omega0(b):
        return math.sqrt(b.M * b.g * b.L / b.B_b)

    return BellScale(length=(bell.M / ref.M) ** (1 / 3), torque=(bell.M * bell.L) / (ref.M * ref.L),
                     time=omega0(ref) / omega0(bell) if bell.L > 0 else math.inf)


#: Order of the model's parameter vector ``p``; ``lr`` is the yoke offset, m.
PARAM_ORDER = ("M", "m", "B_b", "B_c", "L", "l", "l_c", "alpha", "D_c", "D_b", "k", "g",
               "motor_zone", "motor_wavenumber", "lr")
#: The :class:`Bell` fields that describe its drive, not the bell (the motor zone and profile).
MOTOR_FIELDS = ("motor_zone", "motor_wavenumber")
#: Indices of the motor zone's half-width and of its profile's wavenumber in the vector.
ZONE_INDEX = PARAM_ORDER.index("motor_zone")
WAVENUMBER_INDEX = PARAM_ORDER.index("motor_wavenumber")




def heart_of_lodz() -> Bell:
    """The reference bell, "The Heart of Lodz" (Lodz cathedral); see docs/model.rst."""
    return Bell()


#: Fields a bell file must give (or borrow with ``base`` / ``scale_from``); ``g``
#: defaults to standard gravity 9.81 m/s^2 and ``name`` to the file's stem.
REQUIRED_FIELDS = ("M", "m", "B_b", "B_c", "L", "l", "l_c", "alpha", "D_c", "D_b", "k")
#: The fields whose origin a bell file records (its ``[provenance]`` table,
#: :attr:`BellFile.sources`): the required ones and ``g``.
PROVENANCE_FIELDS = (*REQUIRED_FIELDS, "g")

#: Exponent of the length scale in the scaling of the viscous dampings ``D_b``,
#: ``D_c`` (docs/model.rst, 'Scaling a bell'): the same decay per swing period.
DAMPING_EXPONENT = 4.5

#: Exponent of the length scale per :class:`Bell` field in :func:`scale_bell`.
_SCALE_EXPONENT = {"M": 3.0, "m": 3.0, "B_b": 5.0, "B_c": 5.0, "L": 1.0, "l": 1.0, "l_c": 1.0,
                   "alpha": 0.0, "D_c": DAMPING_EXPONENT, "D_b": DAMPING_EXPONENT, "k": 0.0,
                   "g": 0.0}

#: What a bell file may say about where its missing fields come from.
_BASES = ("reference",)


def scale_bell(bell: Bell, s: float, *, name: str | None = None) -> Bell:
    """A geometrically similar bell, ``s`` times the size of ``bell``.

    Lengths scale as ``s``, masses as ``s^3`` (same alloy), inertias as ``s^5``,
    the dampings ``D_b``, ``D_c`` as ``s^4.5`` (:data:`DAMPING_EXPONENT`: the
    same decay per period; docs/model.rst, 'Scaling a bell'); ``alpha``, ``k``
    and ``g`` are unchanged. The scaled bell swings like ``bell`` with times
    ``x s^0.5`` when its torques are ``x s^4`` and its yoke offset ``x s``.

    Parameters
    ----------
    bell : Bell
        The bell to scale.
    s : float
        Length scale factor, > 0.
    name : str, optional
        The new bell's name (default: ``"<name> x s"``).

    Returns
    -------
    Bell

    Raises
    ------
    ParameterError
        If ``s`` is not a positive finite number.
    """
    if isinstance(s, bool) or not isinstance(s, (int, float)) or not (math.isfinite(s) and s > 0):
        raise ParameterError(f"scale must be a positive number, got {s!r}")
    changes = {k: getattr(bell, k) * s ** e for k, e in _SCALE_EXPONENT.items() if e}
    return dataclasses.replace(bell, **changes, name=name or f"{bell.name} x {s:g}")


@dataclass(frozen=True)
class BellFile:
    """A bell read from a file or a table, with what it borrowed.

    Attributes
    ----------
    bell : Bell
    base : str or None
        ``"reference"`` when missing fields came from the reference bell
        (``base`` or ``scale_from``), else None.
    scale : float or None
        The ``scale`` of a ``scale_from`` file, else None.
    given : tuple of str
        Fields the file gave.
    borrowed : tuple of str
        Fields taken from the (scaled) base, in :data:`REQUIRED_FIELDS` order (and ``g``).
    where : str
        The file (or table) it came from.
    provenance : dict
        The file's ``[provenance]`` table, ``{field: text}`` (what ``bellopt bell`` and
        ``bellopt identify`` say of each value); empty if it has none.
    """

    bell: Bell
    base: str | None = None
    scale: float | None = None
    given: tuple = ()
    borrowed: tuple = ()
    where: str = ""
    provenance: dict = field(default_factory=dict)

    @property
    def sources(self) -> dict:
        """Where each parameter came from, ``{field: text}`` over :data:`PROVENANCE_FIELDS`:
        the file's ``[provenance]`` entry (``computed: ...``,
        ``assumed: ...`` as ``bellopt bell`` writes them), else ``given``, or what it
        borrowed from the (scaled) reference bell, or ``default`` (``g``)."""
        base = ("the reference bell" if self.scale is None
                else f"the reference bell scaled by {self.scale:g}")
        out = {}
        for k in PROVENANCE_FIELDS:
            if k in self.provenance:
                out[k] = self.provenance[k]
            elif k in self.borrowed:
                out[k] = f"borrowed: {base}"
            else:
                out[k] = "given" if k in self.given else "default"
        return out

    @property
    def note(self) -> str:
        """One line saying what was borrowed ("" if nothing was)."""
        if not self.borrowed:
            return ""
        src = ("the reference bell" if self.scale is None
               else f"the reference bell scaled by {self.scale:g}")
        return f"{self.where}: took {', '.join(self.borrowed)} from {src}"

    def to_dict(self) -> dict:
        """Plain-JSON form: the bell's fields plus base, scale, given, borrowed, sources."""
        return {"bell": json_safe(self.bell),
                "base": self.base, "scale": self.scale, "given": list(self.given),
                "borrowed": list(self.borrowed), "where": self.where, "sources": self.sources}


def alpha_in_radians(data: dict, where: str) -> dict:
    """Turn a table's ``alpha_deg`` (degrees) into ``alpha`` (rad), in place.

    Parameters
    ----------
    data : dict
        A bell table, or a problem file's overrides of one.
    where : str
        How the table is named in messages.

    Returns
    -------
    dict
        ``data``.

    Raises
    ------
    ParameterError
        If both are given, or ``alpha_deg`` is not a number.
    """
    if "alpha_deg" not in data:
        return data
    if "alpha" in data:
        raise ParameterError(f"{where}: give alpha (rad) or alpha_deg (degrees), not both")
    a = data.pop("alpha_deg")
    if isinstance(a, bool) or not isinstance(a, (int, float)):
        raise ParameterError(f"{where}: alpha_deg must be a number of degrees, got {a!r}")
    data["alpha"] = math.radians(a)
    return data


def bell_from_table(table: dict, *, where: str = "<bell>", name: str = "bell") -> BellFile:
    """A bell from a parsed TOML table: complete, or saying what it borrows.

    Every field of :data:`REQUIRED_FIELDS` must be given, unless the table says
    ``base = "reference"`` (missing fields from the reference bell) or
    ``scale_from = "reference"`` with ``scale = s`` (missing fields from the
    reference bell scaled by :func:`scale_bell`). ``alpha_deg`` (degrees) may
    stand for ``alpha`` (rad). ``g`` defaults to 9.81 m/s^2, ``name`` to ``name``.

    Parameters
    ----------
    table : dict
        The fields (SI units; ``alpha_deg`` in degrees) and the keys above.
    where : str
        How the table is named in messages (a file name).
    name : str
        The bell's name if the table gives none.

    Returns
    -------
    BellFile

    Raises
    ------
    ParameterError
        Naming the missing or unknown fields, or an impossible value.
    """
    data = dict(table)
    if "motor" in data:
        data.update(motor_fields(data.pop("motor"), f"{where} [motor]"))
    allowed = {f.name for f in fields(Bell)} | {"alpha_deg", "base", "scale_from", "scale"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ParameterError(f"{where}: unknown key(s) {', '.join(unknown)}; "
                             f"allowed: {', '.join(sorted(allowed))}")
    base, scale_from, scale = data.pop("base", None), data.pop("scale_from", None), \
        data.pop("scale", None)
    for key, v in (("base", base), ("scale_from", scale_from)):
        if v is not None and v not in _BASES:
            raise ParameterError(f"{where}: {key} = {v!r}; allowed: "
                                 f"{', '.join(repr(b) for b in _BASES)}")
    if base is not None and scale_from is not None:
        raise ParameterError(f"{where}: give base or scale_from, not both")
    if (scale is None) != (scale_from is None):
        raise ParameterError(f"{where}: scale_from = \"reference\" and scale = s go together")
    alpha_in_radians(data, where)
    ref = heart_of_lodz()
    if scale_from is not None:
        try:
            ref = scale_bell(ref, scale)
        except ParameterError as exc:
            raise ParameterError(f"{where}: {exc}") from None
    missing = [k for k in REQUIRED_FIELDS if k not in data]
    if missing and base is None and scale_from is None:
        raise ParameterError(
            f"{where}: missing {', '.join(missing)}; give them, or say base = \"reference\" "
            f"(take them from the reference bell) or scale_from = \"reference\" with scale = s")
    borrowed = tuple(missing) if (base or scale_from) else ()
    given = tuple(k for k in PROVENANCE_FIELDS if k in data)
    values = {k: getattr(ref, k) for k in borrowed}
    if "g" not in data and (base or scale_from):
        values["g"] = ref.g
    values.update(data)
    values.setdefault("name", name)
    try:
        bell = Bell(**values)
    except (ParameterError, TypeError) as exc:
        raise ParameterError(f"{where}: {exc}") from None
    return BellFile(bell=bell, base="reference" if (base or scale_from) else None, scale=scale,
                    given=given, borrowed=borrowed, where=where)


#: Keys of a ``[motor]`` table that describe the drive's zone and profile (bell files and
#: problem files): the zone's half-width in degrees or rad, the profile's name.
MOTOR_KEYS = ("zone_deg", "zone", "profile")


def motor_fields(table, where: str = "[motor]") -> dict:
    """The :class:`Bell` fields ``motor_zone`` and ``motor_wavenumber`` from a ``[motor]``
    table: ``zone_deg`` (degrees) or ``zone`` (rad), the zone's half-width (default 12
    degrees), and ``profile`` (``"cos"``, the default, or ``"flat"``).

    Parameters
    ----------
    table : dict
        Only the keys of :data:`MOTOR_KEYS`.
    where : str
        How the table is named in messages.

    Returns
    -------
    dict

    Raises
    ------
    ParameterError
        Naming the key: unknown, not a positive angle below 90 degrees, an unknown profile.
    """
    if not isinstance(table, dict):
        raise ParameterError(f"{where}: must be a table (zone_deg = ..., profile = ...)")
    unknown = sorted(set(table) - set(MOTOR_KEYS))
    if unknown:
        raise ParameterError(f"{where}: unknown key(s) {', '.join(unknown)}; allowed: "
                             f"{', '.join(MOTOR_KEYS)}")
    if "zone_deg" in table and "zone" in table:
        raise ParameterError(f"{where}: give zone (rad) or zone_deg (degrees), not both")
    zone = MOTOR_ZONE
    for key in ("zone_deg", "zone"):
        if key in table:
            v = table[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v <= 0:
                raise ParameterError(f"{where}: {key} must be a positive number (the zone's "
                                     f"half-width), got {v!r}")
            zone = motor_zone_from_degrees(v) if key == "zone_deg" else float(v)
    if not zone < math.pi / 2:
        raise ParameterError(f"{where}: the zone's half-width must be below 90 degrees, got "
                             f"{math.degrees(zone):.6g}")
    profile = table.get("profile", "cos")
    try:
        k = motor_wavenumber(zone, profile)
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from None
    return {"motor_zone": zone, "motor_wavenumber": k}


def read_bell(path) -> BellFile:
    """Read a bell file and say what it borrowed (see :func:`bell_from_table`).

    Parameters
    ----------
    path : str or path-like
        The TOML file: the fields at top level or in a ``[bell]`` table.

    Returns
    -------
    BellFile

    Raises
    ------
    ParameterError
        If the file is missing, unreadable, not TOML, lacks fields without saying
        where they come from, or has unknown keys or impossible values.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ParameterError(f"{path}: no such bell file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{path}: cannot read bell file ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: not valid TOML ({exc})") from None
    provenance = {}
    if "bell" in data and isinstance(data["bell"], dict):
        motor, prov = data.get("motor"), data.get("provenance")
        data = dict(data["bell"])
        if motor is not None:  # a [motor] table beside [bell]
            data["motor"] = motor
        if isinstance(prov, dict):  # what bellopt bell and bellopt identify say of each value
            provenance = {k: str(v) for k, v in prov.items() if k in PROVENANCE_FIELDS}
    bf = bell_from_table(data, where=str(path), name=path.stem)
    return dataclasses.replace(bf, provenance=provenance) if provenance else bf


def load_bell(path) -> Bell:
    """Read a bell from a TOML file.

    The file holds the :class:`Bell` fields at top level or in a ``[bell]``
    table. It gives every field of :data:`REQUIRED_FIELDS`, or says where the
    missing ones come from: ``base = "reference"`` or ``scale_from =
    "reference"`` with ``scale = s`` (:func:`bell_from_table`; use
    :func:`read_bell` to learn which fields were borrowed).

    Parameters
    ----------
    path : str or path-like
        The TOML file.

    Returns
    -------
    Bell

    Raises
    ------
    ParameterError
        If the file is missing, unreadable, not TOML, lacks fields without saying
        where they come from, or has unknown keys or impossible values.
    """
    return read_bell(path).bell


def save_bell(bell: Bell, path) -> None:
    """Write ``bell`` as a TOML file readable by :func:`load_bell`.

    Parameters
    ----------
    bell : Bell
        The bell to write (a ``[bell]`` table with every field).
    path : str or path-like
        The file to write (overwritten).
    """
    lines = ["[bell]"]
    for f in fields(bell):
        v = getattr(bell, f.name)
        if f.name in MOTOR_FIELDS and v == f.default:
            continue  # the reference drive: the file needs no motor
        lines.append(f"{f.name} = {json.dumps(v) if isinstance(v, str) else repr(v)}")

    write_atomic(Path(path), "\n".join(lines) + "\n")
