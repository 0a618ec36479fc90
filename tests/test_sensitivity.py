"""Sensitivities by the implicit function theorem: exact values on a tiny
analytic system, finite differences of re-solved equilibria on the seed-001
cases and the decelerator, and the ``samara sensitivity`` contract."""
import dataclasses
import json

import casadi as ca
import numpy as np
import pytest
import yaml

import samara_nlp
from samara_nlp.core.case import parse_assignments
from samara_nlp.studies.sensitivity import (SingularJacobianError, UnconvergedError, derivatives, reported_parameters,
                                    sensitivity, state_sensitivities, top)
from samara_nlp.solve import SolverError
from samara_nlp.solve.newton import finish
from samara_nlp.core.system import EquilibriumSystem

from conftest import CASES

DIR = CASES / "seed001"
PRINTED = DIR / "acer_palmatum_printed.yaml"
CONSISTENT = DIR / "acer_palmatum.yaml"


def tiny(a=4.0, b=3.0, c=0.0):
    """x0^2 = a, x1 = b x0: x0 = sqrt(a), x1 = b sqrt(a). ``u`` is in p but
    enters nothing; ``c`` is a parameter whose value is 0."""
    x = ca.SX.sym("x", 2)
    p = ca.SX.sym("p", 4)
    a_, b_, u_, c_ = p[0], p[1], p[2], p[3]
    r = ca.vertcat(x[0] ** 2 - a_, x[1] - b_ * x[0])
    y = ca.vertcat(x[0], x[1], x[1] * (1 + c_), x[1] - b_ * x[0])
    return EquilibriumSystem("tiny", x, p, r, x_names=["x0", "x1"], p_names=["a", "b", "u", "c"],
                             r_names=["square", "line"], y=y, y_names=["x0", "x1", "x1c", "zero"],
                             x0=[1.0, 1.0], p0=[a, b, 0.5, c])


def test_tiny_system_exact_values():
    system = tiny()
    sol = samara_nlp.solve(system)
    assert sol.converged
    dxdp, dydp = derivatives(system, sol)
    s = np.sqrt(4.0)
    assert dxdp[:, 0] == pytest.approx([1 / (2 * s), 3 / (2 * s)], rel=1e-14)
    assert dxdp[:, 1] == pytest.approx([0, s], abs=1e-14)
    assert np.all(dxdp[:, 2] == 0) and np.all(dydp[:, 2] == 0)       # u: not in the residual
    assert dydp[2, 3] == pytest.approx(3 * s, rel=1e-14)             # d(x1 (1 + c))/dc = x1
    tab = sensitivity(system, sol)
    row = tab.set_index(["output", "parameter"])
    assert row.loc[("x0", "a"), "elasticity"] == pytest.approx(0.5, rel=1e-14)
    assert row.loc[("x1", "a"), "elasticity"] == pytest.approx(0.5, rel=1e-14)
    assert row.loc[("x1", "b"), "elasticity"] == pytest.approx(1.0, rel=1e-14)
    assert row.loc[("x0", "u"), "derivative"] == 0 and row.loc[("x0", "u"), "elasticity"] == 0
    # c = 0: no elasticity, but the derivative and scaled (= derivative * 0) are given
    assert np.isnan(row.loc[("x1c", "c"), "elasticity"]) and row.loc[("x1c", "c"), "scaled"] == 0
    assert row.loc[("x1c", "c"), "derivative"] == pytest.approx(6.0)
    # an output that is zero at every solution: elasticity NaN throughout
    assert tab[tab.output == "zero"]["elasticity"].isna().all()
    # a system without a case reports all of p, with no provenance
    assert set(tab.parameter) == {"a", "b", "u", "c"} and not tab.assumed.any()
    # ranked per output by |elasticity|, NaN last
    x1 = tab[tab.output == "x1"]
    assert list(x1.parameter[:2]) == ["b", "a"] and list(x1["rank"]) == [1, 2, 3, 4]
    assert len(top(tab, 1)) == 4 and set(top(tab, 1)["rank"]) == {1}


def test_refuses_unconverged_and_singular():
    system = tiny()
    sol = samara_nlp.solve(system)
    bad = dataclasses.replace(sol, converged=False, message="not converged (test)")
    with pytest.raises(UnconvergedError, match="not converged") as err:
        sensitivity(system, bad)
    assert isinstance(err.value, SolverError) and err.value.solution is bad
    # at a = 0 the root x0 = 0 is double: dr/dx singular
    s0 = tiny(a=0.0)
    sing = finish(s0, np.zeros(2), s0.p0, "test", 0, "", 1e-10)
    assert sing.converged
    with pytest.raises(SingularJacobianError, match="singular"):
        sensitivity(s0, sing)


