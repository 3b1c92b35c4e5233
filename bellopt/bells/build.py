"""A complete :class:`~bellopt.params.Bell` from what a founder and a bell-hanger know.

:func:`build_bell` combines the bell (its profile, or its mass and the standard
profile), the yoke or headstock, the clapper and the swing axis into the model's
parameters, and says of each whether it was given, computed or assumed.
:func:`build_from_spec` reads the same from a TOML spec (``bellopt bell SPEC.toml``).

Coordinates (m): ``z`` along the bell's axis from the crown downward, the bell
hanging at rest; the swing axis ``o1`` and the clapper's pivot ``o2`` lie on that
axis at ``axis_z`` and ``pivot_z``.
"""
from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._io import json_safe
from .._units import unit
from ..params import (
    DAMPING_EXPONENT,
    MOTOR_WAVENUMBER,
    MOTOR_ZONE,
    Bell,
    ParameterError,
    heart_of_lodz,
    motor_fields,
)
from .geometry import (
    BELL_BRONZE_DENSITY,
    STANDARD_PROFILE_SOURCE,
    STEEL_DENSITY,
    MassProperties,
    Profile,
    box,
    read_profile,
    rod,
    shell,
    sphere,
    standard_profile,
)

__all__ = ["Yoke", "Clapper", "BellBuild", "build_bell", "build_from_spec", "contact_angle",
           "ASSUMED_K"]

#: Restitution assumed when none is given: the reference bell's (bronze on iron).
ASSUMED_K = 0.05


@dataclass(frozen=True)
class Yoke:
    """The yoke or headstock (with its fittings), rigid with the bell.

    Give ``mass`` and ``z`` (its centre of gravity) and either ``inertia``
    (about the horizontal axis through that centre, kg m^2) or ``box = (width,
    height)`` (m: a uniform beam, width in the swing direction).

    Attributes
    ----------
    mass : float
        kg.
    z : float
        m, bell coordinates (< 0: above the crown).
    inertia : float or None
        kg m^2.
    box : tuple of float or None
        ``(width, height)``, m.
    """

    mass: float
    z: float
    inertia: float | None = None
    box: tuple | None = None

    def properties(self) -> tuple[MassProperties, str]:
        """Mass properties and how the inertia was found ("given" or "box ...")."""
        if (self.inertia is None) == (self.box is None):
            raise ParameterError("yoke: give inertia (kg m^2) or box = [width, height] (m), "
                                 "one of them")
        if self.inertia is not None:
            return MassProperties(self.mass, self.z, self.inertia), "given"
        if len(self.box) != 2:
            raise ParameterError(f"yoke: box must be [width, height] in m, got {self.box!r}")
        w, h = (float(v) for v in self.box)
        return box(self.mass, w, h, self.z), f"uniform box {w:g} x {h:g} m"


