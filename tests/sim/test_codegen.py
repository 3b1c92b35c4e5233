"""The compiled kernel's equations against the CasADi model (the single source)."""
import casadi as ca
import numpy as np
import pytest

from bellopt import heart_of_lodz
from bellopt.sim import _codegen as codegen
from bellopt.sim import _generated as G
from bellopt.sim.model import build_model

RNG = np.random.default_rng(20261212)


def _random_inputs(f, n):
    """Random states near the physical range, random reference-like parameters."""
    bell = heart_of_lodz()
    for _ in range(n):
        args = []
        for i in range(f.n_in()):
            name = f.name_in(i)
            if name == "x":
                args.append(np.concatenate([RNG.uniform(-1.5, 1.5, 2), RNG.uniform(-3, 3, 2)]))
            elif name == "p":
                p = bell.vector(RNG.uniform(-1.3, 0.23))
                p = p * RNG.uniform(0.8, 1.2, len(p))
                args.append(p)
            elif name == "sigma":
                args.append(float(RNG.choice([-1.0, 1.0])))
            else:
                args.append(float(RNG.uniform(-600, 600)))
        yield args


@pytest.mark.parametrize("name", codegen.KERNEL_FUNCTIONS)
def test_generated_matches_model_at_random_states(name):
    f = getattr(build_model(), name)
    g = getattr(G, name)
    for args in _random_inputs(f, 200):
        want = np.concatenate([np.asarray(o, dtype=float).ravel(order="F") for o in f.call(args)])
        got = np.array(g(*args))
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * (1 + np.abs(want).max()))


def test_generated_module_is_up_to_date():
    text = open(G.__file__).read()
    if f"# casadi {ca.__version__};" not in text:
        pytest.skip("generated with another CasADi version; the numerical test above still applies")
    assert text == codegen.generate_module(), "run `python -m bellopt.sim._codegen`"


def test_unknown_operation_is_refused():
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.erf(x)])
    with pytest.raises(NotImplementedError, match="no translation"):
        codegen.generate_function(f)


@pytest.mark.parametrize("name", codegen.MOTOR_OFF_FUNCTIONS)
def test_motor_off_bodies_match_the_model_at_zero_amplitude(name):
    f = getattr(build_model(), name)
    g = getattr(G, name + "_off")
    for args in _random_inputs(f, 100):
        args[f.index_in("u")] = 0.0
        want = np.concatenate([np.asarray(o, dtype=float).ravel(order="F") for o in f.call(args)])
        got = np.array(g(*args))
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * (1 + np.abs(want).max()))


def test_params_tuple_keeps_the_order():
    p = heart_of_lodz().vector(0.1)
    assert G.params_tuple(p) == tuple(p)
