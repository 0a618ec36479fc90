"""The generated hostile inputs (tools/case_mutations.py) on small cases: every mutation of every leaf key is
refused in one line naming the file and the key, or is a legal value that loads."""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import case_mutations as cm  # noqa: E402


def _fails(muts):
    return [f"{m.case} {m.where} [{m.category}: {m.label}] {m.outcome['reason']}: {m.outcome['stderr']}"
            for m in muts if m.outcome["kind"] != "ok"]


def test_every_mutation_of_a_small_case_is_refused_naming_its_key_or_legal():
    # the drop from rest: assumed values with ranges (so sd mutations too), options, a reference
    muts = cm.run(cm.shipped_cases(["samara_drop/acer_palmatum"]))
    assert {m.category for m in muts} == set(cm.CATEGORIES)
    assert len(muts) > 700
    assert sum(m.legal for m in muts) > 50 and sum(not m.legal for m in muts) > 600
    assert not _fails(muts), "\n".join(_fails(muts)[:20])


def test_the_generator_finds_a_check_taken_away(monkeypatch):
    """The reference values' magnitude check removed, as before this audit: the generator reports the class."""
    from samara_nlp.core import case

    monkeypatch.setattr(case, "_reference_number", lambda v: float(v) if isinstance(v, (int, float)) else None)
    muts = [m for m in cm.run(cm.shipped_cases(["seed001/acer_palmatum_printed"]))
            if m.path[:1] == ("reference",)]
    reasons = {(m.label, m.outcome["reason"].split(" (")[0]) for m in muts if m.outcome["kind"] == "fail"}
    assert ("1e-320", "silent misread") in reasons and ("huge integer", "traceback") in reasons, reasons
