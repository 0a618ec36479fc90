"""The samara-wing decelerator of [decelerator-FE] (seed 000)."""
import json

import numpy as np
import pytest

import samara_nlp
from samara_nlp.numerics.checks import check_jacobian

from conftest import CASES

DIR = CASES / "decelerator"
TEST6 = DIR / "test6.yaml"
SLUG_FT2, LB, IN = 14.593902937 * 0.3048 ** 2, 0.45359237, 0.0254
# the model before issue 16: the seed's equal weights and tension-only cords, Sheldahl & Klimas c_l and c_d,
# the uniform-rod tip inertia (tests that pin its numbers run on it)
PREVIOUS = {"fabric.membrane": "cord_net", "fabric.weights": "seed", "fabric.compressive_stiffness_ratio": 0,
            "section.table": "sheldahl_klimas", "tip_mass.inertia": "uniform_rod"}


@pytest.fixture(scope="module")
def test6():
    case = samara_nlp.load_case(TEST6)
    system = samara_nlp.build(case)
    sol = samara_nlp.solve(system)
    assert sol.converged, sol.message
    return case, system, sol


@pytest.fixture(scope="module")
def previous6():
    case = samara_nlp.load_case(TEST6, overrides=PREVIOUS)
    system = samara_nlp.build(case)
    sol = samara_nlp.solve(system)
    assert sol.converged, sol.message
    return case, system, sol


def test_previous_model_numbers_are_reproduced(previous6):
    """The options reproduce the model before issue 16 at the seed's mesh (README: 8.9447 Hz, 113.918 ft/s,
    18.1721 deg, rod roll 14.2 deg) and the seed's flap angle of that state."""
    o = previous6[2].outputs
    assert o["spin_rate_hz"] == pytest.approx(8.9447, abs=1e-3)
    assert o["sink_rate_ft_s"] == pytest.approx(113.918, abs=1e-2)
    assert o["cone_angle_deg"] == pytest.approx(18.1721, abs=1e-3)
    assert o["tip_rod_roll_deg"] == pytest.approx(14.24, abs=0.01)
    assert o["tip_flap_angle_deg"] == pytest.approx(29.36, abs=0.01)      # the seed's 32.8 is this quantity


def test_unknowns_and_residuals_follow_the_seed():
    case = samara_nlp.load_case(TEST6)
    s = samara_nlp.build(case)
    Nc, Ns = 10, 5
    assert s.nx == 3 * Nc * Ns + 12                           # N_T = 3 N_f + 12
    assert s.x_names[:6] == ["tip.x1", "tip.y1", "tip.z1", "tip.flap", "tip.twist", "tip.yaw"]
    assert s.x_names[-6:] == ["delta_X", "delta_Y", "sink_rate", "omega_x1", "omega_y1", "omega_z1"]
    assert s.r_names[:6] == ["tip.force_X", "tip.force_Y", "tip.force_Z", "tip.moment_x2", "tip.moment_y2",
                             "tip.moment_z2"]
    assert s.r_names[-6:] == ["centerbody.force_X", "centerbody.force_Y", "centerbody.force_Z",
                              "centerbody.moment_x1", "centerbody.moment_y1", "centerbody.moment_z1"]
    assert len(set(s.r_names)) == s.nx