@dataclass(frozen=True)
class Clapper:
    """The clapper, hanging from its pivot ``o2`` at ``pivot_z`` (m, bell coordinates).

    Either its shape -- a round shaft from the pivot down, a ball and an optional
    flight below the ball, all steel unless ``density`` says otherwise -- or its
    ``mass``, ``cg`` (distance pivot to centre of gravity, m) and ``inertia``
    (about the pivot, kg m^2). ``ball_diameter`` and ``ball_at`` (distance pivot to
    ball centre, m) are needed in both cases for the contact angle, unless
    ``alpha_deg`` gives it.

    Attributes
    ----------
    pivot_z : float
        m.
    ball_diameter, ball_at : float or None
        m.
    shaft_length, shaft_diameter : float or None
        m.
    flight_length, flight_diameter : float or None
        m; the flight hangs below the ball.
    density : float
        kg/m^3.
    mass, cg, inertia : float or None
        kg, m, kg m^2 (instead of the shape).
    alpha_deg : float or None
        The contact angle, degrees, when it is known rather than computed.
    """

    pivot_z: float
    ball_diameter: float | None = None
    ball_at: float | None = None
    shaft_length: float | None = None
    shaft_diameter: float | None = None
    flight_length: float | None = None
    flight_diameter: float | None = None
    density: float = STEEL_DENSITY
    mass: float | None = None
    cg: float | None = None
    inertia: float | None = None
    alpha_deg: float | None = None

    def properties(self) -> tuple[MassProperties, str]:
        """Mass properties in the clapper's own coordinates (``z`` from the pivot down)."""
        given = [self.mass, self.cg, self.inertia]
        if any(v is not None for v in given):
            if any(v is None for v in given):
                raise ParameterError("clapper: mass, cg and inertia go together")
            if self.inertia < self.mass * self.cg ** 2:
                raise ParameterError(f"clapper: inertia {self.inertia:g} kg m^2 about the "
                                     f"pivot is below mass cg^2 = {self.mass * self.cg ** 2:g}")
            return (MassProperties(self.mass, self.cg, self.inertia - self.mass * self.cg ** 2),
                    "given")
        need = {"shaft_length": self.shaft_length, "shaft_diameter": self.shaft_diameter,
                "ball_diameter": self.ball_diameter, "ball_at": self.ball_at}
        missing = [k for k, v in need.items() if v is None]
        if missing:
            raise ParameterError(f"clapper: missing {', '.join(missing)} (or give mass, cg, "
                                 "inertia)")
        parts = rod(self.shaft_length, self.shaft_diameter, 0.0, self.density)
        parts = parts + sphere(self.ball_diameter, self.ball_at, self.density)
        how = (f"steel shaft {self.shaft_length:g} m x {self.shaft_diameter * 1e3:g} mm, "
               f"ball {self.ball_diameter * 1e3:g} mm at {self.ball_at:g} m")
        if (self.flight_length is None) != (self.flight_diameter is None):
            raise ParameterError("clapper: flight_length and flight_diameter go together")
        if self.flight_length is not None:
            parts = parts + rod(self.flight_length, self.flight_diameter, self.ball_at,
                                self.density)
            how += f", flight {self.flight_length:g} m x {self.flight_diameter * 1e3:g} mm"
        return parts, how


def contact_angle(profile: Profile, pivot_z: float, ball_at: float,
                  ball_diameter: float) -> tuple[float, float]:
    """The clapper-bell angle at which the ball first touches the inside of the bell.

    The ball's centre swings on a circle of radius ``ball_at`` about the pivot; by
    the axial symmetry the nearest point of the inner surface lies in the plane of
    the swing, so contact is where the centre's distance to the inner profile
    (a polyline in ``(r, z)``) equals the ball's radius.

    Parameters
    ----------
    profile : Profile
    pivot_z, ball_at, ball_diameter : float
        m.

    Returns
    -------
    alpha : float
        rad, in (0, pi/2).
    z_contact : float
        Height of the contact point, m (bell coordinates).

    Raises
    ------
    ParameterError
        If the ball does not fit inside the bell at rest or never reaches it.
    """
    pts = profile.inner_surface()
    a, b = pts[:-1], pts[1:]
    rb = ball_diameter / 2

    def gap(beta):
        c = np.array([ball_at * math.sin(beta), pivot_z + ball_at * math.cos(beta)])
        d = b - a
        L2 = np.maximum(np.sum(d * d, axis=1), 1e-300)
        u = np.clip(np.sum((c - a) * d, axis=1) / L2, 0.0, 1.0)
        near = a + u[:, None] * d
        dist = np.hypot(*(near - c).T)
        i = int(np.argmin(dist))
        return float(dist[i] - rb), float(near[i, 1])

    z_ball = pivot_z + ball_at
    if not profile.z[0] < z_ball < profile.z[-1]:
        raise ParameterError(f"clapper: the ball's centre at rest (z = {z_ball:g} m) is outside "
                             f"the bell (z from {profile.z[0]:g} to {profile.z[-1]:g} m)")
    if gap(0.0)[0] <= 0:
        raise ParameterError("clapper: the ball does not fit inside the bell at rest")
    betas = np.radians(np.arange(0.05, 89.95, 0.05))
    prev = 0.0
    for beta in betas:
        if gap(beta)[0] <= 0:
            lo, hi = prev, float(beta)
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if gap(mid)[0] > 0 else (lo, mid)
            return hi, gap(hi)[1]
        prev = float(beta)
    raise ParameterError("clapper: the ball never reaches the bell below 90 degrees (clapper "
                         "too short or its pivot too high)")


