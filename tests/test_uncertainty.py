"""Uncertainty propagation: linearised against sampled, the distributions,
the handling of unconverged samples, --range/--sd, and the CLI contract."""
import json
import math

import numpy as np
import pandas as pd
import pytest
import yaml

import samara_nlp
from samara_nlp.core.case import CaseError
from samara_nlp.studies.sensitivity import derivatives
from samara_nlp.studies.uncertainty import (latin_hypercube, linearised, parse_range, require_uncertain, solve_samples,
                                    uncertain_parameters, uncertainty, with_uncertainty)

from conftest import CASES

PRINTED = CASES / "seed001" / "acer_palmatum_printed.yaml"
CONSISTENT = CASES / "seed001" / "acer_palmatum.yaml"
KEY = ["sink_rate_m_s", "spin_rate_rad_s", "induced_velocity_m_s", "cone_angle_deg"]


def write_case(tmp_path, src=PRINTED, name="case.yaml", **leaves):
    """A copy of a seed-001 case with some parameters turned into assumed
    values with a range or an sd (the shipped cases have none)."""
    doc = yaml.safe_load(src.read_text())
    for k, leaf in leaves.items():
        doc["parameters"][k] = leaf
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def small(tmp_path, src=PRINTED, rel=1e-3):
    """+/-0.1 % uniform on air density, sd 0.1 % on the lift slope."""
    return write_case(tmp_path, src,
                      air_density={"value": "1.225 kg/m^3", "assumed": "ISA (test)",
                                   "range": [f"{1.225 * (1 - rel)!r} kg/m^3", f"{1.225 * (1 + rel)!r} kg/m^3"]},
                      lift_slope_2d={"value": "5.138 /rad", "assumed": "thin plate (test)",
                                     "sd": f"{5.138 * rel!r} /rad"})


@pytest.mark.parametrize("src", [PRINTED, CONSISTENT], ids=["printed", "consistent"])
def test_linearised_and_sampled_agree_for_small_ranges(tmp_path, src):
    case = samara_nlp.load_case(small(tmp_path, src))
    res = uncertainty(case, samples=256, seed=3, outputs=KEY)
    assert res.n_converged == 256 and res.n_unconverged == 0 and res.backend.startswith("samara_nlp.studies.sweep")
    t = res.table.set_index("output")
    for o in KEY:
        sd = t.loc[o, "linear_sd"]
        assert sd > 0
        assert abs(t.loc[o, "sampled_mean"] - t.loc[o, "linear_mean"]) < 0.03 * sd, o
        assert t.loc[o, "sampled_sd"] == pytest.approx(sd, rel=0.03), o
        for q in ("p5", "p50", "p95"):
            assert abs(t.loc[o, f"sampled_{q}"] - t.loc[o, f"linear_{q}"]) < 0.1 * sd, (o, q)
    # mean of centred inputs = the nominal output
    assert np.allclose(t["linear_mean"], t["nominal"], rtol=1e-14)


def test_linearised_formula(tmp_path):
    """sd = sqrt(sum (dy/dp_i sd_i)^2), sd_uniform = (hi - lo)/sqrt(12); an
    off-centre range moves the mean by dy/dp (mid - p0); shares sum to 1."""
    path = write_case(tmp_path,
                      air_density={"value": "1.225 kg/m^3", "assumed": "t", "range": ["1.2 kg/m^3", "1.3 kg/m^3"]},
                      mass={"value": "0.35 g", "assumed": "t", "sd": "0.01 g"})
    case = samara_nlp.load_case(path)
    system = samara_nlp.build(case)
    sol = samara_nlp.solve(system)
    params = uncertain_parameters(case, system)
    assert [(q.name, q.distribution) for q in params] == [("mass", "normal"), ("air_density", "uniform")]
    assert params[1].sd == pytest.approx(0.1 / math.sqrt(12)) and params[1].mean == pytest.approx(1.25)
    st, contrib = linearised(system, sol, params, outputs=KEY)
    _, dydp = derivatives(system, sol)
    i, jm, jr = system.y_names.index("sink_rate_m_s"), system.p_index("mass"), system.p_index("air_density")
    row = st.set_index("output").loc["sink_rate_m_s"]
    assert row["sd"] == pytest.approx(math.hypot(dydp[i, jm] * 1e-5, dydp[i, jr] * 0.1 / math.sqrt(12)), rel=1e-12)
    assert row["mean"] == pytest.approx(sol.outputs["sink_rate_m_s"] + dydp[i, jr] * (1.25 - 1.225), rel=1e-12)
    assert contrib.groupby("output")["share"].sum().to_numpy() == pytest.approx(1.0)
    # percentiles of the linear model: for normal inputs alone, mean +/- 1.645 sd exactly
    st_n, _ = linearised(system, sol, params[:1], outputs=KEY)
    r = st_n.set_index("output").loc["sink_rate_m_s"]
    assert r["p95"] - r["p50"] == pytest.approx(1.6448536269514722 * r["sd"], rel=1e-12)
    # a single uniform input: the linear model's percentiles are those of the uniform
    st_u, _ = linearised(system, sol, params[1:], outputs=KEY)
    r = st_u.set_index("output").loc["sink_rate_m_s"]
    assert r["p95"] - r["p5"] == pytest.approx(abs(dydp[i, jr]) * 0.1 * 0.9, rel=2e-3)


