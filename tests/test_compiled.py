"""Compiled Newton Functions cached on disk by structure (`samara compile`, numerics/compiled.py)."""
import json
import os
import shutil

import casadi as ca
import numpy as np
import pytest

from conftest import CASES, run_cli_subprocess
from samara_nlp.core.system import EquilibriumSystem
from samara_nlp.numerics import compiled
from samara_nlp.solve import solve


# compiling needs a C compiler (this project's machines have gcc); without one only the refusals are tested
needs_cc = pytest.mark.skipif(shutil.which(os.environ.get("CC", "").strip() or "cc") is None, reason="no C compiler")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SAMARA_NLP_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache" / "compiled"


def coupled(a=2.0):
    """Three unknowns, two parameters; ``a`` is a constant of the graph (a structural change)."""
    x = ca.SX.sym("x", 3)
    p = ca.SX.sym("p", 2)
    r = ca.vertcat(x[0] ** 3 + a * x[1] - p[0], ca.sin(x[1]) + x[2] * x[0] - p[1], ca.exp(x[2]) - 1 - x[0] * x[1])
    return EquilibriumSystem("coupled", x, p, r, x_names=["u", "v", "w"], p_names=["p", "q"],
                             r_names=["r0", "r1", "r2"], x0=[0.5, 0.5, 0.1], p0=[1.5, 0.7])


@needs_cc
def test_compiled_library_is_found_by_a_new_graph_of_the_same_structure(cache):
    s = coupled()
    assert s.graph.compiled is None                       # nothing compiled yet
    vm = s.graph.fast_newton(s.x0, s.p0)
    path, t = s.graph.compile(s.x0, s.p0)
    assert path.is_file() and path.parent == cache and t["instructions"] > 0
    assert s.graph.compiled is not None                   # this process switches to it
    again = coupled()                                     # a new graph, the same expressions
    assert again.graph.compiled is not None
    c = again.graph.fast_newton(s.x0, s.p0)
    assert all(np.allclose(a, b, rtol=1e-13, atol=0) for a, b in zip(vm, c))
    a, b = solve(coupled(), method="newton"), solve(coupled().replace(), method="newton")
    assert a.converged and np.allclose(a.x_vec, b.x_vec, rtol=0, atol=1e-14)
    # another constant in the graph is another structure: its Functions are not the compiled ones
    assert coupled(a=2.5).graph.compiled is None


@needs_cc
def test_compiled_and_virtual_machine_solve_alike(cache, monkeypatch):
    monkeypatch.setenv("SAMARA_NLP_CACHE", "off")
    ref = solve(coupled(), method="newton")
    monkeypatch.setenv("SAMARA_NLP_CACHE", str(cache.parent))
    coupled().graph.compile(coupled().x0, coupled().p0)
    s = coupled()
    sol = solve(s, method="newton")
    assert s.graph.compiled is not None and sol.converged
    assert np.array_equal(sol.x_vec, ref.x_vec) and sol.iterations == ref.iterations


@needs_cc
def test_a_held_system_evaluates_through_its_compiled_parent(cache):
    s = coupled()
    h = s.hold(["w"], release=["r2"])
    xk, ph = np.array([0.4, 0.6]), np.array([1.5, 0.7, 0.2])
    before = [h.graph.fast_newton(xk, ph), h.graph.fast_residual(xk, ph)]
    s.graph.compile(s.x0, s.p0)
    s2 = coupled()
    h2 = s2.hold(["w"], release=["r2"])
    assert s2.graph.compiled is not None and h2.graph.compiled is None
    after = [h2.graph.fast_newton(xk, ph), h2.graph.fast_residual(xk, ph)]
    for u, v in zip(before, after):
        for a, b in zip(u, v):
            assert np.allclose(a, b, rtol=1e-13, atol=0)


def test_a_damaged_library_is_ignored(cache, caplog):
    caplog.set_level("INFO")        # without its seal: said at info level (an older version's library)
    s = coupled()
    cache.mkdir(parents=True)
    (cache / compiled.library_name(s.residual)).write_bytes(b"not a library")
    assert coupled().graph.compiled is None
    assert "ignoring the compiled library" in caplog.text
    assert solve(coupled(), method="newton").converged


@needs_cc
def test_a_truncated_or_foreign_library_is_not_loaded(cache, caplog):
    # a truncated library crashed every command with SIGBUS at dlopen; another structure's library copied
    # under this key solved another model, exit 0 (an audit)
    s = coupled()
    path, _ = s.graph.compile(s.x0, s.p0)
    other = coupled(a=2.5)
    other_path, _ = other.graph.compile(other.x0, other.p0)
    assert coupled().graph.compiled is not None
    shutil.copy(other_path, path)
    assert coupled().graph.compiled is None and "damaged or replaced" in caplog.text
    path.write_bytes(other_path.read_bytes()[:2000])
    assert coupled().graph.compiled is None
    assert solve(coupled(), method="newton").converged
    coupled().graph.compile(s.x0, s.p0)                    # compiling again restores it
    assert coupled().graph.compiled is not None


