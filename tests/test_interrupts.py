"""Ctrl-C keeps what was done, in every phase of every long command: a real SIGINT is raised
in this process at a chosen phase (through the progress callbacks and the writers), the
command exits 130, and the file holds what was computed."""
import json
import signal

import pandas as pd
import pytest

from samara_nlp.interface import progress as P

from conftest import CASES, run_cli

PRINTED = CASES / "seed001" / "acer_palmatum_printed.yaml"
CONSISTENT = CASES / "seed001" / "acer_palmatum.yaml"


@pytest.fixture
def ctrl_c_at(monkeypatch):
    """ctrl_c_at(stage, when) sends SIGINT to this process the first time the command
    reports ``stage`` and ``when(done, total, note)`` holds."""
    def arm(stage, when=lambda d, t, n: True):
        sent = []
        real = P.Bar.__call__

        def hook(self, st, done=None, total=None, note=""):
            if not sent and st == stage and when(done, total, note):
                sent.append((done, total, note))
                signal.raise_signal(signal.SIGINT)
            return real(self, st, done, total, note)

        monkeypatch.setattr(P.Bar, "__call__", hook)
        return sent
    return arm


def test_continue_interrupted_in_the_start_solve(ctrl_c_at, tmp_path):
    out = tmp_path / "b.csv"
    sent = ctrl_c_at("continue", lambda d, t, n: "start solve" in n)
    res = run_cli("continue", CONSISTENT, "--param", "mass", "--to", "0.40 g", "--out", out)
    assert sent and res.returncode == 130, res.stderr
    assert "while solving the start point" in res.stderr and str(out) in res.stderr
    df = pd.read_csv(out)
    assert len(df) == 0 and {"mass_kg", "sink_rate_m_s", "label"} <= set(df.columns)


def test_continue_interrupted_in_the_trace_keeps_the_points(ctrl_c_at, tmp_path):
    out = tmp_path / "b.parquet"
    sent = ctrl_c_at("continue", lambda d, t, n: "step 5/" in n)
    res = run_cli("continue", PRINTED, "--param", "mass", "--to", "0.45 g", "--out", out, "--json")
    assert sent and res.returncode == 130, res.stderr
    df = pd.read_parquet(out)
    assert 5 <= len(df) < 40 and df["label"].iloc[0] == "start"
    doc = json.loads(res.stdout)
    assert doc["branches"][0]["stop_reason"] == "interrupted" and len(doc["branches"][0]["points"]) == len(df)
    assert f"the {len(df)} points traced are in {out}" in res.stderr


def test_continue_interrupted_while_writing_keeps_a_whole_file(monkeypatch, tmp_path):
    from samara_nlp.interface import tables

    out = tmp_path / "b.csv"
    real = tables.write_columns

    def interrupted_write(cols, path, *args, **meta):
        signal.raise_signal(signal.SIGINT)          # arrives as the file is written: deferred
        return real(cols, path, *args, **meta)

    monkeypatch.setattr(tables, "write_columns", interrupted_write)
    import samara_nlp.interface.commands.continuation as cont
    monkeypatch.setattr(cont, "write_columns", interrupted_write)
    res = run_cli("continue", PRINTED, "--param", "mass", "--to", "0.38 g", "--out", out)
    assert res.returncode == 130, res.stderr
    df = pd.read_csv(out)
    assert df["mass_kg"].iloc[-1] == pytest.approx(0.38e-3) and not list(tmp_path.glob("*.tmp"))


def test_validate_interrupted_keeps_the_cases_solved(ctrl_c_at, tmp_path):
    out = tmp_path / "v.json"
    sent = ctrl_c_at("validate", lambda d, t, n: d == 1)
    res = run_cli("validate", PRINTED, CONSISTENT, "--out", out)
    assert sent and res.returncode == 130, res.stderr
    doc = json.loads(out.read_text())
    assert doc["complete"] is False and [r["case"] for r in doc["runs"]] == ["acer_palmatum_printed"]
    assert "--resume" in res.stderr and "acer_palmatum_printed" in res.stdout      # and printed
    res = run_cli("validate", PRINTED, CONSISTENT, "--out", out, "--resume")
    assert res.returncode == 0
    doc = json.loads(out.read_text())
    assert doc["complete"] is True and len(doc["runs"]) == 2


def test_validate_interrupted_without_out_prints_what_it_did(ctrl_c_at):
    sent = ctrl_c_at("validate", lambda d, t, n: d == 1)
    res = run_cli("validate", PRINTED, CONSISTENT)
    assert sent and res.returncode == 130
    assert "acer_palmatum_printed" in res.stdout and "printed above" in res.stderr