def test_geometry_rules_of_the_case_files():
    """Each derived number follows its stated rule (uniform solid cylinder, root on the upper rim)."""
    for name in ("test6", "test1"):
        case = samara_nlp.load_case(DIR / f"{name}.yaml")
        m, Ir, Ip = case["centerbody.weight"], case["centerbody.roll_inertia"], case["centerbody.pitch_inertia"]
        d = np.sqrt(8 * Ir / m)
        L = np.sqrt(12 * (Ip / m - d ** 2 / 16))
        assert case["centerbody.diameter"] == pytest.approx(d, rel=1e-3)
        assert case["centerbody.length"] == pytest.approx(L, rel=1e-3)
        assert case["wing.attachment_radius"] == pytest.approx(d / 2, rel=1e-3)
        assert case["wing.attachment_height"] == pytest.approx(L - case["centerbody.cg_height"], rel=1e-3)
        assert case.parameters["centerbody.diameter"].assumed
    case = samara_nlp.load_case(TEST6)
    assert case["centerbody.weight"] == pytest.approx(31.4 * LB)                  # Table 1
    assert case["centerbody.roll_inertia"] == pytest.approx(0.0461 * SLUG_FT2)
    assert case["wing.chord"] == pytest.approx(7.2 * IN) and case["wing.span"] == pytest.approx(16.5 * IN)
    assert case["tip_mass.cg_chord_fraction"] == pytest.approx(0.356)              # Table 2


@pytest.mark.parametrize("cp_law, outer", [("tn3361", "omega_components"), ("khan_nahon", "spin_cone_roll")])
def test_exact_jacobian_against_finite_differences(cp_law, outer):
    case = samara_nlp.load_case(TEST6, overrides={"mesh.strips": 3, "mesh.chord_nodes": 3, "cp_law": cp_law,
                                                  "outer_unknowns": outer, "fabric.slack_strain_width": 1e-3,
                                                  "tip_mass.crossflow_drag_coefficient": 1.2})
    s = samara_nlp.build(case)
    rng = np.random.default_rng(5)
    xs, _ = s.scales()
    # chordwise strains of +-1e-3 at most: both sides of the (smoothed) slack switch are sampled
    x = s.x0 + 1e-4 * xs * rng.standard_normal(s.nx)
    err, J, _ = check_jacobian(s, x)
    assert err < 1e-5, err
    errp, _, _ = check_jacobian(s, x, wrt="p")
    assert errp < 1e-5, errp
    assert J.shape == (s.nx, s.nx)


def test_jacobian_is_sparse():
    """Nonzeros grow like the number of unknowns, not its square."""
    nnz, n = [], []
    for Nc, Ns in ((10, 5), (20, 10)):
        s = samara_nlp.build(samara_nlp.load_case(TEST6, overrides={"mesh.strips": Nc, "mesh.chord_nodes": Ns}))
        nnz.append(s.jacobian(s.x0, s.p0).nnz())
        n.append(s.nx)
    assert nnz[1] / nnz[0] < 1.6 * n[1] / n[0], (nnz, n)
    assert nnz[1] < 0.1 * n[1] ** 2


def test_test6_converges_from_the_estimate_alone(test6):
    case, system, sol = test6
    o = sol.outputs
    assert sol.residual_norm <= 1e-9
    # the seed's Table 3 (measured): the model should land in the neighbourhood (see README for deviations)
    meas = case.reference["measured"].values
    assert abs(o["sink_rate_ft_s"] - meas["sink_rate_ft_s"]) / meas["sink_rate_ft_s"] < 0.15
    assert 0.5 < o["spin_rate_hz"] / meas["spin_rate_hz"] < 1.5
    assert 5 < o["cone_angle_deg"] < 60


def test_global_balance_at_the_solution(test6):
    """External vertical forces cancel; horizontal ones equal M a_cm (cord forces are internal)."""
    _, _, sol = test6
    o = sol.outputs
    W, M, Om = o["total_weight_n"], o["total_mass_kg"], o["spin_rate_rad_s"]
    assert o["aero_force_Z_n"] == pytest.approx(W, rel=1e-9)
    for axis in ("X", "Y"):
        a_cm = -Om ** 2 * (o[f"mass_center_{axis}_m"] - o[f"spin_axis_{axis}_m"])
        assert o[f"aero_force_{axis}_n"] == pytest.approx(M * a_cm, abs=1e-8 * W)
    assert o["total_thrust_n"] == pytest.approx(W, rel=1e-9)