def _fd_check(system, sol, names, rel_step=1e-5):
    """Central differences of re-solved equilibria (warm-started, tight
    tolerance) against the exact dy/dp; errors relative to the largest
    |dy/dp_j p_j| of each output (outputs that are zero to solve accuracy,
    such as a satisfied torque balance, excluded)."""
    _, dydp = derivatives(system, sol)
    cols = [system.p_index(n) for n in reported_parameters(system)]
    ref = np.max(np.abs(dydp[:, cols] * sol.p_vec[cols]), axis=1)
    y0 = np.array([sol.outputs[k] for k in system.y_names])
    keep = ref > 1e-10 * np.maximum(np.abs(y0), 1e-300)
    keep &= ref > 1e-15
    worst = 0.0
    tol = system.case.numerics.get("tolerance", 1e-10) * 1e-2 if system.case else 1e-12
    for n in names:
        j = system.p_index(n)
        h = rel_step * abs(sol.p_vec[j])
        ys = []
        for sgn in (1, -1):
            p = sol.p_vec.copy()
            p[j] += sgn * h
            s = samara_nlp.solve(system, x0=sol.x_vec, p=p, method="newton", tol=max(tol, 1e-13))
            assert s.converged, (n, s.message)
            ys.append(np.array([s.outputs[k] for k in system.y_names]))
        fd = (ys[0] - ys[1]) / (2 * h)
        err = np.abs(fd - dydp[:, j]) * abs(sol.p_vec[j]) / np.where(keep, ref, 1.0)
        worst = max(worst, float(np.max(err[keep])))
    return worst


SEED_VARIANTS = [
    (PRINTED, {}),                                                   # printed, rigid
    (CONSISTENT, {}),                                                # consistent, rigid
    (PRINTED, {"flexibility": "two_pass", "youngs_modulus": "1 GPa"}),
    (CONSISTENT, {"flexibility": "coupled", "youngs_modulus": "1 GPa"}),
]


@pytest.mark.parametrize("path, overrides", SEED_VARIANTS,
                         ids=["printed-rigid", "consistent-rigid", "printed-two_pass", "consistent-coupled"])
def test_against_finite_differences_of_resolved_equilibria(path, overrides):
    case = samara_nlp.load_case(path, overrides=overrides or None)
    system = samara_nlp.build(case)
    sol = samara_nlp.solve(system)
    assert sol.converged
    err = _fd_check(system, sol, reported_parameters(system))
    assert err < 1e-6, err


def test_state_sensitivities_against_finite_differences():
    system = samara_nlp.build(samara_nlp.load_case(CONSISTENT))
    sol = samara_nlp.solve(system)
    dx = state_sensitivities(system, sol)
    assert list(dx.index) == system.x_names and list(dx.columns) == system.p_names
    j = system.p_index("air_density")
    h = 1e-5 * sol.p_vec[j]
    xs = []
    for sgn in (1, -1):
        p = sol.p_vec.copy()
        p[j] += sgn * h
        xs.append(samara_nlp.solve(system, x0=sol.x_vec, p=p, method="newton", tol=1e-13).x_vec)
    fd = (xs[0] - xs[1]) / (2 * h)
    assert np.max(np.abs(fd - dx["air_density"].to_numpy()) / np.abs(fd)) < 1e-6


def _newton_homotopy(system):
    """r(x, p) - (1 - t) r0 with parameters (p, r0, t), at t = 1: the system itself plus unused parameters."""
    import casadi as ca

    g = system.graph
    x, ph = ca.SX.sym("x", g.nx), ca.SX.sym("p", g.np_ + g.nx + 1)
    pb, r0, t = ph[:g.np_], ph[g.np_:g.np_ + g.nx], ph[-1]
    xs, rs = g.scales(pb)
    return samara_nlp.EquilibriumSystem(
        "homotopy", x, ph, g.residual(x, pb) - (1 - t) * r0, x_names=system.x_names,
        p_names=system.p_names + [f"r0.{n}" for n in system.r_names] + ["homotopy.t"], r_names=system.r_names,
        y=g.outputs(x, pb), y_names=system.y_names, x_scale=xs, r_scale=rs, x0=system.x0,
        p0=np.concatenate([system.p0, np.zeros(system.nx), [1.0]]), x_lb=system.x_lb, x_ub=system.x_ub,
        case=system.case)


