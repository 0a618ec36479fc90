"""Continuation, spin-rate curves and roots on the models' own residuals."""
import json

import numpy as np
import pandas as pd
import pytest

import samara_nlp
from samara_nlp.continuation.systems import continue_parameter, roots, spin_curve, spin_slope

from conftest import CASES

PRINTED = CASES / "seed001" / "acer_palmatum_printed.yaml"


@pytest.fixture(scope="module")
def printed():
    return samara_nlp.build(samara_nlp.load_case(PRINTED))


@pytest.fixture(scope="module")
def mass_branch(printed):
    b, sol = continue_parameter(printed, "mass", 0.45e-3)
    return b


def test_branch_points_are_solutions_of_the_same_residual(printed, mass_branch):
    _, rs = printed.scales()
    im = printed.p_index("mass")
    for x, m in zip(mass_branch.x, mass_branch.points["mass"]):
        p = printed.p0.copy()
        p[im] = m
        _, rsp = printed.scales(p)
        assert np.max(np.abs(printed.eval_residual(x, p) / rsp)) < 1e-9


def test_printed_mass_fold(printed, mass_branch):
    folds = [sp for sp in mass_branch.special_points if sp.kind == "fold"]
    assert len(folds) == 1 and folds[0].located
    m_fold = folds[0].p
    assert 0.39e-3 < m_fold < 0.40e-3
    # just below the fold the direct solve converges; just above it no equilibrium is found
    below = samara_nlp.solve(printed.with_parameters({"mass": m_fold * 0.999}))
    above = samara_nlp.solve(printed.with_parameters({"mass": m_fold * 1.01}), method="newton")
    assert below.converged and not above.converged
    # the Jacobian is singular at the located fold
    p = printed.p0.copy()
    p[printed.p_index("mass")] = m_fold
    xs, rs = printed.scales(p)
    A = printed.jacobian(folds[0].x, p).full() * xs[None, :] / rs[:, None]
    sv = np.linalg.svd(A, compute_uv=False)
    assert sv[-1] / sv[0] < 1e-8
    # the stability indicator changes sign at the fold
    stable = mass_branch.points["stable"].to_numpy()
    assert stable[0] != stable[-1]


def test_continuation_reproduces_direct_solves(printed):
    for m in (0.30e-3, 0.38e-3):
        b, _ = continue_parameter(printed, "mass", m)
        direct = samara_nlp.solve(printed.with_parameters({"mass": m}))
        assert direct.converged and b.points["mass"].iloc[-1] == pytest.approx(m, rel=1e-12)
        assert np.allclose(b.x[-1], direct.x_vec, rtol=1e-7, atol=1e-10)


def test_roots_and_spin_curve_agree(printed):
    found = roots(printed)
    assert len(found) >= 3
    spins = sorted(s.x["spin_rate"] for s in found)
    for s in found:
        assert s.converged and s.residual_norm <= 1e-10
    # distinct
    assert all(b - a > 1e-3 for a, b in zip(spins[:-1], spins[1:]))
    dn, up = spin_curve(printed, 2.0, 120.0)
    df = pd.concat([dn.points.iloc[::-1], up.points])
    w, q = df["p"].to_numpy(), df["torque"].to_numpy()
    zeros = [w[i] - q[i] * (w[i + 1] - w[i]) / (q[i + 1] - q[i]) for i in range(len(w) - 1)
             if np.sign(q[i]) != np.sign(q[i + 1])]
    for z in zeros:
        assert min(abs(z - s) for s in spins) < 0.05 * z
    # spin stability: the published root is on the branch whose torque rises with spin
    pub = min(found, key=lambda s: abs(s.x["spin_rate"] - 30.142))
    assert spin_slope(printed, pub.x_vec) > 0


def test_spin_curve_from_a_start_outside_its_range(printed):
    """The start (the solved equilibrium, 30.14 rad/s) outside the range: the curve is traced from the
    range's nearer end, and covers the same torque as the curve through the start."""
    dn, up = spin_curve(printed, 40.0, 60.0)
    assert dn.points["p"].iloc[0] == pytest.approx(40.0) and up.points["p"].iloc[0] == pytest.approx(40.0)
    assert dn.stop_reason == "reached p_min" and len(dn.points) == 1
    through = spin_curve(printed, 20.0, 60.0)[1]
    # both stop at the first point past where the cone reaches its bound (51.46 rad/s): their last steps
    # bracket the same crossing, with the same torque on the way
    for b in (up, through):
        ic = b.meta["keep"].index(printed.x_names.index("cone_angle"))      # b.x: the held problem's unknowns
        assert b.x[-2, ic] <= 1.5 < b.x[-1, ic]
    assert max(up.p[-2], through.p[-2]) < min(up.p[-1], through.p[-1])
    assert up.points["p"].iloc[-1] == pytest.approx(51.46, abs=0.05)
    w = through.points["p"].to_numpy()
    q = np.interp(48.0, w, through.points["torque"].to_numpy())
    # two sets of points, each interpolated linearly
    assert np.interp(48.0, up.points["p"].to_numpy(), up.points["torque"].to_numpy()) == pytest.approx(q, rel=0.05)


