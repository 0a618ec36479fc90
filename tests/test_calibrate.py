"""Fitting inputs shared by several cases: one reduced-space IPOPT problem over all the equilibria, and the
leave-one-out score (samara_nlp.studies.calibrate)."""
import pytest

import samara_nlp
from samara_nlp.core.case import CaseError, Reference
from samara_nlp.studies.calibrate import calibrate, leave_one_out
from samara_nlp.interface.commands.validate import score_table

from conftest import CASES

DIR = CASES / "decelerator"
MESH = {"mesh.strips": 6, "mesh.chord_nodes": 4}
OUTPUTS = ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg")


def test_fit_box_comes_from_every_cases_range():
    a = samara_nlp.load_case(DIR / "test6.yaml", overrides=MESH)
    with pytest.raises(CaseError, match="assumed value with a range"):
        calibrate([a], {"wing.chord": "offset"})                       # a published value is not fitted
    with pytest.raises(CaseError, match="offset, scale, value"):
        calibrate([a], {"wing.attachment_height": "shift"})


@pytest.mark.slow
def test_fit_recovers_a_shared_offset_and_leave_one_out_predicts():
    """Synthetic measurements made at a known root-attachment height offset (tests 6 and 4, one article):
    the joint fit finds it, and each case predicted from the other's fit matches its measurements."""
    cases = [samara_nlp.load_case(DIR / f"{n}.yaml", overrides=MESH) for n in ("test6", "test4")]
    true = 0.003                                                  # m, inside both ranges
    for c in cases:
        shifted = c.with_overrides({"wing.attachment_height": f"{c['wing.attachment_height'] + true!r} m"})
        sol = samara_nlp.solve(samara_nlp.build(shifted))
        assert sol.converged
        c.reference["measured"] = Reference("measured", "synthetic", {k: sol.outputs[k] for k in OUTPUTS})
    res = calibrate(cases, {"wing.attachment_height": "offset"}, OUTPUTS)
    assert res.converged, res.message
    assert res.theta["wing.attachment_height"] == pytest.approx(true, abs=2e-5)
    assert res.objective < 1e-8 < res.start_objective
    assert res.table["relative_error"].abs().max() < 1e-4
    table, fits = leave_one_out(cases, {"wing.attachment_height": "offset"}, OUTPUTS)
    assert len(table) == 6 and table["relative_error"].abs().max() < 1e-3
    # each left-out fit started where it ends (as from the same fit on a coarser mesh): the same fit, sooner
    starts = {n: r.theta for n, r in fits.items()}
    again, fits2 = leave_one_out(cases, {"wing.attachment_height": "offset"}, OUTPUTS, starts=starts)
    for n in fits:
        assert fits2[n].theta["wing.attachment_height"] == pytest.approx(fits[n].theta["wing.attachment_height"],
                                                                        abs=1e-6)
        assert fits2[n].start_objective < fits[n].start_objective


def test_score_table_means_and_worst_cases():
    rows = []       # the long rows of samara validate: one per case, variant, output and reference
    for case, comp, calc, meas in (("a", 11.0, 12.0, 10.0), ("b", 9.0, 10.0, 10.0), ("c", 5.0, 5.0, 5.0)):
        for variant, c in (("", comp), ("v", meas * 1.3)):
            for ref, v in (("calculated", calc), ("measured", meas)):
                rows.append({"case": case, "variant": variant, "output": "spin_rate_hz", "converged": True,
                             "computed": c, "reference": ref, "reference_value": v})
    sc = score_table(rows, ["a", "b"])
    col = sc["columns"]
    assert col["case files"]["spin_rate_hz"]["mean_pct"] == pytest.approx(10.0)
    assert col["published: calculated"]["spin_rate_hz"]["worst_pct"] == pytest.approx(20.0)
    assert col["published: calculated"]["spin_rate_hz"]["worst_case"] == "a"
    assert col["v"]["spin_rate_hz"]["mean_pct"] == pytest.approx(30.0) and col["v"]["spin_rate_hz"]["n"] == 2
    assert sc["cases"] == ["a", "b"]
