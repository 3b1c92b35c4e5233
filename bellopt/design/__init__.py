"""Design problems: problem files, ``bellopt solve`` and design tables.

* :mod:`.problem` -- :func:`load_problem` reads and checks a problem file;
* :mod:`.solver` -- :func:`solve` runs a problem and writes ``results/NAME/``;
* :mod:`.table` -- :class:`DesignTable` and the robustness margins.
"""
from .problem import Problem, ProblemError, load_problem
from .solver import SolveResult, solve
from .table import DESIGN_COLUMNS, DesignTable

__all__ = ["Problem", "ProblemError", "load_problem", "SolveResult", "solve", "DESIGN_COLUMNS",
           "DesignTable"]
