"""The decelerator's discretisation and inputs beyond the seed: tributary weights and hems, the TN 3361 section
data, the wrinkling membranes, the consistent tip rod, the seed's flap angle (docs/decelerator.md)."""
import casadi as ca
import numpy as np
import pandas as pd
import pytest

import samara_nlp
from samara_nlp.mechanics.membranes import (plane_stress_energy, tension_field_energy, triangle_forces_function,
                                            woven_energy)
from samara_nlp.models import DATA
from samara_nlp.models.decelerator.model import chord_weights, normal_load_shares, rod_variance
from samara_nlp.numerics.checks import check_jacobian

from conftest import CASES

DIR = CASES / "decelerator"
TEST6 = DIR / "test6.yaml"
IN = 0.0254


# -- weights and hems ------------------------------------------------------------------------------------
@pytest.mark.parametrize("rule", ["tributary", "seed"])
def test_chord_weights_sum_to_one_and_place_the_load_at_the_cp(rule):
    for Ns in (2, 3, 5, 10, 40):
        w = chord_weights(Ns, rule)
        assert w.sum() == pytest.approx(1.0) and np.all(w > 0)
        xi = np.linspace(0, 1, Ns)
        for xcp in (0.3, 0.5, 0.62):
            a = np.array(normal_load_shares(w, xi, xcp))
            assert a.sum() == pytest.approx(1.0) and a @ xi == pytest.approx(xcp)


def test_tributary_weights_give_the_chord_its_torsional_stiffness():
    """The chordwise second moment of the spanwise stiffness, sum w (xi - 1/2)^2, against the membrane's
    1/12: the seed's equal weights overstate it by 50 % at 5 nodes and 22 % at 10 (the audit's numbers),
    an error of order 1/N_s; the trapezoidal weights by 2/(N_s - 1)^2, order 1/N_s^2."""
    def excess(Ns, rule):
        xi = np.linspace(0, 1, Ns)
        return (chord_weights(Ns, rule) @ (xi - 0.5) ** 2) * 12 - 1
    assert excess(5, "seed") == pytest.approx(0.50) and excess(10, "seed") == pytest.approx(0.2222, abs=1e-4)
    for Ns in (5, 10, 20, 40):
        assert excess(Ns, "tributary") == pytest.approx(2 / (Ns - 1) ** 2)
    assert excess(40, "seed") > 10 * excess(40, "tributary")


@pytest.mark.parametrize("Ns", [3, 5, 9])
def test_fabric_mass_and_hem_do_not_depend_on_the_chord_nodes(Ns):
    case = samara_nlp.load_case(TEST6, overrides={"mesh.strips": 4, "mesh.chord_nodes": Ns})
    s = samara_nlp.build(case)
    m = s.eval_outputs(s.x0)["total_mass_kg"]
    c, span, h = case["wing.chord"], case["wing.span"], case["fabric.hem_width"]
    fabric = case["fabric.areal_mass"] * span * (c + 2 * h)          # the wing and its two hems
    assert h == pytest.approx(0.375 * IN)
    assert m == pytest.approx(case["centerbody.weight"] + case["tip_mass.weight"] + fabric, rel=1e-12)
    seed = samara_nlp.build(case.with_overrides({"fabric.weights": "seed"}))   # the seed: M_f' s c, no hem
    assert seed.eval_outputs(seed.x0)["total_mass_kg"] == pytest.approx(
        case["centerbody.weight"] + case["tip_mass.weight"] + case["fabric.areal_mass"] * span * c, rel=1e-12)


