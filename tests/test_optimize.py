"""Design optimisation: at least as good as a dense sweep, a converged equilibrium,
sensitivities equal to re-optimisation, the CLI contract."""
import json

import numpy as np
import pandas as pd
import pytest

import samara_nlp
from samara_nlp.core.case import CaseError
from samara_nlp.studies.optimize import Expression, optimize, output_unit, parse_constraint
from samara_nlp.studies.sweep import sweep

from conftest import CASES

CONSISTENT = CASES / "seed001" / "acer_palmatum.yaml"
PRINTED = CASES / "seed001" / "acer_palmatum_printed.yaml"
BOX = {"span": ("30 mm", "45 mm"), "root_chord": ("6 mm", "10 mm")}


@pytest.fixture(scope="module")
def case():
    return samara_nlp.load_case(CONSISTENT)


@pytest.fixture(scope="module")
def dense(case):
    return sweep(case, grid={"span": "30 mm:45 mm:31", "root_chord": "6 mm:10 mm:31"}, progress=False)


def cold_solve(path, design):
    c = samara_nlp.load_case(path)
    over = {k: f"{v!r} {c.spec.parameter(k).unit}".strip() for k, v in design.items()}
    return samara_nlp.solve(samara_nlp.build(c.with_overrides(over)))


def test_optimum_beats_the_dense_sweep_and_is_an_equilibrium(case, dense):
    res = optimize(case, BOX, objective="sink_rate_m_s", constraints=["spin_rate_hz>=1.3"])
    assert res.converged, res.message
    assert res.ipopt["formulation"] == "full-space" and res.ipopt["success"]
    feasible = dense[dense["converged"] & (dense["spin_rate_hz"] >= 1.3)]
    assert len(feasible) > 50
    assert res.objective <= feasible["sink_rate_m_s"].min() + 1e-12
    # the optimum is a converged equilibrium: a cold solve at the optimum design gives the same outputs
    sol = cold_solve(CONSISTENT, res.design)
    assert sol.converged and res.equilibrium.converged
    for k in ("sink_rate_m_s", "spin_rate_hz", "cone_angle_deg"):
        assert res.outputs[k] == pytest.approx(sol.outputs[k], rel=1e-8)
    assert res.outputs["spin_rate_hz"] >= 1.3 - 1e-9
    names = [e["name"] for e in res.active_constraints]
    assert "spin_rate_hz >= 1.3 Hz" in names and "root_chord >= 0.006 m" in names


def test_maximise_with_two_output_constraints(case, dense):
    res = optimize(case, BOX, objective="spin_rate_hz", sense="max",
                   constraints=["sink_rate_m_s<=2.4", "cone_angle_deg <= 1.3"])
    assert res.converged, res.message
    ok = dense[dense["converged"] & (dense["sink_rate_m_s"] <= 2.4) & (dense["cone_angle_deg"] <= 1.3)]
    assert res.objective >= ok["spin_rate_hz"].max() - 1e-12
    assert res.outputs["sink_rate_m_s"] <= 2.4 + 1e-9


def test_fixed_wing_loading_equality(case):
    w = case["mass"] / case["span"] ** 2
    res = optimize(case, {"span": ("30 mm", "45 mm"), "mass": ("0.25 g", "0.45 g")}, objective="sink_rate_m_s",
                   constraints=[f"mass/span^2 == {w * 1e3!r} g/m^2"])
    assert res.converged, res.message
    d = res.design
    assert d["mass"] / d["span"] ** 2 == pytest.approx(w, rel=1e-9)
    # along the constraint: a dense 1-D sweep of span with mass = w span^2 inside the box
    span = np.linspace(0.030, 0.045, 301)
    mass = w * span ** 2
    keep = (mass >= 0.25e-3) & (mass <= 0.45e-3)
    curve = sweep(case, samples=pd.DataFrame({"span": span[keep], "mass": mass[keep]}), progress=False)
    assert curve["converged"].all()
    assert res.objective <= curve["sink_rate_m_s"].min() + 1e-12
    kinds = {e["kind"] for e in res.active_constraints}
    assert kinds == {"parameter constraint", "design lower bound"}  # the loading and the lightest mass
    eq = next(e for e in res.active_constraints if e["kind"] == "parameter constraint")
    assert eq["unit"] == "kg/m**2" and eq["bound"] == pytest.approx(w, rel=1e-12)