def test_seed_start_reaches_the_same_solution(test6):
    _, _, sol = test6
    case = samara_nlp.load_case(DIR / "test6_seed_start.yaml")
    s = samara_nlp.build(case)
    w = s.x0[-3:]
    assert np.allclose(w, [4.68, -28.5, 63.0]) and s.x0[-4] == pytest.approx(103 * 0.3048)
    sol2 = samara_nlp.solve(s)
    assert sol2.converged
    assert np.allclose(sol2.x_vec, sol.x_vec, rtol=1e-6, atol=1e-9)


def test_smoothing_width_does_not_move_the_answer(test6):
    _, system, sol = test6
    base = np.array([sol.outputs[k] for k in ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg")])
    for width in (1e-6, 1e-8):
        s = system.with_parameters({"fabric.slack_strain_width": width})
        alt = samara_nlp.solve(s, x0=sol.x_vec)
        assert alt.converged
        other = np.array([alt.outputs[k] for k in ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg")])
        assert np.max(np.abs(other - base) / base) < 1e-3


def test_residual_compressive_stiffness_does_not_move_the_answer(test6):
    """The slack cords' residual stiffness over its range (0 .. 1e-5 of the taut one; the default 1e-6)."""
    _, system, sol = test6
    keys = ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg")
    for eta in (0.0, 1e-5):
        alt = samara_nlp.solve(system.with_parameters({"fabric.compressive_stiffness_ratio": eta}), x0=sol.x_vec)
        assert alt.converged
        for k in keys[:2]:
            assert alt.outputs[k] == pytest.approx(sol.outputs[k], rel=3e-3), (eta, k)
        assert alt.outputs["cone_angle_deg"] == pytest.approx(sol.outputs["cone_angle_deg"], abs=0.3), eta


@pytest.mark.slow
@pytest.mark.parametrize("membrane", ["tension_field", "woven"])
def test_membrane_smoothing_width_does_not_move_the_answer(membrane):
    """The wrinkling membranes' switches (principal strains, slack, wrinkled) smoothed over 1e-7 of strain:
    a tenth or ten times that gives the same equilibrium (6 x 4 mesh)."""
    case = samara_nlp.load_case(TEST6, overrides={"fabric.membrane": membrane, "mesh.strips": 6,
                                                  "mesh.chord_nodes": 4})
    s = samara_nlp.build(case)
    sol = samara_nlp.solve(s)
    assert sol.converged, sol.message
    keys = ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg", "tip_twist_angle_deg")
    for width in (1e-8, 1e-6):
        alt = samara_nlp.solve(s.with_parameters({"fabric.slack_strain_width": width}), x0=sol.x_vec)
        assert alt.converged, (width, alt.message)
        for k in keys:
            assert alt.outputs[k] == pytest.approx(sol.outputs[k], rel=1e-3, abs=1e-3), (width, k)


def test_inner_outer_and_auto_agree(test6):
    _, system, sol = test6
    io = samara_nlp.solve(system, method="inner_outer")
    assert io.converged and np.allclose(io.x_vec, sol.x_vec, rtol=1e-6, atol=1e-9)


def test_global_homotopy_reaches_the_same_root(previous6):
    _, system, sol = previous6
    gh = samara_nlp.solve(system, method="homotopy")
    assert gh.converged and np.allclose(gh.x_vec, sol.x_vec, rtol=1e-6, atol=1e-9)


def test_global_homotopy_finds_a_second_equilibrium_of_the_default(test6):
    """The default model has (at least) two equilibria for test 6: the homotopy's path reaches the other,
    a real root (every residual re-checked), spinning faster with a larger cone."""
    _, system, sol = test6
    gh = samara_nlp.solve(system, method="homotopy")
    assert gh.converged and gh.residual_norm <= 1e-9
    assert not np.allclose(gh.x_vec, sol.x_vec, rtol=1e-3)
    assert gh.outputs["spin_rate_hz"] > 1.5 * sol.outputs["spin_rate_hz"]


@pytest.mark.parametrize("which", ["test6", "previous6"])
def test_outer_unknown_forms_agree(which, request):
    from samara_nlp.models.decelerator.start import to_outer

    case, _, sol = request.getfixturevalue(which)
    s = samara_nlp.build(case.with_overrides({"outer_unknowns": "spin_cone_roll"}))
    alt = samara_nlp.solve(s, x0=to_outer(sol.x_vec, "spin_cone_roll"))        # the same point, other unknowns
    assert alt.converged
    for k in ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg", "tip_twist_angle_deg"):
        assert alt.outputs[k] == pytest.approx(sol.outputs[k], rel=1e-6)
    if which == "previous6":                 # and from the estimate alone, the same root
        alt = samara_nlp.solve(s)
        assert alt.converged and alt.outputs["spin_rate_hz"] == pytest.approx(sol.outputs["spin_rate_hz"], rel=1e-6)


def test_structure_changes_rebuild_only_once():
    a = samara_nlp.build(samara_nlp.load_case(TEST6))
    b = samara_nlp.build(samara_nlp.load_case(TEST6, overrides={"tip_mass.cg_chord_fraction": "30 percent"}))
    c = samara_nlp.build(samara_nlp.load_case(TEST6, overrides={"mesh.strips": "6"}))
    assert a.residual is b.residual and a.residual is not c.residual and c.nx == 3 * 30 + 12


def test_strip_table_and_plot(test6, cli, tmp_path):
    _, system, sol = test6
    df = system.profile_table(sol.x_vec, sol.p_vec)
    assert len(df) == 10 and {"alpha_deg", "cl", "cd", "V_N_m_s", "V_T_m_s", "twist_deg"} <= set(df.columns)
    assert df["alpha_deg"].between(0, 180).all()
    png = tmp_path / "t6.png"
    res = cli("plot", TEST6, "--out", png)
    assert res.returncode == 0 and png.stat().st_size > 20000


def test_node_and_strip_tables_from_the_cli(test6, cli, tmp_path):
    import pandas as pd

    _, system, sol = test6
    nodes, strips = tmp_path / "nodes.csv", tmp_path / "strips.csv"
    res = cli("solve", TEST6, "--nodes", nodes, "--table", strips)
    assert res.returncode == 0, res.stderr
    df = pd.read_csv(nodes)
    assert list(df.columns) == ["strip", "chord_node", "x1_m", "y1_m", "z1_m"] and len(df) == 50
    # node [3, 2] is the solution's unknowns node[3,2].x1 .. z1
    row = df[(df.strip == 3) & (df.chord_node == 2)].iloc[0]
    i = system.x_index("node[3,2].x1")
    assert np.allclose([row.x1_m, row.y1_m, row.z1_m], sol.x_vec[i:i + 3])
    assert len(pd.read_csv(strips)) == 10
    res = cli("solve", CASES / "seed001" / "acer_palmatum.yaml", "--nodes", nodes)
    assert res.returncode == 2 and "no mesh nodes" in res.stderr and "Traceback" not in res.stderr


@pytest.mark.slow
def test_no_equilibrium_is_reported_not_hidden():
    """Test 3b (tip c.g. at 28.2 %): the estimate, the inner/outer scheme, the homotopy and the spin-rate scan
    find no root; the failure names the worst equations, and the case's `numerics: time_budget` stops the chain
    (the scan walked for a quarter of an hour without it; see docs/decelerator.md)."""
    import time

    case = samara_nlp.load_case(DIR / "test3b.yaml")
    limit = case.numerics["time_budget"]
    t0 = time.monotonic()
    sol = samara_nlp.solve(samara_nlp.build(case))
    elapsed = time.monotonic() - t0
    if sol.converged:          # a better solver may one day find it: then it must be a real root
        assert sol.residual_norm <= 1e-9
    else:
        assert "centerbody" in sol.message and "not converged" in sol.message
        # past its budget the chain says so (no bound on the time itself: that is the machine's speed;
        # tests/test_interrupts.py checks the budget with a fake clock)
        assert "time budget" in sol.message or elapsed < limit


@pytest.mark.slow
def test_validate_command(cli):
    res = cli("validate", DIR / "test4.yaml", DIR / "test6.yaml", "--json")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert {r["case"] for r in d["runs"]} == {"test4", "test6"} and all(r["converged"] for r in d["runs"])
    rows = {r["reference"]: r for r in d["results"] if r["case"] == "test6" and r["output"] == "spin_rate_hz"}
    assert rows["calculated"]["reference_value"] == 12.38 and rows["measured"]["reference_value"] == 10.8
    assert rows["measured"]["unit"] == "Hz" and d["schema_version"] == 1


@pytest.mark.slow
def test_validate_score(cli, tmp_path):
    """--score: the seed reproduction and the converged-mesh default beside the case files and the seed's
    calculated column, mean and worst |computed - measured| / measured, in the JSON under `score`."""
    from samara_nlp.models.decelerator import SCORES

    out = tmp_path / "score.json"
    res = cli("validate", DIR / "test4.yaml", DIR / "test6.yaml", DIR / "test3b.yaml", "--score", "--json",
              "--out", out)
    d = json.loads(res.stdout)
    sc = d["score"]
    assert sc["cases"] == ["test4", "test6"]                      # 3b says score: false
    assert set(sc["columns"]) == {"case files", "published: calculated", *SCORES}
    calc = sc["columns"]["published: calculated"]["spin_rate_hz"]
    # Table 3: test 4 9.37 / 9.07, test 6 12.38 / 10.8
    errs = [abs(9.37 - 9.07) / 9.07, abs(12.38 - 10.8) / 10.8]
    assert calc["mean_pct"] == pytest.approx(100 * np.mean(errs)) and calc["worst_case"] == "test6"
    for label in SCORES:
        col = sc["columns"][label]
        assert all(col[o]["n"] == 2 for o in ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg"))
        rows = [r for r in d["results"] if r["variant"] == label and r["output"] == "sink_rate_ft_s"
                and r["reference"] == "measured"]
        mine = [abs(r["computed"] - r["reference_value"]) / r["reference_value"] for r in rows]
        assert col["sink_rate_ft_s"]["worst_pct"] == pytest.approx(100 * max(mine))
    assert json.loads(out.read_text())["score"] == sc


@pytest.mark.slow
@pytest.mark.parametrize("name", ["test1", "test3", "test4", "test5", "test6", "test8", "test9"])
def test_table2_articles_converge_from_the_estimate(name):
    sol = samara_nlp.solve(samara_nlp.build(samara_nlp.load_case(DIR / f"{name}.yaml")))
    assert sol.converged, sol.message


def _mesh_solution(Nc, Ns, over=PREVIOUS):
    # from the case alone: finer meshes are started from the halved mesh's solution (start.initialise)
    case = samara_nlp.load_case(TEST6, overrides={**over, "mesh.strips": Nc, "mesh.chord_nodes": Ns})
    return samara_nlp.solve(samara_nlp.build(case))


def test_spanwise_refinement_from_the_seed_mesh(test6):
    """20 x 5 is started from the 10 x 5 solution; ten strips already resolve the span."""
    coarse = test6[2]
    fine = _mesh_solution(20, 5, {})
    assert fine.converged, fine.message
    for k in ("spin_rate_hz", "sink_rate_ft_s"):
        assert abs(fine.outputs[k] / coarse.outputs[k] - 1) < 0.005, k


@pytest.mark.slow
def test_mesh_refinement_20x10():
    coarse = _mesh_solution(10, 5)
    fine = _mesh_solution(20, 10)
    assert coarse.converged and fine.converged, fine.message
    # with the seed's equal weights the 10 x 5 mesh is not converged: spin and sink move by several per cent
    for k in ("spin_rate_hz", "sink_rate_ft_s"):
        change = abs(fine.outputs[k] - coarse.outputs[k]) / coarse.outputs[k]
        assert 0.01 < change < 0.2, (k, change)


@pytest.mark.slow
def test_tributary_weights_converge_in_the_chord_nodes():
    """The audit's finding 1, measured: with tributary weights (no hem, Sheldahl & Klimas, the uniform rod:
    the previous model with only the weights changed) the spin rate is within 0.5 % from 5 chord nodes on
    and the sink within 1.5 % from 10 (10 x 5 ... 10 x 20); with the seed's weights it moves by 7 %."""
    trib = dict(PREVIOUS, **{"fabric.weights": "tributary", "fabric.hem_width": "0 in"})
    sols = [_mesh_solution(10, n, trib) for n in (5, 10, 20)]
    assert all(s.converged for s in sols)
    spin = [s.outputs["spin_rate_hz"] for s in sols]
    sink = [s.outputs["sink_rate_ft_s"] for s in sols]
    assert max(spin) / min(spin) - 1 < 0.005
    assert abs(sink[2] / sink[1] - 1) < 0.015
    seed = [_mesh_solution(10, n) for n in (5, 20)]
    assert seed[0].outputs["spin_rate_hz"] / seed[1].outputs["spin_rate_hz"] - 1 > 0.06


@pytest.mark.slow
def test_mesh_refinement_40x20():
    """40 x 20 (2412 unknowns) from the case alone, and the chord nodes, not the strips, move the answer:
    40 x 20 agrees with 10 x 20 much better than with 20 x 10."""
    fine = _mesh_solution(40, 20)
    assert fine.converged, fine.message
    same_chord = _mesh_solution(10, 20)
    half = _mesh_solution(20, 10)
    assert same_chord.converged and half.converged
    for k in ("spin_rate_hz", "sink_rate_ft_s"):
        assert abs(fine.outputs[k] / same_chord.outputs[k] - 1) < 0.01, k
    assert fine.outputs["sink_rate_ft_s"] / half.outputs["sink_rate_ft_s"] - 1 > 0.02


@pytest.mark.slow
def test_mesh_refinement_160x80():
    """160 x 80 (38 412 unknowns) from the case alone converges (it stalled and ended at exit 3 after 687 s:
    the full system's narrowing crawls there and the inner problem's replaces it), within the issue's
    measured mesh convergence of 80 x 40: 0.05 % spin, 0.3 % sink (0.30 % measured), 0.4 deg cone. About
    5 minutes and 2 GB."""
    fine = _mesh_solution(160, 80, {})
    coarse = _mesh_solution(80, 40, {})
    assert fine.converged and coarse.converged, fine.message
    assert abs(fine.outputs["spin_rate_hz"] / coarse.outputs["spin_rate_hz"] - 1) < 5e-4
    assert abs(fine.outputs["sink_rate_ft_s"] / coarse.outputs["sink_rate_ft_s"] - 1) < 3.5e-3
    assert abs(fine.outputs["cone_angle_deg"] - coarse.outputs["cone_angle_deg"]) < 0.4


def _sparse_factorisations(run):
    from samara_nlp.numerics.linalg import factorizations

    before = factorizations()["sparse"]
    out = run()
    return out, factorizations()["sparse"] - before


def test_refined_start_factorisations_20x10():
    """Mesh sequencing's cost, counted, not timed (issue 30): test 6 at 20 x 10 from the case alone takes at
    most 200 sparse LU factorisations (all at 20 x 10: 10 x 5 is dense; 185 measured, 181 before the inner
    problem was narrowed to 3e-5 in two steps for 160 x 80); the refined start
    before the cut (the full system at a 1e-4 switch, six narrowing steps of up to 30 iterations) took 363,
    250 with the homotopy's step doubling after its start and after hard steps, 217 with the points before
    the case's switch width solved to 1e-9. And it lands on the root that recipe reaches from the same
    interpolated 10 x 5 solution."""
    from samara_nlp.core import Stage, StartStep
    from samara_nlp.models.decelerator import start as dstart
    from samara_nlp.solve.start import run_start

    case = samara_nlp.load_case(TEST6, overrides={"mesh.strips": 20, "mesh.chord_nodes": 10})
    fine = samara_nlp.build(case)
    sol, used = _sparse_factorisations(lambda: samara_nlp.solve(fine))
    assert sol.converged, sol.message
    assert used <= 200, used

    before = (StartStep("newton", problem="inner", set={"fabric.slack_strain_width": lambda P: 1e-4}),
              StartStep("inner_outer", max_iter=40),
              StartStep("homotopy", stages=(Stage({"fabric.slack_strain_width": (
                  None, lambda P: P["fabric.slack_strain_width"])}, steps=6, geometric=True),)))
    coarse_case = case.with_overrides({"mesh.strips": 10, "mesh.chord_nodes": 5}, origin="test")
    coarse = samara_nlp.build(coarse_case)
    c = samara_nlp.solve(coarse)
    x, done = run_start(fine, fine.p0, before, dstart.interpolate_start(coarse, c.x_vec, fine))
    old = samara_nlp.solve(fine, x0=x, method="newton")
    assert done == 3 and old.converged, old.message
    for k in ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg", "tip_twist_angle_deg"):
        assert sol.outputs[k] == pytest.approx(old.outputs[k], rel=1e-7), k


@pytest.mark.slow
def test_refined_start_factorisations_40x20():
    """40 x 20 from the case alone (20 x 10, then 40 x 20): at most 340 sparse factorisations (308 measured;
    639 before the cut, 436 before the homotopy's step rule, 370 with the wide-switch points solved to
    1e-9), on the root of docs/decelerator.md's mesh study (spin 8.2893 Hz, sink 124.752 ft/s)."""
    case = samara_nlp.load_case(TEST6, overrides={"mesh.strips": 40, "mesh.chord_nodes": 20})
    sol, used = _sparse_factorisations(lambda: samara_nlp.solve(samara_nlp.build(case)))
    assert sol.converged, sol.message
    assert used <= 340, used
    assert sol.outputs["spin_rate_hz"] == pytest.approx(8.2893, abs=5e-5)
    assert sol.outputs["sink_rate_ft_s"] == pytest.approx(124.752, abs=5e-4)


def test_watchdog_newton_takes_the_full_steps(test6):
    """From a start with the cone raised 1/3 deg and the rates 1 %, the inner problem solved: the monotone
    line search crawls along the stiff cords' valley, the watchdog's relaxed full steps go straight in."""
    from samara_nlp.solve import newton
    from samara_nlp.solve import Stage, homotopy

    _, system, sol = test6
    x = sol.x_vec.copy()
    w = x[-3:]
    Om, th, ph = np.linalg.norm(w) * 1.01, np.arctan2(np.hypot(w[0], w[1]), w[2]) + np.radians(1 / 3), np.arctan2(w[0], w[1])
    x[-3:] = Om * np.array([np.sin(th) * np.sin(ph), np.sin(th) * np.cos(ph), np.cos(th)])
    x[-4] *= 1.01
    hold, release = list(system.hints.inner.hold), list(system.hints.inner.release)
    inner = system.hold(hold, release)
    hi = [system.x_index(n) for n in hold]
    keep = [i for i in range(system.nx) if i not in hi]
    res = homotopy(inner, [Stage({"fabric.slack_strain_width": (1e-4, 1e-7)}, steps=6, geometric=True)],
                   x[keep], np.concatenate([system.p0, x[hi]]), tol=1e-9)
    assert res.converged
    x[keep] = res.solution.x_vec
    monotone = newton(system, x, system.p0, tol=1e-9, watchdog=0)
    watched = newton(system, x, system.p0, tol=1e-9, watchdog=3)
    assert watched.converged and np.allclose(watched.x_vec, sol.x_vec, rtol=1e-6, atol=1e-8)
    assert watched.iterations < 10 and (not monotone.converged or monotone.iterations > 2 * watched.iterations)


@pytest.mark.slow
def test_validate_journal_survives_an_interrupt(tmp_path):
    """An interrupted validate keeps the cases it solved; --resume reuses them (a real SIGINT to
    a process; tests/test_interrupts.py interrupts each phase in process, in the fast suite)."""
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "v.json"
    journal = tmp_path / "v.json.parts" / "cases.jsonl"
    cmd = [sys.executable, "-m", "samara_nlp", "validate", str(DIR / "test4.yaml"), str(DIR / "test6.yaml"),
           str(DIR / "test8.yaml"), "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not (journal.exists() and journal.read_text().count("\n") >= 1) and time.time() - t0 < 120:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    if proc.returncode == 0:
        pytest.skip("validate finished before the interrupt arrived")
    assert proc.returncode == 130 and "--resume" in err and "Traceback" not in err, err
    first = json.loads(journal.read_text().splitlines()[0])
    res = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    runs = json.loads(out.read_text())["runs"]
    assert [r["case"] for r in runs] == ["test4", "test6", "test8"]
    assert runs[0] == first["run"]                  # reused, not solved again
    assert not journal.parent.exists()
    res = subprocess.run(cmd[:-2] + ["--resume"], capture_output=True, text=True)
    assert res.returncode == 2 and "needs --out" in res.stderr


@pytest.mark.parametrize("fine_mesh", [(20, 10), (13, 7)])
def test_mesh_transfer_is_scipys_bilinear_interpolation(test6, fine_mesh):
    """The finer mesh's start (node positions bilinear in span and chord fraction between the attachments
    and the coarse nodes) against scipy's RegularGridInterpolator on the same grid, also for a mesh that is
    not the coarse one halved."""
    from scipy.interpolate import RegularGridInterpolator

    from samara_nlp.models.decelerator import start as dstart

    _, coarse, sol = test6
    Nf, Mf = fine_mesh
    fine = samara_nlp.build(samara_nlp.load_case(TEST6, overrides={"mesh.strips": Nf, "mesh.chord_nodes": Mf}))
    x = np.asarray(sol.x_vec, float)
    got = dstart.interpolate_start(coarse, x, fine)
    Nc, Ns = coarse.info["Nc"], coarse.info["Ns"]
    P = dict(zip(coarse.p_names, coarse.p0))
    c = P["wing.chord"]
    xi = np.linspace(0, 1, Ns)
    root = np.array([[-c / 2 + t * c, P["wing.attachment_radius"], P["wing.attachment_height"]] for t in xi])
    R2 = dstart._rot(x[3], x[4], x[5])
    xcg, a = P["tip_mass.cg_chord_fraction"], P["tip_mass.rod_radius"]
    tip_att = np.array([x[:3] + R2 @ np.array([(t - xcg) * c, -a, 0.0]) for t in xi])
    grid = np.concatenate([root[None], x[6:6 + 3 * Nc * Ns].reshape(Nc, Ns, 3), tip_att[None]])
    span = np.concatenate([[0.0], (np.arange(Nc) + 0.5) / Nc, [1.0]])
    pts = np.array([[(j + 0.5) / Nf, t] for j in range(Nf) for t in np.linspace(0, 1, Mf)])
    want = RegularGridInterpolator((span, xi), grid)(pts).reshape(-1)
    assert got.shape == (fine.nx,)
    np.testing.assert_array_equal(got[6:-6], want)     # to the bit: the path depends on the last bits
    np.testing.assert_array_equal(got[:6], x[:6])
    np.testing.assert_array_equal(got[-6:], x[-6:])
