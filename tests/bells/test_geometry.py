"""Mass properties of shells of revolution against closed forms; scaling laws; the bell builder."""
import math

import numpy as np
import pytest

from bellopt import ParameterError, load_bell
from bellopt.bells import (
    BELL_BRONZE_DENSITY,
    Clapper,
    Profile,
    Yoke,
    build_bell,
    contact_angle,
    shell,
    standard_profile,
)
from bellopt.params import read_bell, scale_bell

RHO = 8600.0


def test_thick_cylinder_exact():
    ro, ri, H, z0 = 0.5, 0.45, 0.8, 0.1
    p = Profile([z0, z0 + H], [ro, ro], [ri, ri])
    got = shell(p, RHO)
    M = RHO * math.pi * (ro ** 2 - ri ** 2) * H
    assert got.mass == pytest.approx(M, rel=1e-12)
    assert got.z == pytest.approx(z0 + H / 2, rel=1e-12)
    assert got.inertia == pytest.approx(M * ((ro ** 2 + ri ** 2) / 4 + H ** 2 / 12), rel=1e-12)


def test_thin_cylindrical_shell():
    R, t, H = 0.6, 6e-5, 1.1
    p = Profile([0.0, 0.37, H], [R + t / 2] * 3, [R - t / 2] * 3)
    got = shell(p, RHO)
    M = 2 * math.pi * R * t * H * RHO
    assert got.mass == pytest.approx(M, rel=1e-6)
    assert got.z == pytest.approx(H / 2, rel=1e-6)
    assert got.inertia == pytest.approx(M * (R ** 2 / 2 + H ** 2 / 12), rel=1e-6)


def _cone(c, h):
    """Solid cone r = c z, 0 <= z <= h (apex at 0): mass/rho, first moment, inertia about apex."""
    R = c * h
    v = math.pi * R ** 2 * h / 3
    return v, v * 3 * h / 4, v * (3 * R ** 2 / 20 + 3 * h ** 2 / 5)


def _frustum(c, apex, z_top, z_bot):
    """Solid frustum of the cone r = c (z - apex) between z_top and z_bot: (v, Sz, I about z=0)."""
    v1, s1, i1 = _cone(c, z_bot - apex)
    v0, s0, i0 = _cone(c, z_top - apex)
    v, s, i = v1 - v0, s1 - s0, i1 - i0
    # move from the apex to z = 0: first moment + v apex; inertia via the centroid
    zc = s / v
    i_c = i - v * zc ** 2
    return v, s + v * apex, i_c + v * (zc + apex) ** 2


def test_conical_frustum_shell():
    z_top, z_bot = 0.05, 0.95
    # outer cone r = 0.4 (z + 0.5), inner r = 0.4 (z + 0.4): a shell of constant horizontal wall
    co, ao, ci, ai = 0.4, -0.5, 0.4, -0.4
    zs = np.array([z_top, z_bot])
    p = Profile(zs, co * (zs - ao), ci * (zs - ai))
    vo, so, io = _frustum(co, ao, z_top, z_bot)
    vi, si, ii = _frustum(ci, ai, z_top, z_bot)
    M = RHO * (vo - vi)
    zc = (so - si) / (vo - vi)
    I = RHO * (io - ii) - M * zc ** 2
    got = shell(p, RHO)
    assert got.mass == pytest.approx(M, rel=1e-6)
    assert got.z == pytest.approx(zc, rel=1e-6)
    assert got.inertia == pytest.approx(I, rel=1e-6)
    # more stations on the same straight lines change nothing
    zs = np.linspace(z_top, z_bot, 7)
    fine = shell(Profile(zs, co * (zs - ao), ci * (zs - ai)), RHO)
    assert fine.mass == pytest.approx(M, rel=1e-12) and fine.inertia == pytest.approx(I, rel=1e-12)


@pytest.mark.parametrize("s", [0.5, 1.7])
def test_scaling_laws_of_the_shell(s):
    a, b = shell(standard_profile(1.0)), shell(standard_profile(s))
    assert b.mass == pytest.approx(a.mass * s ** 3, rel=1e-12)
    assert b.z == pytest.approx(a.z * s, rel=1e-12)
    assert b.inertia == pytest.approx(a.inertia * s ** 5, rel=1e-12)


def test_standard_profile_is_a_plausible_bell():
    p = standard_profile(1.0)
    assert p.diameter == pytest.approx(1.0) and p.height == pytest.approx(0.8)
    # a 1 m church bell weighs roughly 0.5-0.7 t
    assert 450 < shell(p, BELL_BRONZE_DENSITY).mass < 750


