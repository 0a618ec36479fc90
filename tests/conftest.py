import contextlib
import io
import os
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"


def run_cli_subprocess(*args, cwd=None, timeout=600):
    """Run the installed `samara` command as a user would (its own process: for
    terminals, pipes, signals and start-up)."""
    exe = Path(sys.executable).with_name("samara")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "samara_nlp"]
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    return subprocess.run(cmd + [str(a) for a in args], capture_output=True, text=True, cwd=cwd or ROOT, env=env,
                          timeout=timeout)


def run_cli(*args, cwd=None):
    """Run ``samara ARGS`` in this process (the same code path as the command, without
    the interpreter's start-up): a CompletedProcess with the exit code and both streams."""
    from samara_nlp.interface.cli import main

    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    os.chdir(cwd or ROOT)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                code = main([str(a) for a in args])
            except SystemExit as exc:       # argparse: usage errors (2) and --help/--version (0)
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        os.chdir(old)
    return subprocess.CompletedProcess(["samara", *map(str, args)], code, out.getvalue(), err.getvalue())


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture
def cli_process():
    return run_cli_subprocess


@pytest.fixture(autouse=True, scope="session")
def _own_compiled_cache(tmp_path_factory):
    """The suite never sees the libraries `samara compile` left in the user's cache."""
    old = os.environ.get("SAMARA_NLP_CACHE")
    os.environ["SAMARA_NLP_CACHE"] = str(tmp_path_factory.mktemp("samara_cache"))
    yield
    if old is None:
        os.environ.pop("SAMARA_NLP_CACHE", None)
    else:
        os.environ["SAMARA_NLP_CACHE"] = old


def ctrl_c_at_call(monkeypatch, module, name, n):
    """``module.name`` requests the deferred Ctrl-C at its ``n``-th call (as a first press during it would);
    returns the list of calls so far."""
    from samara_nlp.numerics import interrupt

    real, calls = getattr(module, name), []

    def wrapped(*a, **k):
        calls.append(1)
        if len(calls) == n:
            interrupt.request()
        return real(*a, **k)

    monkeypatch.setattr(module, name, wrapped)
    return calls
