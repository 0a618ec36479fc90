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
SUMMARY = CASES / "seed002" / "rabault_double_wing_seed_drops_summary.csv"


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


def _lock_owned_by(path, pid):
    """The lock file is created, then flock'ed, then given its owner's pid: only then is it held (a run
    stopped between the first two had a stale lock to the other, which took it over: exit 0)."""
    try:
        return json.loads(path.read_text() or "{}").get("pid") == pid
    except (OSError, ValueError):
        return False


@pytest.mark.slow
def test_two_concurrent_sweeps_with_different_grids(tmp_path, capsys):
    """The review's case: two runs, one --out, two grids. The second refuses; the first's rows all land."""
    out = tmp_path / "both.parquet"
    first = subprocess.Popen(_samara() + ["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.36 g:40", "--grid",
                                          "span=36 mm:40 mm:40", "--out", str(out), "--no-progress"],
                             cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not _lock_owned_by(Path(f"{out}.lock"), first.pid) and time.time() - t0 < 60 and first.poll() is None:
        time.sleep(0.005)                        # held, not only created (see _lock_owned_by)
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
    assert len(rows) >= 100             # a point tried in one round and reached in a later one has two rows
    # the branch of the case's equilibrium ends at a fold inside the grid: points beyond it are not reached
    assert ref["converged"].any() and not ref["converged"].all()
    assert set(ref.loc[ref["converged"], "branch"]) == {"A"}
    for m in sorted({1, 7, 25, 50, 73, len(rows) - 1}):
        got = _resume_after(parts, rows, m, tmp_path, case, BRANCHY)
        assert _differences(ref, got) == 0, f"killed after {m} rows"
        assert list(got["tried"]) == list(ref["tried"]), f"killed after {m} rows"
        assert list(got["parent"]) == list(ref["parent"]), f"killed after {m} rows"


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
    """A point the branch steps fail on (forced here) but a cold solve gets: the sweep records what was
    tried; --retry-failed solves only the failed rows again, cold with the full chain, journalled, and
    labels them ``cold`` (a root not shown to be on the case's branch)."""
    import samara_nlp.studies.sweep as sw
    from samara_nlp.solve.follow import FollowResult

    real = sw.follow

    def flaky(system, x, ps, p, **kw):
        if abs(p[system.p_index("mass")] - 0.32e-3) < 1e-9:           # this point "fails"
            return FollowResult(None, False, 0.0, "forced failure", 0, 0, 1.0, x)
        return real(system, x, ps, p, **kw)

    monkeypatch.setattr(sw, "follow", flaky)
    out = tmp_path / "r.parquet"
    argv = ["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.34 g:5", "--out", str(out), "--no-progress"]
    assert main(argv) == 3
    df = pd.read_parquet(out)
    bad = df[~df["converged"]]
    assert pytest.approx(0.32e-3) in list(bad["mass_kg"])
    assert "forced failure" in bad[np.isclose(bad["mass_kg"], 0.32e-3)]["reason"].iloc[0]
    assert (df.loc[df["converged"], "branch"] == "A").all() and (df["tolerance"] == 1e-10).all()
    capsys.readouterr()
    assert main(argv + ["--retry-failed"]) == 0
    assert f"{len(bad)} failed points, {len(bad)} now converged" in capsys.readouterr().out
    again = pd.read_parquet(out)
    assert again["converged"].all()
    row = again[np.isclose(again["mass_kg"], 0.32e-3)].iloc[0]
    assert row["method"].startswith("retry: cold") and "retry cold auto: converged" in row["tried"]
    assert row["branch"] == "cold" and row["stable"] in (True, False)
    ref = samara_nlp.solve(samara_nlp.build(samara_nlp.load_case(PRINTED, {"mass": "0.32 g"})))
    assert row["sink_rate_m_s"] == pytest.approx(ref.outputs["sink_rate_m_s"], rel=1e-9)
    ok = again[again["branch"] == "A"]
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
    assert main(["continue", str(PRINTED), "--param", "mass", "--to", "0.351 g", "--json", "--max-steps", "20"]) == 0
    assert json.loads(capsys.readouterr().out)["tolerance"] == 1e-10
    assert main(["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.31 g:2", "--out", str(tmp_path / "t.parquet"),
                 "--json", "--no-progress", "--tol", "1e-8"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["tolerance"] == 1e-8 and (pd.read_parquet(tmp_path / "t.parquet")["tolerance"] == 1e-8).all()
    with pytest.raises(CaseError, match="0 < tol <= 0.001"):
        samara_nlp.solve(samara_nlp.build(samara_nlp.load_case(PRINTED)), tol=0.5)


# ============================================================================ issue 29
DROP = CASES / "samara_drop" / "acer_palmatum.yaml"
TRAJ = CASES / "seed002" / "rabault_double_wing_seed_drop_example_trajectory.csv"
TWO_PI = 2 * np.pi


# ---------------------------------------------------------------------------- Hz: revolutions per second
def test_hz_is_revolutions_per_second_on_every_input_path(tmp_path):
    """`spin --range "1:8 Hz"` read 1 Hz as 2 pi rad/s while case values and --set read it as 1 rad/s."""
    import yaml

    from samara_nlp.continuation.systems import parameter_value
    from samara_nlp.interface.commands.continuation import spin_range
    from samara_nlp.studies.optimize import parse_constraint, parse_design
    from samara_nlp.studies.sweep.grid import parse_grid, parse_range

    drop = samara_nlp.load_case(DROP, overrides={"release.spin_rate": "1 Hz"})           # --set
    assert drop.parameters["release.spin_rate"].value == pytest.approx(TWO_PI, rel=1e-15)
    doc = yaml.safe_load(DROP.read_text())                                                 # a case value
    doc["parameters"]["release"]["spin_rate"].update(value="0.5 Hz", range=["0 Hz", "2 Hz"])
    (tmp_path / "d.yaml").write_text(yaml.safe_dump(doc))
    p = samara_nlp.load_case(tmp_path / "d.yaml").parameters["release.spin_rate"]
    assert p.value == pytest.approx(np.pi) and p.range == pytest.approx((0, 2 * TWO_PI))
    doc = yaml.safe_load(PRINTED.read_text())                                              # an initial guess
    doc["initial_guess"]["spin_rate"]["value"] = "6 Hz"
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(doc))
    assert samara_nlp.load_case(tmp_path / "s.yaml").initial_guess["spin_rate"].value == pytest.approx(6 * TWO_PI)
    spec = drop.spec
    assert parse_grid("release.spin_rate=1 Hz:2 Hz:2", spec)[1] == pytest.approx([TWO_PI, 2 * TWO_PI])  # --grid
    assert parse_range("release.spin_rate=1 Hz:2 Hz", spec)[1] == pytest.approx((TWO_PI, 2 * TWO_PI))   # --lhs
    assert parse_design("release.spin_rate=60 rpm:2 Hz", spec)[1] == pytest.approx((TWO_PI, 2 * TWO_PI))  # --design
    assert spin_range("1:8 Hz") == pytest.approx((TWO_PI, 8 * TWO_PI))                                 # --range
    system = samara_nlp.build(drop)
    assert parameter_value(system, "release.spin_rate", "3 Hz", "to") == pytest.approx(3 * TWO_PI)     # --to
    seed = samara_nlp.load_case(PRINTED)
    seed_system = samara_nlp.build(seed)
    c = parse_constraint("spin_rate_rad_s >= 2 Hz", seed_system, seed)                              # constraints
    assert c.bound == pytest.approx(2 * TWO_PI)
    assert parse_constraint("spin_rate_hz >= 600 rpm", seed_system, seed).bound == pytest.approx(10.0)
    assert parse_constraint("spin_rate_hz >= 3 Hz", seed_system, seed).bound == pytest.approx(3.0)


def test_set_spin_rate_in_hz_is_shown_as_2_pi_rad_s(capsys):
    assert main(["show", str(DROP), "--set", "release.spin_rate=1 Hz"]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if "release.spin_rate" in ln)
    assert "6.28" in line, line


# ---------------------------------------------------------------------------- locks on every output
@pytest.mark.parametrize("argv, out_name", [
    (["validate", str(PRINTED), "--out", "{out}"], "v.json"),
    (["kinematics", str(TRAJ), "--mass", "2.16 g", "--out", "{out}"], "k.csv"),
    (["simulate", str(DROP), "--t-end", "0.05 s", "--n-out", "5", "--out", "{out}"], "d.parquet"),
    (["continue", str(PRINTED), "--param", "mass", "--to", "0.36 g", "--out", "{out}"], "c.csv"),
    (["solve", str(PRINTED), "--table", "{out}"], "t.csv"),
])
def test_every_output_is_locked_before_start_up(argv, out_name, tmp_path, capsys):
    """A second run on an output refuses before it reads anything: with the lock held, even a case
    that does not exist is not looked at (the lock is checked first)."""
    out = tmp_path / out_name
    args = [a.replace("{out}", str(out)) for a in argv]
    with OutputLock(out):
        assert main(args) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and "no other run is writing" in err, err
        bad = [str(tmp_path / "none.yaml") if a in (str(PRINTED), str(DROP), str(TRAJ)) else a for a in args]
        assert main(bad) == 2
        assert "no other run is writing" in capsys.readouterr().err      # not "no such file"
    assert not out.exists() and not Path(f"{out}.parts").exists()
    assert main(args) == 0 and out.exists() and not Path(f"{out}.lock").exists()


def test_two_validate_runs_on_one_out_keep_the_first_ones_cases(tmp_path, capsys):
    """Two overlapping `validate --out v.json` runs once left only the first one's cases, marked complete."""
    out = tmp_path / "v.json"
    case2 = CASES / "seed001" / "acer_palmatum.yaml"
    proc = subprocess.Popen(_samara() + ["validate", str(PRINTED), str(case2), "--out", str(out)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    # held, not only created (see _lock_owned_by)
    while not _lock_owned_by(Path(f"{out}.lock"), proc.pid) and proc.poll() is None and time.time() - t0 < 60:
        time.sleep(0.002)
    running = proc.poll() is None
    if running:
        os.kill(proc.pid, signal.SIGSTOP)          # the overlap does not depend on the machine's speed
    try:
        code = main(["validate", str(PRINTED), "--out", str(out)])
    finally:
        if running:
            os.kill(proc.pid, signal.SIGCONT)
    proc.communicate(timeout=300)
    assert running, "the first run ended before it took its lock"
    assert code == 2 and "no other run is writing" in capsys.readouterr().err
    doc = json.loads(out.read_text())
    assert proc.returncode in (0, 3) and doc["complete"]
    assert {r["case"] for r in doc["results"]} == {"acer_palmatum_printed", "acer_palmatum"}


# ---------------------------------------------------------------------------- write errors
def _fsize_limited(argv, cwd, limit):
    import resource

    def limits():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return subprocess.run(_samara() + argv, cwd=cwd, capture_output=True, text=True, preexec_fn=limits,
                          timeout=300, env=dict(os.environ, PYTHONPATH=str(ROOT)))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_FSIZE and /dev/full")
@pytest.mark.parametrize("name, argv, limit", [
    ("sweep-journal", ["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.32 g:3", "--out", "s.parquet",
                       "--no-progress"], 300),
    ("sweep-table", ["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.32 g:3", "--out", "s.parquet",
                     "--no-progress"], 3000),
    ("validate-journal", ["validate", str(PRINTED), "--out", "v.json"], 300),
    ("simulate", ["simulate", str(DROP), "--t-end", "0.05 s", "--n-out", "50", "--out", "d.csv"], 3000),
    ("continue", ["continue", str(PRINTED), "--param", "mass", "--to", "0.4 g", "--out", "c.csv"], 3000),
    ("kinematics-series", ["kinematics", str(TRAJ), "--mass", "2.16 g", "--series", "k.csv"], 3000),
    ("kinematics-journal", ["kinematics", str(TRAJ), str(TRAJ.with_name("acer_palmatum_free_flight.csv")),
                            "--mass", "2.16 g", "--out", "k.csv"], 200),
    ("plot", ["plot", str(PRINTED), "--out", "p.png"], 3000),
    ("solve-table", ["solve", str(PRINTED), "--table", "t.csv"], 300),
])
def test_a_file_size_limit_is_one_line_naming_the_file_and_leaves_nothing(name, argv, limit, tmp_path):
    """EFBIG (a file-size limit; ENOSPC, a full disk, takes the same path) on every write path: exit 3
    (incomplete), one line naming the output, no journal, lock or temporary left."""
    res = _fsize_limited(argv, tmp_path, limit)
    lines = [ln for ln in res.stderr.strip().splitlines() if ln.strip() and not ln.startswith("CasADi")]
    assert res.returncode == 3, res.stderr
    assert "Traceback" not in res.stderr and len(lines) == 1, res.stderr
    out = argv[argv.index("--out") + 1] if "--out" in argv else argv[-1]
    assert out in lines[0] and "File too large" in lines[0], lines
    assert sorted(p.name for p in tmp_path.iterdir()) == [], sorted(p.name for p in tmp_path.iterdir())


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_stdout_to_a_full_device_is_one_line(tmp_path):
    with open("/dev/full", "w") as full:
        res = subprocess.run(_samara() + ["solve", str(PRINTED), "--json"], stdout=full, stderr=subprocess.PIPE,
                             text=True, timeout=120, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert res.returncode == 3 and "Traceback" not in res.stderr, res.stderr
    assert res.stderr.strip().splitlines() == ["samara: error: could not write the standard output: "
                                               "No space left on device"]


# ---------------------------------------------------------------------------- outputs: umask, stale temporaries
def test_outputs_honour_the_umask_and_stale_temporaries_are_removed(tmp_path):
    out = tmp_path / "t.csv"
    stale = tmp_path / ".t.csv.abcd1234.csv"          # what a run killed while writing leaves
    stale.write_text("half")
    swept = tmp_path / "t.csv.tmp"                     # and a sweep's own temporary
    swept.write_text("half")
    other = tmp_path / ".t.csv.notmine"                # not one of atomic_path's names: kept
    other.write_text("x")
    old = os.umask(0o027)
    try:
        assert main(["solve", str(PRINTED), "--table", str(out)]) == 0
    finally:
        os.umask(old)
    assert out.stat().st_mode & 0o777 == 0o640
    assert not stale.exists() and not swept.exists() and other.exists()


# ---------------------------------------------------------------------------- kinematics and Ctrl-C
def test_kinematics_stops_on_ctrl_c_keeps_the_finished_drops_and_exits_130(tmp_path, monkeypatch, capsys):
    import samara_nlp.drops.kinematics as kin
    from conftest import ctrl_c_at_call

    for i in range(5):
        shutil.copy(TRAJ, tmp_path / f"d{i}.csv")
    real = kin.analyse
    done = ctrl_c_at_call(monkeypatch, kin, "analyse", 2)      # Ctrl-C during the second drop
    out = tmp_path / "k.csv"
    assert main(["kinematics", str(tmp_path / "d*.csv"), "--mass", "2.16 g", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "interrupted after 2 of 5 drops" in err and len(done) == 2
    journal = Path(f"{out}.parts/drops.jsonl")
    assert journal.read_text().count("\n") == 2 and str(journal) in err and not out.exists()
    monkeypatch.setattr(kin, "analyse", real)
    assert main(["kinematics", str(tmp_path / "d*.csv"), "--mass", "2.16 g", "--out", str(out), "--resume"]) == 0
    assert len(pd.read_csv(out)) == 5


def test_a_ctrl_c_during_start_up_names_no_journal(tmp_path, monkeypatch, capsys):
    import samara_nlp.studies.sweep as sw

    def stopped(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(sw, "sweep", stopped)
    out = tmp_path / "s.parquet"
    assert main(["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.31 g:2", "--out", str(out), "--no-progress"]) == 130
    err = capsys.readouterr().err
    assert "before the first point; nothing written" in err and ".parts" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------- Dask
def test_dask_at_a_server_that_is_not_dask_is_one_line(tmp_path, capsys):
    """A tiny TCP server on 127.0.0.1 answering with bytes Dask reads as a 3 EiB frame."""
    import socket
    import threading

    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    srv.settimeout(30)
    port = srv.getsockname()[1]

    def answer():
        try:
            while True:
                conn, _ = srv.accept()
                with conn:
                    conn.sendall(b"HTTP/1.0 200 OK\r\n\r\n" + b"\xff" * 64)
        except OSError:
            return

    th = threading.Thread(target=answer, daemon=True)
    th.start()
    try:
        pytest.importorskip("dask.distributed")
        code = main(["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.31 g:2", "--out", str(tmp_path / "d.parquet"),
                     "--dask", f"tcp://127.0.0.1:{port}", "--no-progress"])
    finally:
        srv.close()
        th.join(timeout=35)
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "dask scheduler" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.slow
def test_local_dask_cluster_serves_no_http_pages_by_default():
    """`--dask local:N` once served worker addresses and scheduler logs in plain HTTP on 127.0.0.1:8787."""
    import urllib.error
    import urllib.request

    pytest.importorskip("dask.distributed")
    from samara_nlp.studies.sweep.executors import Dask

    ex = Dask("local:1")
    try:
        port = ex.cluster.scheduler.http_server.port
        assert port != 8787
        for page in ("/info/main/workers.html", "/info/main/logs.html", "/json/identity.json", "/status"):
            with pytest.raises(urllib.error.HTTPError) as err:
                urllib.request.urlopen(f"http://127.0.0.1:{port}{page}", timeout=5)
            assert err.value.code == 404, page
        assert ex.submit(abs, -3).result() == 3
    finally:
        ex.close()


# ---------------------------------------------------------------------------- smaller ones
def test_solve_max_iter_is_honoured_by_the_ipopt_fallback():
    system = samara_nlp.build(samara_nlp.load_case(PRINTED))
    for method in ("auto", "ipopt"):
        sol = samara_nlp.solve(system, max_iter=1, method=method)
        assert not sol.converged and sol.iterations <= 1, (method, sol.method, sol.iterations)
    assert samara_nlp.solve(system, method="ipopt").converged


def test_solve_max_iter_caps_inner_outer_and_the_homotopy():
    # inner/outer "converged in 12 iterations" and the homotopy in 23 points with max_iterations 1 (an audit)
    dec = samara_nlp.build(samara_nlp.load_case(CASES / "decelerator" / "test6.yaml"))
    sol = samara_nlp.solve(dec, max_iter=1, method="inner_outer")
    assert not sol.converged
    assert samara_nlp.solve(dec, max_iter=50, method="inner_outer").converged
    import importlib

    H = importlib.import_module("samara_nlp.solve.homotopy")     # samara_nlp.solve is also a function
    ctl = samara_nlp.build(samara_nlp.load_case(CASES / "samara_controls" / "A41.yaml"))
    calls = []
    real = H.follow

    def follow(prob, first, t_min, t_max, opts):
        calls.append(opts.max_corrector)
        return real(prob, first, t_min, t_max, opts)

    H.follow = follow
    try:
        H.global_homotopy(ctl, max_iter=1)
        H.global_homotopy(ctl)
    finally:
        H.follow = real
    assert calls == [1, 7]


def test_continue_json_keeps_every_digit(capsys):
    mass = "0.351234567891 g"
    assert main(["continue", str(PRINTED), "--set", f"mass={mass}", "--param", "mass", "--to", "0.352 g",
                 "--max-steps", "50", "--json"]) == 0
    pts = json.loads(capsys.readouterr().out)["branches"][0]["points"]
    assert pts[0]["mass_kg"] == samara_nlp.load_case(PRINTED, {"mass": mass}).parameters["mass"].value


def test_every_shipped_case_loads_under_the_provenance_rules():
    """A range holds its value, an assumed value has a range (or an sd): every shipped case still loads."""
    paths = sorted(CASES.rglob("*.yaml")) + sorted((ROOT / "examples").rglob("*.yaml"))
    assert len(paths) > 20
    for path in paths:
        case = samara_nlp.load_case(path)
        for p in list(case.parameters.values()) + list(case.initial_guess.values()):
            if p.range is not None:
                assert p.range[0] <= p.value <= p.range[1], (path, p.name)
            if p.kind == "assumed":
                assert p.range is not None or p.sd is not None, (path, p.name)


def test_an_output_in_a_validated_folder_is_refused_only_when_it_is_read(tmp_path, capsys):
    """`validate FOLDER --out FOLDER/report.json` reads FOLDER's *.yaml only: its report does not collide
    with them, run after run; `--out FOLDER/c.yaml` would overwrite a case and is refused."""
    shutil.copy(PRINTED, tmp_path / "c.yaml")
    out = tmp_path / "report.json"
    for _ in range(2):
        assert main(["validate", str(tmp_path), "--out", str(out)]) in (0, 3)
    assert out.exists()
    assert main(["validate", str(tmp_path), "--out", str(tmp_path / "c.yaml")]) == 2
    assert "same file" in capsys.readouterr().err


def test_damaged_validate_and_kinematics_journals_are_computed_again(tmp_path, capsys):
    """Lines a journal does not write (a list, a record without its fields, bytes that are not UTF-8) were a
    TypeError/UnicodeDecodeError traceback with --resume; they are skipped and their work done again."""
    junk = b'[1]\n{"a": 1}\n"x"\n{"key": [1]}\n{"key": "k", "rows": 3, "row": 4}\n\xff\xfe\n'
    out = tmp_path / "v.json"
    Path(f"{out}.parts").mkdir()
    Path(f"{out}.parts/cases.jsonl").write_bytes(junk)
    assert main(["validate", str(PRINTED), "--out", str(out), "--resume"]) == 0
    assert json.loads(out.read_text())["complete"] and not Path(f"{out}.parts").exists()
    for name in ("a.csv", "b.csv"):
        shutil.copy(TRAJ, tmp_path / name)
    out = tmp_path / "k.csv"
    Path(f"{out}.parts").mkdir()
    Path(f"{out}.parts/drops.jsonl").write_bytes(junk)
    assert main(["kinematics", str(tmp_path / "a.csv"), str(tmp_path / "b.csv"), "--mass", "2.16 g", "--out",
                 str(out), "--resume"]) == 0
    assert len(pd.read_csv(out)) == 2
    Path(f"{out}.parts/drops.jsonl").mkdir(parents=True)
    assert main(["kinematics", str(tmp_path / "a.csv"), str(tmp_path / "b.csv"), "--mass", "2.16 g", "--out",
                 str(out), "--resume"]) == 2
    assert "not a file" in capsys.readouterr().err


# ---------------------------------------------------------------------------- hostile2: orientation columns in any angle unit
def test_an_orientation_column_in_grad_is_read_as_in_degrees(tmp_path, capsys):
    """alpha_grad was not an orientation column (only _rad and _deg were), so the record's rotation was lost
    with exit 0 ("no orientation columns"); any angle unit is read now, and a non-angle unit is one line."""
    rows = [(i / 30, 1 - 0.01 * i, 720 * i / 30) for i in range(60)]        # 2 turns a second
    rates = []
    for unit, per_deg in (("deg", 1.0), ("grad", 1 / 0.9)):
        p = tmp_path / f"a_{unit}.csv"
        p.write_text(f"t_s,z_m,alpha_{unit}\n" + "".join(f"{t!r},{z!r},{a * per_deg!r}\n" for t, z, a in rows))
        assert main(["kinematics", str(p), "--mass", "1 g", "--json"]) == 0
        rates.append(json.loads(capsys.readouterr().out)["rotation_rate_hz"])
    assert rates[0] == pytest.approx(2.0, rel=1e-6) and rates[1] == pytest.approx(rates[0], rel=1e-9)
    p = tmp_path / "a_m.csv"
    p.write_text("t_s,z_m,alpha_m\n" + "".join(f"{t!r},{z!r},{a!r}\n" for t, z, a in rows))
    assert main(["kinematics", str(p), "--mass", "1 g"]) == 2
    assert "alpha_m: an angle unit" in capsys.readouterr().err


def test_compile_into_a_cache_that_cannot_be_a_folder_is_one_line(tmp_path, monkeypatch, capsys):
    """SAMARA_NLP_CACHE naming a file (or /dev/null) was a NotADirectoryError traceback after the graph was
    built; it is one line naming the variable, exit 2, and nothing is compiled."""
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    for cache in (blocker, Path("/dev/null")):
        monkeypatch.setenv("SAMARA_NLP_CACHE", str(cache))
        assert main(["compile", str(CASES / "seed001" / "acer_palmatum_printed.yaml")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("samara: error: SAMARA_NLP_CACHE:") and "Not a directory" in err[0]
    assert blocker.read_text() == "x"


def test_meta_rows_tell_two_drops_of_one_name_apart_by_their_folders(tmp_path, capsys):
    """Two folders each holding a t.csv: --meta rows by file name alone gave both drops one row (or both rows as
    one); a row naming the folder (a/t.csv) is that drop's, so each drop gets its own mass."""
    for sub in ("a", "b"):
        (tmp_path / sub).mkdir()
        shutil.copy(TRAJ, tmp_path / sub / "t.csv")
    meta = tmp_path / "m.csv"
    meta.write_text("file,mass_g\na/t.csv,2\nb/t.csv,4\n")
    out = tmp_path / "k.csv"
    assert main(["kinematics", str(tmp_path / "a" / "t.csv"), str(tmp_path / "b" / "t.csv"), "--meta", str(meta),
                 "--out", str(out)]) == 0
    df = pd.read_csv(out)
    assert list(df["mass_g"]) == [2, 4]
    assert df["thrust_n"].iloc[1] == pytest.approx(2 * df["thrust_n"].iloc[0], rel=1e-12)


def test_a_pixel_scale_written_per_pixel_is_the_same_scale(capsys):
    """--scale "0.1 mm/px" (as a scale is often written) was refused as "not a bare number" (pint reads px
    as a dimensionless count); it is the scale "0.1 mm" names."""
    out = []
    for scale in ("0.1 mm", "0.1 mm/px", "0.1 mm / pixel"):
        assert main(["kinematics", str(TRAJ), "--mass", "2.16 g", "--scale", scale, "--json"]) == 0
        out.append(json.loads(capsys.readouterr().out)["precession_radius_m"])
    assert out[0] > 0 and out[1] == out[0] and out[2] == out[0]


def test_two_columns_of_one_quantity_are_read_when_they_agree(tmp_path, capsys):
    """A record may give a quantity twice (t_s beside t_ms, z_m beside z_mm, pixels beside millimetres): when
    the two agree it reads as the single column does; when they differ it is refused (one was read, the other
    ignored: tests/bad_inputs.py)."""
    rows = range(40)
    single = tmp_path / "single.csv"
    single.write_text("t_s,z_m,x_mm\n" + "".join(f"{i / 30!r},{1 - 0.01 * i!r},{0.5 * i!r}\n" for i in rows))
    double = tmp_path / "double.csv"
    double.write_text("t_s,t_ms,z_m,z_mm,x_px,x_mm\n" + "".join(
        f"{i / 30!r},{1000 * i / 30!r},{1 - 0.01 * i!r},{1000 * (1 - 0.01 * i)!r},{7 * i},{0.5 * i!r}\n" for i in rows))
    out = []
    for p in (single, double):
        assert main(["kinematics", str(p), "--mass", "1 g", "--json"]) == 0
        d = json.loads(capsys.readouterr().out)
        out.append({k: v for k, v in d.items() if isinstance(v, float)})
    assert out[0]["descent_speed_m_s"] == pytest.approx(0.3, rel=1e-9) and len(out[0]) > 5
    assert out[1] == pytest.approx(out[0], rel=1e-9)
    bad = tmp_path / "bad.csv"
    bad.write_text("t_s,z_m,z_mm\n" + "".join(f"{i / 30!r},{1 - 0.01 * i!r},{1000 - 20 * i!r}\n" for i in rows))
    assert main(["kinematics", str(bad), "--mass", "1 g"]) == 2
    assert "z_mm: one column per coordinate" in capsys.readouterr().err


def test_meta_mass_in_two_units_that_agree_is_the_mass(tmp_path, capsys):
    """mass_g beside mass_kg: the first was read whatever the second held; agreeing columns give the mass,
    differing ones are refused."""
    thrust = []
    for text in ("file,mass_g\nt.csv,2.16\n", "file,mass_g,mass_kg\nt.csv,2.16,0.00216\n"):
        shutil.copy(TRAJ, tmp_path / "t.csv")
        (tmp_path / "m.csv").write_text(text)
        assert main(["kinematics", str(tmp_path / "t.csv"), "--meta", str(tmp_path / "m.csv"), "--json"]) == 0
        thrust.append(json.loads(capsys.readouterr().out)["thrust_n"])
    assert thrust[0] > 0 and thrust[1] == pytest.approx(thrust[0], rel=1e-12)
    (tmp_path / "m.csv").write_text("file,mass_g,mass_kg\nt.csv,2.16,0.003\n")
    assert main(["kinematics", str(tmp_path / "t.csv"), "--meta", str(tmp_path / "m.csv")]) == 2
    assert "mass_kg: one mass column" in capsys.readouterr().err


# ---------------------------------------------------------------------------- track: damaged videos (hostile3)
RENDERED = ROOT / "cases" / "seed002" / "rendered_drop"


def test_a_truncated_video_is_incomplete_exit_3_with_the_frames_read_kept(tmp_path):
    # its header says 300 frames; 20 kB of it decode to 22: the record was written as complete, exit 0
    trunc = tmp_path / "front.avi"
    trunc.write_bytes((RENDERED / "front.avi").read_bytes()[:20000])
    out = tmp_path / "t.csv"
    res = subprocess.run(_samara() + ["track", "--front", str(trunc), "--bottom", str(RENDERED / "bottom.avi"),
                                      "--fps", "300", "--scale", "0.1 mm", "--out", str(out), "--json"],
                         capture_output=True, text=True, timeout=120, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert res.returncode == 3, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "of the 300 frames its header gives" in lines[0], res.stderr   # no FFmpeg lines
    assert json.loads(res.stdout)["complete"] is False
    frames = pd.read_csv(out, comment="#")
    assert 0 < len(frames) < 300


def test_opencv_and_ffmpeg_say_nothing_beside_a_refusal(tmp_path):
    (tmp_path / "v.mp4").write_text("not a video\n")
    folder = tmp_path / "f"
    folder.mkdir()
    shutil.copy(RENDERED / "README.md", folder / "README.md")
    (folder / "a.png").write_bytes(b"\x89PNG\r\n\x1a\n garbage")
    for front in (tmp_path / "v.mp4", folder):
        res = subprocess.run(_samara() + ["track", "--front", str(front), "--bottom", str(RENDERED / "bottom.avi"),
                                          "--fps", "30", "--scale", "0.1 mm", "--out", str(tmp_path / "o.csv")],
                             capture_output=True, text=True, timeout=120, env=dict(os.environ, PYTHONPATH=str(ROOT)))
        assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
        assert not (tmp_path / "o.csv").exists()


def test_stats_whose_tests_could_not_be_computed_is_exit_3(tmp_path, capsys):
    # one configuration: no groups to compare; every test said so in the table, exit 0
    summary = pd.read_csv(ROOT / "cases" / "seed002" / "rabault_double_wing_seed_drops_summary.csv", comment="#")
    summary.iloc[:1].to_csv(tmp_path / "one.csv", index=False)
    assert main(["stats", str(tmp_path / "one.csv"), "--response", "u", "--by", "mass_g", "--json"]) == 3
    cap = capsys.readouterr()
    assert all("error" in r for r in json.loads(cap.out)["tests"])
    assert cap.err.strip().splitlines()[-1].startswith("samara stats: 2 of 2 tests could not be computed")
    assert main(["stats", str(tmp_path / "one.csv"), "--response", "u", "--by", "mass_g",
                 "--out", str(tmp_path / "s.json")]) == 3
    assert (tmp_path / "s.json").exists()         # what was computed is written


def test_not_converged_says_why_on_stderr(capsys):
    # exit 3 said its reason only on stdout (or in the JSON): a script reading stderr saw nothing
    assert main(["solve", str(CASES / "seed001" / "acer_palmatum.yaml"), "--method", "newton", "--json"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("samara solve: not converged") and "worst: weight_support" in err[0]
    assert "`samara roots` searches from more starts" in err[0]      # where a root the chain missed may be found


def test_stdout_closed_is_one_line_exit_3():
    # samara solve --json >&- was an AttributeError traceback (sys.stdout is None)
    res = subprocess.run(_samara() + ["solve", str(PRINTED), "--json"], stderr=subprocess.PIPE, text=True,
                         timeout=120, env=dict(os.environ, PYTHONPATH=str(ROOT)), preexec_fn=lambda: os.close(1))
    assert res.returncode == 3 and res.stderr.strip().splitlines() == [
        "samara: error: could not write the standard output: it is closed"], res.stderr


def test_a_non_utf8_terminal_shows_a_non_ascii_case_name(tmp_path):
    # PYTHONIOENCODING=ascii (a non-UTF-8 locale): the case 'seed é' was a UnicodeEncodeError traceback, exit 1
    case = tmp_path / "seed é.yaml"
    shutil.copy(PRINTED, case)
    res = subprocess.run(_samara() + ["show", str(case)], capture_output=True, timeout=120,
                         env=dict(os.environ, PYTHONPATH=str(ROOT), PYTHONIOENCODING="ascii"))
    assert res.returncode == 0, res.stderr.decode("ascii", "replace")
    assert b"seed \\xe9" in res.stdout.splitlines()[0]


def test_compile_names_the_default_cache_folder_by_what_chose_it(tmp_path, monkeypatch, capsys):
    """With SAMARA_NLP_CACHE unset, an unwritable default folder was reported as SAMARA_NLP_CACHE: the line
    names XDG_CACHE_HOME, else HOME, which chose it."""
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    monkeypatch.delenv("SAMARA_NLP_CACHE", raising=False)
    for env, head in (({"XDG_CACHE_HOME": str(blocker)}, "XDG_CACHE_HOME:"), ({"HOME": str(blocker)}, "HOME ")):
        monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
        for k, v in env.items():
            monkeypatch.setenv(k, v)
        assert main(["compile", str(PRINTED)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"samara: error: {head}") and str(blocker) in err[0], err
    assert blocker.read_text() == "x"


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
@pytest.mark.parametrize("args", [["-h"], ["--version"], ["fit", "-h"], ["solve", "-h"]])
def test_help_that_cannot_be_written_is_an_error(args):
    """argparse ignores a failed write of its help: `samara fit -h > /dev/full` printed nothing and exited 0."""
    with open("/dev/full", "w") as full:
        run = subprocess.run(_samara() + args, stdout=full, stderr=subprocess.PIPE, text=True, timeout=60)
    assert run.returncode == 3
    assert run.stderr.strip().splitlines() == ["samara: error: could not write the standard output: "
                                               "No space left on device"]
    ok = subprocess.run(_samara() + args, capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0 and ok.stdout.strip() and not ok.stderr


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs a folder that cannot be made (/proc/...)")
def test_an_unusable_mplconfigdir_is_one_warning_and_the_figure_is_drawn(tmp_path):
    """MPLCONFIGDIR naming a folder that cannot be made printed matplotlib's 'mkdir -p failed' and a two-line
    notice; now one warning line, and the figure."""
    out = tmp_path / "f.png"
    env = dict(os.environ, MPLCONFIGDIR="/proc/no_such_folder")
    run = subprocess.run(_samara() + ["plot", str(PRINTED), "--out", str(out), "--no-progress"], env=env,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    err = run.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("samara: warning: MPLCONFIGDIR=/proc/no_such_folder:"), err
    assert out.stat().st_size > 1000


@pytest.mark.parametrize("args", [["--help"], ["--version"], ["solve", "--help"]])
def test_help_with_stdout_closed_is_one_line_exit_3(args):
    """`samara --help >&-`: argparse wrote the help to stderr (its sys.stdout is None), then the flush of
    the closed stdout was an AttributeError traceback, exit 1 (hostile4)."""
    res = subprocess.run(_samara() + args, stderr=subprocess.PIPE, text=True, timeout=60,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)), preexec_fn=lambda: os.close(1))
    assert res.returncode == 3 and res.stderr.strip().splitlines() == [
        "samara: error: could not write the standard output: it is closed"], res.stderr


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_a_refusal_with_stderr_to_a_full_device_keeps_exit_2(tmp_path):
    """With stderr on a full device the refusal's own line failed to be written: an OSError, exit 1, so a
    script saw neither the line nor the bad-input code (hostile4)."""
    # with stderr line-buffered (a clean environment) and unbuffered (PYTHONUNBUFFERED=1): the flush at the
    # end failed too, and Python's own at exit made the code 120 (a fresh clone's CI, measured)
    for unbuffered in (None, "1"):
        env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
        env.update(PYTHONPATH=str(ROOT), **({"PYTHONUNBUFFERED": unbuffered} if unbuffered else {}))
        with open("/dev/full", "w") as full:
            res = subprocess.run(_samara() + ["solve", str(PRINTED), "--tol", "5"], stdout=subprocess.PIPE,
                                 stderr=full, timeout=120, env=env, cwd=tmp_path)
        assert res.returncode == 2 and not list(tmp_path.iterdir()), unbuffered


def test_stats_says_how_many_rows_an_empty_factor_cell_leaves_out(tmp_path, capsys):
    """Rows with a response but an empty factor cell were left out of that factor's tests without a word
    (hostile4): now counted in the JSON and said in one warning line."""
    rows = [ln for ln in SUMMARY.read_text(encoding="utf-8").splitlines() if not ln.startswith("#")]
    mass = rows[0].split(",").index("mass_g")
    blanked = 0
    for i in range(1, len(rows)):
        cells = rows[i].split(",")
        if cells[mass] == "0.54":
            cells[mass] = ""
            blanked += 1
        rows[i] = ",".join(cells)
    table = tmp_path / "s.csv"
    table.write_text("\n".join(rows) + "\n", encoding="utf-8")
    assert blanked > 0
    assert main(["stats", str(table), "--response", "u", "--by", "mass_g,psi_deg", "--json"]) == 0
    out, err = capsys.readouterr()
    tests = json.loads(out)["tests"]
    assert {t["factor"]: t["rows_without_factor"] for t in tests} == {"mass_g": blanked, "psi_deg": 0}
    assert err.strip().splitlines() == [f"samara: warning: {table}: mass_g: {blanked} row(s) with an empty cell are "
                                        "left out of its tests"]


def test_matplotlib_default_folders_unusable_is_one_warning(tmp_path):
    """HOME a file (or XDG_CACHE_HOME one) without MPLCONFIGDIR: matplotlib's 'mkdir -p failed' and its two-line
    notice came beside the figure; now one warning line naming the folder and what chose it."""
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    for var in ("HOME", "XDG_CACHE_HOME"):
        out = tmp_path / f"{var}.png"
        env = {k: v for k, v in os.environ.items() if k not in ("MPLCONFIGDIR", "XDG_CONFIG_HOME", "XDG_CACHE_HOME")}
        env[var] = str(blocker)
        run = subprocess.run(_samara() + ["plot", str(PRINTED), "--out", str(out), "--no-progress"], env=env,
                             capture_output=True, text=True, timeout=300)
        assert run.returncode == 0, run.stderr
        err = run.stderr.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"samara: warning: matplotlib's folder {blocker}/"), err
        assert f"({'XDG_CONFIG_HOME' if var == 'HOME' else var} or HOME)" in err[0], err
        assert out.stat().st_size > 1000


def test_a_relative_xdg_cache_home_is_ignored(tmp_path, monkeypatch):
    """The XDG base directory specification: a relative path in XDG_CACHE_HOME is invalid and ignored. The
    compiled cache was made relative to the working folder (each folder a command ran in got its own), and
    matplotlib's caches the same way under `samara plot`."""
    from samara_nlp.numerics import compiled

    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.delenv("SAMARA_NLP_CACHE", raising=False)
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.setenv("XDG_CACHE_HOME", "relcache")
    assert compiled.cache_dir() == home / ".cache" / "samara_nlp" / "compiled"
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "abs"))           # an absolute one is used
    assert compiled.cache_dir() == tmp_path / "abs" / "samara_nlp" / "compiled"

    work = tmp_path / "work"
    work.mkdir()
    (work / "t.csv").write_text("mass_kg,sink_rate_m_s\n0.0003,1\n0.0004,1.2\n")
    env = {k: v for k, v in os.environ.items() if k != "MPLCONFIGDIR"}
    env.update(HOME=str(home), XDG_CACHE_HOME="relcache", XDG_CONFIG_HOME="relconfig")
    run = subprocess.run(_samara() + ["plot", "t.csv", "--out", "p.png"], cwd=work, env=env,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert sorted(p.name for p in work.iterdir()) == ["p.png", "t.csv"]      # no relcache/, relconfig/ here
    assert (home / ".cache" / "matplotlib").is_dir()


def test_a_full_disk_at_the_lock_names_it_and_leaves_no_lock(tmp_path, capsys, monkeypatch):
    """ENOSPC writing OUT.lock said "could not write an output file" and left an empty OUT.lock."""
    import errno

    import samara_nlp.core.lock as lock_module

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(lock_module.os, "fsync", full)
    out = tmp_path / "t.csv"
    code = main(["solve", str(CASES / "seed001" / "acer_palmatum_printed.yaml"), "--table", str(out), "-q"])
    assert code == 3
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"could not write {out}.lock: No space left on device" in err, err
    assert list(tmp_path.iterdir()) == []


def test_plot_refuses_a_text_column_on_an_axis(tmp_path, capsys):
    # --y naming a text column (a stage, a label) was a ValueError traceback for every kind of table
    import pandas as pd

    p = tmp_path / "t.csv"
    pd.DataFrame({"t_s": [0.0, 1.0, 2.0], "sink_rate_m_s": [0.0, 1.0, 1.5], "stage": ["a", "b", "b"]}).to_csv(p, index=False)
    assert main(["plot", str(p), "--y", "stage", "--out", str(tmp_path / "o.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--y: 'stage': a numeric column" in err
    assert not (tmp_path / "o.png").exists()


def test_solve_in_a_deleted_working_folder(tmp_path):
    """The seed's thickness map was read through numpy's DataSource, which calls os.path.abspath: a solve
    from a working folder deleted under it ended in a 38-line traceback."""
    import subprocess
    import sys

    case = CASES / "seed001" / "acer_palmatum.yaml"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if os.path.isabs(p) and os.path.isdir(p)))
    script = f'mkdir gone && cd gone && rmdir ../gone && exec "{sys.executable}" -m samara_nlp solve "{case}" --json'
    res = subprocess.run(["sh", "-c", script], cwd=tmp_path, capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0 and "Traceback" not in res.stderr, res.stderr[-500:]