def test_seed_weights_give_equal_nodal_masses():
    """fabric.weights: seed: every node m_f = M_f' s c / (N_s N_c) ([decelerator-FE] Formulations);
    tributary: half at the edges, plus the hem's."""
    over = {"fabric.membrane": "cord_net", "fabric.weights": "seed", "section.table": "sheldahl_klimas",
            "tip_mass.inertia": "uniform_rod", "fabric.compressive_stiffness_ratio": 0}
    case = samara_nlp.load_case(TEST6, overrides=over)
    s = samara_nlp.build(case)
    i = s.r_index("node[3,2].force_Z")
    # equal nodal masses m_f = M_f' s c / (Ns Nc) (the seed's rule): gravity on a node at the estimate
    g = case["gravity"]
    mf = case["fabric.areal_mass"] * case["wing.span"] * case["wing.chord"] / 50
    aero_off = s.with_parameters({"homotopy.aero": 0.0, "homotopy.stiffness": 1e-12})
    r = aero_off.eval_residual(aero_off.x0)
    assert r[i] == pytest.approx(-mf * g, rel=1e-6)                   # vertical: gravity alone
    trib = samara_nlp.build(case.with_overrides({"fabric.weights": "tributary"}))
    r = trib.with_parameters({"homotopy.aero": 0.0, "homotopy.stiffness": 1e-12}).eval_residual(trib.x0)
    edge = case["fabric.areal_mass"] * case["wing.span"] / 10 * (case["wing.chord"] / 8 + case["fabric.hem_width"])
    assert r[trib.r_index("node[3,1].force_Z")] == pytest.approx(-edge * g, rel=1e-6)
    assert r[trib.r_index("node[3,2].force_Z")] == pytest.approx(-mf * 5 / 4 * g, rel=1e-6)


# -- section data ----------------------------------------------------------------------------------------
def test_section_tables_carry_their_provenance_and_the_seeds_fig7_drag():
    """[decelerator-FE] Fig. 7 text: c_d about 1 near the tip (alpha 38 deg) and 2 at the root (77 deg).
    TN 3361 (its Ref. 11) gives 1.01 / 2.00; Sheldahl & Klimas 0.86 / 1.72."""
    from samara_nlp.aero import reversed_section

    text = (DATA / "naca0012_tn3361.csv").read_text()
    assert "TN 3361" in text and "marek-cel/mscsim-docs" in text and "3c877213b08069a5c84c35c0868d3612e437c31d" in text
    cl, cd = reversed_section(str(DATA / "naca0012_tn3361.csv"))
    a = np.radians([38.0, 77.0])
    assert float(cd(a[0])) == pytest.approx(1.01, abs=0.02) and float(cd(a[1])) == pytest.approx(2.00, abs=0.02)
    _, cd_sk = reversed_section(str(DATA / "naca0012_sheldahl_klimas.csv"))
    assert float(cd_sk(a[0])) == pytest.approx(0.86, abs=0.02) and float(cd_sk(a[1])) == pytest.approx(1.72, abs=0.02)
    # the c.p. table comes from the same rows: x_cp = 1 - (0.25 - cm/cn) with cn from c_l, c_d
    t = pd.read_csv(DATA / "naca0012_tn3361.csv", comment="#").set_index("alpha_deg")
    cp = pd.read_csv(DATA / "cp_naca0012_tn3361.csv", comment="#")
    r = t.loc[180 - cp["alpha_deg"]]
    an = np.radians(180 - cp["alpha_deg"].to_numpy())
    cn = r["cl"].to_numpy() * np.cos(an) + r["cd"].to_numpy() * np.sin(an)
    assert np.allclose(1 - (0.25 - r["cm_c4"].to_numpy() / cn), cp["x_cp"], atol=1e-4)


# -- membranes -------------------------------------------------------------------------------------------
def _energy(law, e11, e22, e12, width=1e-9, residual=0.0):
    Y, nu = 1.0, 0.3
    if law == "tension_field":
        return float(tension_field_energy(e11, e22, e12, Y, nu, width, residual))
    return float(woven_energy(e11, e22, e12, Y, 1e-3, width, residual))


def test_tension_field_energy_is_the_relaxed_energy():
    """Taut: plane stress. Uniaxial tension with free lateral contraction (e2 = -2 nu e1 < -nu e1): wrinkled,
    Y e1^2 / 2 whatever e2. Both principal strains negative: slack, zero. Any rotation of the strain gives
    the same energy (isotropy)."""
    nu = 0.3
    assert _energy("tension_field", 1e-4, 5e-5, 2e-5) == pytest.approx(
        float(plane_stress_energy(1e-4, 5e-5, 2e-5, 1.0, nu)), rel=1e-6)
    for e2 in (-2 * nu * 1e-4, -1e-3, -0.1):
        assert _energy("tension_field", 1e-4, e2, 0.0) == pytest.approx(0.5 * 1e-8, rel=1e-4)
    assert abs(_energy("tension_field", -1e-4, -2e-4, 3e-5)) < 1e-16
    th = 0.7
    c, s = np.cos(th), np.sin(th)
    E = np.array([[1e-4, 0], [0, -3e-4]])
    R = np.array([[c, -s], [s, c]])
    Er = R @ E @ R.T
    assert _energy("tension_field", Er[0, 0], Er[1, 1], Er[0, 1]) == pytest.approx(
        _energy("tension_field", 1e-4, -3e-4, 0.0), rel=1e-6)
    # the residual stiffness: a fraction of the linear energy in compression
    assert _energy("tension_field", -1e-4, -1e-4, 0, residual=1e-3) == pytest.approx(
        1e-3 * float(plane_stress_energy(-1e-4, -1e-4, 0, 1.0, nu)), rel=1e-3)


