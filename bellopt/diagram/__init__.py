"""Ringing-scheme diagrams: a grid of designs, each cell a run classified by its scheme.

* :mod:`.grid` -- the axes and the grid (:class:`Axis`, :class:`Grid`);
* :mod:`.compute` -- :func:`compute_diagram`, :func:`compute_diagram_1d`,
  :func:`compare_diagrams` and their results;
* :mod:`._cell` -- one cell (the run, early stop, the row) and :mod:`._run` --
  chunked, resumable execution on processes or Dask (internal);
* :mod:`.plot` -- figures of diagrams (imports matplotlib; nothing else here does).
"""
from ..classify import DEFAULT_AT
from ._cell import EarlyStop
from .best import BestLaunchDiagram, compute_best_diagram  # enters launch="best" in compute_diagram
from .compute import (
                      DIAGRAM_SIMULATION,
                      TABLE_SCHEMES,
                      Diagram,
                      Diagram1D,
                      DiagramDifference,
                      compare_diagrams,
                      compute_diagram,
                      compute_diagram_1d,
                      read_diagram,
)
from .grid import DEFAULT_LR, DEFAULT_TORQUE, Axis, Grid

__all__ = ["compute_diagram", "compute_diagram_1d", "compare_diagrams", "read_diagram",
           "Diagram", "Diagram1D", "DiagramDifference", "Grid", "Axis", "EarlyStop",
           "DEFAULT_AT", "DEFAULT_LR", "DEFAULT_TORQUE", "TABLE_SCHEMES", "DIAGRAM_SIMULATION",
           "compute_best_diagram", "BestLaunchDiagram"]
