"""The loads package: generated code up to date, validation, the analysis' pieces."""
import math

import casadi as ca
import numpy as np
import pytest

from bellopt import simulate
from bellopt.loads import TowerMode, analyse_loads, harmonics, loads, tower_response
from bellopt.params import ParameterError
from bellopt.sim import _codegen as codegen
from bellopt.sim import _generated_loads as GL


def test_generated_loads_module_is_up_to_date():
    text = open(GL.__file__).read()
    if f"# casadi {ca.__version__};" not in text:
        pytest.skip("generated with another CasADi version")
    assert text == codegen.generate_loads_module(), "run `python -m bellopt.sim._codegen`"


@pytest.mark.parametrize("kw,word", [
    (dict(frequency=0.0, damping=0.02, mass=1e5), "frequency"),
    (dict(frequency=-1.0, damping=0.02, mass=1e5), "frequency"),
    (dict(frequency=1.5, damping=1.0, mass=1e5), "damping"),
    (dict(frequency=1.5, damping=-0.1, mass=1e5), "damping"),
    (dict(frequency=1.5, damping=0.02, mass=0.0), "mass"),
    (dict(frequency=1.5, damping=0.02, mass=1e5, direction="up"), "direction"),
])
def test_tower_mode_out_of_range_is_refused(kw, word):
    with pytest.raises(ParameterError, match=word):
        TowerMode(**kw)


def test_harmonics_of_an_unsettled_window_are_refused():
    ld = loads(simulate(t_end=10.0, sample_rate=10))
    with pytest.raises(ParameterError, match="settled"):
        harmonics(ld, np.ones(len(ld.t)), 0.0, math.nan)
    with pytest.raises(ParameterError, match="settled"):
        harmonics(ld, np.ones(len(ld.t)), 0.0, 2.0, settled=False)


def test_unsettled_run_has_no_harmonics_but_peaks():
    a = analyse_loads(lr=0.0, torque=229.6, at=60.0, window=20.0)
    assert not a.settled and a.harmonics is None
    d = a.to_dict()
    assert d["harmonics_horizontal"] is None and d["period"] is None
    assert d["peak_horizontal"] > 0 and d["launch_peak_horizontal"] > 0


def test_the_launch_keyword_and_its_deprecated_name():
    want = analyse_loads(lr=0.0, torque=229.6, launch="quadratic", at=60.0, window=20.0)
    with pytest.warns(DeprecationWarning, match="use launch="):
        old = analyse_loads(lr=0.0, torque=229.6, schedule="quadratic", at=60.0, window=20.0)
    assert old.to_dict() == want.to_dict()
    assert want.to_dict() != analyse_loads(lr=0.0, torque=229.6, at=60.0, window=20.0).to_dict()
    with pytest.raises(ParameterError, match="give launch= only"):
        analyse_loads(launch="quadratic", schedule="quadratic")

def test_sampling_leaves_the_motion_unchanged():
    """The period's quadrature nodes come from a forked copy: same events, bit for bit."""
    a = simulate(lr=-1.0, torque=600.0, t_end=100.0)
    b = simulate(lr=-1.0, torque=600.0, t_end=100.0, sample_rate=100.0)
    np.testing.assert_array_equal(a.events.t, b.events.t)


def test_tower_resonance_and_margin():
    """A mode tuned to the second harmonic of H: the margin of k = 2 is 0 and the sway of
    that harmonic is the force over the stiffness times 1 / (2 zeta)."""
    a = analyse_loads(lr=-1.0, torque=600.0)
    f = a.harmonics.frequency
    mode = TowerMode(frequency=1 * f, damping=0.02, mass=2e5)
    r = tower_response(mode, a.harmonics, a.launch_loads, a.weight)
    assert r.frequency_margins[0] == pytest.approx(0.0, abs=1e-12)
    # The swing is symmetric: H has no even harmonics, so they have no margin.
    assert np.isnan(r.frequency_margins[1::2]).all() and np.isfinite(r.frequency_margins[::2]).all()
    assert np.abs(a.harmonics.horizontal[1::2]).max() < 1e-6 * np.abs(a.harmonics.horizontal[0])
    assert np.abs(a.harmonics.vertical[::2]).max() < 1e-6 * np.abs(a.harmonics.vertical[1])
    assert r.frequency_margin == pytest.approx(0.0, abs=1e-12)
    want = abs(a.harmonics.horizontal[0]) / mode.stiffness / (2 * 0.02) * 1e3
    assert r.harmonic_sway[0] == pytest.approx(want, rel=1e-12)
    assert r.steady_sway >= r.harmonic_sway[0] * 0.9
    # The launch builds up towards the steady resonance but, from rest, not beyond ~it.
    assert 0 < r.launch_sway < 1.5 * r.steady_sway
    stiff = tower_response(TowerMode(frequency=20 * f, damping=0.02, mass=2e5), a.harmonics,
                           a.launch_loads, a.weight)
    # Far above the forcing the sway is quasi-static: peak |H| / k.
    assert stiff.steady_sway == pytest.approx(a.peak_horizontal / stiff.mode.stiffness * 1e3,
                                              rel=0.1)


def test_motor_figures():
    """Motor sizing of the reference bell: the drive is the constant T inside the zone."""
    a = analyse_loads(lr=0.0, torque=229.6)
    h = a.harmonics
    pl = a.period_loads
    inside = (pl.event_t > h.t_start) & (pl.event_t <= h.t_start + h.period)
    assert inside.any()
    assert a.motor.energy_per_hour > 0
    assert a.motor.peak_torque == pytest.approx(229.6, rel=1e-3)
