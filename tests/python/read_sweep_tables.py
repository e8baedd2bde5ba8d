"""Rule: a sweep's results.csv, points.csv and timing.csv read with pandas and polars with no
options: one row per case (per point), the id, point and seed columns as integers, every
metric column of numbers as floats (booleans as booleans), and the two readers agree on every
numeric value.

Usage: python read_sweep_tables.py SWEEP_DIR   (exit 0 when all hold)
"""
import json
import sys
from pathlib import Path

import pandas as pd
import polars as pl

d = Path(sys.argv[1])
manifest = json.loads((d / "sweep.json").read_text())
cases, points = manifest["cases"], manifest["points"]
for name, rows in [("results.csv", cases), ("points.csv", points), ("timing.csv", cases)]:
    a = pd.read_csv(d / name)
    b = pl.read_csv(d / name)
    assert len(a) == rows and b.height == rows, (name, len(a), b.height, rows)
    assert list(a.columns) == b.columns, name
    for c in a.columns:
        if pd.api.types.is_numeric_dtype(a[c]):
            x = a[c].to_numpy(dtype=float)
            y = b[c].cast(pl.Float64).to_numpy()
            same = ((x == y) | (pd.isna(x) & pd.isna(y))).all()
            assert same, (name, c)
r = pd.read_csv(d / "results.csv")
for c in ["id", "point", "seed"]:
    assert pd.api.types.is_integer_dtype(r[c]), c
metrics = [c for c in r.columns if c not in ("id", "point", "seed", "status", "error")
           and c not in [p["name"] for p in manifest["parameters"]]]
# Numbers read as floats, the booleans (e.g. `stable`) as booleans.
kinds = {c: str(r[c].dtype) for c in metrics}
assert metrics and all(pd.api.types.is_float_dtype(r[c]) or pd.api.types.is_bool_dtype(r[c])
                       for c in metrics), kinds
p = pd.read_csv(d / "points.csv")
assert all(pd.api.types.is_float_dtype(p[f"{m}.mean"]) for m in metrics)
print(f"pandas {pd.__version__} and polars {pl.__version__} read {d}: {cases} cases, {points} points, {len(metrics)} metrics")
