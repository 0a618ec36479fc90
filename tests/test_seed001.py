"""The samara-seed model of [samara-flex]: reproduction, derivatives, flexibility."""
import json

import numpy as np
import pandas as pd
import pytest

import samara_nlp
from samara_nlp.numerics.checks import check_jacobian
from samara_nlp.solve import scan

import seed001_numpy
from conftest import CASES

DIR = CASES / "seed001"
PRINTED = DIR / "acer_palmatum_printed.yaml"
CONSISTENT = DIR / "acer_palmatum.yaml"


def solved(path, **overrides):
    case = samara_nlp.load_case(path, overrides=overrides or None)
    system = samara_nlp.build(case)
    return case, system, samara_nlp.solve(system)


def test_printed_reproduces_first_iteration_table():
    """[samara-flex] Table 'First iteration results', from the code's own start."""
    case, system, sol = solved(PRINTED)
    assert sol.converged
    assert list(system.x0) == [1.0, 40.0, 0.5, 0.1]          # App. B vpasolve start
    ref = case.reference["report"].values
    for name, published in ref.items():
        assert round(sol.outputs[name], 3) == pytest.approx(published, abs=1e-12), name
    assert sol.outputs["lift_slope_3d_per_rad"] == pytest.approx(3.13, abs=0.005)   # Fig. 12 caption


@pytest.mark.parametrize("printed", [True, False])
def test_residual_matches_independent_transcription(printed):
    path = PRINTED if printed else CONSISTENT
    system = samara_nlp.build(samara_nlp.load_case(path))
    rng = np.random.default_rng(7)
    _, rs = system.scales()
    for _ in range(20):
        x = np.array([rng.uniform(0.8, 3), rng.uniform(5, 80), rng.uniform(0.05, 0.7), rng.uniform(0.01, 0.6)])
        mine = system.eval_residual(x)
        theirs = seed001_numpy.residual(x, printed)
        assert np.max(np.abs(mine - theirs) / rs) < 1e-10


def test_consistent_formulation_solution():
    case, system, sol = solved(CONSISTENT)
    assert sol.converged
    o = sol.outputs
    # the root is unique in spin rate over [0.05, 10] x the estimate: the torque scan brackets one zero
    roots, _ = scan(system, hold="spin_rate", release="torque",
                                        values=np.asarray(system.hints.scan.grid) * system.x0[system.x_index("spin_rate")])
    assert len(roots) == 1 and roots[0].x["spin_rate"] == pytest.approx(o["spin_rate_rad_s"], rel=1e-9)
    assert 0 < o["induced_velocity_m_s"] < o["sink_rate_m_s"]
    assert o["thrust_n"] == pytest.approx(case["mass"] * case["gravity"], rel=1e-10)
    # independent check of the root
    assert np.max(np.abs(seed001_numpy.residual(sol.x_vec, False)) / system.scales()[1]) < 1e-9


FLEX = [(f, x) for f in ("printed", "consistent") for x in ("rigid", "two_pass", "coupled")]


@pytest.mark.parametrize("formulation, flexibility", FLEX)
def test_exact_jacobian_against_finite_differences(formulation, flexibility):
    case = samara_nlp.load_case(CONSISTENT, overrides={"formulation": formulation, "flexibility": flexibility,
                                                       "youngs_modulus": "1 GPa"})
    system = samara_nlp.build(case)
    sol = samara_nlp.solve(system)
    assert sol.converged
    rng = np.random.default_rng(3)
    xs, _ = system.scales()
    for _ in range(3):
        x = sol.x_vec + 0.05 * xs * rng.standard_normal(system.nx)
        err, exact, _ = check_jacobian(system, x)
        assert err < 1e-6, err
        errp, _, _ = check_jacobian(system, x, wrt="p")
        assert errp < 1e-6, errp
    assert exact.shape == (system.nx, system.nx)


def test_graph_is_built_once_per_structure():
    a = samara_nlp.build(samara_nlp.load_case(PRINTED))
    b = samara_nlp.build(samara_nlp.load_case(PRINTED, overrides={"mass": "0.45 g", "span": "40 mm"}))
    c = samara_nlp.build(samara_nlp.load_case(PRINTED, overrides={"formulation": "consistent"}))
    assert a.residual is b.residual and a.jacobian is b.jacobian
    assert a.residual is not c.residual
    assert a.p0[a.p_index("mass")] != b.p0[b.p_index("mass")]


