"""What a new user meets: the README's links resolve, its commands exist and run as written,
its Python snippet runs, and it says how to get `samara` on the PATH."""
import argparse
import contextlib
import io
import os
import re
import shlex
import tomllib
import unicodedata
from pathlib import Path

import pytest

from conftest import ROOT, run_cli

README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))
# pages other helpers are writing: linked once they land
PENDING = {"docs/spinning_airplane.md", "docs/samara_dynamics.md"}


def _slug(heading):
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = heading.strip().lower()
    text = "".join(ch for ch in text if ch in " -_" or unicodedata.category(ch)[0] in "LN")
    return text.replace(" ", "-")


def _anchors(path):
    out = set()
    in_code = False
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("```"):
            in_code = not in_code
        elif not in_code and line.startswith("#"):
            out.add(_slug(line.lstrip("#")))
    return out


def _links(path):
    text = re.sub(r"```.*?```", "", path.read_text(encoding="utf-8"), flags=re.S)
    return re.findall(r"\[[^\]]*\]\(([^)\s]+)\)", text)


@pytest.mark.parametrize("page", [README] + DOCS, ids=lambda p: p.name)
def test_every_link_resolves_inside_the_repository(page):
    for link in _links(page):
        assert not re.match(r"^[a-z]+://", link), f"{page.name}: {link} points outside the repository"
        target, _, anchor = link.partition("#")
        dest = (page.parent / target).resolve() if target else page
        rel = dest.relative_to(ROOT.resolve()).as_posix() if dest.is_relative_to(ROOT.resolve()) else None
        assert rel is not None, f"{page.name}: {link} points outside the repository"
        if not dest.exists() and rel in PENDING:
            continue
        assert dest.exists(), f"{page.name}: {link} does not exist"
        if anchor and dest.suffix == ".md":
            assert anchor in _anchors(dest), f"{page.name}: {link}: no heading #{anchor} in {rel}"


def test_readme_is_short_and_links_every_page():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 170
    linked = {(ROOT / t.partition("#")[0]).resolve() for t in _links(README)}
    for page in DOCS:
        assert page.resolve() in linked, f"the README does not link {page.relative_to(ROOT)}"


def test_readme_says_how_to_get_samara_on_the_path():
    text = README.read_text(encoding="utf-8")
    assert ". .venv/bin/activate" in text and ".venv/bin/samara" in text
    make = (ROOT / "Makefile").read_text()
    assert re.search(r"^VENV\s*\?=\s*\.venv$", make, re.M)              # where `make demo` installs
    assert text.index("make demo") < text.index(". .venv/bin/activate")
    assert "samara" in tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert "activate" in make       # `make demo` ends by saying so too


def _shell_commands():
    """The `samara ...` lines of the README's sh blocks ("$ " prompts and comments stripped)."""
    text = README.read_text(encoding="utf-8")
    cmds = []
    for block in re.findall(r"```sh\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            line = line.strip()
            if line.startswith("$ "):
                line = line[2:]
            if not (line.startswith("samara ") or line.startswith(".venv/bin/samara ")):
                continue
            line = line.split("  #")[0].split(" > ")[0].strip()
            cmds.append(shlex.split(line, comments=True))
    return cmds


def test_readme_commands_exist_with_their_flags():
    from samara_nlp.interface.cli import parser

    cmds = _shell_commands()
    assert len(cmds) >= 5
    ap = parser()
    for argv in cmds:
        args = argv[1:]
        if args and args[0] in ("--help", "--version"):
            continue
        with contextlib.redirect_stderr(io.StringIO()) as err:
            try:
                ns = ap.parse_args(args)
            except SystemExit:
                pytest.fail(f"README: `{' '.join(argv)}` does not parse: {err.getvalue().strip()}")
        assert callable(ns.func)
    # and the table's option words are options of their commands
    table = [line for line in README.read_text().splitlines() if line.startswith("| `samara ")]
    sub = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction)).choices
    for row in table:
        cell = row.split("`")[1]
        name = cell.split()[1]
        if name not in sub:
            continue
        known = {o for a in sub[name]._actions for o in a.option_strings}
        for flag in re.findall(r"(--[a-z][a-z-]*)", cell):
            assert flag in known, f"README: {name} has no option {flag}"


def test_readme_commands_run_as_written(tmp_path):
    """The cheap examples run, in a scratch folder that sees the shipped cases."""
    os.symlink(ROOT / "cases", tmp_path / "cases")
    ran = 0
    for argv in _shell_commands():
        args = argv[1:]
        if args[0] in ("validate", "sweep", "optimize", "uncertainty", "track", "kinematics", "stats", "fit"):
            continue       # long or needing data: their flags are checked above
        res = run_cli(*args, cwd=tmp_path)
        assert res.returncode == 0, (argv, res.stderr)
        ran += 1
    assert ran >= 4
    assert (tmp_path / "mass.csv").exists() and (tmp_path / "mass.pdf").stat().st_size > 5000


def test_readme_python_snippet_runs(capsys):
    text = README.read_text(encoding="utf-8")
    code = re.search(r"```python\n(.*?)```", text, flags=re.S).group(1)
    for call in ("samara_nlp.solve(", "sweep(", "continue_parameter(", "optimize("):
        assert call in code
    old = os.getcwd()
    os.chdir(ROOT)
    try:
        exec(compile(code, "README.md", "exec"), {})
    finally:
        os.chdir(old)
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("True ") and out[-1].startswith("True ")
    assert any("fold" in line for line in out)