def test_sweep_interrupted_keeps_the_journal(ctrl_c_at, tmp_path):
    out = tmp_path / "s.parquet"
    sent = ctrl_c_at("sweep", lambda d, t, n: d == 3)
    res = run_cli("sweep", PRINTED, "--grid", "mass=0.30 g:0.36 g:12", "--out", out)
    assert sent and res.returncode == 130, res.stderr
    journal = tmp_path / "s.parquet.parts" / "rows.jsonl"
    assert 3 <= journal.read_text().count("\n") < 12 and "--resume" in res.stderr
    res = run_cli("sweep", PRINTED, "--grid", "mass=0.30 g:0.36 g:12", "--out", out, "--resume")
    assert res.returncode == 0 and len(pd.read_parquet(out)) == 12


def test_uncertainty_interrupted_keeps_the_samples(ctrl_c_at, tmp_path):
    out = tmp_path / "u.csv"
    sent = ctrl_c_at("uncertainty samples", lambda d, t, n: d == 4)
    res = run_cli("uncertainty", CONSISTENT, "--range", "mass=0.34:0.36 g", "--samples", "20",
                  "--samples-table", out, "--json")
    assert sent and res.returncode == 130, res.stderr
    df = pd.read_csv(out)
    assert len(df) == 20 and 4 <= df["converged"].sum() < 20
    assert (df.loc[~df["converged"], "reason"] == "not solved: interrupted").all()
    doc = json.loads(res.stdout)
    assert doc["interrupted"] is True and doc["samples"]["converged"] == int(df["converged"].sum())


def test_optimize_interrupted_between_starts_keeps_the_best_run(ctrl_c_at):
    sent = ctrl_c_at("optimize", lambda d, t, n: d == 1)
    res = run_cli("optimize", CONSISTENT, "--design", "span=34 mm:40 mm", "--minimize", "sink_rate_m_s",
                  "--multistart", "3", "--json")
    assert sent and res.returncode == 130, res.stderr
    doc = json.loads(res.stdout)
    assert doc["interrupted"] is True and len(doc["starts"]) == 1 and "interrupted after 1 of 4" in doc["message"]


def test_a_time_budget_stops_the_chain_and_says_so(monkeypatch):
    """`numerics: time_budget` stops the chain at its next check. The budget's clock is made to advance
    one second per reading, so the test does not depend on how fast this machine solves the case."""
    import itertools
    import types

    import samara_nlp
    from samara_nlp.numerics import interrupt

    case = samara_nlp.load_case(CONSISTENT)
    system = samara_nlp.build(case)
    clock = itertools.count(0.0, 1.0)
    with monkeypatch.context() as m:
        m.setattr(interrupt, "time", types.SimpleNamespace(monotonic=lambda: next(clock)))
        sol = samara_nlp.solve(system, time_budget=0.05)
    assert not sol.converged and "time budget of 0.05 s" in sol.message
    assert samara_nlp.solve(system).converged          # the budget is the call's, not the system's


