"""Case values the tester's audit of cases (/tmp/audit_cases) found misread or wrongly refused:
one quadrature panel or annulus (F7), counts written with a dimensionless unit (F8), physically
impossible combinations of values each inside its own bounds (F1), and commands that went past
the model's cross-parameter checks (F2/F3: continue, sweep, show)."""
from __future__ import annotations

import pytest

import samara_nlp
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


# ---------------------------------------------------------------------------- F1: impossible combinations
IMPOSSIBLE = [     # (case, --set items, the key refused, a fragment of the relation)
    (AIRPLANE, ["inertia.Iz=5000 kg*m^2"], "inertia.Iz", "at most inertia.Ix + Iy"),
    (AIRPLANE, ["inertia.Ix=3000 kg*m^2"], "inertia.Ix", "at most inertia.Iy + Iz"),
    (AIRPLANE, ["inertia.Ixz=2000 kg*m^2"], "inertia.Ixz", "positive definite"),
    (AIRPLANE, ["inertia.Ixz=600 kg*m^2"], "inertia.Ixz", "Cauchy-Schwarz"),     # Ixz^2 < Ix Iz, but not a body
    (AIRPLANE, ["inertia.fuselage_ballast=-1200 kg*m^2"], "inertia.fuselage_ballast", "positive"),
    (DECELERATOR, ["centerbody.cg_height=20 in"], "centerbody.cg_height", "at most centerbody.length"),
    (DECELERATOR, ["centerbody.roll_inertia=1 slug*ft**2"], "centerbody.roll_inertia", "at most twice"),
    (DECELERATOR, ["fabric.hem_width=4 in"], "fabric.hem_width", "less than wing.chord"),
    (A41, ["pitch_inertia=1e-2 kg*m^2"], "pitch_inertia", "at most mass span^2"),
    (A41, ["inertia=lamina", "normal_inertia=1e-4 kg*m^2"], "normal_inertia", "pitch_inertia + roll_inertia"),
    (A41, ["inertia=lamina", "roll_inertia=2e-5 kg*m^2"], "roll_inertia", "pitch_inertia + normal_inertia"),
    (DROP, ["pitch_inertia=1e-2 kg*m^2"], "pitch_inertia", "at most mass span^2"),
    (DROP, ["inertia=lamina", "normal_inertia=1e-4 kg*m^2"], "normal_inertia", "pitch_inertia + roll_inertia"),
]


@pytest.mark.parametrize("command", ["show", "solve"])
@pytest.mark.parametrize("path, items, key, relation", IMPOSSIBLE,
                         ids=[f"{p.parent.name}-{i[-1].split('=')[0]}" for p, i, _, _ in IMPOSSIBLE])
def test_an_impossible_combination_is_refused_naming_the_set_value(command, path, items, key, relation, tmp_path):
    sets = [a for item in items for a in ("--set", item)]
    out = ["--table", tmp_path / "t.csv"] if command == "solve" else []
    line = _refused(run_cli(command, path, *sets, *out), f"--set: {key}: ", relation)
    assert items[-1].split("=", 1)[1] in line                    # the value as written
    assert list(tmp_path.iterdir()) == []                        # nothing written


def test_an_impossible_combination_in_a_case_file_names_the_file(tmp_path):
    text = DECELERATOR.read_text()
    old = "cg_height:                         {value: 3.270 in,"
    assert old in text
    bad = tmp_path / "cg.yaml"
    bad.write_text(text.replace(old, "cg_height: {value: 20 in,", 1))
    _refused(run_cli("show", bad), f"{bad}: parameters.centerbody.cg_height: ", "20 in", "6.673 in")
    with pytest.raises(samara_nlp.CaseError, match="cg_height"):
        build(load_case(bad))


def test_every_shipped_case_passes_the_checks():
    from samara_nlp.core.case import check_case

    paths = sorted(CASES.glob("*/*.yaml"))
    assert len(paths) >= 29
    for path in paths:
        check_case(load_case(path))
    for path in sorted((CASES / "samara_controls").glob("*.yaml")) + sorted((CASES / "samara_drop").glob("*41.yaml")):
        check_case(load_case(path, {"inertia": "lamina"}))     # Table 2's laminae: I33 = I11 + I22 to 0.4 %


# ---------------------------------------------------------------------------- F2/F3: continue, sweep, show
@pytest.mark.parametrize("param, to, relation", [
    ("controls.aileron_inboard", "0.99", "inboard of controls.aileron_outboard"),
    ("section.stall_angle", "44 deg", "wake.full_model_angle above section.stall_angle"),
    ("fuselage.cabin_length", "6 m", "the tail cone needs a length"),
    ("inertia.Iz", "5000 kg*m^2", "at most inertia.Ix + Iy")])
def test_continue_refuses_a_target_past_the_models_checks(param, to, relation, tmp_path):
    out = tmp_path / "c.csv"
    line = _refused(run_cli("continue", AIRPLANE, "--param", param, "--to", to, "--out", out),
                    f"--to: {param}: ", relation)
    assert to in line
    assert list(tmp_path.iterdir()) == []


def test_continue_refuses_a_start_past_the_models_checks(tmp_path):
    _refused(run_cli("continue", AIRPLANE, "--param", "controls.aileron_inboard", "--from", "0.97", "--to", "0.5",
                     "--out", tmp_path / "c.csv"), "--from: controls.aileron_inboard: ")
    assert list(tmp_path.iterdir()) == []


def test_sweep_refuses_grid_points_past_the_models_checks(tmp_path):
    out = tmp_path / "s.csv"
    line = _refused(run_cli("sweep", AIRPLANE, "--grid", "controls.aileron_inboard=0.9:0.99:3", "--out", out,
                            "--no-progress"), "--grid: controls.aileron_inboard: ", "inboard of")
    assert "0.99" in line
    # a point inside both axes' bounds but not together: the corner of two axes
    _refused(run_cli("sweep", AIRPLANE, "--grid", "controls.aileron_inboard=0.5,0.93", "--grid",
                     "controls.aileron_outboard=0.92,1", "--out", out, "--no-progress"),
             "--grid: controls.aileron_", "inboard of")
    _refused(run_cli("sweep", AIRPLANE, "--lhs", "controls.aileron_inboard=0.9:0.99", "--samples", "5", "--out", out,
                     "--no-progress"), "--lhs: controls.aileron_inboard: ")
    assert list(tmp_path.iterdir()) == []


def test_show_runs_the_models_checks():
    _refused(run_cli("show", AIRPLANE, "--set", "fuselage.cabin_length=10 m"), "--set: fuselage.cabin_length: ",
             "10 m")
    assert run_cli("show", AIRPLANE).returncode == 0


def test_solve_names_set_as_the_origin_of_a_value_it_refuses(tmp_path):
    line = _refused(run_cli("solve", AIRPLANE, "--set", "fuselage.cabin_length=10 m"), "--set: fuselage.cabin_length")
    assert str(AIRPLANE) not in line
    # the other value of the relation set: it is the one named
    line = _refused(run_cli("solve", AIRPLANE, "--set", "section.stall_angle=44 deg"), "--set: section.stall_angle: ",
                    "wake.full_model_angle = 40 deg")
