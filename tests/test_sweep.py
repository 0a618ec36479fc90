"""Sweeps: equal to direct solves, honest failures, interrupt and resume, parallel = serial."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import samara_nlp
from samara_nlp.core.case import CaseError
from samara_nlp.studies.sweep import (grid_frame, latin_hypercube, nearest_neighbour_order, parse_grid, parse_range,
                              serpentine_order, sweep)

from conftest import CASES, ROOT

PRINTED = CASES / "seed001" / "acer_palmatum_printed.yaml"
CONSISTENT = CASES / "seed001" / "acer_palmatum.yaml"


def direct(path, **values):
    """The point solved on its own, as `samara solve --set` does (cold start)."""
    case = samara_nlp.load_case(path, overrides={k: f"{v!r} {samara_nlp.load_case(path).spec.parameter(k).unit}"
                                                 for k, v in values.items()})
    return samara_nlp.solve(samara_nlp.build(case))


def assert_same(a, b, names, outputs=("sink_rate_m_s", "spin_rate_rad_s", "cone_angle_rad", "induced_velocity_m_s")):
    assert list(a["point"]) == list(b["point"])
    for n in names:
        np.testing.assert_array_equal(a[n].to_numpy(), b[n].to_numpy())
    np.testing.assert_array_equal(a["converged"].to_numpy(), b["converged"].to_numpy())
    ok = a["converged"].to_numpy()
    for o in outputs:
        np.testing.assert_allclose(a[o].to_numpy()[ok], b[o].to_numpy()[ok], rtol=1e-8, atol=1e-12)


# ---------------------------------------------------------------------------- grids
def test_parse_grid_units_lists_and_integers():
    spec = samara_nlp.load_case(PRINTED).spec
    name, v = parse_grid("mass=0.30 g:0.38 g:9", spec)
    assert name == "mass"
    np.testing.assert_allclose(v, np.linspace(0.30e-3, 0.38e-3, 9))
    name, v = parse_grid("span = 30 mm, 3.5 cm ,40mm", spec)
    np.testing.assert_allclose(v, [0.030, 0.035, 0.040])
    _, v = parse_grid('pitch_angle="-8 deg:-6 deg:3"', spec)
    np.testing.assert_allclose(np.degrees(v), [-8, -7, -6])
    assert parse_range("span=30 mm:45 mm", spec) == ("span", (pytest.approx(0.030), pytest.approx(0.045)))


@pytest.mark.parametrize("text, words", [
    ("mass=0.30 g:0.38 g", "NAME=START:STOP:N"),
    ("mass=0.30 g:0.38 g:x", "whole number"),
    ("mass=0.30 g:0.38 g:0", "whole number"),
    ("mass=0.30:0.38 g:9", "bare number"),
    ("mass=-1 g:0.38 g:9", "unphysical"),
    ("mass", "NAME=START:STOP:N"),
    ("masss=0.3 g:0.4 g:3", "a parameter of model"),
    ("formulation=printed", "is an option"),
    ("mass=0.3 g,,0.4 g", "between the commas"),
])
def test_parse_grid_errors_name_the_argument(text, words):
    spec = samara_nlp.load_case(PRINTED).spec
    with pytest.raises(CaseError) as e:
        parse_grid(text, spec, where="--grid")
    assert str(e.value).startswith("--grid: ") and words in str(e.value)
    with pytest.raises(CaseError) as e:           # the library names the argument, not a flag
        parse_grid(text, spec)
    assert str(e.value).startswith("grid: ") and words in str(e.value)


def test_serpentine_order_moves_one_step_at_a_time():
    shape = (3, 4, 5)
    order = serpentine_order(shape)
    assert sorted(order) == list(range(60))
    idx = np.array(np.unravel_index(order, shape)).T
    steps = np.abs(np.diff(idx, axis=0)).sum(axis=1)
    assert np.all(steps == 1)


def test_latin_hypercube_strata_and_seed():
    df = latin_hypercube({"a": (0.0, 1.0), "b": (10.0, 20.0)}, 8, seed=3)
    assert list(df.columns) == ["a", "b"] and len(df) == 8
    assert sorted(np.floor(df["a"] * 8).astype(int)) == list(range(8))
    assert sorted(np.floor((df["b"] - 10) / 10 * 8).astype(int)) == list(range(8))
    pd.testing.assert_frame_equal(df, latin_hypercube({"a": (0.0, 1.0), "b": (10.0, 20.0)}, 8, seed=3))


def test_nearest_neighbour_order_is_a_tour():
    u = np.random.default_rng(0).random((30, 2))
    order = nearest_neighbour_order(u, start=np.array([0.0, 0.0]))
    assert sorted(order) == list(range(30))
    assert order[0] == int(np.argmin((u ** 2).sum(axis=1)))


# ---------------------------------------------------------------------------- equal to direct solves
def test_mass_grid_equals_direct_solves():
    df = sweep(PRINTED, grid={"mass": "0.30 g:0.38 g:9"}, progress=False)
    assert list(df.columns[:3]) == ["point", "key", "mass_kg"]
    for col in ["converged", "iterations", "residual_norm", "method", "reason", "sink_rate_m_s", "spin_rate_hz"]:
        assert col in df.columns
    assert df["converged"].all() and (df["reason"] == "").all()
    for r in df.itertuples():
        sol = direct(PRINTED, mass=r.mass_kg)
        assert sol.converged
        for o, v in sol.outputs.items():
            assert getattr(r, o) == pytest.approx(v, rel=1e-8, abs=1e-12), o


def test_2d_grid_equals_direct_solves():
    grid = {"mass": "0.30 g:0.40 g:4", "root_chord": "6 mm:10 mm:3"}
    df = sweep(CONSISTENT, grid=grid, progress=False)
    assert len(df) == 12 and df["converged"].all()
    table, _ = grid_frame(grid, samara_nlp.load_case(CONSISTENT).spec)
    np.testing.assert_array_equal(df[["mass_kg", "root_chord_m"]].to_numpy(), table.to_numpy())
    for r in df.itertuples():
        sol = direct(CONSISTENT, mass=r.mass_kg, root_chord=r.root_chord_m)
        assert sol.converged
        assert r.sink_rate_m_s == pytest.approx(sol.outputs["sink_rate_m_s"], rel=1e-8)
        assert r.spin_rate_rad_s == pytest.approx(sol.outputs["spin_rate_rad_s"], rel=1e-8)


def test_samples_equal_direct_solves():
    samples = latin_hypercube({"mass": (0.30e-3, 0.37e-3), "span": (0.036, 0.040)}, 10, seed=1)
    df = sweep(PRINTED, samples=samples, progress=False)
    np.testing.assert_array_equal(df[["mass_kg", "span_m"]].to_numpy(), samples.to_numpy())
    assert df["converged"].all()
    for r in df.itertuples():
        sol = direct(PRINTED, mass=r.mass_kg, span=r.span_m)
        assert r.sink_rate_m_s == pytest.approx(sol.outputs["sink_rate_m_s"], rel=1e-8)


# ---------------------------------------------------------------------------- failures
def test_points_beyond_the_fold_fail_with_reasons():
    assert not direct(PRINTED, mass=0.42e-3).converged  # the point on its own does not converge either
    df = sweep(PRINTED, grid={"mass": "0.36 g:0.44 g:9"}, progress=False)
    ok = df[df["mass_kg"] <= 0.39e-3 + 1e-12]
    bad = df[df["mass_kg"] >= 0.40e-3 - 1e-12]
    assert ok["converged"].all() and len(bad) == 5 and not bad["converged"].any()
    for r in bad.itertuples():
        assert "not reached on the case's branch" in r.reason
        assert np.isnan(r.sink_rate_m_s) and r.branch == ""
    # the point next to the branch's end names how far off it is; those further out, that none reached them
    assert "worst:" in bad.iloc[0].reason
    assert any(name in bad.iloc[0].reason for name in ("weight_support", "inplane_force", "momentum_thrust", "torque"))
    assert all("no neighbour of this point was reached" in r for r in bad["reason"].iloc[1:])
    # the first point beyond the fold says where the branch stopped: the fold continuation locates at 0.395035 g
    first = bad.iloc[0]
    assert "from point 4" in first.reason or "from point 3" in first.reason
    stop = float(first.reason.split("(at mass = ")[1].split(",")[0])
    assert stop == pytest.approx(0.395035e-3, rel=2e-3)
    assert (ok["branch"] == "A").all()
    # every converged row is a root at its own parameters
    system = samara_nlp.build(samara_nlp.load_case(PRINTED))
    for r in ok.itertuples():
        assert r.residual_norm <= 1e-10


# ---------------------------------------------------------------------------- CLI
def test_cli_writes_parquet_and_exits_3_on_failures(cli, tmp_path):
    out = tmp_path / "m.parquet"
    res = cli("sweep", PRINTED, "--grid", "mass=0.37 g:0.42 g:6", "--out", out, "--no-progress")
    assert res.returncode == 3, res.stderr
    assert "points: 6  converged: 3  failed: 3" in res.stdout
    df = pd.read_parquet(out)
    assert list(df["converged"]) == [True, True, True, False, False, False]
    assert {"mass_kg", "converged", "sink_rate_m_s", "spin_rate_hz", "cone_angle_deg", "reason"} <= set(df.columns)
    assert not (tmp_path / "m.parquet.parts").exists()  # the journal is gone once the file is written
    res = cli("sweep", PRINTED, "--grid", "mass=0.30 g:0.34 g:3", "--out", out, "--json", "--no-progress")
    assert res.returncode == 0
    assert json.loads(res.stdout)["converged"] == 3


def test_cli_set_and_quiet_in_a_pipe(cli, tmp_path):
    """--set applies under the grid; no progress bar where stderr is not a terminal
    (tests/test_progress.py shows it on one)."""
    out = tmp_path / "s.parquet"
    res = cli("sweep", PRINTED, "--set", "mass=0.33 g", "--grid", "span=36 mm:38 mm:3", "--out", out)
    assert res.returncode == 0, res.stderr
    assert res.stderr == "" and "\r" not in res.stdout
    df = pd.read_parquet(out)
    sol = direct(PRINTED, mass=0.33e-3, span=0.037)
    assert df["sink_rate_m_s"][1] == pytest.approx(sol.outputs["sink_rate_m_s"], rel=1e-8)


@pytest.mark.parametrize("args, words", [
    (["--grid", "mass=0.30 g:0.38 g"], "--grid: mass=0.30 g:0.38 g: NAME=START:STOP:N"),
    (["--grid", "mass=0.30 g:0.38:9"], "--grid: mass STOP:"),
    (["--grid", "masss=1 g:2 g:3"], "--grid: masss=1 g:2 g:3: a parameter"),
    (["--grid", "mass=0.3 g:0.4 g:3", "--grid", "mass=0.3 g:0.4 g:3"], "given twice"),
    (["--lhs", "mass=0.3 g:0.4 g"], "--samples"),
    (["--lhs", "mass=0.4 g:0.3 g", "--samples", "4"], "LOW < HIGH"),
    (["--grid", "mass=0.3 g:0.4 g:3", "--workers", "0"], "--workers: 0: a whole number 1 <= N"),
    (["--grid", "mass=0.3 g:0.4 g:3", "--set", "mass=3"], "--set: mass"),
    ([], "--grid"),
])
def test_cli_bad_input_exits_2_with_one_line(cli, tmp_path, args, words):
    res = cli("sweep", PRINTED, *args, "--out", tmp_path / "x.parquet", "--no-progress")
    assert res.returncode == 2, (res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("samara: error: ") and words in lines[0], lines
    assert not (tmp_path / "x.parquet").exists()


# ---------------------------------------------------------------------------- interrupt and resume
def _samara():
    exe = Path(sys.executable).with_name("samara")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "samara_nlp"]


def test_sigkill_midway_then_resume_loses_and_duplicates_nothing(tmp_path, cli):
    grid = ["--grid", "mass=0.30 g:0.36 g:30", "--grid", "span=36 mm:40 mm:30"]
    out = tmp_path / "r.parquet"
    journal = tmp_path / "r.parquet.parts" / "rows.jsonl"
    proc = subprocess.Popen(_samara() + ["sweep", str(PRINTED), *grid, "--out", str(out)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    written = 0
    while time.time() - t0 < 120:
        if journal.exists():
            written = journal.read_text().count("\n")
            if written >= 150:
                break
        if proc.poll() is not None:
            break
        time.sleep(0.005)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    kept = journal.read_text().count("\n")
    print(f"\nkilled (SIGKILL) after {written} rows seen in the journal; {kept} rows kept; "
          f"exit {proc.returncode}; final file written: {out.exists()}")
    assert proc.returncode == -signal.SIGKILL and not out.exists()
    assert 150 <= kept < 900
    res = cli("sweep", PRINTED, *grid, "--out", out, "--resume", "--no-progress")
    print(res.stdout)
    assert res.returncode == 0, res.stderr
    assert f"({900 - kept} computed, {kept} from the journal" in res.stdout
    got = pd.read_parquet(out)
    assert len(got) == 900 and got["key"].is_unique and list(got["point"]) == list(range(900))
    ref = sweep(PRINTED, grid={"mass": "0.30 g:0.36 g:30", "span": "36 mm:40 mm:30"}, progress=False)
    assert_same(got, ref, ["mass_kg", "span_m"])
    assert list(got["key"]) == list(ref["key"])


def test_resume_rejects_another_case(tmp_path):
    out = tmp_path / "x.parquet"
    parts = tmp_path / "x.parquet.parts"
    parts.mkdir()
    (parts / "meta.json").write_text(json.dumps({"case_hash": "0000", "names": ["mass"]}))
    with pytest.raises(CaseError, match="another case, grid or tolerance"):
        sweep(PRINTED, grid={"mass": "0.30 g:0.31 g:2"}, out=out, resume=True, progress=False)


def test_resume_of_a_finished_file_computes_nothing(tmp_path):
    out = tmp_path / "f.parquet"
    a = sweep(PRINTED, grid={"mass": "0.30 g:0.34 g:5"}, out=out, progress=False)
    b = sweep(PRINTED, grid={"mass": "0.30 g:0.34 g:5"}, out=out, resume=True, progress=False)
    assert b.attrs["summary"]["computed"] == 0 and b.attrs["summary"]["reused"] == 5
    assert_same(a, b, ["mass_kg"])
    # another grid: its points have other keys (index, values), so all are computed
    c = sweep(PRINTED, grid={"mass": "0.30 g:0.34 g:5", "span": "36.8 mm,38 mm"}, out=out, resume=True,
              progress=False)
    assert c.attrs["summary"]["computed"] == 10 and c["converged"].all()


# ---------------------------------------------------------------------------- parallel
GRID2 = {"mass": "0.30 g:0.38 g:9", "span": "34 mm:40 mm:7"}  # crosses the fold at small span and high mass


@pytest.fixture(scope="module")
def serial2():
    return sweep(PRINTED, grid=GRID2, progress=False)


def test_local_processes_equal_serial(serial2):
    par = sweep(PRINTED, grid=GRID2, workers=2, progress=False, start_workers="always")
    assert par.attrs["summary"]["workers"] == 2
    assert 0 < (~serial2["converged"]).sum() < len(serial2)
    assert_same(par, serial2, ["mass_kg", "span_m"])


def test_dask_local_cluster_equals_serial(serial2, tmp_path):
    par = sweep(PRINTED, grid=GRID2, dask="local:2", out=tmp_path / "d.parquet", progress=False)
    assert par.attrs["summary"]["workers"] == 2
    assert_same(par, serial2, ["mass_kg", "span_m"])
    assert_same(pd.read_parquet(tmp_path / "d.parquet"), serial2, ["mass_kg", "span_m"])


def test_dask_scheduler_address(serial2):
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        par = sweep(PRINTED, grid=GRID2, dask=cluster.scheduler_address, progress=False)
    assert_same(par, serial2, ["mass_kg", "span_m"])


@pytest.mark.slow
def test_killed_worker_process_is_replaced(tmp_path):
    """SIGKILL one local worker mid-sweep: its tasks are run again, nothing lost or doubled."""
    import threading

    out = tmp_path / "w.parquet"
    journal = tmp_path / "w.parquet.parts" / "rows.jsonl"
    grid = {"mass": "0.30 g:0.36 g:30", "span": "36 mm:40 mm:30"}
    killed = []

    def killer():
        t0 = time.time()
        while time.time() - t0 < 120 and not killed:
            if journal.exists() and journal.read_text().count("\n") >= 100:
                kids = subprocess.run(["pgrep", "-P", str(os.getpid())], capture_output=True, text=True).stdout.split()
                for pid in kids:
                    cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
                    if b"multiprocessing" in cmd and b"resource_tracker" not in cmd:
                        os.kill(int(pid), signal.SIGKILL)
                        killed.append(pid)
                        break
            time.sleep(0.01)

    th = threading.Thread(target=killer)
    th.start()
    df = sweep(PRINTED, grid=grid, workers=2, out=out, progress=False, batch=2, start_workers="always")
    th.join()
    assert killed
    assert len(df) == 900 and df["key"].is_unique and df["converged"].all()


@pytest.mark.slow
def test_decelerator_sweep_converges_and_is_consistent():
    """The 162-unknown model: every point converges and equals its own cold solve."""
    path = CASES / "decelerator" / "test6.yaml"
    name = "tip_mass.cg_chord_fraction"
    df = sweep(path, grid={name: "34 percent:37 percent:4"}, progress=False)
    assert df["converged"].all() and (df["residual_norm"] <= 1e-9).all()
    for r in df.iloc[[0, 3]].itertuples():
        sol = direct(path, **{name: getattr(r, "_3")})
        assert sol.converged
        for o in ("spin_rate_hz", "sink_rate_m_s", "cone_angle_deg"):
            assert getattr(r, o) == pytest.approx(sol.outputs[o], rel=1e-6), o


def test_ctrl_c_keeps_the_journal_and_says_how_to_resume(tmp_path):
    out = tmp_path / "c.parquet"
    journal = tmp_path / "c.parquet.parts" / "rows.jsonl"
    proc = subprocess.Popen(_samara() + ["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.36 g:30",
                                         "--grid", "span=36 mm:40 mm:30", "--out", str(out), "--no-progress"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while time.time() - t0 < 120 and proc.poll() is None:
        if journal.exists() and journal.read_text().count("\n") >= 50:
            break
        time.sleep(0.005)
    assert proc.poll() is None
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "--resume" in err and "points kept" in err
    assert not out.exists() and journal.read_text().count("\n") >= 50


def test_with_x_gives_each_converged_state():
    df = sweep(PRINTED, grid={"mass": "0.38 g:0.42 g:3"}, progress=False, with_x=True)
    system = samara_nlp.build(samara_nlp.load_case(PRINTED))
    for r in df.itertuples():
        if r.converged:
            p = system.with_parameters({"mass": r.mass_kg}).p0
            assert np.max(np.abs(system.eval_residual(r.x, p) / system.scales(p)[1])) <= 1e-10
        else:
            assert r.x is None
    assert df["converged"].tolist() == [True, False, False]


# ---------------------------------------------------------------------------- branch identity (issue: branch-true studies)
def test_printed_seed_span_sweep_stays_on_the_case_branch():
    """The printed seed over span 30-45 mm: every converged row is on the case's branch (autorotating,
    cone 5-35 deg), none is the near-non-spinning root a cold or jumping solve lands on below the fold at
    34.709 mm; the points beyond the fold are not converged and say so; every row has branch and stable."""
    df = sweep(PRINTED, grid={"span": "30 mm:45 mm:10"}, progress=False)
    assert {"branch", "stable", "parent", "n_unstable", "stability_value"} <= set(df.columns)
    on = df[df["converged"]]
    assert (on["branch"] == "A").all() and on["stable"].notna().all()
    assert (on["cone_angle_deg"].between(5, 35)).all() and (on["spin_rate_rad_s"] > 10).all()
    assert (on["span_m"] >= 0.0347).all() and (df.loc[~df["converged"], "span_m"] < 0.0347).all()
    assert not df["converged"].all()
    at35 = on[np.isclose(on["span_m"], 0.035)].iloc[0]
    sol = direct(PRINTED, span=0.035)         # the case's own solve there is on the same branch
    assert at35["spin_rate_rad_s"] == pytest.approx(sol.outputs["spin_rate_rad_s"], rel=1e-8)
    assert bool(at35["stable"]) == bool(sol.stable)


def test_rows_are_identical_with_one_and_two_workers():
    grid = {"mass": "0.30 g:0.40 g:9", "span": "30 mm:45 mm:10"}
    a = sweep(PRINTED, grid=grid, progress=False)
    b = sweep(PRINTED, grid=grid, workers=2, progress=False, start_workers="always")
    assert b.attrs["summary"]["workers"] == 2
    pd.testing.assert_frame_equal(a, b)
    assert set(a.loc[a["converged"], "branch"]) == {"A"}
    assert (a.loc[a["converged"], "cone_angle_deg"] > 1).all()   # no near-non-spinning root on the branch


def test_a_structural_parameter_the_case_leaves_to_its_default_is_swept_per_structure():
    """A grid over a structural parameter (the controls model's quadrature panels, which the case leaves to
    its default): each structure anchored at its own solve of the case, labelled A@panels=N, every row with
    its stability (a KeyError before)."""
    case = CASES / "samara_controls" / "A41.yaml"
    df = sweep(case, grid={"panels": [4, 6], "mass": "5 g:6 g:3"}, progress=False)   # a body: I11 <= m R^2
    assert df["converged"].all()
    assert set(df["branch"]) == {"A@panels=4", "A@panels=6"}
    assert df["stable"].notna().all()
    for r in df.itertuples():      # each point equals the direct solve of its structure
        sol = direct(case, panels=int(r.panels), mass=r.mass_kg)
        assert r.sink_rate_m_s == pytest.approx(sol.outputs["sink_rate_m_s"], rel=1e-8)


def test_a_pool_broken_by_a_killed_worker_is_replaced_when_a_task_is_handed_to_it():
    """The slow kill test failed once (loaded machine): a worker died between two rounds' tasks and
    the next submit met the broken pool (BrokenProcessPool raised by submit, not by a future).
    Processes.submit replaces the pool then, and the task runs; the future says which pool ran it."""
    from concurrent.futures import wait

    from samara_nlp.studies.sweep.executors import Processes

    ex = Processes(1)
    try:
        pid = ex.submit(_pid, 0).result(timeout=120)
        os.kill(pid, signal.SIGKILL)
        f = ex.submit(_pid, 0)                  # may be accepted by the dying pool, then fail ...
        wait([f], timeout=120)
        if f.exception() is not None:           # ... and the next submit meets the broken pool
            f = ex.submit(_pid, 0)
        assert f.result(timeout=120) != pid
        assert ex.generation == 1 and f.generation == 1
    finally:
        ex.close(cancel=True)


def _pid(_):
    return os.getpid()


def test_resume_at_another_tolerance_does_not_keep_rows_met_at_the_old_one(tmp_path):
    out = tmp_path / "t.parquet"
    sweep(PRINTED, grid={"mass": "0.30 g:0.34 g:5"}, out=out, tol=1e-4, progress=False)
    # the rows met to 1e-4 were reused and reported as met to 1e-13 (an independent audit)
    try:
        b = sweep(PRINTED, grid={"mass": "0.30 g:0.34 g:5"}, out=out, tol=1e-12, resume=True, progress=False)
    except CaseError as exc:
        assert "another case, grid or tolerance" in str(exc)
    else:
        assert (b.loc[b["converged"], "residual_norm"] <= 1e-12).all()


def test_the_table_says_what_stability_value_is(tmp_path):
    from samara_nlp.interface.cli import main

    out = tmp_path / "c.csv"
    # it had no unit and the same name meant N m s for the seed and 1/s for the controls model
    assert main(["sweep", str(CASES / "samara_controls" / "A41.yaml"), "--grid", "mass=5 g:5.5 g:2", "--out",
                 str(out), "--no-progress"]) == 0
    meta = json.loads(Path(str(out) + ".json").read_text())
    assert meta["units"]["stability_value"] == "1/s"
    assert any(n.startswith("stability_value: the rightmost eigenvalue") for n in meta["notes"])


def test_solve_says_whether_its_root_is_the_cases_branch(cli):
    """solve --set: the root followed from the case's own equilibrium (branch A), or not. Decelerator test 8 at
    a tip c.g. of 30 % is beyond the fold of the case's branch (30.98 %): the chain's global homotopy finds a
    57.8 Hz root, which solve now says is not on the case's branch; at 36 % it is."""
    import json

    from conftest import CASES

    t8 = CASES / "decelerator" / "test8.yaml"
    far = cli("solve", t8, "--set", "tip_mass.cg_chord_fraction=30 percent", "--json", "--no-progress")
    assert far.returncode == 0, far.stderr
    b = json.loads(far.stdout)["branch"]
    assert b["label"] == "other" and "not on the case's branch" in b["message"]
    near = cli("solve", t8, "--set", "tip_mass.cg_chord_fraction=36 percent", "--no-progress")
    assert near.returncode == 0 and "branch: the case's branch" in near.stdout
    own = cli("solve", CASES / "seed001" / "acer_palmatum.yaml", "--json")
    assert json.loads(own.stdout)["branch"]["label"] == "A"


