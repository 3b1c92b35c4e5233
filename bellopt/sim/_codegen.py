"""Generate the compiled kernel's equations from the CasADi model.

The simulator's hot loop runs in numba. Rather than writing the equations a
second time, this module walks the instruction list of each CasADi SX
function of :func:`bellopt.sim.model.build_model` and prints it as straight-line
Python, which numba compiles. The result is committed as
``bellopt/sim/_generated.py``; ``tests/sim/test_codegen.py`` checks it against the
model at random states and that it is up to date.

Run ``python -m bellopt.sim._codegen`` after changing :mod:`bellopt.sim.model`.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import casadi as ca

from ..params import PARAM_ORDER
from .model import build_model

__all__ = ["generate_function", "generate_module", "KERNEL_FUNCTIONS", "MOTOR_OFF_FUNCTIONS", "write_module",
           "LOADS_FUNCTIONS", "generate_loads_module", "write_loads_module"]

#: Model functions exported to the kernel, in this order.
KERNEL_FUNCTIONS = ("free_rhs", "stuck_rhs", "impact", "plastic", "energy", "momentum")
#: Right-hand sides also exported with the motor off (``<name>_off``, ``u`` ignored): outside
#: the motor zone the motor's cosine is skipped.
MOTOR_OFF_FUNCTIONS = ("free_rhs", "stuck_rhs")

#: Model functions exported to the loads evaluation (``bellopt/sim/_generated_loads.py``):
#: a module of its own, so that the kernel does not compile them.
LOADS_FUNCTIONS = ("loads_free", "loads_stuck", "linear_momentum", "bearing_impulse")

_BINARY = {ca.OP_ADD: "{0} + {1}", ca.OP_SUB: "{0} - {1}", ca.OP_MUL: "{0} * {1}",
           ca.OP_DIV: "{0} / {1}", ca.OP_POW: "{0} ** {1}", ca.OP_CONSTPOW: "{0} ** {1}",
           ca.OP_FMIN: "min({0}, {1})", ca.OP_FMAX: "max({0}, {1})",
           ca.OP_ATAN2: "math.atan2({0}, {1})", ca.OP_COPYSIGN: "math.copysign({0}, {1})",
           ca.OP_LT: "float({0} < {1})", ca.OP_LE: "float({0} <= {1})",
           ca.OP_EQ: "float({0} == {1})", ca.OP_NE: "float({0} != {1})",
           ca.OP_IF_ELSE_ZERO: "({1} if {0} != 0.0 else 0.0)"}
_UNARY = {ca.OP_NEG: "-{0}", ca.OP_SQ: "{0} * {0}", ca.OP_TWICE: "2.0 * {0}",
          ca.OP_INV: "1.0 / {0}", ca.OP_SQRT: "math.sqrt({0})", ca.OP_SIN: "sin({0})",
          ca.OP_COS: "cos({0})", ca.OP_TAN: "math.tan({0})", ca.OP_EXP: "math.exp({0})",
          ca.OP_LOG: "math.log({0})", ca.OP_FABS: "abs({0})", ca.OP_ASSIGN: "{0}",
          ca.OP_SIGN: "(1.0 if {0} > 0 else (-1.0 if {0} < 0 else 0.0))",
          ca.OP_TANH: "math.tanh({0})", ca.OP_ATAN: "math.atan({0})"}


def _fused_angles(f: ca.Function) -> set:
    """Values (instruction index of their definition) whose sine AND cosine are both taken."""
    defined, sin_of, cos_of = {}, set(), set()
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        i_in, i_out = f.instruction_input(k), f.instruction_output(k)
        if op in (ca.OP_SIN, ca.OP_COS):
            (sin_of if op == ca.OP_SIN else cos_of).add(defined[i_in[0]])
        if op != ca.OP_OUTPUT and len(i_out):
            defined[i_out[0]] = k
    return sin_of & cos_of


def generate_function(f: ca.Function, name: str | None = None) -> str:
    """Python source of one SX function as a scalar, straight-line ``def``.

    Scalar inputs become scalar arguments, vector inputs 1-D arrays; the
    function returns a flat tuple of all outputs' entries (dense, column-major),
    in output order. Sines and cosines go to :mod:`bellopt.sim._trig`; where
    both are taken of the same value they are computed by one ``sincos``.

    Parameters
    ----------
    f : casadi.Function
        An SX function.
    name : str, optional
        Name of the generated ``def`` (default: the function's own).
    """
    if not f.is_a("SXFunction"):
        raise TypeError(f"{f.name()} is not an SX function")
    names = [f.name_in(i) for i in range(f.n_in())]
    scalar_in = [f.numel_in(i) == 1 for i in range(f.n_in())]
    offsets, n = [], 0
    for i in range(f.n_out()):
        offsets.append(n)
        n += f.numel_out(i)
    outputs = ["0.0"] * n
    fused, defined, done = _fused_angles(f), {}, set()
    body = []
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        i_in, i_out = f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_INPUT:
            src = names[i_in[0]] if scalar_in[i_in[0]] else f"{names[i_in[0]]}[{i_in[1]}]"
            body.append(f"w{i_out[0]} = {src}")
        elif op == ca.OP_OUTPUT:
            o, nz = i_out
            dense = f.sparsity_out(o).find()[nz]
            var = f"o{offsets[o] + dense}"
            body.append(f"{var} = w{i_in[0]}")
            outputs[offsets[o] + dense] = var
        elif op == ca.OP_CONST:
            body.append(f"w{i_out[0]} = {float(f.instruction_constant(k))!r}")
        elif op in (ca.OP_SIN, ca.OP_COS) and defined[i_in[0]] in fused:
            v = defined[i_in[0]]
            if v not in done:
                body.append(f"s{v}, c{v} = sincos(w{i_in[0]})")
                done.add(v)
            body.append(f"w{i_out[0]} = {'s' if op == ca.OP_SIN else 'c'}{v}")
        elif op in _BINARY:
            body.append(f"w{i_out[0]} = " + _BINARY[op].format(f"w{i_in[0]}", f"w{i_in[1]}"))
        elif op in _UNARY:
            body.append(f"w{i_out[0]} = " + _UNARY[op].format(f"w{i_in[0]}"))
        else:
            raise NotImplementedError(f"{f.name()}: CasADi operation {op} has no translation")
        if op != ca.OP_OUTPUT and len(i_out):
            defined[i_out[0]] = k
    lines = [f"def {name or f.name()}({', '.join(names)}):"]
    lines += ["    " + b for b in body]
    lines.append(f"    return ({', '.join(outputs)},)")
    return "\n".join(lines) + "\n"


def _motor_off(f: ca.Function) -> ca.Function:
    """``f`` with the motor amplitude ``u`` set to zero (same inputs; the motor's cosine
    drops out of the expression graph), for the steps outside the motor zone."""
    args = [ca.SX.sym(f.name_in(i), f.sparsity_in(i)) for i in range(f.n_in())]
    call = list(args)
    call[f.index_in("u")] = 0
    return ca.Function(f.name() + "_off", args, f.call(call), f.name_in(), f.name_out())


def _params_tuple(n: int) -> str:
    """Source of ``params_tuple(p)``: the parameter vector as a tuple of ``n`` floats."""
    items = ", ".join(f"p[{i}]" for i in range(n))
    return ("def params_tuple(p):\n"
            '    """The parameter vector as a tuple (kept in registers, no reference count)."""\n'
            f"    return ({items},)\n")


def generate_module() -> str:
    """Source of ``bellopt/sim/_generated.py`` (numba-jitted model functions)."""
    model = build_model()
    funcs = [generate_function(getattr(model, name)) for name in KERNEL_FUNCTIONS]
    funcs += [generate_function(_motor_off(getattr(model, name))) for name in MOTOR_OFF_FUNCTIONS]
    digest = hashlib.sha256("".join(funcs).encode()).hexdigest()[:16]
    head = [
        '"""Model equations for the compiled kernel. GENERATED by bellopt.sim._codegen: do not edit.',
        "",
        "Regenerate with ``python -m bellopt.sim._codegen`` after changing bellopt/sim/model.py.",
        '"""',
        f"# casadi {ca.__version__}; body sha256 {digest}",
        "import math",
        "",
        "from numba import njit",
        "",
        "from ._trig import cos, sin, sincos  # noqa: F401 (used by whichever body needs it)",
        "",
        "#: Index of the motor zone's half-width (rad) in the parameter vector",
        "#: (bellopt.params.PARAM_ORDER; copied, as importing the CasADi model here is heavy).",
        f"ZONE_INDEX = {PARAM_ORDER.index('motor_zone')!r}",
        "",
    ]
    n_p = model.free_rhs.numel_in(model.free_rhs.index_in("p"))
    funcs.append(_params_tuple(n_p))
    blocks = ["\n@njit(cache=True, inline='always')\n" + src for src in funcs]
    return "\n".join(head) + "\n".join(blocks)