def test_ctrl_c_during_a_sweep_keeps_the_done_points_and_resume_completes_them(tmp_path, monkeypatch, capsys):
    """A Ctrl-C while a point is being solved: that point gets no row (it is not a failure), the rows so far
    are journalled and written to OUT.partial.parquet, exit 130; --resume then gives the uninterrupted rows."""
    import pandas as pd

    import samara_nlp.studies.sweep as sw
    from samara_nlp.interface.cli import main
    from samara_nlp.numerics import interrupt

    real, calls = sw.follow, []

    def stop_at_the_eighth(system, *a, **kw):
        calls.append(1)
        if len(calls) == 8:
            interrupt.request()            # what the first Ctrl-C does, while this point is solved
            interrupt.check()
        return real(system, *a, **kw)

    out = tmp_path / "s.parquet"
    argv = ["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.36 g:15", "--out", str(out), "--no-progress"]
    monkeypatch.setattr(sw, "follow", stop_at_the_eighth)
    assert main(argv) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "--resume" in err and not out.exists()
    partial = pd.read_parquet(f"{out}.partial.parquet")
    assert 0 < len(partial) < 15 and partial["converged"].all()     # the point being solved is not a failure
    monkeypatch.setattr(sw, "follow", real)
    assert main(argv + ["--resume"]) == 0
    ref = sw.sweep(PRINTED, grid={"mass": "0.30 g:0.36 g:15"}, progress=False)
    pd.testing.assert_frame_equal(pd.read_parquet(out).drop(columns=[]), ref, check_dtype=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.parquet"]     # the partial rows were left beside it


def test_sigterm_is_a_ctrl_c_the_traced_points_kept(monkeypatch, tmp_path):
    # a SIGTERM (kill, a batch system's stop) killed the run: exit -15, the branch lost, b.csv.lock left
    sent = []
    real = P.Bar.__call__

    def hook(self, st, done=None, total=None, note=""):
        if not sent and st == "continue" and "step 5/" in note:
            sent.append(note)
            signal.raise_signal(signal.SIGTERM)
        return real(self, st, done, total, note)

    monkeypatch.setattr(P.Bar, "__call__", hook)
    out = tmp_path / "b.csv"
    res = run_cli("continue", PRINTED, "--param", "mass", "--to", "0.45 g", "--out", out)
    assert sent and res.returncode == 130, res.stderr
    df = pd.read_csv(out)
    assert 5 <= len(df) < 40 and f"the {len(df)} points traced are in {out}" in res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.csv", "b.csv.json"]
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL      # restored after the command


def test_a_log_line_written_inside_a_casadi_line_does_not_loop(tmp_path):
    # optimize --multistart 2000 with Ctrl-C at 2.2-2.8 s hung (killed after 60 s): the log handler writes to
    # the CasADi filter itself, and the filter logged its pending line before taking it off, so the
    # handler's write re-read the same line, without end
    import subprocess
    import sys

    code = """
from samara_nlp.interface.logs import CasadiToLog, configured
import io
out = io.StringIO()
err = CasadiToLog(out)
with configured(stream=err):
    err.write('CasADi - 2025-12-24 08:00:00 WARNING("KeyboardInterruptException") [x.cpp:1]\\n')
    err.write('CasADi - 2025-12-24 08:00:00 WARNING("a warning") [x.cpp:1]\\n')
    err.flush()
print(out.getvalue(), end="")
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                         cwd=tmp_path, env={**__import__("os").environ, "PYTHONPATH": str(CASES.parent)})
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.splitlines() == ["samara: warning: casadi: a warning"], res.stdout   # Ctrl-C's own: debug


def test_uncertainty_interrupted_before_two_samples_says_so_once(ctrl_c_at, tmp_path):
    # it said "interrupted: the statistics below are of the 0 samples" and then "only 0 of 20 samples converged"
    sent = ctrl_c_at("uncertainty samples", lambda d, t, n: d == 1)
    res = run_cli("uncertainty", CONSISTENT, "--range", "mass=0.34:0.36 g", "--samples", "20",
                  "--samples-table", tmp_path / "u.csv")
    assert sent and res.returncode == 130, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "no sampled statistics" in lines[0] and "u.csv" in lines[0], res.stderr


def test_simulate_interrupted_while_writing_says_so_and_keeps_the_file(monkeypatch, tmp_path):
    """A Ctrl-C that arrived while the finished run was written was dropped: exit 0, "completed"."""
    import samara_nlp.interface.commands.simulate as sim

    out = tmp_path / "s.csv"
    real = sim.write_atomic

    def interrupted_write(df, path, case=None, **kw):
        signal.raise_signal(signal.SIGINT)          # arrives as the file is written: deferred
        return real(df, path, case=case, **kw)

    monkeypatch.setattr(sim, "write_atomic", interrupted_write)
    res = run_cli("simulate", CASES / "samara_drop" / "acer_palmatum.yaml", "--t-end", "0.5 s", "--n-out", "50",
                  "--out", out)
    assert res.returncode == 130, res.stderr
    assert "interrupted after the run was complete" in res.stderr and str(out) in res.stderr
    assert len(pd.read_csv(out, comment="#")) == 51


def test_a_ctrl_c_after_the_results_were_complete_still_exits_130(monkeypatch, capsys):
    """A Ctrl-C that came after the last check (the work done, its output written) said so and exited 0;
    every Ctrl-C is 130 (docs/limits.md), with the results said to be whole."""
    from conftest import CASES, ctrl_c_at_call
    import samara_nlp.interface.commands.solve as solve_command
    from samara_nlp.interface.cli import main

    ctrl_c_at_call(monkeypatch, solve_command, "stability_text", 1)   # while solve prints its last lines
    code = main(["solve", str(CASES / "seed001" / "acer_palmatum.yaml")])
    err = capsys.readouterr().err
    assert code == 130 and "interrupted after the results were complete" in err