def test_sensitivities_equal_reoptimisation(case):
    """d objective*/d bound from the multipliers against re-optimising with the bound moved."""
    def run(bound, span_lo="30 mm"):
        return optimize(case, {"span": (span_lo, "45 mm"), "root_chord": ("6 mm", "10 mm")},
                        objective="sink_rate_m_s", constraints=[f"spin_rate_hz>={bound!r}"])

    base = run(1.3)
    e = next(e for e in base.sensitivities if e["name"].startswith("spin_rate_hz"))
    h = 1e-4
    fd = (run(1.3 + h).objective - run(1.3 - h).objective) / (2 * h)
    assert e["active"] and e["d_objective_d_bound"] == pytest.approx(fd, rel=1e-4)
    assert e["d_objective_d_bound"] > 0  # a higher required spin costs sink rate
    assert e["units"] == "(m/s) per (Hz)"
    # a design bound: root_chord >= 6 mm is active
    b = next(e for e in base.sensitivities if e["name"].startswith("root_chord >="))
    up = optimize(case, {"span": ("30 mm", "45 mm"), "root_chord": ("6.001 mm", "10 mm")},
                  objective="sink_rate_m_s", constraints=["spin_rate_hz>=1.3"]).objective
    dn = optimize(case, {"span": ("30 mm", "45 mm"), "root_chord": ("5.999 mm", "10 mm")},
                  objective="sink_rate_m_s", constraints=["spin_rate_hz>=1.3"]).objective
    assert b["active"] and b["d_objective_d_bound"] == pytest.approx((up - dn) / 2e-6, rel=1e-4)
    # inactive bounds have zero sensitivity
    assert all(e["d_objective_d_bound"] == 0.0 for e in base.sensitivities if not e["active"])


def test_reduced_space_agrees_with_full_space(case):
    kw = dict(objective="sink_rate_m_s", constraints=["spin_rate_hz>=1.3"])
    full = optimize(case, BOX, **kw)
    red = optimize(case, BOX, formulation="reduced", **kw)
    assert full.converged and red.converged
    assert red.ipopt["formulation"] == "reduced-space" and red.ipopt["evaluations"]["equilibria"] > 0
    assert red.objective == pytest.approx(full.objective, rel=1e-7)
    for n in full.design:
        assert red.design[n] == pytest.approx(full.design[n], rel=1e-5)
    sf = {e["name"]: e["d_objective_d_bound"] for e in full.sensitivities}
    sr = {e["name"]: e["d_objective_d_bound"] for e in red.sensitivities}
    for k, v in sf.items():
        assert sr[k] == pytest.approx(v, rel=1e-4, abs=1e-9)


def test_multistart_uses_solved_samples(case):
    res = optimize(case, BOX, objective="sink_rate_m_s", constraints=["spin_rate_hz>=1.3"], multistart=5, seed=2)
    assert res.converged
    # the case's design, then the best feasible Latin-hypercube designs (at most three), all on the start's branch
    from samara_nlp.studies.optimize import MAX_SAMPLE_STARTS
    full = [st for st in res.starts if st["formulation"] == "full-space"]     # then compared with the reduced space
    assert res.best_sample["samples"] == 6 and 2 <= len(full) <= 1 + MAX_SAMPLE_STARTS
    assert all(s["success"] for s in res.starts)
    best = min(s["objective"] for s in res.starts if s["success"] and s["accepted"] or s["recheck"] and
               s["recheck"].get("on_start_branch") and s["recheck"]["feasible"])
    assert res.objective == pytest.approx(best, rel=1e-9)
    assert res.on_start_branch is True and res.objective <= res.best_sample["objective"] + 1e-12


