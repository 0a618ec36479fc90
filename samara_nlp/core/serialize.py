"""Plain-JSON values from NumPy scalars and arrays (non-finite numbers become null), and table
files with their metadata (a parquet file's schema metadata under :data:`TABLE_META_KEY`)."""
from __future__ import annotations

import json
import math
from pathlib import Path

# the key of a parquet file's schema metadata that holds samara's JSON (schema version, case, units)
TABLE_META_KEY = b"samara"


def jsonable(v):
    import numpy as np

    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.ndarray):
        return jsonable(v.tolist())
    return v


def write_table_file(df, path, meta=None):
    """``df`` to ``path`` by its suffix: ``.parquet`` with ``meta`` (JSON) in the schema metadata under
    :data:`TABLE_META_KEY`; anything else a plain CSV (one header row, then the rows: what
    ``pandas.read_csv`` reads; its metadata belongs in a sidecar, which the caller writes)."""
    path = Path(path)
    if path.suffix.lower() != ".parquet":
        df.to_csv(path, index=False)
        return
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(df, preserve_index=False)
    if meta:
        table = table.replace_schema_metadata({**(table.schema.metadata or {}),
                                               TABLE_META_KEY: json.dumps(jsonable(meta)).encode("utf-8")})
    pq.write_table(table, path)


def read_table_meta(path) -> dict:
    """The metadata a table carries: a parquet file's under :data:`TABLE_META_KEY`, a CSV's in its
    sidecar ``F.csv.json``; ``{}`` when there is none."""
    path = Path(path)
    try:
        if path.suffix.lower() == ".parquet":
            import pyarrow.parquet as pq

            raw = (pq.read_schema(path).metadata or {}).get(TABLE_META_KEY)
            return json.loads(raw) if raw else {}
        side = sidecar_path(path)
        return json.loads(side.read_text(encoding="utf-8")) if side.is_file() else {}
    except (OSError, ValueError):
        return {}


def sidecar_path(path) -> Path:
    """Where a CSV table's metadata is kept: ``F.csv`` -> ``F.csv.json``."""
    path = Path(path)
    return path.with_name(path.name + ".json")