def test_woven_energy_has_tension_only_yarns():
    assert _energy("woven", 1e-4, -0.05, 0.0) == pytest.approx(0.5e-8, rel=1e-4)          # weft buckles
    assert _energy("woven", 1e-4, 2e-4, 0.0) == pytest.approx(0.5 * (1e-8 + 4e-8), rel=1e-4)
    assert _energy("woven", 0.0, 0.0, 1e-2) == pytest.approx(2 * 1e-3 * 1e-4, rel=1e-3)   # trellis shear


@pytest.mark.parametrize("law", ["tension_field", "woven"])
def test_triangle_forces_are_the_energy_gradient_and_balance(law):
    tri = triangle_forces_function(law)
    X = np.array([0.0, 0.0, 0.1, 0.0, 0.0, 0.05])
    rng = np.random.default_rng(3)
    x = np.array([0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.05, 0.0]) + 1e-5 * rng.standard_normal(9)
    R = np.array([[1, 0, 0], [0, np.cos(1.0), -np.sin(1.0)], [0, np.sin(1.0), np.cos(1.0)]])
    x = (R @ x.reshape(3, 3).T).T.reshape(-1)          # rotated in space: the energy does not care
    q = np.array([2.9e7, 0.3, 1e-7, 1e-3, 1.0, 1e-4])
    f = np.asarray(tri(x, X, q), float).ravel()
    assert np.allclose(f.reshape(3, 3).sum(axis=0), 0, atol=1e-9 * np.abs(f).max())     # no net force
    moment = sum(np.cross(x[3 * a:3 * a + 3], f[3 * a:3 * a + 3]) for a in range(3))
    assert np.allclose(moment, 0, atol=1e-9 * np.abs(f).max())                          # no net moment
    # -dU/dx by central differences of the energy
    xs = ca.SX.sym("x", 9)
    Ds = ca.horzcat(xs[3:6] - xs[0:3], xs[6:9] - xs[0:3])
    Dm = np.array([[0.1, 0.0], [0.0, 0.05]])
    C = ca.mtimes([np.linalg.inv(Dm).T, ca.mtimes(Ds.T, Ds), np.linalg.inv(Dm)])
    e = [0.5 * (C[0, 0] - 1), 0.5 * (C[1, 1] - 1), 0.5 * C[0, 1]]
    W = (tension_field_energy(*e, q[0], q[1], q[2], q[3]) if law == "tension_field"
         else woven_energy(*e, q[0], q[5], q[2], q[3]))
    U = ca.Function("U", [xs], [0.5 * 0.1 * 0.05 * W])
    h = 1e-9
    fd = np.array([-(float(U(x + h * np.eye(9)[i])) - float(U(x - h * np.eye(9)[i]))) / (2 * h) for i in range(9)])
    assert np.allclose(f, fd, rtol=1e-4, atol=1e-6 * np.abs(f).max())


@pytest.mark.parametrize("over", [{"fabric.membrane": "woven"}, {"fabric.membrane": "tension_field"},
                                  {"fabric.membrane": "cord_net", "fabric.weights": "tributary"},
                                  {"tip_mass.inertia": "uniform_rod", "section.table": "sheldahl_klimas"}])