def test_cli_continue_json_and_table(cli, tmp_path):
    out = tmp_path / "branch.parquet"
    res = cli("continue", PRINTED, "--param", "mass", "--to", "0.45 g", "--json", "--out", out)
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    b = d["branches"][0]
    assert b["parameter"] == "mass" and any(sp["kind"] == "fold" for sp in b["special_points"])
    assert {"mass_kg", "sink_rate_m_s", "stable", "label"} <= set(b["points"][0])
    assert set(b["points"][0]["x"]) == {"descent_velocity", "spin_rate", "induced_velocity", "cone_angle"}
    assert d["schema_version"] == 1 and d["x_units"]["spin_rate"] == "rad/s"
    fold = next(sp for sp in b["special_points"] if sp["kind"] == "fold")
    assert fold["unit"] == "kg" and 0.39e-3 < fold["value"] < 0.40e-3
    df = pd.read_parquet(out)
    assert "fold" in set(df["label"]) and len(df) == len(b["points"])
    png = tmp_path / "b.png"
    res = cli("plot", out, "--out", png)
    assert res.returncode == 0 and png.stat().st_size > 10000


def test_cli_roots_and_bad_param(cli):
    res = cli("roots", PRINTED, "--json")
    assert res.returncode == 0
    d = json.loads(res.stdout)
    assert len(d["roots"]) >= 3 and all("outputs" in r and "stable" in r for r in d["roots"])
    res = cli("continue", PRINTED, "--param", "wingspan", "--to", "3 mm")
    assert res.returncode == 2 and "wingspan" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    res = cli("continue", PRINTED, "--param", "mass", "--to", "3 m")
    assert res.returncode == 2 and "mass" in res.stderr


def test_continue_takes_unit_strings_like_load_case(printed, mass_branch):
    """continue_parameter(system, "mass", "0.45 g") is continue_parameter(system, "mass", 0.45e-3)."""
    from samara_nlp.core.errors import CaseError

    b, _ = continue_parameter(printed, "mass", "0.45 g", max_steps=5)
    assert np.allclose(b.points["mass"], mass_branch.points["mass"].iloc[:len(b.points)], rtol=1e-12)
    b2, _ = continue_parameter(printed, "mass", "0.38 g", frm="0.36 g")
    assert b2.points["mass"].iloc[0] == pytest.approx(0.36e-3) and b2.points["mass"].iloc[-1] == pytest.approx(0.38e-3)
    with pytest.raises(CaseError, match="mass"):
        continue_parameter(printed, "mass", "0.45 m")
    with pytest.raises(CaseError, match="mass"):
        continue_parameter(printed, "mass", "0.45")          # a string without its unit, as in a case file


def test_spin_zeros_agree_with_roots_and_an_unreached_range_is_exit_3(cli, printed, tmp_path):
    """`samara spin --range 1:300` on the printed seed: the held branch above ~51.5 rad/s leaves the
    bounds (cone angle past 1.5 rad, the sink rate running off); the command says so and exits 3, and
    its zeros, refined by Newton on the full system, are the roots in the range."""
    out = tmp_path / "spin.csv"
    res = cli("spin", PRINTED, "--range", "1:300 rad/s", "--out", out)
    assert res.returncode == 3, res.stderr
    assert "did not reach HI = 300 rad/s" in res.stderr and "leaves the bounds" in res.stderr
    df = pd.read_csv(out)
    assert list(df.columns) == ["spin_rate_rad_s", "spin_rate_hz", "torque_n_m", "label"]
    assert df["spin_rate_rad_s"].min() == pytest.approx(1.0) and df["spin_rate_rad_s"].max() < 60
    spins = sorted(s.x["spin_rate"] for s in roots(printed))
    listed = [float(line.split()[0]) for line in res.stdout.split("refined by Newton")[1].splitlines()[3:]
              if line.strip() and line.split()[0].replace(".", "").isdigit()]
    inside = [w for w in spins if 1 <= w <= 300]
    assert len(listed) == len(inside) == 2
    for z, w in zip(listed, inside):
        assert z == pytest.approx(w, rel=1e-5)
    # a range the curve covers is exit 0; Hz are turns per second
    res = cli("spin", PRINTED, "--range", "4 Hz:6 Hz")
    assert res.returncode == 0, res.stderr
    assert "30.14" in res.stdout
    res = cli("spin", PRINTED, "--range", "1:300 m")
    assert res.returncode == 2 and "not a rotation rate" in res.stderr


FLEXIBLE = CASES / "seed001" / "acer_palmatum_printed_flexible_coupled.yaml"


