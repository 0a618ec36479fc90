"""Is a resumed sweep the same as an uninterrupted one? (issue 17, measured)

Runs the printed seed's 20 x 20 grid once without interruption, then, for
each kill point m, replays a kill after m rows (the journal cut to its first
m rows and no final file, which is what SIGKILL leaves: rows are journalled
in order) and resumes. Prints, per kill point, how many points differ from
the uninterrupted run (converged flag, or sink rate by more than 1e-9 rel.).

    python tools/resume_experiment.py [--workers N] [--kills 50,120,226] [--grid ...]

Uses whatever ``samara_nlp`` is importable (PYTHONPATH), so the same script
measures main and a branch.
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default=str(ROOT / "cases/seed001/acer_palmatum_printed.yaml"))
    ap.add_argument("--grid", action="append", default=None)
    ap.add_argument("--kills", default="50,120,226")
    ap.add_argument("--workers", type=int, default=1)
    a = ap.parse_args()
    grids = a.grid or ["mass=0.30 g:0.44 g:20", "span=30 mm:45 mm:20"]
    from samara_nlp.studies.sweep import parse_grid, sweep
    from samara_nlp import load_case

    case = load_case(a.case)
    grid = dict(parse_grid(g, case.spec) for g in grids)
    work = Path(tempfile.mkdtemp(prefix="resume-exp-"))
    try:
        ref = sweep(case, grid=grid, out=work / "ref.parquet", progress=False, workers=a.workers)
        print(f"uninterrupted: {int(ref['converged'].sum())}/{len(ref)} converged; "
              f"sink rate {np.nanmin(ref['sink_rate_m_s']):.3f}..{np.nanmax(ref['sink_rate_m_s']):.3f} m/s")
        # a journal of the whole run, in the order rows were computed: from a run kept unfinished
        full = work / "full.parquet"
        import samara_nlp.studies.sweep as sw
        keep = sw._write_parquet
        sw._write_parquet = lambda df, out: None          # stop before the final file: the journal stays
        journal_remove = sw.Journal.remove
        sw.Journal.remove = lambda self: self.close()
        try:
            sweep(case, grid=grid, out=full, progress=False, workers=a.workers)
        finally:
            sw._write_parquet = keep
            sw.Journal.remove = journal_remove
        rows = (work / "full.parquet.parts" / "rows.jsonl").read_text().splitlines(keepends=True)
        print(f"journal of the whole run: {len(rows)} rows")
        for m in [int(k) for k in a.kills.split(",")]:
            out = work / f"kill{m}.parquet"
            parts = Path(f"{out}.parts")
            shutil.copytree(work / "full.parquet.parts", parts)
            (parts / "rows.jsonl").write_text("".join(rows[:m]))
            lock = Path(f"{full}.lock")
            if lock.exists():
                lock.unlink()
            res = sweep(case, grid=grid, out=out, resume=True, progress=False, workers=a.workers)
            diff = _diff(ref, res)
            print(f"killed after {m} rows, resumed: {len(diff)} of {len(ref)} points differ"
                  + (f"; e.g. point {diff[0][0]}: sink {diff[0][1]:.4g} vs {diff[0][2]:.4g} m/s, converged "
                     f"{diff[0][3]} vs {diff[0][4]}" if diff else ""))
            flips = sum(1 for d in diff if d[3] != d[4])
            if flips:
                print(f"    {flips} of them changed converged/failed")
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _diff(a: pd.DataFrame, b: pd.DataFrame):
    out = []
    for (i, ra), (_, rb) in zip(a.iterrows(), b.iterrows()):
        sa, sb = ra["sink_rate_m_s"], rb["sink_rate_m_s"]
        same = ra["converged"] == rb["converged"] and (
            (np.isnan(sa) and np.isnan(sb)) or abs(sa - sb) <= 1e-9 * max(abs(sa), 1.0))
        if not same:
            out.append((int(ra["point"]), sa, sb, bool(ra["converged"]), bool(rb["converged"])))
    return out


if __name__ == "__main__":
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    sys.exit(main())
