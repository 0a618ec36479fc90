"""Bad input is answered with one line naming file, key and expectation (exit 2)."""
import math

import pytest
import yaml

import samara_nlp
from samara_nlp.core.case import CaseError

from conftest import CASES

PRINTED = CASES / "seed001" / "acer_palmatum_printed.yaml"


def _doc():
    return yaml.safe_load(PRINTED.read_text())


def _write(tmp_path, doc, name="case.yaml"):
    path = tmp_path / name
    path.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc, sort_keys=False))
    return path


def _mutate(fn):
    d = _doc()
    fn(d)
    return d


BAD = {
    "empty": ("", None, "empty"),
    "not_yaml": ("model: [unclosed\n  x: :\n", None, "valid YAML"),
    "not_mapping": ("- just\n- a list\n", None, "mapping"),
    "unknown_model": (_mutate(lambda d: d.update(model="helicopter")), "model", "known model"),
    "missing_model": (_mutate(lambda d: d.pop("model")), "model", "missing"),
    "unknown_top_key": (_mutate(lambda d: d.update(colour="red")), "colour", "case keys"),
    "unknown_parameter": (_mutate(lambda d: d["parameters"].update(wingspan={"value": "3 mm", "source": "x"})),
                          "parameters.wingspan", "parameter of model"),
    "missing_parameter": (_mutate(lambda d: d["parameters"].pop("mass")), "parameters.mass", "missing"),
    "no_unit": (_mutate(lambda d: d["parameters"]["span"].update(value=0.0368)), "parameters.span.value",
                "bare number"),
    "wrong_dimension": (_mutate(lambda d: d["parameters"]["mass"].update(value="0.35 m")), "parameters.mass.value",
                        "convertible to kg"),
    "angle_as_length": (_mutate(lambda d: d["parameters"]["pitch_angle"].update(value="7 mm")),
                        "parameters.pitch_angle.value", "angle"),
    "negative_mass": (_mutate(lambda d: d["parameters"]["mass"].update(value="-0.35 g")), "parameters.mass.value",
                      "unphysical"),
    "negative_length": (_mutate(lambda d: d["parameters"]["root_chord"].update(value="-8 mm")),
                        "parameters.root_chord.value", "unphysical"),
    "nan": (_mutate(lambda d: d["parameters"]["mass"].update(value=float("nan"))), "parameters.mass.value",
            "finite"),
    "nan_text": (_mutate(lambda d: d["parameters"]["air_density"].update(value="nan kg/m^3")),
                 "parameters.air_density.value", "finite"),
    "string_for_number": (_mutate(lambda d: d["parameters"]["gravity"].update(value="heavy")),
                          "parameters.gravity.value", "number"),
    "no_provenance": (_mutate(lambda d: d["parameters"]["mass"].pop("source")), "parameters.mass",
                      "source"),
    "two_provenances": (_mutate(lambda d: d["parameters"]["mass"].update(assumed="guess")), "parameters.mass",
                        "exactly one"),
    "bare_parameter": (_mutate(lambda d: d["parameters"].update(mass="0.35 g")), "parameters.mass",
                       "mapping"),
    "unknown_option": (_mutate(lambda d: d["options"].update(formulation="vpasolve")), "formulation",
                       "one of printed, consistent"),
    "unknown_reference_output": (_mutate(lambda d: d["reference"]["report"]["values"].update(speed=3)),
                                 "reference.report.values.speed", "output of model"),
    "unknown_guess": (_mutate(lambda d: d["initial_guess"].update(omega={"value": "3 rad/s", "source": "x"})),
                      "initial_guess.omega", "unknown of model"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_case_api(tmp_path, name):
    doc, key, expect = BAD[name]
    path = _write(tmp_path, doc)
    with pytest.raises(CaseError) as err:
        samara_nlp.load_case(path)
    msg = str(err.value)
    assert str(path) in msg
    if key:
        assert key in msg
    assert expect.lower() in msg.lower()


@pytest.mark.parametrize("name", ["empty", "not_yaml", "unknown_model", "no_unit", "negative_mass", "nan",
                                  "string_for_number", "wrong_dimension", "missing_parameter"])
def test_bad_case_cli(tmp_path, cli, name):
    doc, key, expect = BAD[name]
    path = _write(tmp_path, doc)
    res = cli("solve", path)
    assert res.returncode == 2, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.stderr and str(path) in lines[0]
    if key:
        assert key in lines[0]
    assert res.stdout == ""


def test_missing_file(cli, tmp_path):
    res = cli("solve", tmp_path / "nope.yaml")
    assert res.returncode == 2 and "no such file" in res.stderr and len(res.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("setting, key, expect", [
    ("mass=3", "mass", "bare number"),
    ("mass=-1 g", "mass", "unphysical"),
    ("mass=0.3 m", "mass", "convertible to kg"),
    ("wingspan=3 mm", "wingspan", "parameter or option"),
    ("noequals", "noequals", "NAME=VALUE"),
    ("formulation=exact", "formulation", "one of"),
])
def test_bad_override_cli(cli, setting, key, expect):
    res = cli("solve", PRINTED, "--set", setting)
    assert res.returncode == 2
    line = res.stderr.strip()
    assert "\n" not in line and "Traceback" not in line
    assert "--set" in line and key in line and expect in line


def test_overrides_api_and_provenance():
    case = samara_nlp.load_case(PRINTED, overrides={"mass": "0.45 g", "formulation": "consistent"})
    assert math.isclose(case["mass"], 0.45e-3)
    assert case.options["formulation"] == "consistent"
    p = case.parameters["mass"]
    assert p.kind == "override" and "0.35 g" in p.provenance


def test_every_shipped_number_has_provenance():
    for path in sorted(CASES.rglob("*.yaml")):
        case = samara_nlp.load_case(path)
        for p in list(case.parameters.values()) + list(case.initial_guess.values()):
            assert p.kind in ("source", "assumed") and p.provenance, (path, p.name)
            if p.kind == "assumed":      # an assumed number says how far it may be off
                assert p.range is not None or p.sd is not None, (path, p.name, "an assumed value without range:")
        for ref in case.reference.values():
            assert ref.source.strip()


def test_show_table(cli):
    res = cli("show", PRINTED)
    assert res.returncode == 0
    assert "provenance" in res.stdout and "0.35" in res.stdout and "3.50000e-04" in res.stdout
    assert "[samara-flex] Table 1" in res.stdout


def test_bounds_also_in_the_unit_written():
    """A value typed in deg out of its range is told the range in deg too (it was told only in rad)."""
    from samara_nlp.core.spec import ParamSpec

    ps = ParamSpec("dihedral", "rad", "", min=-math.pi / 12, max=math.pi / 12)
    text = ps.expectation("deg")
    assert "<= 0.261799 rad" in text and "<= 15 deg" in text and "> -15" in text
    assert "deg" not in ps.expectation() and ps.expectation("rad") == ps.expectation()
    zero = ParamSpec("mass", "kg", "", min=0)
    assert zero.expectation("g") == zero.expectation()          # 0 kg is 0 g: nothing to add
    with pytest.raises(samara_nlp.CaseError, match="<= 15 deg"):
        samara_nlp.core.case.read_value(ps, "20 deg", "--set", "dihedral")


@pytest.mark.parametrize("value", ["mass=0.35\ng", "mass=0.35\tg", "mass=0.35\rg", "mass=0.35\x0bg",
                                   "mass=0.35\x1cg", "mass=0.35\x85g", "mass=0.35\u2028g", "\nmass=0.35 g",
                                   "mass=0.35 g\u202e"])
def test_a_command_line_value_with_a_control_character_is_refused(cli, value):
    """A case file refuses control and line-break characters by code point; on the command line they were
    read as a space (--set 'mass=0.35\\ng' gave 0.35 g, exit 0)."""
    res = cli("show", PRINTED, "--set", value)
    assert res.returncode == 2 and res.stdout == ""
    line = res.stderr.strip()
    assert "\n" not in line and "--set" in line and "control characters" in line and "Traceback" not in line


@pytest.mark.parametrize("args", [("--set", ""), ("--set", "   "), ("--tol=",), ("--method", "")])
def test_an_option_given_an_empty_value_is_refused(cli, args):
    """plot --x '', --x-unit '' and stats --where '' ran as if the option were left out (exit 0)."""
    res = cli("solve", PRINTED, *args)
    assert res.returncode == 2 and "it is empty" in res.stderr and len(res.stderr.strip().splitlines()) == 1