def test_unused_parameter_has_zero_sensitivity():
    """The Newton-homotopy system r(x, p) - (1 - t) r0 at t = 1 has the
    parameters r0.* in p, which then enter nothing: their sensitivities are
    exactly zero, they are not reported (not case parameters), and the
    reported ones are those of the original system."""
    system = samara_nlp.build(samara_nlp.load_case(CONSISTENT))
    sol = samara_nlp.solve(system)
    # the Newton-homotopy system has the case's p plus r0.* and homotopy.t (not case parameters)
    hom = _newton_homotopy(system)
    hsol = samara_nlp.solve(hom, x0=sol.x_vec)
    assert hsol.converged
    tab = sensitivity(hom, hsol)
    assert set(tab.parameter) == set(system.p_names)
    # at t = 1 the r0 terms are multiplied by 0: their (unreported) derivatives are exactly zero
    _, dydp = derivatives(hom, hsol)
    r0 = [hom.p_index(f"r0.{n}") for n in system.r_names]
    assert np.all(dydp[:, r0] == 0)
    # the same sensitivities as the original system
    base = sensitivity(system, sol).set_index(["output", "parameter"])["derivative"]
    mine = tab.set_index(["output", "parameter"])["derivative"]
    assert np.allclose(mine.loc[base.index], base, rtol=1e-10, atol=0)
    # aspect_ratio depends on the geometry only
    ar = tab[tab.output == "aspect_ratio"].set_index("parameter")["derivative"]
    assert set(ar[ar != 0].index) == {"span", "root_chord"}


def _assumed_case(tmp_path, src=PRINTED, **leaves):
    doc = yaml.safe_load(src.read_text())
    for name, leaf in leaves.items():
        doc["parameters"][name] = leaf
    path = tmp_path / "case.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def test_table_carries_case_metadata(tmp_path):
    path = _assumed_case(tmp_path, air_density={"value": "1.225 kg/m^3", "assumed": "ISA sea level (test)",
                                                "range": ["1.2 kg/m^3", "1.25 kg/m^3"]})
    case = samara_nlp.load_case(path, overrides={"mass": "0.36 g"})
    system = samara_nlp.build(case)
    tab = sensitivity(system, samara_nlp.solve(system), outputs=["sink_rate_m_s"])
    r = tab.set_index("parameter")
    assert list(tab.columns[:3]) == ["output", "parameter", "rank"]
    assert r.loc["air_density", "assumed"] and r.loc["air_density", "kind"] == "assumed"
    assert r.loc["air_density", "provenance"] == "ISA sea level (test)" and r.loc["air_density", "unit"] == "kg/m^3"
    assert r.loc["mass", "kind"] == "override" and not r.loc["mass", "assumed"]
    assert r.loc["mass", "value"] == pytest.approx(0.36e-3)
    assert r.loc["span", "kind"] == "source" and r.loc["span", "unit"] == "m"
    with pytest.raises(KeyError, match="no output"):
        sensitivity(system, samara_nlp.solve(system), outputs=["nope"])


# -- CLI ----------------------------------------------------------------------
def test_cli_json_contract(cli, tmp_path):
    path = _assumed_case(tmp_path, air_density={"value": "1.225 kg/m^3", "assumed": "ISA (test)",
                                                "range": ["1.2 kg/m^3", "1.25 kg/m^3"]})
    res = cli("sensitivity", path, "--json", "--top", "3", "--outputs", "sink_rate_m_s", "cone_angle_deg",
              "--set", "mass=0.36 g")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["model"] == "samara_seed" and d["case"] == "case" and d["converged"] is True
    rows = d["sensitivities"]
    assert {r["output"] for r in rows} == {"sink_rate_m_s", "cone_angle_deg"} and len(rows) == 6
    for r in rows:
        for key in ("output", "parameter", "derivative", "elasticity", "assumed", "scaled", "rank", "unit",
                    "provenance"):
            assert key in r
    # the parameter names are the ones --set takes, and agree with the API
    case = samara_nlp.load_case(path, overrides={"mass": "0.36 g"})
    system = samara_nlp.build(case)
    api = top(sensitivity(system, samara_nlp.solve(system), outputs=["sink_rate_m_s", "cone_angle_deg"]), 3)
    assert [(r["output"], r["parameter"]) for r in rows] == list(zip(api.output, api.parameter))
    assert [r["elasticity"] for r in rows] == pytest.approx(list(api.elasticity), rel=1e-12)
    for r in rows:
        assert r["assumed"] == (r["parameter"] == "air_density")
    for r in {r["parameter"]: r for r in rows}.values():   # as --set reads them
        item = f"{r['parameter']}={r['value']}" + (f" {r['unit']}" if r["unit"] else "")
        again = samara_nlp.load_case(path, overrides=parse_assignments([item]), origin="--set")
        assert again[r["parameter"]] == pytest.approx(r["value"], rel=1e-12)