def test_truncated_normal_and_bounds(tmp_path):
    path = write_case(tmp_path,
                      mass={"value": "0.35 g", "assumed": "t", "sd": "0.2 g"},   # a normal reaching below 0 g
                      air_density={"value": "1.225 kg/m^3", "assumed": "t", "sd": "0.05 kg/m^3",
                                   "range": ["1.2 kg/m^3", "1.25 kg/m^3"]})
    case = samara_nlp.load_case(path)
    params = {q.name: q for q in uncertain_parameters(case)}
    rho = params["air_density"]
    assert rho.distribution == "truncated normal" and 0 < rho.sd < 0.05 / math.sqrt(3) + 1e-12
    draws = latin_hypercube(list(params.values()), 200, seed=0)
    assert draws["air_density"].between(1.2, 1.25).all()
    assert (draws["mass"] <= 0).any()          # outside the model's bounds (mass > 0): not solved
    table, _ = solve_samples(case, draws.head(16), params=list(params.values()))
    out = table["mass_kg"] <= 0
    assert (~table.loc[out, "inside_bounds"]).all() and not table.loc[out, "converged"].any()
    assert table.loc[out, "sink_rate_m_s"].isna().all() and (table.loc[out, "reason"] != "").all()
    assert table.loc[~out, "inside_bounds"].all()


def test_unconverged_samples_are_counted_and_excluded(tmp_path, monkeypatch):
    import samara_nlp.studies.sweep as sweep_mod

    case = samara_nlp.load_case(small(tmp_path, rel=1e-2))
    real = sweep_mod.sweep

    def failing_sweep(case, samples, **kw):   # pretend the upper half in density failed
        df = real(case, samples=samples, **kw)
        bad = df["air_density_kg_m3"] > 1.225
        df.loc[bad, "converged"] = False
        df.loc[bad, KEY] = np.nan
        return df

    monkeypatch.setattr(sweep_mod, "sweep", failing_sweep)
    res = uncertainty(case, samples=60, seed=1, outputs=KEY)
    ok = res.samples["converged"]
    assert res.n_unconverged == int((res.samples["air_density_kg_m3"] > 1.225).sum()) > 0
    assert res.n_converged + res.n_unconverged == 60
    s = res.sampled.set_index("output")
    for o in KEY:
        v = res.samples.loc[ok, o]
        assert s.loc[o, "n"] == ok.sum() and s.loc[o, "mean"] == pytest.approx(v.mean(), rel=1e-14)
        assert s.loc[o, "p95"] == pytest.approx(np.percentile(v, 95), rel=1e-14)