def test_a_start_aimed_at_one_spin_band_that_lands_in_another_says_so(cli):
    """spin_start: steep on Model A tail 3 converges on the flat mode (alpha 80 deg, outside 25-60 deg): solve
    says so in a note (it said nothing); flat lands inside its band, no note."""
    import json

    from conftest import CASES

    tail3 = CASES / "spinning_airplane" / "model_a_tail3.yaml"
    steep = json.loads(cli("solve", tail3, "--set", "spin_start=steep", "--json").stdout)
    assert steep["converged"] and steep["outputs"]["alpha_deg"] > 60
    assert any("no steep spin mode was reached" in n for n in steep["notes"])
    flat = json.loads(cli("solve", tail3, "--set", "spin_start=flat", "--json").stdout)
    assert "notes" not in flat and flat["branch"]["label"] == "A"


def test_the_samples_neighbour_graph_is_the_pairwise_one_and_large_ones_are_cheap():
    """The samples' nearest neighbours from a k-d tree equal the all-pairs search they replace (which took
    18 s at 15 000 samples); a round scanning only the points next to a reached one makes the same attempts."""
    import numpy as np

    from samara_nlp.studies.sweep.rounds import neighbour_graph, next_round

    rng = np.random.default_rng(5)
    vals = np.column_stack([rng.uniform(0.1, 0.5, 400), rng.uniform(30, 45, 400), np.repeat([1.0, 2.0], 200)])
    span = np.array([0.4, 15.0])
    got = neighbour_graph(vals, None, [0, 1], [2], span)
    want = [set() for _ in range(400)]           # the pairwise search, as it was
    for g in (1.0, 2.0):
        ii = np.flatnonzero(vals[:, 2] == g)
        u = vals[np.ix_(ii, [0, 1])] / span
        for a, i in enumerate(ii):
            d = np.sum((u - u[a]) ** 2, axis=1)
            d[a] = np.inf
            for b in np.lexsort((ii, d))[:6]:
                want[i].add(int(ii[b]))
                want[int(ii[b])].add(int(i))
    assert got == [sorted(s) for s in want]
    reached = {0: None, 7: None}
    unreached = set(range(400)) - set(reached)
    adjacent = (set(got[0]) | set(got[7])) & unreached

    def dist(i, j):
        return float(np.sum(((vals[i, :2] - vals[j, :2]) / span) ** 2))
    assert next_round(unreached, reached, got, {}, dist) == next_round(unreached, reached, got, {}, dist,
                                                                        among=adjacent)


def test_the_sample_order_stops_for_a_ctrl_c():
    """The O(n^2) nearest-neighbour tour of 100 000 samples took minutes with a Ctrl-C waiting."""
    import numpy as np

    from samara_nlp.numerics import interrupt
    from samara_nlp.studies.sweep.grid import nearest_neighbour_order

    interrupt._STATE["flag"] = True
    try:
        with pytest.raises(KeyboardInterrupt):
            nearest_neighbour_order(np.random.default_rng(0).uniform(size=(5000, 2)))
    finally:
        interrupt._STATE["flag"] = False