def write_module(path: Path | None = None) -> Path:
    """Write the generated module (default: next to this file)."""
    path = Path(path) if path else Path(__file__).with_name("_generated.py")
    path.write_text(generate_module())
    return path


def generate_loads_module() -> str:
    """Source of ``bellopt/sim/_generated_loads.py`` (numba-jitted load functions)."""
    model = build_model()
    funcs = [generate_function(getattr(model, name)) for name in LOADS_FUNCTIONS]
    digest = hashlib.sha256("".join(funcs).encode()).hexdigest()[:16]
    head = [
        '"""Bearing loads for bellopt.loads. GENERATED by bellopt.sim._codegen: do not edit.',
        "",
        "Regenerate with ``python -m bellopt.sim._codegen`` after changing bellopt/sim/model.py.",
        '"""',
        f"# casadi {ca.__version__}; body sha256 {digest}",
        "import math  # noqa: F401 (used by whichever body needs it)",
        "",
        "from numba import njit",
        "",
        "from ._trig import cos, sin, sincos  # noqa: F401 (used by whichever body needs it)",
        "",
        "",
    ]
    blocks = ["@njit(cache=True, inline='always')\n" + src for src in funcs]
    return "\n".join(head) + "\n" + "\n\n".join(blocks)


def write_loads_module(path: Path | None = None) -> Path:
    """Write the generated loads module (default: next to this file)."""
    path = Path(path) if path else Path(__file__).with_name("_generated_loads.py")
    path.write_text(generate_loads_module())
    return path


if __name__ == "__main__":
    print(f"wrote {write_module()}")
    print(f"wrote {write_loads_module()}")
