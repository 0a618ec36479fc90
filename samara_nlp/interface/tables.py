"""Plain-text tables for the terminal and the README (markdown-compatible)."""
from __future__ import annotations

import math


def fmt(v, digits=6):
    if v is None:
        return ""
    if isinstance(v, str):
        return v
    if isinstance(v, bool):
        return "yes" if v else "no"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(f):        # what the JSON writes as null: not a number a reader should take ("nan")
        return "n/a"
    if math.isinf(f):
        return "inf" if f > 0 else "-inf"
    a = abs(f)
    if a != 0 and (a < 1e-3 or a >= 1e6):
        return f"{f:.{digits - 1}e}"
    return f"{f:.{digits}g}"


def table(header, rows, *, markdown=False, numeric=None) -> str:
    """Rows of cells -> aligned text (text columns left, numbers right)."""
    cells = [[fmt(c) for c in r] for r in rows]
    if numeric is None:
        numeric = [all(_is_num(r[i]) for r in rows if r[i] not in (None, "")) and any(r[i] not in (None, "")
                   for r in rows) for i in range(len(header))] if rows else [False] * len(header)
    widths = [max([len(h)] + [len(r[i]) for r in cells]) for i, h in enumerate(header)]

    def line(cs):
        parts = [c.rjust(w) if num else c.ljust(w) for c, w, num in zip(cs, widths, numeric)]
        return ("| " + " | ".join(parts) + " |") if markdown else "  ".join(parts).rstrip()

    sep = ("|" + "|".join(("-" * (w + 1) + ":") if num else ("-" * (w + 2)) for w, num in zip(widths, numeric)) + "|"
           if markdown else "  ".join("-" * w for w in widths))
    return "\n".join([line(header), sep] + [line(r) for r in cells])


def _is_num(v):
    if isinstance(v, bool):
        return False
    if isinstance(v, (int, float)):
        return True
    try:
        float(v)
        return True
    except (TypeError, ValueError):
        return False


def write_frame(df, out, **meta):
    """Write a table (.parquet, else CSV) whole or not at all, with its metadata (``case=``,
    ``display_units=``: :func:`outputs.write_table`)."""
    from .outputs import write_table

    write_table(df, out, **meta)
    return out


def write_columns(cols, out, records, frame, **meta):
    """Write a dict of columns (name -> array) whole or not at all, with its metadata (as
    :func:`write_frame`): CSV with the csv module (no pandas: floats as Python writes them, NaN empty,
    as pandas writes them) and its sidecar JSON, Parquet through ``frame(cols)`` (a DataFrame).
    ``records(cols)`` gives the rows as dicts."""
    import csv
    import math
    from pathlib import Path
    from types import SimpleNamespace

    from ..core.serialize import sidecar_path
    from .outputs import atomic_path, table_meta, write_json

    if Path(out).suffix.lower() == ".parquet":
        return write_frame(frame(cols), out, **meta)
    with atomic_path(Path(out)) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(list(cols))
            for rec in records(cols):
                w.writerow(["" if v is None or (isinstance(v, float) and math.isnan(v)) else v
                            for v in rec.values()])
    write_json(sidecar_path(Path(out)), table_meta(SimpleNamespace(columns=list(cols)), case=meta.get("case"),
                                                   display_units=meta.get("display_units"),
                                                   notes=meta.get("header_lines", ())))
    return out
