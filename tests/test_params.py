"""Bell parameters: validation, the yoke transform, TOML round trip."""
import math

import pytest

from bellopt import Bell, ParameterError, heart_of_lodz, load_bell, save_bell
from bellopt.params import PARAM_ORDER


def test_reference_bell_values():
    b = heart_of_lodz()
    assert (b.M, b.m, b.B_b, b.B_c, b.L, b.l, b.l_c) == (2633, 57.4, 1375, 45.15, 0.236, 0.739, -0.1)
    assert b.alpha == pytest.approx(0.5349, abs=1e-4)
    assert (b.D_c, b.D_b, b.k, b.g) == (4.539, 26.68, 0.05, 9.81)


@pytest.mark.parametrize("field,value", [
    ("M", 0.0), ("m", -1.0), ("B_b", 0.0), ("B_c", -3.0), ("alpha", 0.0), ("alpha", math.pi / 2),
    ("k", -0.1), ("k", 1.5), ("L", float("nan")), ("D_b", -1.0), ("g", float("inf")),
    ("l", "abc"),
])
def test_impossible_values_name_the_field(field, value):
    with pytest.raises(ParameterError, match=f"Bell.{field}"):
        Bell(**{field: value})


def test_lr_must_stay_below_L():
    b = heart_of_lodz()
    with pytest.raises(ParameterError, match="l_r"):
        b.vector(0.236)
    with pytest.raises(ParameterError, match="l_r"):
        b.check_lr(float("nan"))
    assert b.vector(0.235)[-1] == 0.235


def test_yoke_transform():
    b = heart_of_lodz()
    e = b.with_yoke(-0.5)
    assert e.L == pytest.approx(0.736)
    assert e.l_c == pytest.approx(0.4)
    # The inertia about the centre of mass does not depend on the yoke.
    assert e.B_b - e.M * e.L ** 2 == pytest.approx(b.B_b - b.M * b.L ** 2)
    assert len(b.vector()) == len(PARAM_ORDER)


def test_toml_round_trip(tmp_path):
    b = heart_of_lodz().replace(m=60.0, name='My "bell"')
    save_bell(b, tmp_path / "b.toml")
    assert load_bell(tmp_path / "b.toml") == b


def test_toml_errors_name_file_and_key(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[bell]\nmass = 3\n")
    with pytest.raises(ParameterError, match=r"bad.toml.*mass"):
        load_bell(p)
    p.write_text("[bell]\nbase = \"reference\"\nk = 2.0\n")
    with pytest.raises(ParameterError, match=r"bad.toml.*Bell.k"):
        load_bell(p)
    p.write_text("k = = 2\n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_bell(p)
    with pytest.raises(ParameterError, match="no such bell file"):
        load_bell(tmp_path / "missing.toml")


def test_replace_rejects_unknown():
    with pytest.raises(ParameterError, match="unknown bell parameter"):
        heart_of_lodz().replace(mass=1.0)


def test_a_renamed_keyword_takes_its_old_name_with_a_warning():
    from bellopt.continuation.design import design_stability
    from bellopt.params import renamed_keyword

    kw = dict(where="f", name="torque", old="T")
    assert renamed_keyword(3.0, None, **kw) == 3.0
    assert renamed_keyword(None, None, **kw) is None
    with pytest.warns(DeprecationWarning, match=r"f\(T=\.\.\.\) is deprecated; use torque="):
        assert renamed_keyword(None, 2.0, **kw) == 2.0
    with pytest.raises(ParameterError, match="give torque= only"):
        renamed_keyword(1.0, 2.0, **kw)
    # design_stability's reach_T: both names refused before any continuation runs
    with pytest.raises(ParameterError, match="give reach_torque= only"):
        design_stability(heart_of_lodz(), lr=0.0, torque=229.6, scheme="falling_2",
                         reach_torque=100.0, reach_T=100.0)


def test_a_new_motor_zone_keeps_the_drives_profile():
    ref = Bell()
    wide = ref.replace(motor_zone=math.radians(20.0))
    # the cos push still vanishes at the new zone's edges
    assert wide.motor_wavenumber == pytest.approx(math.pi / (2 * math.radians(20.0)))
    flat = ref.replace(motor_zone=0.2, motor_wavenumber=0.0)
    assert flat.replace(motor_zone=0.3).motor_wavenumber == 0.0
    # a wavenumber given with the zone is taken as given
    assert ref.replace(motor_zone=0.1, motor_wavenumber=3.0).motor_wavenumber == 3.0
    with pytest.raises(ParameterError, match="motor_zone"):
        ref.replace(motor_zone=-0.1)
