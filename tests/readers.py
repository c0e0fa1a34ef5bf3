"""Read a ridesweep dataset with pyarrow, DuckDB, polars and pandas; check row counts,
column types and that the metrics are finite and positive.

usage: readers.py DATASET_DIR EXPECTED_SCENARIOS
"""
import math
import sys

import duckdb
import pandas as pd
import polars as pl
import pyarrow as pa
import pyarrow.dataset as ds

root, expected = sys.argv[1], int(sys.argv[2])
metrics = ["ovtv_m_s2", "msdv_m_s15", "msi_pct", "aw_seat_z_m_s2", "vdv_seat_z_m_s175", "mtvv_seat_z_m_s2"]

# pyarrow: the folder of parts is one dataset; strings come back dictionary-encoded.
scenarios = ds.dataset(f"{root}/scenarios", format="parquet").to_table()
assert scenarios.num_rows == expected, scenarios.num_rows
assert pa.types.is_dictionary(scenarios.schema.field("roughness_class").type)
assert scenarios.schema.field("scenario_id").type == pa.int64()
assert scenarios.schema.field("ovtv_m_s2").type == pa.float64()
for m in metrics:
    values = scenarios.column(m).to_pylist()
    assert all(v is not None and math.isfinite(v) and v > 0 for v in values), m
organs = ds.dataset(f"{root}/organs", format="parquet").to_table()
assert organs.num_rows == expected * 14, organs.num_rows
dose = ds.dataset(f"{root}/dose", format="parquet").to_table()
assert dose.num_rows >= expected, dose.num_rows

# DuckDB: globs over the parts, joins across tables.
con = duckdb.connect()
(n, bad) = con.execute(
    f"SELECT count(*), count(*) FILTER (WHERE NOT isfinite(ovtv_m_s2) OR ovtv_m_s2 <= 0) "
    f"FROM read_parquet('{root}/scenarios/*.parquet')"
).fetchall()[0]
assert (n, bad) == (expected, 0), (n, bad)
rows = con.execute(
    f"SELECT s.roughness_class, o.organ, max(o.peak_psd_m2_s4_hz) FROM read_parquet('{root}/scenarios/*.parquet') s "
    f"JOIN read_parquet('{root}/organs/*.parquet') o USING (scenario_id) GROUP BY ALL"
).fetchall()
assert len(rows) == len({r[0] for r in rows}) * 14 and all(r[2] > 0 for r in rows)

# polars and pandas.
pdf = pl.read_parquet(f"{root}/scenarios/*.parquet")
assert pdf.height == expected and pdf["msi_pct"].min() > 0
assert pdf.schema["roughness_class"] in (pl.Categorical, pl.Enum) or str(pdf.schema["roughness_class"]).startswith("Categorical")
frame = pd.read_parquet(f"{root}/scenarios")
assert len(frame) == expected and isinstance(frame["roughness_class"].dtype, pd.CategoricalDtype)
assert (frame.groupby("roughness_class", observed=True)["ovtv_m_s2"].mean().diff().dropna() > 0).all()
print(f"pyarrow {pa.__version__}, duckdb {duckdb.__version__}, polars {pl.__version__}, pandas {pd.__version__}: "
      f"{expected} scenarios, {organs.num_rows} organ rows, {dose.num_rows} dose rows read")
