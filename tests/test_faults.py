"""Faults (issue 17): a locked sweep output, a resume equal to an uninterrupted run
at every kill point, workers that die with their parent, a local Dask cluster
over TLS, failed points that say what was tried and can be retried."""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import samara_nlp
from samara_nlp.core.errors import CaseError
from samara_nlp.interface.cli import main
from samara_nlp.studies.sweep import sweep
from samara_nlp.studies.sweep.lock import OutputLock

from conftest import CASES, ROOT

PRINTED = CASES / "seed001" / "acer_palmatum_printed.yaml"


def _samara():
    exe = Path(sys.executable).with_name("samara")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "samara_nlp"]


# ---------------------------------------------------------------------------- the output lock
def test_second_sweep_on_the_same_out_refuses_and_the_first_keeps_its_rows(tmp_path, capsys):
    out = tmp_path / "same.parquet"
    with OutputLock(out):                      # a run in progress on `out`
        code = main(["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.31 g:2", "--out", str(out), "--no-progress"])
        err = capsys.readouterr().err
        assert code == 2 and len(err.strip().splitlines()) == 1, err
        assert "no other run is writing" in err and str(os.getpid()) in err
        assert not out.exists() and not Path(f"{out}.parts").exists()
    # the lock is gone with its run: the sweep now runs
    assert main(["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.31 g:2", "--out", str(out), "--no-progress"]) == 0
    assert len(pd.read_parquet(out)) == 2 and not Path(f"{out}.lock").exists()


def test_a_stale_lock_of_a_killed_run_is_taken_over(tmp_path):
    out = tmp_path / "stale.parquet"
    Path(f"{out}.lock").write_text(json.dumps({"pid": 999999, "host": "elsewhere"}))   # nobody holds its flock
    df = sweep(PRINTED, grid={"mass": "0.30 g:0.31 g:2"}, out=out, progress=False)
    assert len(df) == 2 and not Path(f"{out}.lock").exists()


