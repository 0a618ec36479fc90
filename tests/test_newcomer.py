"""What a new user meets outside the figures (issue 25 items 12, 13, 16): help text, dependencies,
output files that other tools read, log levels."""
import re
import sys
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


# ---------------------------------------------------------------------------- 13: log levels, CasADi's messages
def test_log_options_before_or_after_the_command():
    ap = parser("show")
    assert ap.parse_args(["-v", "show", "c.yaml"]).verbose == 1
    assert ap.parse_args(["show", "c.yaml", "-vv"]).verbose == 2
    assert ap.parse_args(["--quiet", "show", "c.yaml"]).quiet is True
    assert ap.parse_args(["show", "c.yaml", "-q"]).quiet is True
    args = ap.parse_args(["show", "c.yaml"])
    assert getattr(args, "verbose", 0) == 0 and not getattr(args, "quiet", False)


def test_casadi_nan_warnings_go_to_the_log_not_the_terminal():
    """CasADi's own 'NaN detected' line is caught on its way to stderr and logged (DEBUG, without its
    time stamp); other text on stderr passes unchanged."""
    import contextlib
    import io

    import casadi as ca

    from samara_nlp.interface.logs import CasadiToLog, configured

    x = ca.SX.sym("x")
    rf = ca.rootfinder("rf", "newton", ca.Function("F", [x], [ca.sqrt(x) - 1]), {"error_on_fail": False})
    raw = io.StringIO()
    with contextlib.redirect_stderr(raw):
        rf(-1.0)
    assert "CasADi - " in raw.getvalue() and "NaN detected" in raw.getvalue()   # what would reach the terminal

    for verbose, shown in ((0, False), (2, True)):
        term = io.StringIO()
        err = CasadiToLog(term)
        with configured(verbose, stream=term), contextlib.redirect_stderr(err):
            rf(-1.0)
            print("samara: a message of the command", file=sys.stderr)
        err.flush()
        text = term.getvalue()
        assert "CasADi - " not in text, text
        assert "samara: a message of the command\n" in text
        assert ("samara: debug: casadi: rf:" in text and "NaN detected" in text) is shown, text


def test_quiet_hides_library_warnings_and_verbose_shows_info():
    import io
    import logging

    from samara_nlp.interface.logs import configured

    log = logging.getLogger("samara_nlp.studies.sweep")
    for kw, want in (({}, ["samara: warning: w"]), ({"quiet": True}, []),
                     ({"verbose": 1}, ["samara: i", "samara: warning: w"])):
        term = io.StringIO()
        with configured(stream=term, **kw):
            log.info("i")
            log.warning("w")
        assert term.getvalue().splitlines() == want, (kw, term.getvalue())
    assert logging.getLogger("samara_nlp").propagate and not logging.getLogger("samara_nlp").handlers
