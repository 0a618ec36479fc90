"""Case values the tester's audit of cases (/tmp/audit_cases) found misread or wrongly refused:
one quadrature panel or annulus (F7), counts written with a dimensionless unit (F8), physically
impossible combinations of values each inside its own bounds (F1), and commands that went past
the model's cross-parameter checks (F2/F3: continue, sweep, show)."""
from __future__ import annotations

import pytest

from samara_nlp import build, load_case, solve

from conftest import CASES, run_cli

A41 = CASES / "samara_controls" / "A41.yaml"
DROP = CASES / "samara_drop" / "A41.yaml"
AIRPLANE = CASES / "spinning_airplane" / "model_a_tail3.yaml"
DECELERATOR = CASES / "decelerator" / "test6.yaml"


def _refused(r, *fragments):
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])
    return lines[0]


# ---------------------------------------------------------------------------- F7: one panel, one annulus
def test_one_panel_is_a_crude_but_legitimate_quadrature():
    """Two Gauss points on the whole span: sink 1.347 m/s against 1.247 m/s with the default 40 panels."""
    sol = solve(build(load_case(A41, {"panels": "1"}, origin="--set")))
    assert sol.converged
    assert sol.outputs["sink_rate_m_s"] == pytest.approx(1.3466, rel=1e-3)


def test_one_annulus_builds_and_converges():
    """One annulus held the inflow as a 1x1 that CasADi indexed into a row (a dimension mismatch)."""
    sol = solve(build(load_case(DROP, {"annuli": "1"}, origin="--set")))
    assert sol.converged and sol.outputs["sink_rate_m_s"] > 0


def test_zero_panels_stay_refused():
    _refused(run_cli("show", A41, "--set", "panels=0"), "--set", "panels", ">= 1")


# ---------------------------------------------------------------------------- F8: counts are bare numbers
@pytest.mark.parametrize("text", ["1000 %", "1e7 ppm", "10 count", "10 dimensionless"])
def test_a_count_with_a_unit_is_refused(text):
    line = _refused(run_cli("show", A41, "--set", f"panels={text}"), "--set", "panels", "without a unit")
    assert repr(text) in line


def test_a_count_with_a_unit_in_a_case_file_names_the_file_and_key(tmp_path):
    text = DECELERATOR.read_text()
    assert "strips:                            {value: 10," in text
    bad = tmp_path / "strips.yaml"
    bad.write_text(text.replace("strips:                            {value: 10,", "strips: {value: 1000 %,", 1))
    _refused(run_cli("show", bad), str(bad), "parameters.mesh.strips.value", "without a unit")


def test_a_bare_count_is_read():
    assert load_case(A41, {"panels": "12"}, origin="--set")["panels"] == 12
