"""The bad-input corpus, table-driven (tests/bad_inputs.py): each entry is refused
with exit code 2, one line on stderr naming what was expected, nothing written.
Run in process (the CLI's ``main``), so the whole table takes seconds."""
from __future__ import annotations

import pytest

from bad_inputs import CORPUS, clean_refusal, install_fault, listing, prepare
from samara_nlp.interface.cli import main


@pytest.mark.parametrize("entry", CORPUS, ids=[e.id for e in CORPUS])
def test_refused_with_one_line_and_nothing_written(entry, tmp_path, monkeypatch, capsys):
    work = tmp_path / "w"
    work.mkdir()
    argv = prepare(entry, work)
    before = listing(work)
    monkeypatch.chdir(work)
    if entry.fault:
        install_fault(entry.fault, monkeypatch.setattr)
    try:
        code = main(argv)
    except SystemExit as exc:          # argparse
        code = exc.code
    monkeypatch.undo()
    err = capsys.readouterr().err
    assert code == entry.code, err
    assert clean_refusal(code, err), err
    assert entry.fragment.lower() in err.lower(), err
    assert listing(work) == before, sorted(listing(work) - before)
