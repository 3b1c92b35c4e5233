"""
A ringing-scheme diagram for another bell
=========================================

Load a bell from a TOML file (``problems/bells/small_bell.toml``: the reference
bell scaled to 0.6 of its size), compute its settled ringing-scheme diagram
over a small grid of yoke offsets and motor torques with
:func:`bellopt.diagram.compute_diagram`, and draw it with
:func:`bellopt.diagram.plot.plot_diagram`.
"""
import os
import tempfile
from pathlib import Path

import bellopt
from bellopt.diagram import Axis, Grid, compute_diagram
from bellopt.diagram.plot import plot_diagram

out = Path(os.environ.get("BELLOPT_EXAMPLES_OUT") or tempfile.mkdtemp()) / "diagram_other_bell"
out.mkdir(parents=True, exist_ok=True)

# The bell file sits in the repository; a script elsewhere would give its own path.
here = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()
bell = bellopt.load_bell(here.parent / "problems" / "bells" / "small_bell.toml")
print(bell)

# %%
# A small grid: ``l_r`` from -0.3 to 0.12 m in steps of 0.03 (15 values) by
# ``T`` from 10 to 40 N m in steps of 5 (7 values), 105 cells. Each cell is a
# run from rest judged "settled after 38 minutes" (``at = 2400`` s; a cell
# stops early once its motion is periodic). Finished chunks are written to
# ``out`` as they come, so an interrupted run resumes.
grid = Grid(x=Axis("lr", -0.3, 0.12, 0.03), y=Axis("torque", 10.0, 40.0, 5.0))
d = compute_diagram(grid, bell=bell, judge="settled", at=2400.0, workers=2, out_dir=out)
print(len(d), "cells;", {s: n for s, n in d.counts().items() if n})

# %%
# The table has one row per cell (``diagram.csv`` in ``out``).
df = d.to_pandas()
print(df[["lr", "torque", "scheme", "period", "transient_time"]].head(8).to_string(index=False))

# %%
# The diagram in the paper's colours. ``plot_diagram`` draws on a figure it is
# given (here one from pyplot, so that it is shown) or on a new one.
import matplotlib.pyplot as plt  # noqa: E402

fig = plot_diagram(d, fig=plt.figure(figsize=(10, 6), layout="constrained"),
                   title=f"{bell.name}: settled after 38 minutes")
fig.savefig(out / "diagram.png")
