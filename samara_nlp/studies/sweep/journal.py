"""The sweep's journal: rows appended to ``OUT.parts/rows.jsonl`` as they are computed.

Each row is handed to the OS as soon as it is known and fsync'd at least
every half second, so an interrupted sweep (Ctrl-C, a killed process) keeps
all it computed and a lost machine all but the last half second; a resumed
sweep reads the rows back by their keys (case hash, point index, values).
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
from pathlib import Path

import pandas as pd

from ...core.case import Case, CaseError
from .lock import OutputLock

JOURNAL_VERSION = 2   # 2: rows carry their branch, parents and state (branch-true sweeps)


def case_hash(case: Case) -> str:
    """A stable hash of everything that decides the case's solutions."""
    doc = {
        "model": case.model,
        "options": {k: str(v) for k, v in sorted(case.options.items())},
        "parameters": {k: repr(float(p.value)) for k, p in sorted(case.parameters.items())},
        "initial_guess": {k: repr(float(p.value)) for k, p in sorted(case.initial_guess.items())},
        "numerics": {k: repr(v) for k, v in sorted(case.numerics.items())},
    }
    return hashlib.sha1(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


def point_key(chash: str, index: int, values) -> str:
    text = f"{chash}|{int(index)}|" + ",".join(repr(float(v)) for v in values)
    return hashlib.sha1(text.encode()).hexdigest()[:20]


class Journal:
    """Rows appended to ``OUT.parts/rows.jsonl`` as they come (one JSON line each).

    The output is locked first (:class:`OutputLock`): a second run on the same
    ``out`` refuses before it reads or removes anything. A later row of a key (a point reached in a
    later round, or a failed point solved again) replaces the earlier one."""

    def __init__(self, out: Path, meta: dict, resume: bool, flag: str = "out"):
        self.out = Path(out)
        self.dir = self.out.with_name(self.out.name + ".parts")
        self.path = self.dir / "rows.jsonl"
        self.meta_path = self.dir / "meta.json"
        self.rows = {}
        self.lock = OutputLock(self.out, flag).acquire()
        try:
            self.meta = dict(meta)
            if resume:
                self._load(meta)
            elif self.dir.exists():
                shutil.rmtree(self.dir)
            self.dir.mkdir(parents=True, exist_ok=True)
            if not self.meta_path.exists():
                self._write_meta()
            self._fh = open(self.path, "a", encoding="utf-8")
        except BaseException:
            self.lock.release()
            raise

    def _write_meta(self):
        tmp = self.meta_path.with_suffix(".tmp")
        tmp.write_text(json.dumps(self.meta, indent=1))
        fsync_file(tmp)
        os.replace(tmp, self.meta_path)

    def _load(self, meta):
        if self.meta_path.exists():
            try:
                old = json.loads(self.meta_path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:     # UnicodeDecodeError and JSONDecodeError are ValueErrors
                raise CaseError("resume", str(self.out), f"a readable journal ({self.meta_path} is damaged: "
                                f"{type(exc).__name__}); run without --resume to start again") from None
            if not isinstance(old, dict) or not isinstance(old.get("names", []), list):
                raise CaseError("resume", str(self.out), f"a readable journal ({self.meta_path} is not a "
                                "journal's record); run without --resume to start again")
            if old.get("case_hash") != meta["case_hash"] or old.get("names") != meta["names"]:
                raise CaseError("resume", str(self.out),
                                f"the results in {self.dir} are of another case, grid or tolerance (case hash "
                                f"{old.get('case_hash')} over {', '.join(old.get('names', []))}); "
                                "run without resuming to start again")
            if old.get("version") != meta.get("version"):
                raise CaseError("resume", str(self.out),
                                f"the results in {self.dir} were written by another version of the sweep (journal "
                                f"version {old.get('version')}, this one {meta.get('version')}); run without "
                                "resuming to start again")
            self.meta = dict(meta)
        if self.path.exists() and not self.path.is_file():
            raise CaseError("resume", str(self.out), f"a readable journal ({self.path} is not a file); "
                            "run without --resume to start again")
        if self.path.exists():
            with open(self.path, encoding="utf-8", errors="replace") as fh:
                for line in fh:
                    try:
                        row = json.loads(line)
                    except json.JSONDecodeError:  # a line cut short by a kill
                        continue
                    if not (isinstance(row, dict) and isinstance(row.get("key"), str)
                            and isinstance(row.get("values"), dict) and isinstance(row.get("point"), int)
                            and isinstance(row.get("converged"), bool) and isinstance(row.get("outputs"), dict)
                            and all(n in row["values"] for n in meta["names"])):
                        continue                  # not a row this journal writes: computed again
                    self.rows[row.get("key")] = row      # a point's later attempt (or retry) replaces it
        if self.out.exists():  # a finished run: its rows (without states) under the journal's own
            try:
                df = _read_results(self.out)
            except Exception:
                df = None
            cols = meta.get("columns") or {n: n for n in meta["names"]}     # the file's parameter columns
            if df is not None and {"key", "point", *cols.values()} <= set(df.columns):  # else: another grid
                for rec in df.to_dict(orient="records"):
                    self.rows.setdefault(rec["key"], _row_from_record(rec, meta))

    def write(self, rows, *, replace: bool = False):
        for row in rows:
            if row["key"] in self.rows and not replace:
                continue
            self.rows[row["key"]] = row
            self._fh.write(json.dumps(row, allow_nan=True) + "\n")
            self._fh.flush()   # in the OS after each row: a killed process loses nothing it computed

    def sync(self):
        self._fh.flush()
        os.fsync(self._fh.fileno())  # on disk (every half second): a lost machine loses at most that

    def close(self):
        if not self._fh.closed:
            self.sync()
            self._fh.close()

    def release(self):
        """Close the journal and give up the lock (its rows stay for a resume)."""
        self.close()
        self.lock.release()

    def remove(self):
        self.close()
        shutil.rmtree(self.dir, ignore_errors=True)
        self.lock.release()


def _row_from_record(rec, meta):
    names, outputs = meta["names"], meta["outputs"]
    cols = meta.get("columns") or {n: n for n in names}
    return {"point": int(rec["point"]), "key": rec["key"], "values": {n: float(rec[cols[n]]) for n in names},
            "converged": bool(rec["converged"]), "iterations": int(rec["iterations"]),
            "residual_norm": float(rec["residual_norm"]), "method": rec["method"], "reason": rec["reason"] or "",
            **{k: rec[k] for k in ("tolerance", "tried", "branch", "parent", "stable", "n_unstable", "stability_value")
               if k in rec and rec[k] is not None},
            "outputs": {o: float(rec[o]) for o in outputs if o in rec and rec["converged"]}}


def fsync_file(path):
    with open(path, "rb+") as fh:
        os.fsync(fh.fileno())


def _read_results(out):
    """A finished run's table, ``.parquet`` or ``.csv`` (its text columns read as text: a key of digits
    stays a key, an empty reason an empty string)."""
    if out.suffix.lower() != ".csv":
        return pd.read_parquet(out)
    text = ("key", "method", "reason", "tried")
    df = pd.read_csv(out, dtype={c: str for c in text})
    for c in text:
        if c in df.columns:
            df[c] = df[c].fillna("")
    return df
