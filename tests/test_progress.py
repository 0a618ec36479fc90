"""Progress: every long command tells its bar what runs and how far; the bar draws on a terminal
only (never in a pipe or a log); the library itself prints nothing."""
import io
import os
import pty
import select
import subprocess
import sys
from pathlib import Path

import pytest

from samara_nlp.interface import progress as P

from conftest import CASES, ROOT, run_cli

PRINTED = CASES / "seed001" / "acer_palmatum_printed.yaml"
CONSISTENT = CASES / "seed001" / "acer_palmatum.yaml"
TRAJ = CASES / "seed002" / "rabault_double_wing_seed_drop_example_trajectory.csv"


class FakeTTY(io.StringIO):
    def isatty(self):
        return True


def test_bar_draws_on_a_terminal_and_not_elsewhere():
    tty, pipe = FakeTTY(), io.StringIO()
    for stream in (tty, pipe):
        bar = P.Bar(stream=stream)
        for k in range(5):
            bar("sweep", k + 1, 5, "2 failed")
        bar("solve", None, None, "newton")
        bar.close()
    assert "sweep" in tty.getvalue() and "5/5" in tty.getvalue() and "newton" in tty.getvalue()
    assert pipe.getvalue() == ""
    assert P.Bar(stream=tty, enabled=False).enabled is False


@pytest.fixture
def stages(monkeypatch):
    """Record what the commands tell their bar (the bar itself stays quiet off a terminal)."""
    seen = []
    real = P.Bar.__call__

    def record(self, stage, done=None, total=None, note=""):
        seen.append((stage, done, total, note))
        return real(self, stage, done, total, note)

    monkeypatch.setattr(P.Bar, "__call__", record)
    return seen


@pytest.mark.parametrize("args, stage", [
    (["solve", CONSISTENT], "solve"),
    (["validate", PRINTED, CONSISTENT], "validate"),
    (["continue", PRINTED, "--param", "mass", "--to", "0.38 g"], "continue"),
    (["spin", PRINTED, "--range", "20:40 rad/s"], "spin"),
    (["roots", PRINTED], "roots"),
    (["sweep", PRINTED, "--grid", "mass=0.30 g:0.34 g:3", "--out", "{tmp}/s.parquet"], "sweep"),
    (["uncertainty", CONSISTENT, "--range", "mass=0.34:0.36 g", "--samples", "4"], "uncertainty samples"),
    (["optimize", CONSISTENT, "--design", "span=34 mm:40 mm", "--minimize", "sink_rate_m_s", "--multistart", "2"],
     "optimize"),
    (["kinematics", "{tmp}/drops", "--mass", "2 g"], "kinematics"),
    (["simulate", CASES / "samara_drop" / "acer_palmatum.yaml", "--t-end", "0.05 s", "--n-out", "10",
      "--out", "{tmp}/sim.parquet"], "simulate"),
])
def test_every_long_command_reports_progress(stages, tmp_path, args, stage):
    (tmp_path / "drops").mkdir()
    for k in range(3):
        (tmp_path / "drops" / f"d{k}.csv").write_text(TRAJ.read_text())
    res = run_cli(*[str(a).format(tmp=tmp_path) for a in args])
    assert res.returncode in (0, 3), res.stderr
    mine = [s for s in stages if s[0] == stage]
    assert mine, f"{args[0]} told its bar nothing about {stage!r}: {stages[:5]}"
    if stage not in ("solve", "roots"):
        assert any(s[2] for s in mine), "a total, for an ETA"
        assert max(s[1] or 0 for s in mine) == max(s[2] or 0 for s in mine), "it reaches its total"
    assert "\r" not in res.stderr and "\r" not in res.stdout


def test_library_calls_print_nothing(capsys):
    import samara_nlp
    from samara_nlp.continuation.systems import continue_parameter

    case = samara_nlp.load_case(PRINTED)
    samara_nlp.sweep(case, grid={"mass": "0.30 g:0.32 g:2"})
    continue_parameter(samara_nlp.build(case), "mass", "0.36 g")
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""


def _samara():
    exe = Path(sys.executable).with_name("samara")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "samara_nlp"]


def test_bar_on_a_terminal_and_quiet_in_a_pipe(tmp_path):
    """The same sweep with stderr on a pseudo-terminal and on a pipe."""
    args = _samara() + ["sweep", str(PRINTED), "--grid", "mass=0.30 g:0.34 g:2"]
    master, slave = pty.openpty()
    proc = subprocess.Popen(args + ["--out", str(tmp_path / "a.parquet")], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=slave, env=dict(os.environ, COLUMNS="100"))
    os.close(slave)
    seen = b""
    while True:
        r, _, _ = select.select([master], [], [], 60)
        if not r:
            break
        try:
            chunk = os.read(master, 4096)
        except OSError:
            break
        if not chunk:
            break
        seen += chunk
    proc.wait(timeout=120)
    os.close(master)
    assert proc.returncode == 0
    text = seen.decode(errors="replace")
    assert "sweep" in text and "2/2" in text and "\r" in text, text
    piped = subprocess.run(args + ["--out", str(tmp_path / "b.parquet")], cwd=ROOT, capture_output=True, text=True)
    assert piped.returncode == 0 and piped.stderr == "", piped.stderr
