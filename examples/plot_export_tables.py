"""
Export design tables: CSV, Markdown, Parquet, Excel
===================================================

:func:`bellopt.design.solve` writes ``design_table.csv`` and
``design_table.md``; a :class:`~bellopt.design.DesignTable` also gives a pandas
DataFrame, so any format pandas writes is one line away. Parquet needs
``pyarrow`` and ``.xlsx`` needs ``openpyxl`` (both in the ``docs`` extra:
``pip install '.[docs]'``).
"""
import os
import tempfile
from pathlib import Path

import pandas as pd

from bellopt.design import load_problem, solve

out = Path(os.environ.get("BELLOPT_EXAMPLES_OUT") or tempfile.mkdtemp()) / "export_tables"
out.mkdir(parents=True, exist_ok=True)

# %%
# A small problem: the reference bell's own yoke and motor, scheme and
# robustness only (no launch optimisation, no figures).
(out / "reference_only.toml").write_text("""
name = "reference_only"
[design]
lr = 0.0
torque = 229.6
[target]
schemes = ["falling_2"]
[outputs]
optimise_launch = false
figures = false
""")
result = solve(load_problem(out / "reference_only.toml"), results_dir=out, workers=2)
table = result.table
print(result.status, "-", result.message)

# %%
# The formats. Units are SI: ``lr`` m, ``torque`` N m, margins m and N m,
# transient times s, energy J (see the user guide, 'Reading the outputs');
# the spreadsheet gets them on a second sheet.
UNITS = {"lr": "m", "torque": "N m", "robustness_margin_lr": "m",
         "robustness_margin_torque": "N m",
         "transient_constant": "s", "transient_quadratic": "s", "transient_optimised": "s",
         "max_energy_dissipated": "J", "peak_motor_torque": "N m"}
table.to_csv(out / "designs.csv")                       # CSV
(out / "designs.md").write_text(table.to_markdown())    # GitHub-flavoured Markdown
df = table.to_pandas()
df.to_parquet(out / "designs.parquet", index=False)     # Parquet (pyarrow)
with pd.ExcelWriter(out / "designs.xlsx") as xlsx:      # Excel (openpyxl)
    df.to_excel(xlsx, sheet_name="designs", index=False)
    pd.DataFrame({"column": df.columns, "unit": [UNITS.get(c, "") for c in df.columns]}
                 ).to_excel(xlsx, sheet_name="units", index=False)

print(table.to_markdown())
for name in ("designs.csv", "designs.md", "designs.parquet", "designs.xlsx"):
    print(f"{name:16s} {(out / name).stat().st_size:6d} bytes")

# %%
# Each file reads back to the same table.
back = {"csv": pd.read_csv(out / "designs.csv"),
        "parquet": pd.read_parquet(out / "designs.parquet"),
        "xlsx": pd.read_excel(out / "designs.xlsx", sheet_name="designs")}
for fmt, frame in back.items():
    pd.testing.assert_frame_equal(frame, df, check_dtype=False)
    print(fmt, "round trip ok:", frame.shape)
