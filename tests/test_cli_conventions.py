"""CLI conventions: --version, help text on every option, a top-level help with examples and exit
codes, a fast `samara --help`, and exit codes that survive a closed pipe."""
import argparse
import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

import samara_nlp
from samara_nlp.interface.cli import parser

from conftest import CASES, ROOT, run_cli

SAMARA = Path(sys.executable).with_name("samara")


def _walk(p, name="samara"):
    for a in p._actions:
        if isinstance(a, argparse._SubParsersAction):
            for n, sp in a.choices.items():
                yield from _walk(sp, n)
        else:
            yield name, a


def test_version(cli):
    res = cli("--version")
    assert res.returncode == 0 and res.stdout.strip() == f"samara {samara_nlp.__version__}"


def test_every_option_has_help():
    missing = [(cmd, a.option_strings or a.dest) for cmd, a in _walk(parser()) if not a.help and a.dest != "help"]
    assert not missing


def test_top_level_help_has_examples_and_exit_codes(cli):
    res = cli("--help")
    assert res.returncode == 0
    text = res.stdout
    assert "examples:" in text and "samara solve cases/" in text
    for code in ("0 ", "2 ", "3 ", "130"):
        assert f"\n  {code}" in text.split("exit codes:")[1]
    for cmd in ("solve", "continue", "sweep", "validate", "plot"):
        assert cmd in text