@pytest.mark.slow
def test_two_concurrent_sweeps_with_different_grids(tmp_path, capsys):
    """The review's case: two runs, one --out, two grids. The second refuses; the first's rows all land."""
    out = tmp_path / "both.parquet"
    first = subprocess.Popen(_samara() + ["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.36 g:40", "--grid",
                                          "span=36 mm:40 mm:40", "--out", str(out), "--no-progress"],
                             cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not Path(f"{out}.lock").exists() and time.time() - t0 < 60 and first.poll() is None:
        time.sleep(0.005)
    running = first.poll() is None
    if running:            # paused while the second runs: the overlap does not depend on the machine's speed
        os.kill(first.pid, signal.SIGSTOP)
    try:
        code = main(["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.34 g:5", "--out", str(out), "--no-progress"])
    finally:
        if running:
            os.kill(first.pid, signal.SIGCONT)
    err = capsys.readouterr().err
    first.communicate(timeout=300)
    assert running, "the first sweep ended before it took its lock"
    assert code == 2 and "no other run is writing" in err, err
    assert first.returncode == 0
    assert len(pd.read_parquet(out)) == 1600


# ---------------------------------------------------------------------------- resume = uninterrupted
def _journal_of_whole_run(case, grid, tmp, workers=1):
    """The journal an uninterrupted run writes (rows in the order computed), kept."""
    import samara_nlp.studies.sweep as sw

    out = tmp / "full.parquet"
    keep, remove = sw._write_parquet, sw.Journal.remove
    sw._write_parquet = lambda df, o: None
    sw.Journal.remove = lambda self: self.release()
    try:
        ref = sweep(case, grid=grid, out=out, progress=False, workers=workers)
    finally:
        sw._write_parquet, sw.Journal.remove = keep, remove
    return ref, Path(f"{out}.parts")


def _resume_after(parts, rows, m, tmp, case, grid, workers=1):
    """What SIGKILL after m journalled rows leaves (the first m rows, no final file), resumed."""
    out = tmp / f"kill{m}.parquet"
    shutil.copytree(parts, f"{out}.parts")
    Path(f"{out}.parts/rows.jsonl").write_text("".join(rows[:m]))
    return sweep(case, grid=grid, out=out, resume=True, progress=False, workers=workers)


def _differences(a, b):
    bad = (a["converged"].to_numpy() != b["converged"].to_numpy())
    sa, sb = a["sink_rate_m_s"].to_numpy(), b["sink_rate_m_s"].to_numpy()
    both = a["converged"].to_numpy() & b["converged"].to_numpy()
    bad |= both & ~np.isclose(sa, sb, rtol=1e-9, atol=0)
    return int(bad.sum())


# mass x pitch on the printed seed: two branches (sink about 1.35 and 2.5 m/s); resumed on main
# before issue 17, 24 of 400 points of the 20 x 20 grid landed on the other branch after a kill at
# 50 or 120 rows (measured: tools/resume_experiment.py)
BRANCHY = {"mass": "0.2 g:0.6 g:10", "pitch_angle": "-12 deg:-2 deg:10"}


def test_resume_equals_an_uninterrupted_run_at_every_kill_point(tmp_path):
    case = samara_nlp.load_case(PRINTED)
    ref, parts = _journal_of_whole_run(case, BRANCHY, tmp_path)
    rows = (parts / "rows.jsonl").read_text().splitlines(keepends=True)
    assert len(rows) == 100
    assert ref["sink_rate_m_s"].max() > 2.0 > 1.5 > ref["sink_rate_m_s"].min()   # both branches in the grid
    for m in (1, 7, 25, 50, 73, 99):
        got = _resume_after(parts, rows, m, tmp_path, case, BRANCHY)
        assert _differences(ref, got) == 0, f"killed after {m} rows"
        assert list(got["tried"]) == list(ref["tried"]), f"killed after {m} rows"


@pytest.mark.slow
def test_resume_equals_an_uninterrupted_run_20x20_and_with_workers(tmp_path):
    case = samara_nlp.load_case(PRINTED)
    grid = {"mass": "0.2 g:0.6 g:20", "pitch_angle": "-12 deg:-2 deg:20"}
    ref, parts = _journal_of_whole_run(case, grid, tmp_path)
    rows = (parts / "rows.jsonl").read_text().splitlines(keepends=True)
    for m in (50, 120, 226, 333):
        assert _differences(ref, _resume_after(parts, rows, m, tmp_path, case, grid)) == 0, m
    # two workers: the chains are recorded in the journal, so a resume (even serial) keeps them
    (tmp_path / "w").mkdir()
    ref2, parts2 = _journal_of_whole_run(case, grid, tmp_path / "w", workers=2)
    rows2 = (parts2 / "rows.jsonl").read_text().splitlines(keepends=True)
    for m, workers in ((80, 2), (200, 1)):
        got = _resume_after(parts2, rows2, m, tmp_path / "w", case, grid, workers=workers)
        assert _differences(ref2, got) == 0, (m, workers)


@pytest.mark.slow
def test_sigkill_then_resume_equals_uninterrupted(tmp_path):
    grid = ["--grid", "mass=0.2 g:0.6 g:12", "--grid", "pitch_angle=-12 deg:-2 deg:12"]
    out = tmp_path / "k.parquet"
    journal = Path(f"{out}.parts/rows.jsonl")
    proc = subprocess.Popen(_samara() + ["sweep", str(PRINTED), *grid, "--out", str(out), "--no-progress"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    t0 = time.time()
    while time.time() - t0 < 120 and proc.poll() is None:
        if journal.exists() and journal.read_text().count("\n") >= 40:
            break
        time.sleep(0.005)
    assert proc.poll() is None
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert main(["sweep", str(PRINTED), *grid, "--out", str(out), "--resume", "--no-progress"]) in (0, 3)
    ref = sweep(PRINTED, grid={"mass": "0.2 g:0.6 g:12", "pitch_angle": "-12 deg:-2 deg:12"}, progress=False)
    assert _differences(ref, pd.read_parquet(out)) == 0


# ---------------------------------------------------------------------------- workers die with their parent
def _children(pid):
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            if ppid == pid:
                out.append(int(d.name))
    return out


def _alive(pid):
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_killing_the_parent_of_a_two_worker_sweep_ends_its_workers(tmp_path):
    out = tmp_path / "p.parquet"
    journal = Path(f"{out}.parts/rows.jsonl")
    proc = subprocess.Popen(_samara() + ["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.36 g:40", "--grid",
                                         "span=36 mm:40 mm:40", "--out", str(out), "--workers", "2",
                                         "--no-progress"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    t0 = time.time()
    while time.time() - t0 < 180 and proc.poll() is None:
        if journal.exists() and journal.read_text().count("\n") >= 20:
            break
        time.sleep(0.05)
    kids = _children(proc.pid)
    assert len(kids) >= 3, kids          # two workers and the resource tracker
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    t0 = time.time()
    while time.time() - t0 < 15 and any(_alive(k) for k in kids):
        time.sleep(0.2)
    left = [k for k in kids if _alive(k)]
    for k in left:
        os.kill(k, signal.SIGKILL)
    assert not left, f"still alive {time.time() - t0:.0f} s after the parent was killed: {left}"


# ---------------------------------------------------------------------------- the local Dask cluster
@pytest.mark.slow
def test_local_dask_cluster_speaks_tls_and_refuses_plain_clients():
    from dask.distributed import Client

    from samara_nlp.studies.sweep.executors import Dask

    ex = Dask("local:1")
    try:
        address = ex.cluster.scheduler_address
        assert address.startswith("tls://127.0.0.1:"), address
        with pytest.raises(Exception):                     # no certificate: no way in
            Client(address.replace("tls://", "tcp://"), timeout=3)
        with pytest.raises(Exception):
            Client(address, timeout=3)
        assert ex.submit(abs, -3).result() == 3            # the sweep's own client has the credentials
    finally:
        ex.close()


# ---------------------------------------------------------------------------- failed points: what was tried, retry
def test_failed_points_say_what_was_tried_and_retry_recovers_them(tmp_path, monkeypatch, capsys):
    """A point the warm starts fail on (forced here) but a cold solve gets: the sweep records what was
    tried; --retry-failed solves only the failed rows again, cold with the full chain, journalled."""
    import samara_nlp.studies.sweep as sw

    real = sw.solve_near

    def flaky(ctx, values, starts, method, tol, tried=None):
        sol, how, note = real(ctx, values, starts, method, tol, tried=tried)
        if abs(values[0] - 0.32e-3) < 1e-9:           # this point "fails"
            sol.converged = False
            sol.message = "forced failure"
        return sol, how, note

    monkeypatch.setattr(sw, "solve_near", flaky)
    out = tmp_path / "r.parquet"
    argv = ["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.34 g:5", "--out", str(out), "--no-progress"]
    assert main(argv) == 3
    df = pd.read_parquet(out)
    bad = df[~df["converged"]]
    assert list(bad["mass_kg"]) == [pytest.approx(0.32e-3)]
    assert "predictor+newton: converged" in bad["tried"].iloc[0]
    assert (df["tried"] != "").all() and (df["tolerance"] == 1e-10).all()
    capsys.readouterr()
    assert main(argv + ["--retry-failed"]) == 0
    assert "1 failed points, 1 now converged" in capsys.readouterr().out
    again = pd.read_parquet(out)
    assert again["converged"].all()
    row = again[np.isclose(again["mass_kg"], 0.32e-3)].iloc[0]
    assert row["method"].startswith("retry: cold") and "retry cold auto: converged" in row["tried"]
    ref = samara_nlp.solve(samara_nlp.build(samara_nlp.load_case(PRINTED, {"mass": "0.32 g"})))
    assert row["sink_rate_m_s"] == pytest.approx(ref.outputs["sink_rate_m_s"], rel=1e-9)
    ok = again[~np.isclose(again["mass_kg"], 0.32e-3)]
    pd.testing.assert_frame_equal(ok.reset_index(drop=True), df[df["converged"]].reset_index(drop=True))


def test_retry_needs_nothing_but_is_harmless_without_failures(tmp_path):
    out = tmp_path / "n.parquet"
    a = sweep(PRINTED, grid={"mass": "0.30 g:0.31 g:2"}, out=out, progress=False)
    b = sweep(PRINTED, grid={"mass": "0.30 g:0.31 g:2"}, out=out, progress=False, retry_failed=True)
    assert b.attrs["summary"]["computed"] == 0 and b.attrs["summary"]["retried"] == 0
    assert list(a["key"]) == list(b["key"])


# ---------------------------------------------------------------------------- tolerance in every result
def test_every_result_reports_its_tolerance(tmp_path, capsys):
    assert main(["solve", str(PRINTED), "--json", "--tol", "1e-9"]) == 0
    assert json.loads(capsys.readouterr().out)["tolerance"] == 1e-9
    assert main(["continue", str(PRINTED), "--param", "mass", "--to", "0.351 g", "--json", "--max-steps", "3"]) == 0
    assert json.loads(capsys.readouterr().out)["tolerance"] == 1e-10
    assert main(["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.31 g:2", "--out", str(tmp_path / "t.parquet"),
                 "--json", "--no-progress", "--tol", "1e-8"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["tolerance"] == 1e-8 and (pd.read_parquet(tmp_path / "t.parquet")["tolerance"] == 1e-8).all()
    with pytest.raises(CaseError, match="0 < tol <= 0.001"):
        samara_nlp.solve(samara_nlp.build(samara_nlp.load_case(PRINTED)), tol=0.5)