def test_ranges_from_the_command_line(tmp_path):
    case = samara_nlp.load_case(PRINTED)
    with pytest.raises(CaseError, match="nothing to propagate") as err:
        require_uncertain(case)
    assert "acer_palmatum_printed.yaml" in str(err.value) and "--range" in str(err.value)
    assert parse_range("mass=0.3:0.4 g") == ("mass", "0.3 g", "0.4 g")
    assert parse_range('pitch_angle="-8 deg:-6 deg"') == ("pitch_angle", "-8 deg", "-6 deg")
    c2 = with_uncertainty(case, ranges=["mass=0.3:0.4 g", "pitch_angle=-8 deg:-6 deg"], sds=["span=0.5 mm"])
    assert c2.parameters["mass"].range == pytest.approx((3e-4, 4e-4))
    assert c2.parameters["pitch_angle"].range == pytest.approx((math.radians(-8), math.radians(-6)))
    assert c2.parameters["span"].sd == pytest.approx(5e-4) and c2.parameters["span"].range is None
    assert case.parameters["mass"].range is None                       # the original is untouched
    assert [q.name for q in require_uncertain(c2)] == ["mass", "span", "pitch_angle"]
    for bad, what in [("mass=0.4:0.3 g", "LO < HI"), ("wingspan=1:2 mm", "wingspan"), ("mass=0.3 g", "NAME=LO:HI"),
                      ("mass=0.3:0.4 m", "mass"), ("mass0.3:0.4", "NAME=LO:HI")]:
        with pytest.raises(CaseError, match=what):
            with_uncertainty(case, ranges=[bad])
    with pytest.raises(CaseError, match="positive"):
        with_uncertainty(case, sds=["mass=-1 g"])
    dec = samara_nlp.load_case(CASES / "decelerator" / "test6.yaml")
    with pytest.raises(CaseError, match="structural"):
        with_uncertainty(dec, ranges=["mesh.strips=8:12"])


# -- CLI -----------------------------------------------------------------------
def test_cli_json_contract(cli, tmp_path):
    path = small(tmp_path)
    res = cli("uncertainty", path, "--samples", "32", "--seed", "2", "--outputs", "sink_rate_m_s", "cone_angle_deg",
              "--json", "--range", "mass=0.3495:0.3505 g", "--set", "span=36.9 mm")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["model"] == "samara_seed" and d["case"] == "case" and d["converged"] is True
    assert [p["parameter"] for p in d["parameters"]] == ["mass", "lift_slope_2d", "air_density"]
    assert d["samples"]["requested"] == 32 and d["samples"]["converged"] == 32 and d["samples"]["not_converged"] == 0
    assert [o["output"] for o in d["outputs"]] == ["sink_rate_m_s", "cone_angle_deg"]
    for o in d["outputs"]:
        for m in ("linearised", "sampled"):
            assert set(o[m]) >= {"mean", "sd", "p5", "p50", "p95"}
        assert o["sampled"]["n"] == 32
        assert {c["parameter"] for c in o["contributions"]} == {"mass", "lift_slope_2d", "air_density"}
        assert sum(c["share"] for c in o["contributions"]) == pytest.approx(1.0)
    # the same as the API
    case = with_uncertainty(samara_nlp.load_case(path, overrides={"span": "36.9 mm"}), ranges=["mass=0.3495:0.3505 g"])
    api = uncertainty(case, samples=32, seed=2, outputs=["sink_rate_m_s", "cone_angle_deg"]).table
    assert d["outputs"][0]["sampled"]["mean"] == pytest.approx(api["sampled_mean"][0], rel=1e-9)
    assert d["outputs"][1]["linearised"]["sd"] == pytest.approx(api["linear_sd"][1], rel=1e-12)


def test_cli_text_and_samples_table(cli, tmp_path):
    out = tmp_path / "s.parquet"
    res = cli("uncertainty", small(tmp_path), "--samples", "16", "--samples-table", out,
              "--outputs", "sink_rate_m_s")
    assert res.returncode == 0, res.stderr
    assert "lin. sd" in res.stdout and "smp. sd" in res.stdout and "16 converged" in res.stdout
    assert "largest shares" in res.stdout
    df = pd.read_parquet(out)
    assert len(df) == 16 and df["converged"].all() and "sink_rate_m_s" in df and "lift_slope_2d_per_rad" in df


@pytest.mark.parametrize("args, where", [
    ([], "nothing to propagate"),
    (["--range", "mass=0.4:0.3 g"], "LO < HI"),
    (["--range", "nope=1:2"], "nope"),
    (["--samples", "-1"], "--samples"),
    (["--workers", "0"], "--workers"),
    (["--range", "mass=0.3:0.4 g", "--outputs", "nope"], "--outputs"),
    (["--range", "mass=0.3:0.4 g", "--samples-table", "x.txt"], "--samples-table"),
])
def test_cli_bad_input_one_line(cli, args, where):
    res = cli("uncertainty", PRINTED, *args)
    assert res.returncode == 2, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and where in res.stderr and res.stdout == ""


