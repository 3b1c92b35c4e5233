"""The launch optimiser's cap on the bearings' horizontal force."""
import pytest

from bellopt import heart_of_lodz
from bellopt.optimize import optimize_launch
from bellopt.optimize.launch import launch_peak_loads
from bellopt.params import ParameterError

BELL = heart_of_lodz()
DK = dict(lr=0.15, torque=275.0, passes=7, time_limit=60.0, robustness=False)
# The double kiss's own orbit has peak |H| 296.3 N; its time-optimal launch does not
# overshoot it (296.4 N).


def test_a_cap_above_the_orbit_gives_a_validated_launch_within_it():
    r = optimize_launch(BELL, **DK, max_horizontal=300.0)
    assert r.status == "ok", r.message
    peak = launch_peak_loads(BELL, lr=0.15, torque=275.0, schedule=r.schedule,
                             t_end=r.objective)["peak_horizontal"]
    assert 290.0 < peak <= 300.0 * 1.02


@pytest.mark.slow  # the command line's test_a_cap_as_a_factor_below_the_orbit_finds_no_launch
def test_a_cap_below_the_orbit_is_infeasible():
    r = optimize_launch(BELL, **DK, max_horizontal=250.0)
    assert r.status != "ok"


def test_bad_cap_is_refused():
    with pytest.raises(ParameterError, match="max_horizontal"):
        optimize_launch(BELL, **DK, max_horizontal=-1.0)