def test_exact_jacobian_of_every_fabric(over):
    case = samara_nlp.load_case(TEST6, overrides={"mesh.strips": 3, "mesh.chord_nodes": 3, **over,
                                                  "fabric.slack_strain_width": 1e-3,
                                                  "fabric.compressive_stiffness_ratio": 1e-3})
    s = samara_nlp.build(case)
    rng = np.random.default_rng(5)
    xs, _ = s.scales()
    x = s.x0 + 1e-4 * xs * rng.standard_normal(s.nx)
    err, _, _ = check_jacobian(s, x)
    errp, _, _ = check_jacobian(s, x, wrt="p")
    assert err < 1e-5 and errp < 1e-5, (err, errp)


# -- tip rod and flap angle --------------------------------------------------------------------------------
def test_tip_rod_inertia_is_consistent_with_its_cg():
    v = lambda x: float(rod_variance(x))   # noqa: E731
    assert v(0.5) == pytest.approx(1 / 12)
    assert v(1 / 3) == pytest.approx(1 / 18) and v(2 / 3) == pytest.approx(1 / 18)
    for x0 in (1 / 3, 2 / 3):                                  # continuous with its slope
        h = 1e-7
        assert v(x0 + h) == pytest.approx(v(x0 - h), abs=1e-6)
        assert (v(x0 + 2 * h) - v(x0 + h)) / h == pytest.approx((v(x0 - h) - v(x0 - 2 * h)) / h, abs=1e-5)
    # Table 2's 35.6 %: a linear density; the uniform rod's inertia about that c.g. is 33 % too large
    assert v(0.356) == pytest.approx(0.356 - 1 / 6 - 0.356 ** 2)
    assert (1 / 12) / v(0.356) - 1 == pytest.approx(0.331, abs=0.002)
    # the distribution is a density: second moment about the c.g. of a linear density on [0, 1]
    xcg = 0.45
    b = 12 * (xcg - 0.5)
    a = 1 - b / 2
    u = np.linspace(0, 1, 200001)
    rho = a + b * u
    assert np.all(rho >= 0) and np.trapezoid(rho * (u - xcg) ** 2, u) == pytest.approx(v(xcg), rel=1e-6)


def test_flap_angle_is_the_seeds_wing_elevation():
    case = samara_nlp.load_case(TEST6, overrides={"mesh.strips": 3, "mesh.chord_nodes": 3})
    s = samara_nlp.build(case)
    x = s.x0.copy()
    x[1], x[2] = case["wing.attachment_radius"] + 0.3, case["wing.attachment_height"] + 0.1
    x[3] = 0.2
    o = s.eval_outputs(x)
    assert o["tip_flap_angle_deg"] == pytest.approx(np.degrees(np.arctan2(0.1, 0.3)))
    assert o["tip_rod_roll_deg"] == pytest.approx(np.degrees(0.2))


def test_woven_membrane_without_shear_continues_the_cord_net(tmp_path):
    """examples/decelerator_woven_branch.py: at G = 0 the woven membrane solved from the cord net's state is
    the cord net's equilibrium (the same spin, sink and cone to 1e-3; measured 1e-5 to 1e-4), and the branch is followed in G."""
    import re
    import subprocess
    import sys

    from conftest import ROOT

    res = subprocess.run([sys.executable, str(ROOT / "examples" / "decelerator_woven_branch.py"), "--meshes", "10x5",
                          "--to", "1e-6", "--cache", str(tmp_path), "--csv", str(tmp_path)],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    cord = dict(re.findall(r"(spin_hz|sink_ft_s|cone_deg) ([-0-9.e+]+)", res.stdout.split("woven, G = 0")[0]))
    woven = dict(re.findall(r"(spin_rate_hz|sink_rate_ft_s|cone_angle_deg) ([-0-9.e+]+)",
                            res.stdout.split("woven, G = 0")[1].splitlines()[0]))
    for a, b in (("spin_hz", "spin_rate_hz"), ("sink_ft_s", "sink_rate_ft_s"), ("cone_deg", "cone_angle_deg")):
        assert float(woven[b]) == pytest.approx(float(cord[a]), rel=1e-3), (a, cord, woven)
    pts = pd.read_csv(tmp_path / "woven_branch_test6_10x5.csv")
    g = pts["fabric.shear_modulus_ratio"].to_numpy()
    assert g[0] == 0 and g[-1] == pytest.approx(1e-6) and pts["label"].iloc[-1] == "bound"
    assert pts["cone_angle_deg"].iloc[-1] < pts["cone_angle_deg"].iloc[0] - 1.0   # 1e-6 E_f of shear already moves it