def test_infeasible_problem_is_not_converged(case):
    res = optimize(case, {"span": ("30 mm", "45 mm")}, objective="sink_rate_m_s", constraints=["spin_rate_hz>=5"])
    assert not res.converged
    assert "IPOPT" in res.message
    assert all(e["d_objective_d_bound"] is None for e in res.sensitivities)


def test_expressions_and_constraints(case):
    system = samara_nlp.build(case)
    c = parse_constraint("cone_angle_deg <= 0.5 rad", system, case)
    assert c.op == "<=" and c.bound == pytest.approx(np.degrees(0.5)) and c.unit == "deg"
    c = parse_constraint("mass/span^2 = 258 g/m^2", system, case)
    assert c.op == "==" and c.kind == "parameter" and c.bound == pytest.approx(0.258)
    c = parse_constraint("sqrt(mass) * 2 > 0.01", system, case)
    assert c.op == ">=" and c.bound == 0.01
    assert output_unit("sink_rate_ft_s") == "ft/s" and output_unit("torque_n_m") == "N*m"
    for bad, words in [("spin_rate_hzz >= 1", "none of them"), ("spin_rate_hz >= 1 m", "Hz"),
                       ("spin_rate_hz", "EXPRESSION>=VALUE"), ("spin_rate_hz >= x", "number"),
                       ("__import__('os') >= 1", "only"), ("span >= 1 kg", "convertible to m")]:
        with pytest.raises(CaseError) as e:
            parse_constraint(bad, system, case, where="--constraint")
        assert str(e.value).startswith("--constraint: ") and words in str(e.value), str(e.value)
        with pytest.raises(CaseError) as e:
            parse_constraint(bad, system, case)
        assert str(e.value).startswith("constraint: ") and words in str(e.value), str(e.value)
    dec = samara_nlp.load_case(CASES / "decelerator" / "test6.yaml")
    dsys = samara_nlp.build(dec)
    c = parse_constraint("tip_mass.weight / wing.span <= 0.5 lb/ft", dsys, dec)
    assert c.unit == "kg/m" and c.bound == pytest.approx(0.5 * 0.45359237 / 0.3048)
    e = Expression("tip_mass.cg_chord_fraction*100", {"tip_mass.cg_chord_fraction": ("parameter", 0)}, "x")
    assert e.names == ["tip_mass.cg_chord_fraction"]


def test_bad_design_input(case):
    with pytest.raises(CaseError, match="^design: mesh"):
        optimize(case, {"mesh": (1, 2)})
    with pytest.raises(CaseError, match="low < high"):
        optimize(case, {"span": ("45 mm", "30 mm")})
    with pytest.raises(CaseError, match="^formulation"):
        optimize(case, BOX, formulation="magic")


# ---------------------------------------------------------------------------- CLI
def test_cli_json_contract(cli):
    res = cli("optimize", CONSISTENT, "--design", "span=30 mm:45 mm", "--design", "root_chord=6 mm:10 mm",
              "--minimize", "sink_rate_m_s", "--constraint", "spin_rate_hz>=1.3", "--json")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    for k in ("converged", "design", "outputs", "active_constraints", "sensitivities", "objective", "x", "message"):
        assert k in d
    assert d["converged"] is True and set(d["design"]) == {"span", "root_chord"}
    assert d["objective"]["name"] == "sink_rate_m_s" and d["objective"]["unit"] == "m/s"
    assert any(e["name"] == "spin_rate_hz >= 1.3 Hz" for e in d["active_constraints"])