E_GRID = ["0.1 GPa", "0.5 GPa", "1 GPa", "2 GPa", "5 GPa", "50 GPa", "1000 GPa"]


@pytest.mark.parametrize("path", [PRINTED, CONSISTENT])
def test_youngs_modulus_sweep_limits(path):
    _, _, rigid = solved(path)
    two, coup, tip = [], [], []
    for E in E_GRID:
        _, _, s2 = solved(path, flexibility="two_pass", youngs_modulus=E)
        _, _, sc = solved(path, flexibility="coupled", youngs_modulus=E)
        assert s2.converged and sc.converged
        two.append(s2.outputs["sink_rate_m_s"])
        coup.append(sc.outputs["sink_rate_m_s"])
        tip.append(s2.outputs["tip_deflection_m"])
        # the two-pass rigid block is the rigid solution itself
        assert s2.outputs["rigid_sink_rate_m_s"] == pytest.approx(rigid.outputs["sink_rate_m_s"], rel=1e-9)
    V = rigid.outputs["sink_rate_m_s"]
    dev = np.abs(np.array(two) - V)
    assert np.all(np.diff(dev) < 0)                        # approaches the rigid value as E grows
    assert dev[-1] / V < 1e-4
    tip = np.array(tip)
    assert np.allclose(tip * np.array([float(e.split()[0]) for e in E_GRID]), tip[0] * 0.1, rtol=1e-6)  # delta ~ 1/E
    # coupled and two-pass agree where the deflection is small (they differ at first order in it)
    span = 0.0368
    gap = np.abs(np.array(coup) - np.array(two)) / V
    assert gap[-1] < 1e-4 and tip[-1] / span < 1e-3
    assert np.all(gap[tip / span < 0.03] < 0.005)


def test_flexible_outputs_and_profiles():
    case, system, sol = solved(PRINTED, flexibility="coupled", youngs_modulus="1 GPa")
    assert {"tip_deflection_m", "tip_cone_angle_deg", "sink_rate_m_s", "spin_rate_hz"} <= set(sol.outputs)
    df = system.profile_table(sol.x_vec, sol.p_vec)
    assert isinstance(df, pd.DataFrame) and len(df) == 80
    for c in ("r_m", "chord_m", "alpha_deg", "inflow_angle_deg", "thrust_element_n", "torque_element_n_m",
              "deflection_m"):
        assert c in df
    thrust = np.sum(df["thrust_element_n"] * np.cos(np.radians(df["local_cone_angle_deg"])))
    assert thrust == pytest.approx(sol.outputs["thrust_n"], rel=1e-12)
    assert df["deflection_m"].iloc[-1] == pytest.approx(sol.outputs["tip_deflection_m"], rel=1e-12)
    assert df["torque_element_n_m"].sum() == pytest.approx(0, abs=1e-12)


def test_cli_json_contract(cli):
    res = cli("solve", PRINTED, "--json")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    for key in ("model", "case", "converged", "iterations", "residual_norm", "x", "outputs", "reference"):
        assert key in d
    assert d["model"] == "samara_seed" and d["case"] == "acer_palmatum_printed" and d["converged"] is True
    assert round(d["outputs"]["sink_rate_m_s"], 3) == d["reference"]["report"]["values"]["sink_rate_m_s"]
    assert set(d["x"]) == {"descent_velocity", "spin_rate", "induced_velocity", "cone_angle"}


def test_cli_not_converged_exit_code(cli):
    # Newton alone from the printed start cannot reach the consistent root: exit 3, JSON still printed
    res = cli("solve", CONSISTENT, "--method", "newton", "--json")
    assert res.returncode == 3
    d = json.loads(res.stdout)
    assert d["converged"] is False and d["worst_residuals"][0]["name"] in d["message"]


def test_cli_override_table_and_plot(cli, tmp_path):
    out = tmp_path / "dist.csv"
    res = cli("solve", PRINTED, "--set", 'mass="0.36 g"', "--table", out)
    assert res.returncode == 0 and "sink_rate_m_s" in res.stdout and "report" in res.stdout
    df = pd.read_csv(out)
    assert len(df) == 80 and "alpha_deg" in df
    png = tmp_path / "p.png"
    res = cli("plot", PRINTED, "--out", png)
    assert res.returncode == 0 and png.stat().st_size > 10000