@pytest.mark.parametrize("z,ro,ri,pattern", [
    ([0, 0.5, 1.0], [0.3, 0.4, 0.5], [0.2, 0.4, 0.45], r"row 2: r_inner = 0.4 m >= r_outer = 0.4"),
    ([0, 0.5, 0.4], [0.3, 0.4, 0.5], [0.2, 0.3, 0.45], r"row 3: .*self-intersecting"),
    ([0, 0.5], [0.3, 0.4], [-0.1, 0.3], r"row 1: r_inner = -0.1 m < 0"),
    ([0.0], [0.3], [0.2], r"at least 2 rows"),
])
def test_impossible_profiles(z, ro, ri, pattern):
    with pytest.raises(ParameterError, match=pattern):
        Profile(z, ro, ri)


def test_contact_angle_in_a_cylinder():
    Ri, H, zp, a, d = 0.4, 1.0, 0.05, 0.7, 0.1
    p = Profile([0, H], [0.45, 0.45], [Ri, Ri])
    alpha, zc = contact_angle(p, zp, a, d)
    beta = math.asin((Ri - d / 2) / a)
    assert alpha == pytest.approx(beta, abs=1e-9)
    assert zc == pytest.approx(zp + a * math.cos(beta), abs=1e-9)
    with pytest.raises(ParameterError, match="never reaches"):
        contact_angle(Profile([0, H], [2.0, 2.0], [1.9, 1.9]), zp, a, d)


def _parts(s=1.0):
    return dict(diameter=1.0 * s,
                yoke=Yoke(mass=150 * s ** 3, z=-0.15 * s, box=(0.3 * s, 0.25 * s)),
                clapper=Clapper(pivot_z=0.03 * s, shaft_length=0.62 * s, shaft_diameter=0.035 * s,
                                ball_diameter=0.11 * s, ball_at=0.74 * s, flight_length=0.12 * s,
                                flight_diameter=0.04 * s),
                axis_z=-0.08 * s)


def test_build_bell_scales_like_scale_bell():
    a = build_bell(**_parts(1.0)).bell
    s = 1.6
    b = build_bell(**_parts(s)).bell
    want = scale_bell(a, s)
    for k in ("M", "m", "B_b", "B_c", "L", "l", "l_c", "alpha", "D_b", "D_c", "k"):
        assert getattr(b, k) == pytest.approx(getattr(want, k), rel=1e-9, abs=1e-12), k


def test_build_bell_parts_add_up():
    r = build_bell(**_parts())
    b = r.bell
    shell_p = r.parts["bell"]
    assert b.M == pytest.approx(shell_p.mass + 150)
    zg = (shell_p.mass * shell_p.z + 150 * -0.15) / b.M
    assert b.L == pytest.approx(zg + 0.08)
    I = shell_p.inertia + shell_p.mass * (shell_p.z + 0.08) ** 2 \
        + 150 * (0.3 ** 2 + 0.25 ** 2) / 12 + 150 * 0.07 ** 2
    assert b.B_b == pytest.approx(I)
    assert b.l_c == pytest.approx(0.11)
    # clapper: shaft + ball + flight of steel
    rho = 7850
    ms = rho * math.pi * 0.0175 ** 2 * 0.62
    mb = rho * 4 / 3 * math.pi * 0.055 ** 3
    mf = rho * math.pi * 0.02 ** 2 * 0.12
    assert b.m == pytest.approx(ms + mb + mf)
    assert b.l == pytest.approx((ms * 0.31 + mb * 0.74 + mf * 0.80) / b.m)
    Ic = (ms * (3 * 0.0175 ** 2 + 0.62 ** 2) / 12 + ms * 0.31 ** 2 + 0.4 * mb * 0.055 ** 2
          + mb * 0.74 ** 2 + mf * (3 * 0.02 ** 2 + 0.12 ** 2) / 12 + mf * 0.80 ** 2)
    assert b.B_c == pytest.approx(Ic)
    assert {v[0] for v in r.provenance.values()} <= {"given", "computed", "assumed"}
    assert r.provenance["D_b"][0] == "assumed" and r.provenance["alpha"][0] == "computed"
    assert 0.8 < r.details["contact_fraction_of_height"] < 1.0


def test_mass_and_standard_profile():
    r = build_bell(mass=800.0, clapper=Clapper(pivot_z=0.0, mass=20.0, cg=0.6, inertia=8.0,
                                               alpha_deg=30.0), axis_z=-0.1)
    assert r.parts["bell"].mass == pytest.approx(800.0)
    assert r.details["density"] == pytest.approx(BELL_BRONZE_DENSITY)
    assert r.bell.alpha == pytest.approx(math.radians(30.0))
    assert r.provenance["m"][0] == "given"
    r2 = build_bell(mass=800.0, diameter=1.0, clapper=Clapper(pivot_z=0.0, mass=20.0, cg=0.6,
                                                              inertia=8.0, alpha_deg=30.0),
                    axis_z=-0.1)
    assert r2.parts["bell"].mass == pytest.approx(800.0) and r2.details["density"] > 10000
    assert "imply a density of 12614" in r2.message


