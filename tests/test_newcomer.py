"""What a new user meets outside the figures (issue 25 items 12, 13, 16): help text, dependencies,
output files that other tools read, log levels."""
import re
import tomllib
from pathlib import Path

import pytest

from samara_nlp.interface.cli import parser

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
REST = re.compile(r"``|:(mod|func|class|meth|attr):`")


def test_no_command_help_shows_rest_markup():
    ap = parser()
    commands = ap._subparsers._group_actions[0].choices
    assert "compile" in commands
    for name, p in commands.items():
        text = p.format_help()
        assert not REST.search(text), f"samara {name} --help shows reST markup: {REST.search(text).group(0)!r}"


def test_cryptography_only_in_the_dask_extra():
    deps = PYPROJECT["project"]["dependencies"]
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert not any(d.startswith("cryptography") for d in deps)
    assert any(d.startswith("cryptography") for d in extras["dask"])
    assert any(d.startswith("cryptography") for d in extras["dev"])
    # nothing outside the Dask executor names it
    users = [p.relative_to(ROOT) for top in ("samara_nlp", "models") for p in (ROOT / top).rglob("*.py")
             if "cryptography" in p.read_text(encoding="utf-8")]
    assert users == [Path("samara_nlp/studies/sweep/executors.py")], users


def test_every_figure_in_docs_is_linked():
    """docs/figures holds only figures some page shows."""
    pages = "".join(p.read_text(encoding="utf-8") for p in [ROOT / "README.md", *(ROOT / "docs").glob("*.md")])
    orphans = [str(f.relative_to(ROOT / "docs")) for f in (ROOT / "docs" / "figures").rglob("*.png")
               if str(f.relative_to(ROOT / "docs")) not in pages and f.name not in pages]
    assert not orphans, f"figures no page links: {orphans}"