@dataclass(frozen=True)
class BellBuild:
    """What :func:`build_bell` returns.

    Attributes
    ----------
    status : str
        ``"ok"`` (errors raise :class:`~bellopt.params.ParameterError`).
    message : str
        A summary and any warnings.
    bell : Bell
    provenance : dict
        ``{field: (kind, how)}``: ``kind`` is ``"given"``, ``"computed"`` or
        ``"assumed"``; ``how`` says from what.
    parts : dict
        ``{"bell", "yoke", "clapper": MassProperties}`` (the clapper's in its own
        coordinates, from the pivot down).
    details : dict
        Diameter (m), height (m), density (kg/m^3), contact height ``z_contact``
        (m) and its fraction of the bell's height, the small-swing period (s) at
        ``l_r = 0``, the profile's source.
    """

    status: str
    message: str
    bell: Bell
    provenance: dict
    parts: dict
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Plain-JSON form."""
        return {"status": self.status, "message": self.message,
                "bell": json_safe(self.bell),
                "provenance": {k: {"kind": v[0], "how": v[1]} for k, v in self.provenance.items()},
                "parts": {k: {"mass": p.mass, "z": p.z, "inertia": p.inertia}
                          for k, p in self.parts.items()},
                "details": self.details}

    def to_pandas(self):
        """The provenance table: one row per field (``field, value, unit, kind, how``)."""
        import pandas as pd

        return pd.DataFrame([{"field": k, "value": getattr(self.bell, k), "unit": unit(k) or "1",
                              "kind": v[0], "how": v[1]} for k, v in self.provenance.items()])

    def to_toml(self, *, command: str | None = None) -> str:
        """A bell file (readable by :func:`~bellopt.params.load_bell`) with its provenance.

        Parameters
        ----------
        command : str, optional
            The command that built it, written as a comment.

        Returns
        -------
        str
        """
        b = self.bell
        lines = [f"# {b.name}: built by bellopt bell from the founder's and bell-hanger's data."]
        if command:
            lines.append(f"# {command}")
        lines += [f"# {self.message}".replace("\n", "\n# "), "", "[bell]",
                  f"name = {json.dumps(b.name)}"]
        for k, (kind, how) in self.provenance.items():
            v = getattr(b, k)
            if k == "alpha":
                lines.append(f"alpha_deg = {math.degrees(v)!r}  # {kind}: {how}; "
                             f"{v:.6f} rad")
            else:
                lines.append(f"{k} = {v!r}  # {unit(k) or '1'}, {kind}: {how}")
        if (b.motor_zone, b.motor_wavenumber) != (MOTOR_ZONE, MOTOR_WAVENUMBER):
            profile = "flat" if b.motor_wavenumber == 0 else "cos"
            lines += ["", "[motor]  # the drive, given",
                      f"zone = {b.motor_zone!r}  # rad ({math.degrees(b.motor_zone):.6g} degrees)",
                      f"profile = {json.dumps(profile)}"]
        lines += ["", "[provenance]"]
        lines += [f"{k} = {json.dumps(kind + ': ' + how)}" for k, (kind, how) in
                  self.provenance.items()]
        lines += ["", "[details]"]
        for k, v in self.details.items():
            lines.append(f"{k} = {json.dumps(v) if isinstance(v, str) else repr(float(v))}")
        return "\n".join(lines) + "\n"




def build_bell(*, clapper: Clapper, axis_z: float, profile: Profile | None = None,
               diameter: float | None = None, mass: float | None = None,
               density: float | None = None, yoke: Yoke | None = None,
               D_b: float | None = None, D_c: float | None = None, k: float | None = None,
               g: float = 9.81, name: str = "bell") -> BellBuild:
    """A complete bell from its parts.

    The bell's shell is ``profile`` (with ``density``, default bell bronze), or
    the standard profile (:func:`~bellopt.bells.geometry.standard_profile`) scaled
    to ``diameter``, or to the diameter at which it has ``mass`` in bell bronze;
    with ``diameter`` and ``mass`` both, the density is ``mass`` over the
    profile's volume. ``M`` and ``B_b`` are the shell plus the yoke (the clapper
    apart, as the model has it), ``L`` the distance from the swing axis down to
    their centre of gravity, ``l_c`` from the axis to the pivot (< 0: pivot above
    it), ``alpha`` the angle at which the clapper's ball meets the bell. Damping
    and restitution not given are assumed: the reference bell's, with the damping
    scaled by the size ratio ``s = (M / M_ref)^(1/3)`` (``D_c``: ``(m /
    m_ref)^(1/3)``) to the power :data:`~bellopt.params.DAMPING_EXPONENT`
    (docs/model.rst, 'Scaling a bell'), ``k`` = :data:`ASSUMED_K`.

    Parameters
    ----------
    clapper : Clapper
    axis_z : float
        Height of the swing axis ``o1``, m (bell coordinates; < 0 above the crown).
    profile : Profile, optional
    diameter, mass, density : float, optional
        m, kg, kg/m^3.
    yoke : Yoke, optional
        None: the bell hangs without one (its own mass only).
    D_b, D_c, k : float, optional
        N m s, N m s, 1: given values (else assumed as above).
    g : float
        m/s^2.
    name : str

    Returns
    -------
    BellBuild

    Raises
    ------
    ParameterError
        Naming what is impossible (a profile with ``r_inner >= r_outer``, a clapper
        that never reaches the bell, an axis at or below the centre of gravity...).
    """
    b = _Build()
    sh = _shell(b, profile, diameter, mass, density)
    bodies = _bodies(b, sh, yoke, clapper, axis_z, mass)
    alpha, z_contact = _alpha(b, clapper, sh.profile)
    ref = heart_of_lodz()
    M, L, B_b, cp = bodies.total.mass, bodies.L, bodies.total.about(axis_z), bodies.clapper
    D_b = _damping(b, "D_b", D_b, ref.D_b, (M / ref.M) ** (1 / 3), f"M / {ref.M:g} kg")
    D_c = _damping(b, "D_c", D_c, ref.D_c, (cp.mass / ref.m) ** (1 / 3), f"m / {ref.m:g} kg")
    if k is None:
        k = ASSUMED_K
        b.prov["k"] = ("assumed", "the reference bell's restitution (bronze on iron)")
    else:
        b.prov["k"] = ("given", "")
    b.prov["g"] = ("given" if g != 9.81 else "assumed", "standard gravity" if g == 9.81 else "")
    bell = Bell(M=M, m=cp.mass, B_b=B_b, B_c=cp.about(0.0), L=L, l=cp.z,
                l_c=clapper.pivot_z - axis_z, alpha=alpha, D_c=float(D_c), D_b=float(D_b),
                k=float(k), g=g, name=name)
    order = ("M", "B_b", "L", "m", "B_c", "l", "l_c", "alpha", "D_b", "D_c", "k", "g")
    prov = {f: b.prov[f] for f in order}
    period = 2 * math.pi * math.sqrt(B_b / (M * g * L))
    profile = sh.profile
    details = {"diameter": profile.diameter, "height": profile.height, "density": sh.rho,
               "bell_mass": sh.props.mass, "z_cg": bodies.total.z, "axis_z": float(axis_z),
               "pivot_z": float(clapper.pivot_z),
               "z_contact": z_contact, "contact_fraction_of_height":
               (z_contact - profile.z[0]) / profile.height if math.isfinite(z_contact)
               else math.nan, "small_swing_period": period,
               "profile_source": STANDARD_PROFILE_SOURCE if sh.src.startswith("standard")
               else sh.src}
    msg = (f"{name}: M = {M:.4g} kg, B_b = {B_b:.4g} kg m^2, L = {L:.4g} m, m = {cp.mass:.4g} kg, "
           f"alpha = {math.degrees(alpha):.2f} deg ({alpha:.4f} rad); small-swing period "
           f"{period:.3g} s")
    if b.notes:
        msg += "\n" + "\n".join(b.notes)
    return BellBuild("ok", msg, bell, prov, bodies.parts, details)


@dataclass
class _Build:
    """What the steps of :func:`build_bell` record: each field's provenance
    (``{field: (kind, how)}``) and the notes and warnings for its message, in order."""

    prov: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)


@dataclass(frozen=True)
class _Shell:
    """The bell's shell: its profile, density and mass properties, the profile's source and
    how its mass was found."""

    profile: Profile
    rho: float
    props: MassProperties
    src: str
    mass_how: str


def _shell(b: _Build, profile, diameter, mass, density) -> _Shell:
    """The shell: of ``profile``, or of the standard profile at ``diameter`` and/or ``mass``."""
    if profile is not None:
        if diameter is not None or mass is not None:
            raise ParameterError("bell: give a profile, or the standard profile's diameter "
                                 "and/or mass, not both")
        rho = BELL_BRONZE_DENSITY if density is None else float(density)
        src = f"profile {profile.where}"
        return _Shell(profile, rho, shell(profile, rho), src, f"{src}, density {rho:g} kg/m^3")
    if diameter is None and mass is None:
        raise ParameterError("bell: give a profile CSV, or a diameter and/or mass for the "
                             "standard profile")
    unit = standard_profile(1.0)
    if diameter is None:
        rho = BELL_BRONZE_DENSITY if density is None else float(density)
        diameter = (float(mass) / shell(unit, rho).mass) ** (1 / 3)
        b.notes.append(f"diameter {diameter:.4g} m from the mass {mass:g} kg in bronze of "
                       f"{rho:g} kg/m^3")
    profile = standard_profile(float(diameter))
    if mass is not None and density is None:
        rho = float(mass) / shell(profile, 1.0).mass
    else:
        rho = BELL_BRONZE_DENSITY if density is None else float(density)
    if mass is not None and density is not None:
        raise ParameterError("bell: with the standard profile give mass or density, "
                             "not both")
    src = f"standard profile at diameter {diameter:.4g} m"
    mass_how = (f"bell mass {mass:g} kg" if mass is not None else
                f"{src}, density {rho:g} kg/m^3")
    if mass is not None and not 7000 <= rho <= 10000:
        b.notes.append(f"warning: the mass and diameter imply a density of {rho:.0f} kg/m^3 "
                       "(bell bronze: 8600); the standard profile may not fit this bell")
    return _Shell(profile, rho, shell(profile, rho), src, mass_how)


@dataclass(frozen=True)
class _Bodies:
    """The swinging parts: each part's mass properties (for the result), the bell with its
    yoke (``total``), the clapper (in its own coordinates) and ``L``."""

    parts: dict
    total: MassProperties
    clapper: MassProperties
    L: float


def _bodies(b: _Build, sh: _Shell, yoke, clapper, axis_z, mass) -> _Bodies:
    """The bell, yoke and clapper combined about the swing axis (provenance of ``M, B_b, L,
    m, B_c, l, l_c``)."""
    parts = {"bell": sh.props}
    total = sh.props
    yoke_how = "no yoke"
    if yoke is not None:
        yp, yoke_how = yoke.properties()
        parts["yoke"] = yp
        total = total + yp
        yoke_how = f"yoke {yp.mass:g} kg at z = {yp.z:g} m ({yoke_how})"
    cp, clapper_how = clapper.properties()
    parts["clapper"] = cp
    L = total.z - axis_z
    if not L > 0:
        raise ParameterError(f"axis: the swing axis at z = {axis_z:g} m is not above the centre "
                             f"of gravity of bell and yoke (z = {total.z:.4g} m); the model "
                             "needs L > 0 on its reference yoke")
    prov = b.prov
    prov["M"] = ("given" if mass is not None and yoke is None else "computed",
                 sh.mass_how + (f" + {yoke_how}" if yoke is not None else ""))
    prov["B_b"] = ("computed", f"shell of revolution ({sh.src}) + {yoke_how}, about the axis at "
                   f"z = {axis_z:g} m")
    prov["L"] = ("computed", f"centre of gravity of bell and yoke at z = {total.z:.6g} m, axis "
                 f"at z = {axis_z:g} m")
    shape_given = clapper.mass is not None
    prov["m"] = ("given" if shape_given else "computed", clapper_how)
    prov["B_c"] = ("given" if shape_given else "computed", f"about the pivot; {clapper_how}")
    prov["l"] = ("given" if shape_given else "computed", f"pivot to centre of gravity; "
                 f"{clapper_how}")
    prov["l_c"] = ("computed", f"pivot at z = {clapper.pivot_z:g} m, axis at z = {axis_z:g} m")
    return _Bodies(parts, total, cp, L)


def _alpha(b: _Build, clapper: Clapper, profile: Profile):
    """``(alpha, z_contact)``: the contact angle, given or where the ball meets the profile
    (``z_contact`` NaN if given)."""
    if clapper.alpha_deg is not None:
        b.prov["alpha"] = ("given", f"{clapper.alpha_deg:g} deg")
        return math.radians(clapper.alpha_deg), math.nan
    if clapper.ball_diameter is None or clapper.ball_at is None:
        raise ParameterError("clapper: the contact angle needs ball_diameter and ball_at "
                             "(or give alpha_deg)")
    alpha, z_contact = contact_angle(profile, clapper.pivot_z, clapper.ball_at,
                                     clapper.ball_diameter)
    b.prov["alpha"] = ("computed", f"ball {clapper.ball_diameter * 1e3:g} mm at "
                       f"{clapper.ball_at:g} m from the pivot meets the inner profile at "
                       f"z = {z_contact:.4g} m")
    frac = (z_contact - profile.z[0]) / profile.height
    if frac < 0.8:
        b.notes.append(f"warning: the ball meets the bell at {100 * frac:.0f} % of its height, "
                       "above the sound bow (near 90 %)")
    return alpha, z_contact


def _damping(b: _Build, key: str, given, ref_value: float, s: float, ratio: str) -> float:
    """Damping ``key``: given, or the reference bell's scaled by the size ratio ``s``
    (``ratio``: of what) to the power DAMPING_EXPONENT."""
    if given is not None:
        b.prov[key] = ("given", "")
        return given
    b.prov[key] = ("assumed", f"reference {ref_value:g} N m s x s^{DAMPING_EXPONENT:g}, "
                   f"s = ({ratio})^(1/3) = {s:.4g}")
    return ref_value * s ** DAMPING_EXPONENT

_SPEC = {"": {"name", "bell", "yoke", "clapper", "axis", "assumed", "motor"},
         "bell": {"profile", "diameter", "mass", "density"},
         "yoke": {"mass", "z", "inertia", "box"},
         "clapper": {"pivot_z", "ball_diameter", "ball_at", "shaft_length", "shaft_diameter",
                     "flight_length", "flight_diameter", "density", "mass", "cg", "inertia",
                     "alpha_deg"},
         "axis": {"z"},
         "assumed": {"D_b", "D_c", "k", "g"}}


def build_from_spec(path) -> BellBuild:
    """:func:`build_bell` from a TOML spec (format: docs/guide/your_bell.md).

    Tables ``[bell]`` (``profile`` CSV relative to the spec, or ``diameter`` and/or
    ``mass``; ``density``), ``[yoke]`` (``mass``, ``z``, ``inertia`` or ``box``),
    ``[clapper]`` (the :class:`Clapper` fields), ``[axis]`` (``z``), ``[assumed]``
    (``D_b``, ``D_c``, ``k``, ``g`` to give instead of assume), ``[motor]`` (the drive's
    ``zone_deg`` and ``profile``, default the reference drive's); ``name`` at top level.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    BellBuild

    Raises
    ------
    ParameterError
        Naming the file and what is wrong.
    """
    path = Path(path)
    data = _read_spec(path)
    _check_spec(data, path)
    b = dict(data.get("bell", {}))
    try:
        profile = None
        if "profile" in b:
            f = Path(b.pop("profile"))
            profile = read_profile(f if f.is_absolute() else path.parent / f)
        built = build_bell(clapper=Clapper(**data["clapper"]), axis_z=data["axis"]["z"],
                           profile=profile, diameter=b.get("diameter"), mass=b.get("mass"),
                           density=b.get("density"), yoke=_spec_yoke(data.get("yoke")),
                           name=data.get("name", path.stem), **data.get("assumed", {}))
        if "motor" in data:  # the drive: given, not computed
            drive = motor_fields(data["motor"], "[motor]")
            built = dataclasses.replace(built, bell=dataclasses.replace(built.bell, **drive))
        return built
    except ParameterError as exc:
        raise ParameterError(f"{path}: {exc}") from None


def _read_spec(path: Path) -> dict:
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ParameterError(f"{path}: no such bell spec") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{path}: cannot read ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: not valid TOML ({exc})") from None


def _check_spec(data: dict, path: Path) -> None:
    """Every key known, every value a number (but a profile's file and a yoke's box),
    the clapper's pivot and the axis given."""
    for key in data:
        if key not in _SPEC[""]:
            raise ParameterError(f"{path}: unknown key {key!r}; allowed: "
                                 f"{', '.join(sorted(_SPEC['']))}")
    for table in ("bell", "yoke", "clapper", "axis", "assumed"):
        t = data.get(table, {})
        if not isinstance(t, dict):
            raise ParameterError(f"{path}: [{table}] must be a table")
        for key, v in t.items():
            if key not in _SPEC[table]:
                raise ParameterError(f"{path}: unknown key {key!r} in [{table}]; allowed: "
                                     f"{', '.join(sorted(_SPEC[table]))}")
            if key not in ("profile", "box") and (isinstance(v, bool)
                                                  or not isinstance(v, (int, float))):
                raise ParameterError(f"{path}: {table}.{key} must be a number, got {v!r}")
    for table in ("clapper", "axis"):
        if table not in data:
            raise ParameterError(f"{path}: [{table}] is required")
    if "pivot_z" not in data["clapper"]:
        raise ParameterError(f"{path}: clapper.pivot_z (m) is required")
    if "z" not in data["axis"]:
        raise ParameterError(f"{path}: axis.z (m) is required")


def _spec_yoke(y: dict | None):
    """The ``[yoke]`` table as a :class:`Yoke` (None: no yoke)."""
    if y is None:
        return None
    for key in ("mass", "z"):
        if key not in y:
            raise ParameterError(f"yoke.{key} is required")
    return Yoke(mass=y["mass"], z=y["z"], inertia=y.get("inertia"),
                box=tuple(y["box"]) if "box" in y else None)