def test_toml_round_trip(tmp_path):
    r = build_bell(**_parts())
    p = tmp_path / "b.toml"
    p.write_text(r.to_toml(command="bellopt bell x.toml --out b.toml"))
    src = read_bell(p)
    assert src.borrowed == ()
    for k in ("M", "m", "B_b", "B_c", "L", "l", "l_c", "D_b", "D_c", "k"):
        assert getattr(src.bell, k) == getattr(r.bell, k)
    assert src.bell.alpha == pytest.approx(r.bell.alpha, abs=1e-15)
    assert load_bell(p).name == "bell"


SPEC = """name = "test bell"
[bell]
profile = "prof.csv"
[yoke]
mass = 30.0
z = -0.08
inertia = 0.4
[clapper]
pivot_z = 0.02
shaft_length = 0.33
shaft_diameter = 0.02
ball_diameter = 0.06
ball_at = 0.36
[axis]
z = -0.04
"""


def test_cli_bell(tmp_path, capsys):
    from bellopt.cli import main

    (tmp_path / "prof.csv").write_text(standard_profile(0.55).to_csv_text())
    (tmp_path / "spec.toml").write_text(SPEC)
    out = tmp_path / "b.toml"
    assert main(["bell", str(tmp_path / "spec.toml"), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "alpha" in text and "deg" in text and "computed" in text and "assumed" in text
    b = load_bell(out)
    assert b.name == "test bell" and 50 < b.M < 150
    # a bad profile: one line, exit 2
    (tmp_path / "prof.csv").write_text("z,r_outer,r_inner\n0,0.2,0.1\n0.3,0.25,0.25\n")
    assert main(["bell", str(tmp_path / "spec.toml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "prof.csv: row 2: r_inner = 0.25 m >= r_outer" in err
    (tmp_path / "prof.csv").write_text("z,r_outer,r_inner\n0,0.2,0.1\n0.3,0.25,0.2\n0.2,0.3,0.2\n")
    assert main(["bell", str(tmp_path / "spec.toml"), "--out", str(out)]) == 2
    assert "self-intersecting" in capsys.readouterr().err
    (tmp_path / "prof.csv").write_text(standard_profile(0.55).to_csv_text())
    (tmp_path / "spec.toml").write_text(SPEC.replace("[axis]\nz = -0.04", "[axis]\nz = 0.4"))
    assert main(["bell", str(tmp_path / "spec.toml"), "--out", str(out)]) == 2
    assert "not above the centre of gravity" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["bell_150kg", "bell_800kg", "bell_5t"])
def test_catalogue_bells_are_rebuilt_from_their_specs(name):
    from pathlib import Path

    from bellopt.bells import build_from_spec

    root = Path(__file__).resolve().parents[2] / "problems" / "bells"
    built = build_from_spec(root / "specs" / f"{name}.toml")
    src = read_bell(root / f"{name}.toml")
    assert src.borrowed == ()
    for k in ("M", "m", "B_b", "B_c", "L", "l", "l_c", "D_b", "D_c", "k"):
        # to 1e-12: the profile's integrals are numpy sums, whose last digit depends on
        # the CPU's vector width (B_b one ulp apart on two machines)
        assert getattr(src.bell, k) == pytest.approx(getattr(built.bell, k), rel=1e-12), k
    assert src.bell.alpha == pytest.approx(built.bell.alpha, abs=1e-15)
    assert built.parts["bell"].mass == pytest.approx(float(name[5:].replace("kg", "")
                                                           .replace("5t", "5000")))


def test_a_spec_s_motor_table_gives_the_built_bell_its_drive(tmp_path):
    import math
    from pathlib import Path

    from bellopt.bells import build_from_spec

    root = Path(__file__).resolve().parents[2] / "problems" / "bells" / "specs"
    text = (root / "bell_800kg.toml").read_text()
    (tmp_path / "spec.toml").write_text(text + "\n[motor]\nzone_deg = 15\nprofile = \"flat\"\n")
    built = build_from_spec(tmp_path / "spec.toml")
    assert built.bell.motor_zone == pytest.approx(math.radians(15))
    assert built.bell.motor_wavenumber == 0.0
    (tmp_path / "bell.toml").write_text(built.to_toml())
    assert read_bell(tmp_path / "bell.toml").bell == built.bell  # the file keeps the drive
    plain = build_from_spec(root / "bell_800kg.toml")
    assert "[motor]" not in plain.to_toml()  # the reference drive is not written