def test_every_command_has_no_progress():
    sub = next(a for a in parser()._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        assert any("--no-progress" in a.option_strings for a in p._actions), name


def _child_cpu(cmd):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    res = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, PYTHONWARNINGS="ignore"))
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return res, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def test_help_is_fast_and_imports_nothing_heavy():
    """`samara --help` in under 0.2 s of CPU (wall time on a shared machine says little), and
    building the parser imports none of the numerical libraries."""
    cmd = [str(SAMARA)] if SAMARA.exists() else [sys.executable, "-m", "samara_nlp"]
    best = min(_child_cpu(cmd + ["--help"])[1] for _ in range(3))
    assert best < 0.2, f"samara --help took {best:.3f} s of CPU"
    code = ("import sys; from samara_nlp.interface.cli import parser; parser(); "
            "print(' '.join(m for m in ('numpy', 'casadi', 'pandas', 'scipy', 'matplotlib', 'pint', 'tqdm') "
            "if m in sys.modules))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0 and res.stdout.strip() == "", res.stdout


def _piped(args, into):
    cmd = " ".join([str(SAMARA) if SAMARA.exists() else f"{sys.executable} -m samara_nlp"] + [f"'{a}'" for a in args])
    res = subprocess.run(["bash", "-c", f"set -o pipefail; {cmd} | {into}; echo \"rc=${{PIPESTATUS[0]}}\""],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    return int(res.stdout.strip().rsplit("rc=", 1)[1]), res.stderr


def test_exit_codes_survive_a_closed_pipe():
    """A failed solve piped into a reader that closes at once is still exit 3 (it was 0), a
    converged one is 0, and neither writes a traceback."""
    failed = ["solve", CASES / "seed001" / "acer_palmatum.yaml", "--method", "newton", "--json"]
    rc, err = _piped(failed, "true")
    assert rc == 3 and "Traceback" not in err and "BrokenPipe" not in err, err
    rc, err = _piped(["solve", CASES / "seed001" / "acer_palmatum_printed.yaml", "--json"], "head -c 1 >/dev/null")
    assert rc == 0 and "Traceback" not in err, err


def test_broken_pipe_in_process_keeps_the_code(monkeypatch, capsys):
    """The same through the command's own stdout wrapper: a write that fails with EPIPE
    does not change the result."""
    from samara_nlp.interface import cli as cli_mod

    class Closed:
        def write(self, text):
            raise BrokenPipeError

        def flush(self):
            raise BrokenPipeError

        def fileno(self):
            raise OSError

    monkeypatch.setattr(sys, "stdout", Closed())
    code = cli_mod.main(["solve", str(CASES / "seed001" / "acer_palmatum.yaml"), "--method", "newton", "--json"])
    assert code == 3


def test_commands_import_only_what_they_need(tmp_path):
    """Issue 30: `samara continue` of the README example (CSV out) imports neither pandas, pint nor
    scipy.stats; `samara show` no pandas; a grid sweep no scipy.stats."""
    seed = str(CASES / "seed001" / "acer_palmatum_printed.yaml")
    cases = [
        (["continue", seed, "--param", "mass", "--to", "0.45 g", "--out", str(tmp_path / "mass.csv")],
         ("pandas", "pint", "scipy.stats")),
        (["show", seed], ("pandas", "pint", "scipy.stats")),
        (["sweep", seed, "--grid", "mass=0.3 g:0.35 g:2", "--out", str(tmp_path / "s.parquet")], ("scipy.stats",)),
    ]
    for argv, banned in cases:
        code = ("import sys, io, contextlib; from samara_nlp.interface.cli import main\n"
                f"with contextlib.redirect_stdout(io.StringIO()): rc = main({argv!r})\n"
                f"print(rc, ' '.join(m for m in {banned!r} if m in sys.modules))")
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300,
                             env=dict(os.environ, PYTHONWARNINGS="ignore", PYTHONPATH=str(ROOT)))
        assert res.returncode == 0, res.stderr
        assert res.stdout.split("\n")[-2].strip() == "0", (argv[0], res.stdout)       # exit 0, nothing imported
    assert (tmp_path / "mass.csv").stat().st_size > 1000


def test_one_kinematics_drop_loads_neither_pint_scipy_signal_nor_scipy_stats():
    """Issue 30: one `samara kinematics` drop imports no pint or scipy.signal, and statsmodels'
    module-level `from scipy import stats` stays a lazy module that is never loaded; scipy.stats
    still works afterwards in the same process."""
    drop = str(ROOT / "cases" / "seed002" / "rabault_double_wing_seed_drop_example_trajectory.csv")
    code = ("import sys, io, contextlib; from samara_nlp.interface.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()) as out: rc = main(['kinematics', "
            f"{drop!r}, '--mass', '2.16 g'])\n"
            "assert 'rotation rate' in out.getvalue(), out.getvalue()\n"
            "st = sys.modules.get('scipy.stats')\n"
            "loaded = st is not None and type(st).__name__ == 'module'\n"
            "print(rc, [m for m in ('pint', 'scipy.signal') if m in sys.modules], loaded)\n"
            "import scipy.stats\n"
            "print(scipy.stats.norm.cdf(0.0))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300,
                         env=dict(os.environ, PYTHONWARNINGS="ignore", PYTHONPATH=str(ROOT)))
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().split("\n")
    assert lines[-2] == "0 [] False", lines
    assert float(lines[-1]) == 0.5


@pytest.mark.parametrize("argv", [
    ["solve"], ["solvee", "x.yaml"], ["--frobnicate"],
    ["continue", "cases/seed001/acer_palmatum_printed.yaml", "--param", "mass"],
    ["solve", "cases/seed001/acer_palmatum_printed.yaml", "--method", "bogus"],
])
def test_a_command_line_mistake_is_one_line(argv, capsys):
    """argparse printed its usage (up to six lines) before the one line that says what is wrong."""
    from samara_nlp.interface.cli import main

    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "error:" in err and "--help" in err, err


@pytest.mark.parametrize("argv", [
    ["show", "cases/seed001/acer_palmatum_printed.yaml/"],
    ["stats", "cases/seed002/rabault_double_wing_seed_drops_summary.csv/", "--response", "u", "--by", "mass_g"],
    ["kinematics", "cases/seed002/rabault_double_wing_seed_drop_example_trajectory.csv/"],
])
def test_a_file_named_with_a_trailing_slash_is_refused(argv, capsys):
    """Python's paths drop a trailing '/': `samara show case.yaml/` read the file (the system says: not a
    directory)."""
    from samara_nlp.interface.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and argv[1] in err and "trailing '/'" in err, err


@pytest.mark.parametrize("argv, words", [
    (["continue", "cases/seed001/acer_palmatum.yaml", "--param", "mass", "--to", "350 mg"],
     "--to: 350 mg: an end value other than the start"),
    (["sweep", "cases/seed001/acer_palmatum.yaml", "--grid", "mass=0.35 g:350 mg:3", "--out", "{tmp}/s.csv"],
     "START and STOP that differ"),
    (["sweep", "cases/seed001/acer_palmatum.yaml", "--grid", "mass=0.35 g,350 mg", "--out", "{tmp}/s.csv"],
     "each value once"),
    (["sweep", "cases/seed001/acer_palmatum.yaml", "--lhs", "mass=0.35 g:350 mg", "--samples", "3",
      "--out", "{tmp}/s.csv"], "LOW < HIGH"),
    (["continue", "cases/seed001/acer_palmatum.yaml", "--param", "mass", "--to", "0.36 g", "--root", "0_1"],
     "--root: an integer"),
    (["solve", "cases/seed001/acer_palmatum.yaml", "--tol", "\uff11e-8"], "--tol: \uff11e-8: digits 0-9"),
    (["uncertainty", "cases/seed001/acer_palmatum.yaml", "--sd", "mass=1e-320 g", "--samples", "3"],
     "--sd: mass: a standard deviation of magnitude"),
    (["show", "cases/seed001/acer_palmatum.yaml", "--set", "pitch_angle=1e-400 deg"], "below 1e-308"),
])
def test_equal_values_one_ulp_apart_and_other_value_slips_are_refused(argv, words, tmp_path, capsys):
    """An independent audit of values: 350 mg is 3.5000000000000005e-4 kg, one ulp from 0.35 g, and got past
    every "not the same value" check; --root took int()'s 0_1; a fullwidth digit's refusal named no option;
    an --sd of 1e-320 g was sampled from; 1e-400 was read as 0."""
    from samara_nlp.interface.cli import main

    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err


def test_a_low_end_with_its_unit_glued_keeps_it():
    """'100%:120 %' read LOW as '100% %' (0.01, exit 0): a unit glued to the number is LOW's own."""
    from samara_nlp.studies.sweep.grid import split_range

    assert split_range("edge_correction=100%:120 %")[1:] == ("100%", "120 %")
    assert split_range("mass=300mg:0.4 g")[1:] == ("300mg", "0.4 g")
    assert split_range("mass=0.3:0.4 g")[1:] == ("0.3 g", "0.4 g")
    assert split_range("mass=0.3:0.4")[1:] == ("0.3", "0.4")


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
def test_a_signal_after_the_results_are_written_keeps_the_run_exit_code(sig):
    # SIGTERM once the JSON was out killed the process in its shutdown (exit 143; SIGINT: a traceback, exit 0).
    # Where the signal lands depends on the machine's load: in the shutdown the run's code stands (0); before
    # the command has returned, it is 130 with the line saying the results are complete (cli.py). Either way
    # no kill, no traceback, and the JSON whole.
    import signal
    import time

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.Popen([sys.executable, "-m", "samara_nlp", "solve", str(CASES / "seed001" / "acer_palmatum_printed.yaml"),
                          "--json", "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    out = b""
    while not out.rstrip().endswith(b"}") or out.count(b"{") != out.count(b"}"):
        chunk = p.stdout.read1(65536)
        if not chunk:
            break
        out += chunk
    for _ in range(3):              # during the interpreter's shutdown, three times
        if p.poll() is not None:
            break
        p.send_signal(getattr(signal, sig))
        time.sleep(0.02)
    rest, err = p.communicate(timeout=60)
    assert p.returncode in (0, 130), (p.returncode, err.decode()[-500:])
    if p.returncode == 130:
        assert b"interrupted after the results were complete" in err, err.decode()[-500:]
    assert b"Traceback" not in err
    assert json.loads(out + rest)["outputs"]