def test_cli_text_flags_assumed(cli, tmp_path):
    path = _assumed_case(tmp_path, air_density={"value": "1.225 kg/m^3", "assumed": "ISA (test)",
                                                "range": ["1.2 kg/m^3", "1.25 kg/m^3"]})
    res = cli("sensitivity", path, "--outputs", "sink_rate_m_s", "torque_n_m")
    assert res.returncode == 0, res.stderr
    assert "* air_density" in res.stdout and "largest assumed: air_density" in res.stdout
    assert "elasticity undefined" in res.stdout      # the torque balance is zero at the solution
    res = cli("sensitivity", path, "--outputs", "sink_rate_m_s", "--assumed", "--markdown", "--top", "2")
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().splitlines()
    assert lines[0].startswith("| output") and len(lines) == 3       # header, rule, the one assumed value
    cells = [c.strip() for c in lines[2].strip("|").split("|")]
    system = samara_nlp.build(samara_nlp.load_case(path))
    full = sensitivity(system, samara_nlp.solve(system), outputs=["sink_rate_m_s"]).set_index("parameter")
    assert cells[:4] == ["sink_rate_m_s", str(full.loc["air_density", "rank"]), "`air_density`", "assumed"]


@pytest.mark.parametrize("args, where", [
    (["--outputs", "nope"], "--outputs"),
    (["--top", "0"], "--top"),
    (["--top", "three"], "--top"),
    (["--set", "mass=3 m"], "mass"),
    (["--set", "wingspan=3 mm"], "wingspan"),
])
def test_cli_bad_input_one_line(cli, args, where):
    res = cli("sensitivity", PRINTED, *args)
    assert res.returncode == 2
    assert len(res.stderr.strip().splitlines()) == 1 and where in res.stderr and res.stdout == ""


def test_cli_missing_case_and_not_converged(cli, tmp_path):
    res = cli("sensitivity", tmp_path / "nope.yaml")
    assert res.returncode == 2 and "no such file" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    doc = yaml.safe_load(CONSISTENT.read_text())
    doc["numerics"] = {"method": "newton", "max_iterations": 1}
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(doc))
    res = cli("sensitivity", bad, "--json")
    assert res.returncode == 3
    d = json.loads(res.stdout)
    assert d["converged"] is False and d["sensitivities"] == [] and d["worst_residuals"]


# -- the decelerator (162 unknowns): consistency of the two estimates
@pytest.fixture(scope="module")
def test6():
    case = samara_nlp.load_case(CASES / "decelerator" / "test6.yaml")
    system = samara_nlp.build(case)
    sol = samara_nlp.solve(system)
    assert sol.converged, sol.message            # test 6 converges from its estimate (test_decelerator.py)
    return system, sol


def test_decelerator_against_finite_differences(test6):
    """About 12 s, most of it the cold solve: under the ~30 s limit for a default test."""
    system, sol = test6
    tab = sensitivity(system, sol)
    # internal homotopy parameters are not reported
    assert set(tab.parameter) == set(reported_parameters(system)) == set(system.case.parameters) & set(system.p_names)
    assert not any(n.startswith("homotopy.") for n in tab.parameter)
    names = ["centerbody.axial_force_coefficient", "air_density", "tip_mass.weight", "wing.attachment_radius"]
    _, dydp = derivatives(system, sol)
    keys = [system.y_names.index(k) for k in ("spin_rate_hz", "sink_rate_m_s", "cone_angle_deg")]
    for n in names:
        j = system.p_index(n)
        h = 1e-5 * abs(sol.p_vec[j])
        ys = []
        for sgn in (1, -1):
            p = sol.p_vec.copy()
            p[j] += sgn * h
            s = samara_nlp.solve(system, x0=sol.x_vec, p=p, method="newton")
            assert s.converged, (n, s.message)
            ys.append(np.array([s.outputs[k] for k in system.y_names]))
        fd = (ys[0] - ys[1]) / (2 * h)
        for i in keys:
            scale = np.max(np.abs(dydp[i, [system.p_index(m) for m in reported_parameters(system)]]
                                  * sol.p_vec[[system.p_index(m) for m in reported_parameters(system)]]))
            assert abs(fd[i] - dydp[i, j]) * abs(sol.p_vec[j]) < 1e-6 * scale, (n, system.y_names[i])
