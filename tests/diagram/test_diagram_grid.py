"""Grid specifications of the diagrams: values, validation before any work."""
import numpy as np
import pytest

from bellopt import ParameterError, heart_of_lodz
from bellopt.diagram.grid import DEFAULT_LR, DEFAULT_TORQUE, Axis, Grid


def test_default_grid_is_the_papers():
    assert len(DEFAULT_LR) == 154 and len(DEFAULT_TORQUE) == 43
    g = Grid()
    assert g.shape == (43, 154) and len(g) == 6622
    lr = DEFAULT_LR.values
    assert lr[0] == -1.3 and lr[-1] == 0.23 and lr[130] == 0.0  # exact: rounded values
    assert DEFAULT_TORQUE.values[-1] == 625.0
    # cell numbering: x fastest
    assert g.cell(0) == {"lr": -1.3, "torque": 100.0}
    assert g.cell(155) == {"lr": -1.29, "torque": 112.5}
    cols = g.columns()
    assert cols["lr"][155] == -1.29 and cols["torque"][155] == 112.5


def test_stop_not_on_the_grid_is_left_out():
    a = Axis("torque", 100, 130, 12.5)
    np.testing.assert_array_equal(a.values, [100, 112.5, 125])
    assert len(Axis("lr", 0.1, 0.1, 1.0)) == 1


@pytest.mark.parametrize("args, fragment", [
    (("lr", 0.2, -0.3, 0.01), "reversed or empty"),
    (("lr", -0.3, 0.2, 0.0), "step must be > 0"),
    (("lr", -0.3, 0.2, -0.01), "step must be > 0"),
    (("lr", -0.3, float("nan"), 0.01), "finite"),
    (("torque", 0, 1e9, 1e-3), "right unit"),
    (("colour", 0, 1, 0.1), "cannot sweep"),
])
def test_bad_axes_are_rejected(args, fragment):
    with pytest.raises(ParameterError, match=fragment):
        Axis(*args)


def test_physical_range_checked_against_the_bell():
    bell = heart_of_lodz()
    Grid().check(bell)
    with pytest.raises(ParameterError, match="below L"):
        Grid(x=Axis("lr", 0.0, 0.24, 0.01)).check(bell)
    with pytest.raises(ParameterError, match=">= 0"):
        Grid(y=Axis("torque", -10, 100, 10)).check(bell)
    with pytest.raises(ParameterError, match="k"):
        Grid(x=Axis("k", 0.5, 1.5, 0.5), y=DEFAULT_TORQUE).check(bell)
    # a bell field swept against l_r: l_r must stay below the swept L
    with pytest.raises(ParameterError, match="below L"):
        Grid(x=Axis("L", 0.1, 0.3, 0.1), y=Axis("lr", 0.0, 0.2, 0.1)).check(bell)
    with pytest.raises(ParameterError, match="different"):
        Grid(x=DEFAULT_LR, y=Axis("lr", 0, 0.1, 0.1))


def test_grid_round_trips_through_a_dict():
    g = Grid(x=Axis("k", 0.01, 0.2, 0.01), y=DEFAULT_TORQUE, lr=-0.2)
    assert Grid.from_dict(g.to_dict()) == g
    assert g.cell(0) == {"lr": -0.2, "torque": 100.0, "k": 0.01}
