"""Bell files are complete or say what they borrow; geometric scaling of a bell."""
import math
from pathlib import Path

import numpy as np
import pytest

import bellopt
from bellopt import ParameterError, heart_of_lodz, load_bell
from bellopt.design.problem import ProblemError, load_problem
from bellopt.params import DAMPING_EXPONENT, REQUIRED_FIELDS, read_bell, save_bell, scale_bell

ROOT = Path(__file__).resolve().parents[1]


def _write(tmp_path, text, name="b.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_missing_fields_are_named(tmp_path):
    p = _write(tmp_path, "[bell]\nM = 800.0\nm = 20.0\nD_c = 1.0\n")
    with pytest.raises(ParameterError) as exc:
        load_bell(p)
    msg = str(exc.value)
    assert "b.toml: missing B_b, B_c, L, l, l_c, alpha, D_b, k;" in msg
    assert 'base = "reference"' in msg and "\n" not in msg


def test_complete_file_needs_no_base_and_keeps_its_values(tmp_path):
    b = heart_of_lodz().replace(m=60.0, D_b=3.0, name="mine")
    save_bell(b, tmp_path / "b.toml")
    src = read_bell(tmp_path / "b.toml")
    assert src.bell == b and src.borrowed == () and src.note == ""
    assert set(src.given) == set(REQUIRED_FIELDS) | {"g"}


def test_g_and_name_have_defaults(tmp_path):
    text = "\n".join(f"{k} = {getattr(heart_of_lodz(), k)!r}" for k in REQUIRED_FIELDS)
    b = load_bell(_write(tmp_path, text, "tower.toml"))
    assert b.g == 9.81 and b.name == "tower"


def test_base_reference_says_what_it_took(tmp_path):
    src = read_bell(_write(tmp_path, 'base = "reference"\nm = 40.0\nD_b = 5.0\n'))
    ref = heart_of_lodz()
    assert src.bell == ref.replace(m=40.0, D_b=5.0, name="b")
    assert src.borrowed == ("M", "B_b", "B_c", "L", "l", "l_c", "alpha", "D_c", "k")
    assert src.note.endswith("took M, B_b, B_c, L, l, l_c, alpha, D_c, k from the reference bell")


def test_scale_from_reference(tmp_path):
    src = read_bell(_write(tmp_path, 'scale_from = "reference"\nscale = 0.68\nk = 0.1\n'))
    ref, s = heart_of_lodz(), 0.68
    b = src.bell
    assert b.M == pytest.approx(ref.M * s ** 3, rel=1e-12)
    assert b.m == pytest.approx(ref.m * s ** 3, rel=1e-12)
    assert b.B_b == pytest.approx(ref.B_b * s ** 5, rel=1e-12)
    assert b.B_c == pytest.approx(ref.B_c * s ** 5, rel=1e-12)
    for k in ("L", "l", "l_c"):
        assert getattr(b, k) == pytest.approx(getattr(ref, k) * s, rel=1e-12)
    assert b.D_b == pytest.approx(ref.D_b * s ** 4.5, rel=1e-12)
    assert b.D_c == pytest.approx(ref.D_c * s ** 4.5, rel=1e-12)
    assert (b.alpha, b.k, b.g) == (ref.alpha, 0.1, ref.g)
    assert "k" not in src.borrowed and "scaled by 0.68" in src.note
    assert DAMPING_EXPONENT == 4.5


@pytest.mark.parametrize("text,pattern", [
    ('base = "lodz"\n', r"base = 'lodz'; allowed: 'reference'"),
    ('scale_from = "reference"\n', r"scale_from = \"reference\" and scale = s go together"),
    ('scale = 0.5\n', r"go together"),
    ('scale_from = "reference"\nscale = -1\n', r"scale must be a positive number"),
    ('base = "reference"\nscale_from = "reference"\nscale = 2\n', r"not both"),
    ('base = "reference"\nalpha = 0.5\nalpha_deg = 30\n', r"alpha \(rad\) or alpha_deg"),
    ('base = "reference"\nalpha_deg = 95\n', r"Bell.alpha must lie in"),
])
def test_bad_bases_are_refused(tmp_path, text, pattern):
    with pytest.raises(ParameterError, match=pattern):
        load_bell(_write(tmp_path, text))


def test_alpha_in_degrees(tmp_path):
    b = load_bell(_write(tmp_path, 'base = "reference"\nalpha_deg = 30.65\n'))
    assert b.alpha == pytest.approx(heart_of_lodz().alpha, abs=1e-15)


def test_shipped_bell_files_are_complete():
    for f in sorted((ROOT / "problems" / "bells").glob("*.toml")):
        src = read_bell(f)
        assert src.borrowed == (), f


def test_problem_inline_bell_and_file_overrides(tmp_path):
    design = "[design]\nlr = 0.0\ntorque = 20.0\n[target]\nschemes = ['falling_2']\n"
    p = _write(tmp_path, "[bell]\nscale_from = 'reference'\nscale = 0.5\n" + design, "p.toml")
    prob = load_problem(p)
    assert prob.bell.M == pytest.approx(2633 * 0.125)
    assert "scaled by 0.5" in prob.bell_note
    p = _write(tmp_path, "[bell]\n" + design, "q.toml")
    assert load_problem(p).bell == heart_of_lodz() and load_problem(p).bell_note == ""
    save_bell(heart_of_lodz().replace(name="x"), tmp_path / "x.toml")
    p = _write(tmp_path, "[bell]\nfile = 'x.toml'\nalpha_deg = 25\n" + design, "r.toml")
    assert load_problem(p).bell.alpha == pytest.approx(math.radians(25))
    p = _write(tmp_path, "[bell]\nfile = 'x.toml'\nbase = 'reference'\n" + design, "s.toml")
    with pytest.raises(ProblemError, match="belongs in the bell file"):
        load_problem(p)


def test_cli_notes_what_was_borrowed(tmp_path, capsys):
    from bellopt.cli import main

    p = _write(tmp_path, 'base = "reference"\nm = 40.0\n')
    assert main(["simulate", "--duration", "1", "--bell", str(p)]) == 0
    assert "took M, B_b" in capsys.readouterr().err
    p = _write(tmp_path, "m = 40.0\n", "c.toml")
    assert main(["simulate", "--duration", "1", "--bell", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "c.toml: missing M, B_b" in err


def test_scaled_bell_swings_like_the_reference():
    """Dynamic similarity: angles equal at times x s^0.5 with torques x s^4, l_r x s."""
    s, lr, T, t_end = 0.68, -0.1, 229.6, 90.0
    ref = heart_of_lodz()
    small = scale_bell(ref, s)
    a = bellopt.simulate(ref, lr=lr, torque=T, t_end=t_end)
    b = bellopt.simulate(small, lr=lr * s, torque=T * s ** 4, t_end=t_end * math.sqrt(s))
    assert a.ok and b.ok
    xa, xb = np.asarray(a.x, float), np.asarray(b.x, float)
    # state (phi1, phi2, w1, w2): angles equal, angular velocities x s^-0.5
    np.testing.assert_allclose(xb[[0, 1]], xa[[0, 1]], atol=1e-6)
    np.testing.assert_allclose(xb[[2, 3]] * math.sqrt(s), xa[[2, 3]], atol=1e-6)
    # a wrong damping law breaks the similarity
    wrong = small.replace(D_b=ref.D_b * s ** 5, D_c=ref.D_c * s ** 5)
    c = bellopt.simulate(wrong, lr=lr * s, torque=T * s ** 4, t_end=t_end * math.sqrt(s))
    assert np.max(np.abs(np.asarray(c.x, float)[[0, 1]] - xa[[0, 1]])) > 1e-3


# -- the drive's motor zone and profile -------------------------------------------------
def test_a_motor_table_sets_the_zone_and_profile(tmp_path):
    b = load_bell(_write(tmp_path, 'base = "reference"\n[motor]\nzone_deg = 15\nprofile = "flat"\n'))
    assert b.motor_zone == pytest.approx(math.radians(15)) and b.motor_wavenumber == 0.0
    # beside a [bell] table too, with the cos profile vanishing at the zone's edges
    b = load_bell(_write(tmp_path, '[bell]\nbase = "reference"\n[motor]\nzone_deg = 10\n'))
    assert b.motor_wavenumber * b.motor_zone == pytest.approx(math.pi / 2)


def test_the_reference_drive_stated_is_the_default_exactly(tmp_path):
    b = load_bell(_write(tmp_path, 'base = "reference"\n[motor]\nzone_deg = 12\nprofile = "cos"\n'))
    assert np.array_equal(b.vector(0.1), heart_of_lodz().vector(0.1))


@pytest.mark.parametrize("motor, words", [
    ('zone_deg = 95', "below 90 degrees"),
    ('zone_deg = -3', "positive number"),
    ('profile = "square"', "profile must be one of cos, flat"),
    ('zone_deg = 12\nzone = 0.2', "not both"),
    ('width = 12', "unknown key(s) width"),
])
def test_a_bad_motor_table_is_named(tmp_path, motor, words):
    with pytest.raises(ParameterError, match="motor") as exc:
        load_bell(_write(tmp_path, f'base = "reference"\n[motor]\n{motor}\n'))
    assert words in str(exc.value)


def test_a_profile_that_reverses_inside_the_zone_is_refused():
    with pytest.raises(ParameterError, match="must not reverse"):
        bellopt.Bell(motor_wavenumber=10.0)


def test_saved_bell_keeps_its_drive_and_the_reference_drive_writes_nothing(tmp_path):
    import dataclasses

    other = dataclasses.replace(heart_of_lodz(), motor_zone=0.25, motor_wavenumber=0.0)
    save_bell(other, tmp_path / "o.toml")
    assert load_bell(tmp_path / "o.toml") == other
    save_bell(heart_of_lodz(), tmp_path / "r.toml")
    assert "motor" not in (tmp_path / "r.toml").read_text()


def test_each_parameter_says_where_it_came_from(tmp_path):
    # a file bellopt bell built: its [provenance] table
    built = read_bell(ROOT / "problems" / "bells" / "bell_800kg.toml").sources
    assert built["B_b"].startswith("computed: shell of revolution")
    assert built["D_b"].startswith("assumed: reference") and built["g"].startswith("assumed")
    # a scaled file: what it gave and what it borrowed
    scaled = read_bell(_write(tmp_path, 'scale_from = "reference"\nscale = 0.68\nk = 0.1\n'))
    assert scaled.sources["k"] == "given"
    assert scaled.sources["M"] == "borrowed: the reference bell scaled by 0.68"
    assert list(scaled.sources) == [*REQUIRED_FIELDS, "g"]
    # a problem file: the reference bell, or a file with the problem's overrides
    design = "[design]\nlr = 0.0\ntorque = 20.0\n[target]\nschemes = ['falling_2']\n"
    prob = load_problem(_write(tmp_path, "[bell]\n" + design, "q.toml"))
    assert set(prob.bell_sources.values()) == {"the reference bell"}
    (tmp_path / "bells").mkdir()
    (tmp_path / "bells" / "b.toml").write_text(
        (ROOT / "problems" / "bells" / "bell_800kg.toml").read_text())
    prob = load_problem(_write(tmp_path, "[bell]\nfile = 'bells/b.toml'\nD_b = 8.0\n" + design,
                               "r.toml"))
    assert prob.bell_sources["D_b"] == "given in the problem file"
    assert prob.bell_sources["B_b"] == built["B_b"]
