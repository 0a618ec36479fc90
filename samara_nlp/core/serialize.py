"""Plain-JSON values from NumPy scalars and arrays (non-finite numbers become null), and table
files with their metadata (a parquet file's schema metadata under :data:`TABLE_META_KEY`)."""
from __future__ import annotations

import json
import logging
import math
from pathlib import Path

log = logging.getLogger(__name__)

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
            where, meta = path, (json.loads(raw) if raw else {})
        else:
            where = sidecar_path(path)
            meta = json.loads(where.read_text(encoding="utf-8")) if where.is_file() else {}
    except (OSError, ValueError) as exc:     # a damaged sidecar was left out without a word
        if path.suffix.lower() != ".parquet" and sidecar_path(path).is_file():
            log.warning("%s: not readable table metadata (%s): ignored", sidecar_path(path), type(exc).__name__)
        return {}
    return _checked_meta(meta, where)


# the metadata's keys a reader uses, and the JSON type each must have (another writer's file may hold anything)
_META_TYPES = {"case": str, "display_units": dict, "notes": list, "units": dict, "steady_state": dict}


def _checked_meta(meta, where) -> dict:
    """``meta`` with what a reader cannot use left out (a warning says so): not an object, or a key
    of the wrong type, or display units that are not unit strings."""
    if not isinstance(meta, dict):
        log.warning("%s: not a table's metadata (a JSON object, got %s): ignored", where, type(meta).__name__)
        return {}
    out = dict(meta)
    for key, kind in _META_TYPES.items():
        if key in out and not isinstance(out[key], kind):
            log.warning("%s: metadata %r: a JSON %s expected (got %s): ignored", where, key,
                        "object" if kind is dict else "array" if kind is list else "string", type(out[key]).__name__)
            del out[key]
    du = out.get("display_units")
    if du is not None and not all(isinstance(k, str) and isinstance(v, str) for k, v in du.items()):
        log.warning("%s: metadata 'display_units': column names mapped to unit strings expected: ignored", where)
        del out["display_units"]
    return out


def sidecar_path(path) -> Path:
    """Where a CSV table's metadata is kept: ``F.csv`` -> ``F.csv.json``."""
    path = Path(path)
    return path.with_name(path.name + ".json")