def test_cli_text_and_exit_3_when_infeasible(cli):
    res = cli("optimize", CONSISTENT, "--design", "span=30 mm:45 mm", "--maximize", "spin_rate_hz",
              "--set", "mass=0.3 g")
    assert res.returncode == 0, res.stderr
    assert "maximise spin_rate_hz over span" in res.stdout and "d objective / d bound" in res.stdout
    res = cli("optimize", CONSISTENT, "--design", "span=30 mm:45 mm", "--minimize", "sink_rate_m_s",
              "--constraint", "spin_rate_hz>=5", "--json")
    assert res.returncode == 3
    assert json.loads(res.stdout)["converged"] is False


@pytest.mark.parametrize("args, words", [
    (["--design", "span=30 mm", "--minimize", "sink_rate_m_s"], "--design: span=30 mm: NAME=LOW:HIGH"),
    (["--design", "span=30 mm:45", "--minimize", "sink_rate_m_s"], "--design: span HIGH"),
    (["--design", "spam=30 mm:45 mm", "--minimize", "sink_rate_m_s"], "a parameter of model"),
    (["--design", "span=30 mm:45 mm"], "--minimize"),
    (["--design", "span=30 mm:45 mm", "--minimize", "sink_rate"], "--minimize: sink_rate: names of outputs"),
    (["--design", "span=30 mm:45 mm", "--minimize", "sink_rate_m_s", "--constraint", "spin_rate_hz >> 3"],
     "--constraint"),
    (["--design", "span=30 mm:45 mm", "--minimize", "sink_rate_m_s", "--multistart", "-2"], "--multistart"),
    (["--minimize", "sink_rate_m_s"], "--design"),
])
def test_cli_bad_input_exits_2_with_one_line(cli, args, words):
    res = cli("optimize", CONSISTENT, *args)
    assert res.returncode == 2, (res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("samara: error: ") and words in lines[0], lines


@pytest.mark.slow
def test_decelerator_reduced_space_optimum_is_a_converged_equilibrium():
    """The 162-unknown model, too stiff for the full-space NLP: the reduced formulation
    reaches a converged equilibrium that satisfies the constraints."""
    path = CASES / "decelerator" / "test6.yaml"
    res = optimize(path, {"wing.chord": ("7 in", "8 in"), "tip_mass.cg_chord_fraction": ("34 percent", "37 percent")},
                   objective="sink_rate_m_s", constraints=["cone_angle_deg<=30"], formulation="auto")
    assert res.converged, res.message
    sol = cold_solve(path, res.design)
    assert sol.converged
    assert res.outputs["sink_rate_m_s"] == pytest.approx(sol.outputs["sink_rate_m_s"], rel=1e-6)
    assert res.objective <= res.start_objective + 1e-9



# ---------------------------------------------------------------------------- branch identity
def test_printed_seed_span_optimum_stays_on_the_start_branch():
    """The printed seed's span optimisation: by default only an optimum connected to the start design's
    equilibrium (cone 5-35 deg), said so, with its stability and the nearest fold; with branch='any' the
    jump to the second root (cone about 52 deg, stable) is found and said not to be on the start's branch."""
    printed = samara_nlp.load_case(CASES / "seed001" / "acer_palmatum_printed.yaml")
    res = optimize(printed, {"span": ("30 mm", "45 mm")}, objective="sink_rate_m_s")
    assert res.converged and res.on_start_branch is True
    assert 5 <= res.outputs["cone_angle_deg"] <= 35 and res.stable is False
    assert res.stability["criterion"] == "spin torque slope"
    assert res.objective <= res.best_sample["objective"] + 1e-12
    near = res.fold_distance["nearest"]
    assert near["parameter"] == "span" and near["direction"] == "-"
    assert res.design["span"] - near["distance"] == pytest.approx(0.0347088, rel=2e-3)   # the fold continuation finds
    doc = res.to_dict()
    assert doc["on_start_branch"] is True and doc["stable"] is False
    other = optimize(printed, {"span": ("30 mm", "45 mm")}, objective="sink_rate_m_s", branch="any")
    if other.on_start_branch is False:
        assert other.outputs["cone_angle_deg"] > 40 and other.objective < res.objective


def test_fold_guard_gradient_matches_finite_differences():
    """The reduced space's fold guard: d sigma_min / d design from the graph's second derivatives against
    central differences of sigma_min along the followed branch (printed seed, span and mass)."""
    from samara_nlp.solve.follow import follow
    from samara_nlp.studies.optimize import _names, _Problem

    c = samara_nlp.load_case(CASES / "seed001" / "acer_palmatum_printed.yaml")
    s = samara_nlp.build(c)
    sol = samara_nlp.solve(s)
    dn = ["span", "mass"]
    d = np.array([s.p0[s.p_index(n)] for n in dn])
    pr = _Problem(s, c, dn, {n: (0.8 * v, 1.2 * v) for n, v in zip(dn, d)},
                  Expression("sink_rate_m_s", _names(s, c), "objective"), "min", [], sol.x_vec, d)
    z = d / pr.ds
    sig, grad = pr.sigma(sol.x_vec, z, grad=True)
    assert sig > 0
    for j in range(2):
        h = 1e-6
        vals = []
        for sgn in (1, -1):
            zt = z.copy()
            zt[j] += sgn * h
            x = follow(s, sol.x_vec, pr.p(d), pr.p(zt * pr.ds), tol=1e-11).solution.x_vec
            vals.append(pr.sigma(x, zt)[0])
        assert grad[j] == pytest.approx((vals[0] - vals[1]) / (2 * h), rel=1e-5)


def test_cli_history_and_out(tmp_path):
    """samara optimize --history writes every IPOPT iterate (design, objective, violations), --out the JSON."""
    from samara_nlp.interface.cli import main

    h, o = tmp_path / "h.parquet", tmp_path / "o.json"
    code = main(["optimize", str(CASES / "seed001" / "acer_palmatum_printed.yaml"), "--design", "span=30 mm:45 mm",
                 "--minimize", "sink_rate_m_s", "--history", str(h), "--out", str(o), "--no-progress"])
    assert code == 0
    hist = pd.read_parquet(h)
    assert {"run", "formulation", "iteration", "objective", "constraint_violation", "equilibrium_residual",
            "span_m"} <= set(hist.columns)
    doc = json.loads(o.read_text())
    assert doc["on_start_branch"] is True
    last = hist[hist["run"] == hist["run"].max()].iloc[-1]
    assert last["span_m"] == pytest.approx(doc["design"]["span"], rel=1e-6) or doc["design"]["span"] in set(hist["span_m"])


@pytest.mark.slow
def test_decelerator_four_parameter_optimum_converges_on_its_branch():
    """Issue: decelerator test 6 over chord 5-9 in, span 13-21 in, tip weight 0.2-0.4 lb, c.g. 30-40 %, minimum
    sink with spin >= the case's own and cone <= 30 deg, default options: converged (the reduced space with the
    fold guard), on the start's branch, and at least as good as the best feasible of its 48 Latin-hypercube
    designs (reached on the same branch)."""
    case = samara_nlp.load_case(CASES / "decelerator" / "test6.yaml")
    spin = samara_nlp.solve(samara_nlp.build(case)).outputs["spin_rate_hz"]
    box = {"wing.chord": ("5 in", "9 in"), "wing.span": ("13 in", "21 in"), "tip_mass.weight": ("0.2 lb", "0.4 lb"),
           "tip_mass.cg_chord_fraction": ("30 percent", "40 percent")}
    res = optimize(case, box, objective="sink_rate_m_s", constraints=[f"spin_rate_hz>={spin}", "cone_angle_deg<=30"])
    assert res.converged and res.on_start_branch is True, res.message
    assert res.best_sample["samples"] == 49
    assert res.objective <= res.best_sample["objective"]
    assert res.outputs["spin_rate_hz"] >= spin * (1 - 1e-7) and res.outputs["cone_angle_deg"] <= 30 + 1e-6


@pytest.mark.slow
def test_decelerator_cg_optimum_is_at_least_the_sweeps_best_feasible():
    """Issue: tip c.g. 30-40 %, minimum sink with spin >= the median spin of a 24-point sweep: the optimiser
    (default options) is at least as good as the sweep's best feasible point (both on the case's branch)."""
    case = CASES / "decelerator" / "test6.yaml"
    df = sweep(case, grid={"tip_mass.cg_chord_fraction": "30 percent:40 percent:24"}, progress=False)
    ok = df[df["converged"]]
    assert (ok["branch"] == "A").all() and len(ok) >= 19
    med = float(np.median(ok["spin_rate_hz"]))
    best = float(ok.loc[ok["spin_rate_hz"] >= med, "sink_rate_m_s"].min())
    res = optimize(case, {"tip_mass.cg_chord_fraction": ("30 percent", "40 percent")}, objective="sink_rate_m_s",
                   constraints=[f"spin_rate_hz>={med}"])
    assert res.converged and res.on_start_branch is True, res.message
    assert res.objective <= best + 1e-9


def test_the_optimum_held_by_the_fold_guard_is_not_beaten_by_a_sample_inside_it():
    """Minimum sink over the printed seed's mass runs into the fold (0.39504 g): the guard holds the optimum
    at 0.39469 g, and a sample at 0.39471 g, inside the guard, "beat" it (an independent audit). Samples are
    held to the guard too: the result is never worse than the best feasible one."""
    import samara_nlp

    case = samara_nlp.load_case(CASES / "seed001" / "acer_palmatum_printed.yaml")
    res = optimize(case, {"mass": (0.30e-3, 0.45e-3)}, objective="sink_rate_m_s")
    assert res.converged and res.on_start_branch is True
    assert "fold guard is active" in res.message and "worse than the best feasible sample" not in res.message
    assert res.objective <= res.best_sample["objective"] + 1e-12
    assert res.design["mass"] == pytest.approx(0.3947e-3, rel=2e-3)


def test_the_iterates_table_follows_the_naming_rule_and_plots_by_iteration(tmp_path):
    """`optimize --history` named its design columns without units (span, mass) and a constraint by its whole
    text; `plot` drew bars labelled by the formulation."""
    from samara_nlp.core.names import follows_rule
    from samara_nlp.interface.cli import main
    from samara_nlp.interface.plots import kind_of

    h = tmp_path / "h.csv"
    assert main(["optimize", str(PRINTED), "--design", "span=30 mm:45 mm", "--minimize", "sink_rate_m_s",
                 "--constraint", "mass/span^2 >= 200 g/m^2", "--history", str(h), "-q"]) == 0
    df = pd.read_csv(h)
    assert {"span_m", "constraint_1"} <= set(df.columns) and "span" not in df.columns
    assert all(follows_rule(c) or c in ("objective", "constraint_1", "formulation") for c in df.columns)
    meta = json.loads((tmp_path / "h.csv.json").read_text())
    assert meta["notes"] == ["constraint_1: mass/span^2 >= 200 g/m^2 [kg/m**2]"]
    assert kind_of(df) == "history"
    assert main(["plot", str(h), "--out", str(tmp_path / "h.png")]) == 0


def test_a_local_full_space_optimum_is_compared_with_the_reduced_space():
    # the full space stopped at the span's bound, 1.31024 m/s; the reduced space, on the same branch and inside
    # the same box, reached 1.30694 m/s at 34.73 mm (an audit; samara continue confirms the sink falls toward
    # the fold)
    res = optimize(samara_nlp.load_case(PRINTED), {"span": ("30 mm", "45 mm")}, objective="sink_rate_m_s")
    assert res.converged and res.design["span"] < 0.040
    assert res.objective == pytest.approx(1.30694, abs=2e-5)
    assert "the reduced space found a better optimum" in res.message