def test_cache_off_and_no_compiler(cache, monkeypatch):
    s = coupled()
    monkeypatch.setenv("CC", "no-such-compiler-here")
    with pytest.raises(compiled.CompileError, match="no C compiler"):
        s.graph.compile(s.x0, s.p0)
    assert not cache.exists() or not any(cache.glob("*"))          # nothing half-written
    monkeypatch.setenv("SAMARA_NLP_CACHE", "off")
    assert compiled.cache_dir() is None and coupled().graph.compiled is None
    with pytest.raises(compiled.CompileError, match="off"):
        s.graph.compile(s.x0, s.p0)


@needs_cc
def test_a_library_whose_values_differ_is_not_installed(cache, monkeypatch):
    s = coupled()
    monkeypatch.setattr(compiled, "CHECK_RTOL", -1.0)      # any difference at all, even none, fails the check
    with pytest.raises(compiled.CompileError, match="differs"):
        s.graph.compile(s.x0, s.p0)
    assert not list(cache.glob("*.so"))


@needs_cc
def test_samara_compile_then_solve(tmp_path):
    """The command as a user runs it: compile the printed seed once, then solve it through the
    library; the answer is the virtual machine's to the last digit printed."""
    env = {"SAMARA_NLP_CACHE": str(tmp_path)}
    case = CASES / "seed001" / "acer_palmatum_printed.yaml"
    old = dict(os.environ)
    try:
        os.environ.update(env)
        res = run_cli_subprocess("compile", case, "--no-progress")
        assert res.returncode == 0, res.stderr
        assert "checked against CasADi's virtual machine" in res.stdout and "written" in res.stdout
        assert len(list((tmp_path / "compiled").glob("*.so"))) == 1
        again = run_cli_subprocess("compile", case, "--no-progress")
        assert again.returncode == 0 and "already compiled" in again.stdout
        fast = run_cli_subprocess("solve", case, "--json")
        os.environ["SAMARA_NLP_CACHE"] = "off"
        slow = run_cli_subprocess("solve", case, "--json")
        os.environ["CC"] = "no-such-compiler-here"
        os.environ["SAMARA_NLP_CACHE"] = str(tmp_path / "other")
        none = run_cli_subprocess("compile", case, "--no-progress")
    finally:
        os.environ.clear()
        os.environ.update(old)
    assert fast.returncode == slow.returncode == 0
    assert json.loads(fast.stdout)["outputs"] == json.loads(slow.stdout)["outputs"]
    assert none.returncode == 2 and "Traceback" not in none.stderr
    assert none.stderr.strip().count("\n") == 0 and "cannot be compiled: no C compiler" in none.stderr


def test_a_failing_compiler_installs_nothing(cache, monkeypatch, tmp_path):
    cc = tmp_path / "broken-cc"
    cc.write_text("#!/bin/sh\necho 'x.c:1: error: broken on purpose' >&2\nexit 1\n")
    cc.chmod(0o755)
    monkeypatch.setenv("CC", str(cc))
    s = coupled()
    with pytest.raises(compiled.CompileError, match="broken on purpose"):
        s.graph.compile(s.x0, s.p0)
    assert not list(cache.rglob("*")) and s.graph.compiled is None


@needs_cc
def test_a_compiler_failure_names_its_error_and_a_full_disk_is_a_write_error(cache, monkeypatch):
    import subprocess

    s = coupled()
    real = subprocess.run

    def cc(out):
        def run(args, **kw):
            return subprocess.CompletedProcess(args, 1, "", out)
        return run

    # cc's last line was the caret under the error ("|   ^~~~~~"), and a full cache disk said only that
    monkeypatch.setattr(subprocess, "run", cc("x.c:3:1: error: expected ';'\n    3 | }\n      |   ^~~~~~\n"))
    with pytest.raises(compiled.CompileError, match="error: expected ';'"):
        s.graph.compile(s.x0, s.p0)
    monkeypatch.setattr(subprocess, "run", cc("x.c: fatal error: error writing to /tmp/cc.s: No space left on device\n"))
    with pytest.raises(OSError) as err:
        s.graph.compile(s.x0, s.p0)
    assert err.value.errno == 28 and not isinstance(err.value, compiled.CompileError)
    monkeypatch.setattr(subprocess, "run", real)
