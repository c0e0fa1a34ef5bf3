"""Exit 0 when two ridesweep datasets hold the same rows and values (sorted by scenario_id),
whatever their sharding. usage: same_dataset.py DIR_A DIR_B"""
import sys

import pyarrow as pa
import pyarrow.dataset as ds

a, b = sys.argv[1], sys.argv[2]
for table in ["scenarios", "organs", "dose", "sensitivity"]:
    ta = ds.dataset(f"{a}/{table}", format="parquet").to_table()
    tb = ds.dataset(f"{b}/{table}", format="parquet").to_table()
    # Within a scenario rows keep their written order (organ table order, checkpoint order).
    def canonical(t):
        t = t.append_column("_row", pa.array(range(t.num_rows)))
        t = t.sort_by([("scenario_id", "ascending"), ("_row", "ascending")]).drop(["_row"])
        return [{k: (v if not isinstance(v, float) else repr(v)) for k, v in r.items()} for r in t.to_pylist()]
    ra, rb = canonical(ta), canonical(tb)
    if ra != rb:
        diff = next(i for i, (x, y) in enumerate(zip(ra, rb)) if x != y) if len(ra) == len(rb) else None
        print(f"{table}: {len(ra)} vs {len(rb)} rows; first difference at row {diff}", file=sys.stderr)
        sys.exit(1)
print("datasets equal")
