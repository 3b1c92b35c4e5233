"""
Solve a design problem from a script
====================================

Write a design problem (the same TOML as the files in ``problems/``), solve it
with :func:`bellopt.design.solve` and read the design table with pandas.

The problem: keep the reference bell's motor near its torque, look for yokes
near the reference one that give the symmetric falling clapper
(``falling_2``), and sort them by robustness (the smaller of the two
margins to another scheme, counted in grid steps). The launch optimiser is switched
off here to keep the example short (``optimise_launch = true`` adds the
optimised launch of the best candidates, about 20 s each).
"""
import os
import tempfile
from pathlib import Path

import pandas as pd

from bellopt.design import load_problem, solve

out = Path(os.environ.get("BELLOPT_EXAMPLES_OUT") or tempfile.mkdtemp()) / "solve_problem"
out.mkdir(parents=True, exist_ok=True)

problem_file = out / "near_reference.toml"
problem_file.write_text("""
name = "near_reference"
description = "Yokes near the reference one that give falling_2"

[design]
lr = [-0.04, 0.04]      # m
lr_step = 0.02
torque = [200.0, 250.0] # N m
torque_step = 25.0

[target]
schemes = ["falling_2"]

[objective]
maximise = "robustness"
candidates = 2

[outputs]
optimise_launch = false
figures = true
""")

problem = load_problem(problem_file)
result = solve(problem, results_dir=out, workers=2)
print(result.status, "-", result.message)

# %%
# The design table, one row per candidate, sorted by the objective. It is
# also on disk as ``design_table.csv`` (and ``design_table.md``).
df = result.table.to_pandas()
print(df[["lr", "torque", "scheme", "scheme_2min", "robustness_margin_lr",
          "robustness_margin_torque", "transient_constant", "transient_quadratic"]]
      .to_string(index=False))

same = pd.read_csv(result.out_dir / "design_table.csv")
assert list(same.columns) == list(df.columns) and len(same) == len(df)

# %%
# Plain pandas from here on: e.g. the candidates that are ``falling_2`` after
# 2 minutes already, fastest constant-drive transient first.
quick = df[df["scheme_2min"] == "falling_2"].sort_values("transient_constant")
print(quick[["lr", "torque", "transient_constant"]].head().to_string(index=False))
print("files:", sorted(p.name for p in result.out_dir.iterdir()))

# %%
# The settled diagram ``solve`` computed, with the candidates marked.
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

fig, ax = plt.subplots(figsize=(7, 4.5))
ax.imshow(mpimg.imread(result.out_dir / "diagram_settled.png"))
ax.set_axis_off()