def test_84_unknowns_reach_the_fold_with_default_steps():
    """Issue 30: the flexible coupled seed (84 unknowns, most of them deflections whose scale is 1 % of
    their size) stopped at 400 steps at 0.380 g; the weighted arclength and the adaptive step reach
    the fold (0.406019 g, located on the Moore-Spence system) and come back in at most 80 points."""
    system = samara_nlp.build(samara_nlp.load_case(FLEXIBLE))
    assert system.nx == 84
    b, _ = continue_parameter(system, "mass", "0.45 g")
    folds = [sp for sp in b.special_points if sp.kind == "fold" and sp.located]
    assert len(folds) == 1 and folds[0].p == pytest.approx(0.40602e-3, abs=0.00001e-3)
    assert len(b.points) <= 80 and b.stop_reason == "reached p_min" and b.meta["complete"]
    # every point is an equilibrium of the residual the solve uses
    i = system.p_index("mass")
    for x, m in zip(b.x[::7], b.points["mass"].to_numpy()[::7]):
        p = system.p0.copy()
        p[i] = m
        assert np.max(np.abs(system.eval_residual(x, p) / system.scales()[1])) < 1e-8


def test_cli_continue_step_options_direction_and_incomplete_exit_3(cli, tmp_path):
    out = tmp_path / "short.csv"
    res = cli("continue", PRINTED, "--param", "mass", "--to", "0.45 g", "--max-steps", "3", "--out", out)
    assert res.returncode == 3, res.stderr
    assert "incomplete" in res.stderr and "max_steps" in res.stderr and "no fold" in res.stderr
    assert len(pd.read_csv(out)) == 4                      # the start and 3 steps, kept
    res = cli("continue", PRINTED, "--param", "mass", "--to", "0.45 g", "--ds", "0.01", "--ds-max", "0.05",
              "--json")
    assert res.returncode == 0, res.stderr
    fine = json.loads(res.stdout)["branches"][0]
    coarse = json.loads(cli("continue", PRINTED, "--param", "mass", "--to", "0.45 g", "--json").stdout)["branches"][0]
    assert len(fine["points"]) > len(coarse["points"])
    for b in (fine, coarse):                                # the same fold, whatever the steps
        f = [sp["value"] for sp in b["special_points"] if sp["kind"] == "fold"]
        assert f == [pytest.approx(0.395035141e-3, rel=1e-7)]
    res = cli("continue", PRINTED, "--param", "mass", "--to", "0.45 g", "--direction", "down", "--json")
    assert res.returncode == 0, res.stderr
    m = [p["mass_kg"] for p in json.loads(res.stdout)["branches"][0]["points"]]
    assert m[1] < m[0] and min(m) == pytest.approx(0.25e-3)       # down first, as far as 0.45 g is up


def test_cli_fold_in_a_second_parameter_follows_the_printed_seeds_fold(tmp_path):
    """samara continue --fold-in: the fold in mass (0.395035 g) followed in pitch angle; at the case's own
    pitch the fold curve passes through the fold the one-parameter trace located; special points carry x."""
    import json

    import pandas as pd

    from samara_nlp.interface.cli import main

    case = CASES / "seed001" / "acer_palmatum_printed.yaml"
    out = tmp_path / "fold.csv"
    import io
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with redirect_stdout(buf):
        code = main(["continue", str(case), "--param", "mass", "--to", "0.45 g", "--fold-in",
                     "pitch_angle=-20 deg:0 deg", "--fold-out", str(out), "--json", "--no-progress"])
    assert code == 0
    doc = json.loads(buf.getvalue())
    fold = [sp for sp in doc["branches"][0]["special_points"] if sp["kind"] == "fold"][0]
    assert fold["x"] and set(fold["x"]) >= {"spin_rate", "cone_angle"}
    curves = doc["fold_curves"]
    assert len(curves) == 2 and all(c["fold"] == pytest.approx(fold["value"]) for c in curves)
    df = pd.read_csv(out)
    import samara_nlp

    q0 = samara_nlp.load_case(case)["pitch_angle"]
    at = df.iloc[(df["pitch_angle_rad"] - q0).abs().argsort()[:1]]
    assert float(at["mass_kg"].iloc[0]) == pytest.approx(fold["value"], rel=1e-6)
    assert df["pitch_angle_rad"].min() < q0 < df["pitch_angle_rad"].max()


def test_decelerator_continuation_says_stability_as_solve_does(tmp_path):
    """The decelerator names its spin balance for stability only (omega_z1: its spin rate is no unknown):
    `samara continue` had no stable column for it (an independent audit); it has the solve's criterion now."""
    import pandas as pd

    import samara_nlp
    from samara_nlp.interface.cli import main

    case = CASES / "decelerator" / "test6.yaml"
    out = tmp_path / "c.csv"
    assert main(["continue", str(case), "--param", "tip_mass.cg_chord_fraction", "--to", "36 percent",
                 "--out", str(out), "-q"]) == 0
    df = pd.read_csv(out, comment="#")
    sol = samara_nlp.solve(samara_nlp.build(samara_nlp.load_case(case)))
    assert df["stable"].iloc[0] == sol.stable and df["stable"].notna().all()
    assert df["spin_torque_slope_n_m_s"].iloc[0] == pytest.approx(sol.stability_value, rel=1e-6)