def test_cli_nominal_not_converged(cli, tmp_path):
    doc = yaml.safe_load(small(tmp_path, CONSISTENT).read_text())
    doc["numerics"] = {"method": "newton", "max_iterations": 1}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc))
    res = cli("uncertainty", path, "--json")
    assert res.returncode == 3
    d = json.loads(res.stdout)
    assert d["converged"] is False and d["outputs"] == []


@pytest.mark.slow
def test_cli_workers_equal_serial(cli, tmp_path):
    path = small(tmp_path, rel=1e-2)
    one = json.loads(cli("uncertainty", path, "--samples", "24", "--json").stdout)
    two = json.loads(cli("uncertainty", path, "--samples", "24", "--json", "--workers", "2").stdout)
    assert two["samples"]["converged"] == 24
    for a, b in zip(one["outputs"], two["outputs"]):
        assert b["sampled"]["mean"] == pytest.approx(a["sampled"]["mean"], rel=1e-8, abs=1e-15)
        assert b["sampled"]["sd"] == pytest.approx(a["sampled"]["sd"], rel=1e-6, abs=1e-15)


@pytest.mark.slow
def test_decelerator_linearised_and_sampled_agree():
    """The decelerator (162 unknowns), +/-0.1 % on two assumed values: the two
    estimates agree (a consistency check: the model is still being worked on)."""
    case = samara_nlp.load_case(CASES / "decelerator" / "test6.yaml")
    # only the two small ranges below: drop the plausible ranges the case file gives
    from dataclasses import replace
    case.parameters = {k: replace(v, range=None, sd=None) for k, v in case.parameters.items()}
    case = with_uncertainty(case, ranges=["centerbody.axial_force_coefficient=0.947052:0.948948",
                                          "air_density=1.223775 kg/m^3:1.226225 kg/m^3"])
    system = samara_nlp.build(case)
    sol = samara_nlp.solve(system)
    assert sol.converged, sol.message            # test 6 converges from its estimate (test_decelerator.py)
    out = ["spin_rate_hz", "sink_rate_m_s", "cone_angle_deg"]
    res = uncertainty(case, samples=24, seed=0, outputs=out, system=system, nominal=sol)
    assert res.n_converged == 24
    t = res.table.set_index("output")
    for o in out:
        assert t.loc[o, "sampled_sd"] == pytest.approx(t.loc[o, "linear_sd"], rel=0.05), o
        assert abs(t.loc[o, "sampled_mean"] - t.loc[o, "linear_mean"]) < 0.05 * t.loc[o, "linear_sd"], o


def test_a_drop_case_ranges_of_its_release_state_are_left_out_not_refused(capsys):
    """Every samara_drop case was refused: its release.* ranges (initial states for `simulate`, which the
    equilibrium does not depend on) were called structural. They are left out, and said once each."""
    from samara_nlp.interface.cli import main
    from samara_nlp.studies import uncertainty

    uncertainty._LEFT_OUT.clear()          # said once a process: another test may have said it
    code = main(["uncertainty", str(CASES / "samara_drop" / "A41.yaml"), "--range", "mass=5 g:5.5 g",
                 "--samples", "4", "--json"])
    assert code in (0, 3)
    err = capsys.readouterr().err
    assert err.count("release.cone_angle: its range is left out") == 1 and "structural" not in err, err


def test_uncertainty_json_says_an_incomplete_run_on_stderr(capsys):
    """--json exited 3 with nothing on stderr (the text mode said why)."""
    from samara_nlp.interface.cli import main

    code = main(["uncertainty", str(CASES / "seed001" / "acer_palmatum_printed.yaml"), "--range", "mass=0.33:0.38 g",
                 "--range", "air_density=1.1:1.3 kg/m^3", "--samples", "50", "--json"])
    assert code == 3
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "did not converge" in err, err


def test_samples_that_no_body_has_are_left_out_and_counted():
    # the airplane's assumed ranges let Iz exceed Ix + Iy: such samples were solved and averaged (an audit)
    from samara_nlp.studies.uncertainty import uncertainty

    case = samara_nlp.load_case(CASES / "spinning_airplane" / "model_a_tail3.yaml")
    res = uncertainty(case, samples=40, seed=0)
    bad = res.samples["reason"].astype(str).str.startswith("an impossible body")
    assert res.n_impossible == int(bad.sum()) > 0
    assert not res.samples.loc[bad, "inside_bounds"].any() and not res.samples.loc[bad, "converged"].any()
