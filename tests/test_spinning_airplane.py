"""The steadily spinning airplane of [spin-airplane] (seed 003): component formulas against
hand values and the printed theta-form, symmetry, exact derivatives, and the spin modes."""
import json

import casadi as ca
import numpy as np
import pandas as pd
import pytest
from scipy.integrate import quad

import samara_nlp
from samara_nlp.continuation.systems import roots
from samara_nlp.core import Scan2D
from samara_nlp.numerics.checks import check_jacobian, fd_jacobian
from samara_nlp.models.spinning_airplane import COMPONENTS, components as comp, model as M, tables

from conftest import CASES

DIR = CASES / "spinning_airplane"
TAIL3, TAIL4 = DIR / "model_a_tail3.yaml", DIR / "model_a_tail4.yaml"
SIX = comp.SIX
DEG = np.pi / 180


# The seed's own configuration (eqs. 1-56 as printed): the 2-D section, strips over the whole span,
# no dihedral, no controls, the assumed fuselage table as written. The formula tests use it; the
# cases' additions (finite wing, exposed span, dihedral, controls) are tested on their own below.
SEED_FORM = {"post_stall": "section", "wing_span": "full", "chordwise_cp": "section", "htail_kinematics": "seed",
             "htail_span": "full", "wing.dihedral": "0 deg", "controls.elevator": "0 deg",
             "controls.aileron": "0 deg", "controls.rudder": "0 deg",
             "fuselage.side_force_reversal_angle": f"{np.degrees(tables.fuselage_side_force_reversal())} deg"}


@pytest.fixture(scope="module")
def case3():
    return samara_nlp.load_case(TAIL3).with_overrides(SEED_FORM)


@pytest.fixture(scope="module")
def cases_as_filed():
    return samara_nlp.load_case(TAIL3), samara_nlp.load_case(TAIL4)


def coefficients_at(case):
    f, p, _ = M.coefficients(case)

    def at(alpha_deg, w, beta_deg=0.0):
        tot, parts = f(alpha_deg * DEG, w, beta_deg * DEG, p)
        parts = np.asarray(parts, float)
        return dict(zip(SIX, np.asarray(tot, float).ravel())), {c: dict(zip(SIX, parts[k])) for k, c in
                                                                enumerate(COMPONENTS)}
    return at


@pytest.fixture(scope="module")
def coeffs(case3):
    f, p, _ = M.coefficients(case3)

    def at(alpha_deg, w, beta_deg=0.0, p=p):
        tot, parts = f(alpha_deg * DEG, w, beta_deg * DEG, p)
        tot = dict(zip(SIX, np.asarray(tot, float).ravel()))
        parts = np.asarray(parts, float)
        return tot, {c: dict(zip(SIX, parts[k])) for k, c in enumerate(COMPONENTS)}
    return at


def section_numeric(case):
    """c_n, c_a, x_cp of the case's section as numbers (the model's own formula)."""
    a = ca.SX.sym("a")
    cn, cax, xcp = comp.section_normal_axial(a, case["section.post_stall_normal_force_ratio"],
                                             case["section.stall_angle"])
    f = ca.Function("s", [a], [cn, cax, xcp])
    return lambda v: [float(x) for x in f(v)]


# --------------------------------------------------------------------------- wing strip theory
@pytest.mark.parametrize("alpha_deg, w", [(35, 0.218), (50, 0.33), (50, -0.33), (77, 0.92), (25, 0.6), (80, -0.62)])
def test_span_form_equals_printed_theta_form(case3, coeffs, alpha_deg, w):
    """Eqs. 6-10 as printed (theta-form, with the minus signs of eqs. 8 and 9 restored)
    against the model's span-fraction form, to quadrature accuracy."""
    a = alpha_deg * DEG
    lam = np.arctan(w)
    xcg = case3["cg.chord_fraction"]
    # the theta-form on [0, lambda] by a composite 8-point Gauss rule on 400 panels (far finer
    # than the model's 32 points), the section evaluated by the model's own formula
    x8, w8 = np.polynomial.legendre.leggauss(8)
    edges = np.linspace(0.0, lam, 401)
    h = np.diff(edges)[:, None] / 2
    t = ((edges[:-1, None] + edges[1:, None]) / 2 + h * x8).ravel()
    wt = (h * w8).ravel()
    s_ = ca.SX.sym("a")
    f = ca.Function("s", [s_], [ca.vertcat(*comp.section_normal_axial(
        s_, case3["section.post_stall_normal_force_ratio"], case3["section.stall_angle"]))]).map(t.size)
    cnR, caR, xR = np.asarray(f(a + t), float)
    cnL, caL, xL = np.asarray(f(a - t), float)
    sec4 = 1 / np.cos(t) ** 4
    tn = np.tan(t)
    ref = {
        "C_N": np.sum(wt * (cnR + cnL) * sec4) / (2 * np.tan(lam)),
        "C_A": np.sum(wt * (caR + caL) * sec4) / (2 * np.tan(lam)),
        "C_l": np.sum(wt * (cnL - cnR) * tn * sec4) / (4 * np.tan(lam) ** 2),   # eq. 8, its minus restored
        "C_n": np.sum(wt * (caR - caL) * tn * sec4) / (4 * np.tan(lam) ** 2),   # eq. 9, its minus restored
        "C_m": np.sum(wt * (cnR * (xcg - xR) + cnL * (xcg - xL)) * sec4) / (2 * np.tan(lam)),
    }
    _, parts = coeffs(alpha_deg, w)
    for k, v in ref.items():
        assert parts["wing"][k] == pytest.approx(v, abs=2e-6 if alpha_deg > 30 else 2e-4), k  # 25 deg: the strips cross the stall


@pytest.mark.parametrize("alpha_deg", [20, 35, 50, 77, 90])
def test_strip_theory_at_zero_spin_is_the_section_polar(case3, coeffs, alpha_deg):
    cn, cax, xcp = section_numeric(case3)(alpha_deg * DEG)
    _, parts = coeffs(alpha_deg, 0.0)
    wing = parts["wing"]
    assert wing["C_N"] == pytest.approx(cn, rel=1e-12)
    assert wing["C_A"] == pytest.approx(cax, rel=1e-12, abs=1e-14)
    assert wing["C_m"] == pytest.approx(cn * (case3["cg.chord_fraction"] - xcp), rel=1e-12)
    assert wing["C_l"] == 0 and wing["C_n"] == 0


def test_section_tables_follow_their_sources():
    df = tables.read_table(tables.SECTION_TABLE)
    f = tables.section()
    for a, cl, cd in zip(df["alpha_deg"], df["cl"], df["cd"]):
        v = np.asarray(f(a * DEG), float).ravel()
        assert v[0] == pytest.approx(cl, abs=1e-9) and v[1] == pytest.approx(cd, abs=1e-9)
        w = np.asarray(f(-a * DEG), float).ravel()
        assert w[0] == pytest.approx(-cl, abs=1e-9) and w[1] == pytest.approx(cd, abs=1e-9)
    cp = tables.read_table(tables.CP_TABLE)        # TN 3361 reversed-flow c.p., turned round
    for aw, x in zip(cp["alpha_deg"], cp["x_cp"]):
        assert float(tables._cp()((180 - aw) * DEG)) == pytest.approx(1 - x, abs=1e-9)
    assert tables.section_stall_angle() == pytest.approx(13 * DEG)
    x, eta = tables.jorgensen_table()                 # the smooth fit stays within the digitised scatter
    assert np.max(np.abs(tables.jorgensen_eta(x) - eta)) < 0.01


# --------------------------------------------------------------------------- rotational flow
def test_fully_stalled_normal_force_increment_eq11(case3, coeffs):
    for w in (0.2, 0.5, -0.5):
        _, parts = coeffs(80, w)
        rot = parts["wing_rotational"]
        assert rot["C_N"] == pytest.approx(2 * w * w / 3, rel=1e-9)       # eq. 11
        assert rot["C_l"] == pytest.approx(0.0, abs=1e-9)                 # eq. 11: C'_l = 0
        xcg = case3["cg.chord_fraction"]
        assert rot["C_m"] == pytest.approx(2 * w * w / 3 * (xcg - 0.5), rel=1e-9)   # eq. 17, x_cp = 0.5


@pytest.mark.parametrize("w", [0.6, 0.9, -0.6])
def test_partly_stalled_increments_eqs12_16(case3, coeffs, w):
    """Left wing partly stalled in a right spin (vice versa in a left spin): eq. 12 and the
    corrected eq. 16, damping (opposite to the spin's sign)."""
    alpha = 25 * DEG
    eta_s = np.tan(alpha - case3["section.stall_angle"]) / abs(w)
    assert eta_s < 0.5                                                   # far from the smoothed corner
    _, parts = coeffs(25, w)
    rot = parts["wing_rotational"]
    assert rot["C_N"] == pytest.approx(w * w / 3 * (1 + eta_s ** 3), rel=1e-6)
    assert rot["C_l"] == pytest.approx(-np.sign(w) * w * w / 16 * (1 - eta_s ** 4), rel=1e-6)
    assert rot["C_l"] != pytest.approx(-np.sign(w) * w * w / 16 * (1 - eta_s ** 2) ** 2, rel=1e-3)  # McCormick's eq. 13


def test_rotational_increments_vanish_below_stall(coeffs):
    _, parts = coeffs(8, 0.5)
    assert all(parts["wing_rotational"][k] == 0 for k in SIX)


def test_fully_shielded_fin_impingement_eq54():
    """Eq. 53 integrated by hand (11 c_v/24) and eq. 54 from the model's formula."""
    g = {"fin_arm": 3.4, "fin_cp_height": 0.6}
    ref = {"S": 9.1, "b": 7.46, "c": 1.22}
    S_v, c_v = 0.6, 0.62
    b_v = S_v / c_v
    for alpha_deg, w in ((80, 0.62), (50, -0.33)):
        a = alpha_deg * DEG
        out = comp.vertical_tail_rotational(a, w, 0.0, g, ref, S_v)
        eq54 = np.sign(w) * 11 * S_v / (3 * ref["S"]) * (w * g["fin_arm"] * np.sin(a) / ref["b"]) ** 2
        assert float(out["C_Y"]) == pytest.approx(eq54, rel=1e-12)
        Omega_over_V = 2 * w / ref["b"]
        eq53 = np.sign(w) * 2 * b_v / ref["S"] * (Omega_over_V * g["fin_arm"] * np.sin(a)) ** 2 * \
            quad(lambda r: 1 - (r / c_v) ** 2, 0, c_v / 2)[0]
        assert float(out["C_Y"]) == pytest.approx(eq53, rel=1e-10)
        assert float(out["C_n"]) == pytest.approx(-eq54 * g["fin_arm"] / ref["b"], rel=1e-12)   # eq. 56: antispin
        assert float(out["C_l"]) == pytest.approx(eq54 * g["fin_cp_height"] / ref["b"], rel=1e-12)  # prospin roll


# --------------------------------------------------------------------------- fuselage, tails
def test_fuselage_static_limit_is_eqs_21_25(case3, coeffs):
    """At w = 0 the spinning-fuselage strips (eqs. 29-33) are the static eqs. 21-25 on the
    same strips (on S_w: the seed's fuselage coefficients are on S_Bmax and vol)."""
    n = int(case3["fuselage.strips"])
    P = {k: case3[k] for k in M._param_names()}
    g, ref, *_ = M._geometry({k: ca.DM(v) for k, v in P.items()})
    l, ln, lc = case3["fuselage.length"], case3["fuselage.nose_length"], case3["fuselage.cabin_length"]
    # strips of equal width within nose, cabin and tail cone (a quarter, a quarter, the rest of n)
    pieces = [(0.0, ln, round(n / 4)), (ln, lc, round(n / 4)), (ln + lc, l - ln - lc, n - 2 * round(n / 4))]
    x = np.concatenate([a + L * (np.arange(m) + 0.5) / m for a, L, m in pieces])
    dx = np.concatenate([np.full(m, L / m) for a, L, m in pieces])
    assert x.size == n and dx.sum() == pytest.approx(l, rel=1e-14)
    b, db = (np.asarray(v, float).ravel() for v in g["fus_width"](ca.DM(x)))
    K = 1 - 2 * (1 - np.pi / 4) * case3["fuselage.corner_radius_ratio"] ** 2
    dS = 2 * K * b * db
    C1k = case3["fuselage.apparent_mass_factor"] * float(g["fus_k"])
    eps = float(g["fus_eta"])
    xcg = float(g["x_cg"])
    cn0 = float(tables.fuselage_section()(0.0)[0])
    for a_deg in (35, 60, 85):
        a = a_deg * DEG
        N = C1k * np.sin(2 * a) * np.cos(a / 2) * dS + np.sin(a) ** 2 * eps * b * cn0
        _, parts = coeffs(a_deg, 0.0)
        fus = parts["fuselage"]
        assert fus["C_N"] == pytest.approx((N * dx).sum() / float(ref["S"]), rel=1e-10)
        assert fus["C_m"] == pytest.approx((N * dx * (xcg - x)).sum() / float(ref["S"] * ref["c"]), rel=1e-10)
        assert fus["C_Y"] == pytest.approx(0.0, abs=1e-14) and fus["C_n"] == pytest.approx(0.0, abs=1e-14)
    assert float(g["fus_k"]) == pytest.approx(0.859, abs=2e-3)       # Munk k2 - k1, prospheroid l/d = 5.6


def test_fuselage_moments_are_smooth_in_the_fuselage_lengths(case3):
    """The strips end where nose, cabin and tail cone end, so no strip centre crosses the tail
    cone's start (where dS_B/dx jumps) as a length changes: the fuselage's C_m and C_n change by
    their derivative times the step across nose lengths where equal strips jumped (1.2830 to
    1.2834 m: alpha jumped 0.16 deg), and over a fine scan no step is far beyond its neighbours."""
    w = 0.4
    vals = []
    grid = np.linspace(1.20, 1.36, 161)
    for ln in grid:
        _, parts = coefficients_at(case3.with_overrides({"fuselage.nose_length": f"{ln} m"}))(50.0, w, -10.0)
        vals.append((parts["fuselage"]["C_m"], parts["fuselage"]["C_n"]))
    d = np.abs(np.diff(np.asarray(vals), axis=0))
    med = np.median(d, axis=0)
    assert np.all(d <= 3 * med + 1e-12), (d.max(axis=0), med)


def test_fuselage_is_prospin_and_tail_cone_galloping(coeffs):
    """[spin-airplane] 'the contribution of body was generally found to be prospin at all alpha'."""
    for a in (35, 50, 77, 80):
        _, parts = coeffs(a, 0.3)
        assert parts["fuselage"]["C_n"] > 0


def test_wing_wake_immersion_rule(case3):
    s = samara_nlp.build(case3).with_parameters({"htail.wake_edge_width": 0.005})   # the band is 0.14 m wide at 6.7 deg
    at = lambda a: s.eval_outputs([a * DEG, 0.3, 0.0, 30.0])["htail_wake_factor"]  # noqa: E731
    assert at(6.7) < 0.1                # the low tail is in the wake between 5.4 and 8 deg (geometry)
    assert at(3) > 0.9 and at(12) > 0.9
    assert at(40) > 0.999 and at(80) > 0.999


def test_shielded_area_geometry():
    """A rectangular unswept fin wholly inside the wake ellipse at 90 deg is fully shielded;
    one below the tail plane is not shielded at all."""
    sm = {"angle_width": 2 * DEG}
    g = {"htail_chord": 1.0, "htail_mid_x": 5.0, "htail_z": 0.0, "htail_stall": 13 * DEG,
         "wake_offset": 0.5, "wake_length": 3.8, "wake_width": np.sqrt(2), "wake_full_angle": 40 * DEG,
         "shield_width": 1e-4, "fin_root_chord": 0.6, "fin_tip_chord": 0.6, "fin_height": 1.0,
         "fin_root_x": 4.7, "fin_root_z": 0.05, "fin_sweep": 0.0}
    A = float(comp.shielded_area(90 * DEG, g, 24, sm))
    assert A == pytest.approx(0.6, rel=2e-3)
    g_low = dict(g, fin_root_z=-1.2, fin_height=1.0)
    assert float(comp.shielded_area(90 * DEG, g_low, 24, sm)) == pytest.approx(0.0, abs=1e-3)
    # a fin reaching above the bubble's top (2.4 c_t at 90 deg) keeps its top unshielded
    g_tall = dict(g, fin_height=3.0)
    A_tall = float(comp.shielded_area(90 * DEG, g_tall, 48, sm))
    assert 0.6 * 1.5 < A_tall < 0.6 * 2.35


def test_tails_differ_in_shielding_only():
    c3, c4 = samara_nlp.load_case(TAIL3).with_overrides(SEED_FORM), samara_nlp.load_case(TAIL4).with_overrides(SEED_FORM)
    differ = [k for k in c3.parameters if c3[k] != c4[k]]
    assert differ == ["htail.height"]
    s3, s4 = samara_nlp.build(c3), samara_nlp.build(c4)
    a3 = [s3.eval_outputs([a * DEG, 0.3, 0, 30])["shielded_area_m2"] for a in (35, 80)]
    a4 = [s4.eval_outputs([a * DEG, 0.3, 0, 30])["shielded_area_m2"] for a in (35, 80)]
    assert a3[0] < a4[0] and a3[1] > a4[1]       # the raised tail shields more at 35 deg, less at 80 deg


# --------------------------------------------------------------------------- symmetry
@pytest.mark.parametrize("alpha_deg", [30, 50, 77])
def test_symmetry_in_spin_direction(coeffs, alpha_deg):
    for w in (0.2, 0.6, 1.0):
        tp, pp = coeffs(alpha_deg, w)
        tm, pm = coeffs(alpha_deg, -w)
        for k in SIX:
            sign = 1 if k in ("C_N", "C_A", "C_m") else -1
            assert tm[k] == pytest.approx(sign * tp[k], abs=1e-12), k
            for c in COMPONENTS:
                assert pm[c][k] == pytest.approx(sign * pp[c][k], abs=1e-12), (c, k)


def test_sideslip_mirror(coeffs):
    """(w, beta) -> (-w, -beta) mirrors the airplane: even and odd coefficients as above."""
    tp, _ = coeffs(50, 0.4, 6.0)
    tm, _ = coeffs(50, -0.4, -6.0)
    for k in SIX:
        sign = 1 if k in ("C_N", "C_A", "C_m") else -1
        assert tm[k] == pytest.approx(sign * tp[k], abs=1e-12)


# --------------------------------------------------------------------------- the equilibrium
def test_inertial_moments_are_the_issue_forms(case3):
    """Euler's omega x (I omega) in coefficient form equals the closed forms the issue quotes."""
    s = samara_nlp.build(case3)
    m, b, c, rho = case3["mass"], case3["wing.span"], case3["wing.mean_chord"], case3["air_density"]
    S = b * c
    mu = m / (rho * S * b)
    Ix, Iy, Iz, Ixz = (case3[f"inertia.{k}"] for k in ("Ix", "Iy", "Iz", "Ixz"))
    Ixz = 37.0                                     # a nonzero product to test its terms
    sys2 = s.with_parameters({"inertia.Ixz": Ixz})
    mb2 = m * b * b
    rng = np.random.default_rng(3)
    for _ in range(5):
        a, w, beta = rng.uniform(0.3, 1.5), rng.uniform(-1, 1), rng.uniform(-0.3, 0.3)
        y = sys2.eval_outputs([a, w, beta, 30.0])
        Cm = -4 * mu * (b / c) * w ** 2 * np.cos(beta) ** 2 * ((Iz - Ix) / mb2 * np.sin(2 * a)
                                                              - 2 * Ixz / mb2 * np.cos(2 * a))
        Cl = -8 * mu * w ** 2 * np.sin(beta) * np.cos(beta) * ((Iy - Iz) / mb2 * np.sin(a) + Ixz / mb2 * np.cos(a))
        Cn = -8 * mu * w ** 2 * np.sin(beta) * np.cos(beta) * ((Ix - Iy) / mb2 * np.cos(a) - Ixz / mb2 * np.sin(a))
        assert y["C_m_inertial"] == pytest.approx(Cm, rel=1e-12, abs=1e-15)
        assert y["C_l_inertial"] == pytest.approx(Cl, rel=1e-12, abs=1e-15)
        assert y["C_n_inertial"] == pytest.approx(Cn, rel=1e-12, abs=1e-15)


@pytest.fixture(scope="module")
def coarse_roots():
    """Both tails' roots on a coarser grid than `samara roots` uses (fast)."""
    out = {}
    for name, path in (("tail3", TAIL3), ("tail4", TAIL4)):
        s = samara_nlp.build(samara_nlp.load_case(path))
        h = s.hints.scan2d
        s = s.replace(hints=s.hints.replace(scan2d=Scan2D(h.hold, h.release, M.search_grid(15, 12))))
        out[name] = (s, roots(s))
    return out


def test_spin_modes_found_for_both_tails(coarse_roots):
    for name, (s, found) in coarse_roots.items():
        assert found, name
        search = found.search
        assert search is not None and not search.unexplained, name
        assert np.count_nonzero(search.winding) >= 1
        inside = [r for r in found if 20 <= r.outputs["alpha_deg"] <= 90 and 0 < r.outputs["reduced_spin_rate"] <= 1.2]
        assert inside, name
        for r in found:
            assert r.converged and r.residual_norm <= 1e-10
            res = s.eval_residual(r.x_vec)
            _, rs = s.scales()
            assert np.max(np.abs(res / rs)) <= 1e-10
            o = r.outputs
            # the vertical force balance: the weight on the axial force along the spin axis
            assert o["descent_speed_m_s"] > 0 and o["spin_radius_m"] >= 0
            assert o["spin_rate_rad_s"] == pytest.approx(2 * o["descent_speed_m_s"] * o["reduced_spin_rate"] /
                                                          s.case["wing.span"], rel=1e-12)
        assert "every winding cell holds a root found" in search.statement()


def test_modes_do_not_depend_on_the_smoothing(coarse_roots):
    """Every smoothing width halved (exponent doubled): the mode moves by less than the
    quoted modes' precision."""
    s, found = coarse_roots["tail3"]
    base = found[0]
    finer = s.with_parameters({"smoothing.stall_extent_exponent": 32, "smoothing.angle_width": 1 * DEG,
                               "htail.wake_edge_width": 0.025, "wake.shield_width": 0.005})
    sol = samara_nlp.solve(finer, x0=base.x_vec, method="newton")
    assert sol.converged
    assert abs(sol.outputs["alpha_deg"] - base.outputs["alpha_deg"]) < 0.2
    assert abs(sol.outputs["reduced_spin_rate"] - base.outputs["reduced_spin_rate"]) < 0.005


def test_exact_jacobian_of_the_spin_equilibrium(coarse_roots):
    s, found = coarse_roots["tail4"]
    for x in (found[0].x_vec, np.array([40 * DEG, 0.3, 0.05, 35.0]), np.array([80 * DEG, -0.7, -0.1, 25.0])):
        err, _, _ = check_jacobian(s, x)
        assert err < 1e-6
    err_p, _, _ = check_jacobian(s, found[0].x_vec, wrt="p")
    assert err_p < 1e-5


def test_exact_jacobian_of_the_coefficients(case3):
    f, p, _ = M.coefficients(case3)
    a, w, b = ca.MX.sym("a"), ca.MX.sym("w"), ca.MX.sym("b")
    tot, parts = f(a, w, b, p)
    out = ca.vertcat(tot, ca.vec(parts))
    J = ca.Function("J", [a, w, b], [ca.jacobian(out, ca.vertcat(a, w, b))])
    F = ca.Function("F", [a, w, b], [out])
    for x in ([35 * DEG, 0.22, 0.0], [77 * DEG, 0.92, -0.08], [52 * DEG, -0.45, 0.12]):
        exact = np.asarray(J(*x), float)
        approx = fd_jacobian(lambda v: np.asarray(F(*v), float).ravel(), np.array(x), rel_step=1e-6)
        scale = np.maximum(np.max(np.abs(exact), axis=1, keepdims=True), 1e-3)
        assert np.max(np.abs(exact - approx) / scale) < 1e-5


# --------------------------------------------------------------------------- command line
def test_coefficients_json_contract(cli):
    r = cli("coefficients", TAIL3, "--alpha", "60 deg", "--omega", "0.3", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["schema_version"] == 1
    assert doc["alpha_deg"] == pytest.approx(60) and doc["omega_hat"] == 0.3
    assert set(doc["coefficients"]) == set(SIX)
    assert set(doc["components"]) == set(COMPONENTS)
    for c in COMPONENTS:
        assert set(doc["components"][c]) == set(SIX)
    for k in SIX:
        assert doc["coefficients"][k] == pytest.approx(sum(doc["components"][c][k] for c in COMPONENTS), abs=1e-12)


def test_coefficients_table_and_plot(tmp_path, capsys):
    from samara_nlp.interface.cli import main
    out = tmp_path / "T.parquet"
    assert main(["coefficients", str(TAIL4), "--alpha", "30 deg:90 deg:13", "--omega", "-0.9:0.9:19",
                 "--out", str(out)]) == 0       # a negative range after --omega is its value
    df = pd.read_parquet(out)
    assert len(df) == 13 * 19 and {"alpha_deg", "omega_hat", "C_n_vtail_rotational"} <= set(df.columns)
    png = tmp_path / "T.png"
    assert main(["plot", str(out), "--alpha", "35 deg", "--out", str(png)]) == 0
    assert png.stat().st_size > 20000
    assert main(["plot", str(out), "--alpha", "52 deg", "--out", str(png)]) == 2
    assert "alpha = 52 deg" in capsys.readouterr().err


@pytest.mark.parametrize("args, key", [
    (["--alpha", "60", "--omega", "0.3"], "--alpha"),
    (["--alpha", "60 deg", "--omega", "0.3:1"], "--omega"),
    (["--alpha", "60 deg", "--omega", "0.3", "--out", "x.txt"], "--out"),
])
def test_coefficients_bad_input_exits_2(args, key, capsys):
    from samara_nlp.interface.cli import main
    assert main(["coefficients", str(TAIL3), *args]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and key in err and "Traceback" not in err


@pytest.mark.parametrize("key, value, reported", [
    ("fuselage.cabin_length", "4.5 m", None), ("fuselage.max_width", "6 m", None),
    ("wake.full_model_angle", "10 deg", None),
    ("wake.full_model_angle", "19 deg", None),              # below the finite tail's stall, 20.3 deg
    ("htail.span", "0.5 m", "wake.full_model_angle"),        # AR 0.68: the tail's A_CL1 is 44 deg
    ("section.lift_slope", "0.02 /deg", "wing.span"),        # AERODAS' lift would not peak (eq. 6c)
    ("controls.aileron_inboard", "0.97", None)])
def test_inconsistent_geometry_is_bad_input(key, value, reported):
    case = samara_nlp.load_case(TAIL3, overrides={key: value})
    with pytest.raises(samara_nlp.CaseError, match=(reported or key).replace(".", r"\.")):
        samara_nlp.build(case)


def test_inconsistent_geometry_on_the_command_line(cli):
    r = cli("solve", TAIL3, "--set", "fuselage.cabin_length=4.5 m")
    assert r.returncode == 2 and "fuselage.cabin_length" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


# --------------------------------------------------------------------------- the finite wing, exposed span, controls
def _aerodas(case, AR, tc):
    sec = {"cl_max": case["section.max_lift_coefficient"], "stall_deg": case["section.stall_angle"] / DEG,
           "cd_stall": case["section.drag_at_stall"], "cd0": case["section.zero_lift_drag"],
           "slope_deg": case["section.lift_slope"] * DEG, "AR": AR, "tc": tc}
    k = comp.aerodas_constants(sec)
    a = ca.SX.sym("a")
    f = ca.Function("f", [a], [ca.vertcat(*comp.finite_wing_normal_axial(a, k, 2 * DEG)[:2])])
    return k, lambda deg: np.asarray(f(deg * DEG), float).ravel()


def test_aerodas_finite_wing_hand_values(case3):
    """[aerodas] eqs. 8-11 by hand at Model A's stand-in AR = 6.11, t/c = 0.12: C_D2max and C_L2max,
    the normal force at 90 deg (C_D2max plus nothing of C_L, which crosses zero at 92 deg) and the
    post-stall lift at 45 deg; the pre-stall lift peaks at A_CL1 (eq. 6: dC_L1/dalpha = 0 there)."""
    AR, tc = case3["wing.span"] / case3["wing.mean_chord"], 0.12
    k, f = _aerodas(case3, AR, tc)
    G = 2.3 * np.exp(-(0.65 * tc) ** 0.9) * (0.52 + 0.48 * np.exp(-(6.5 / AR) ** 1.1))
    F = 1.19 * (1 - tc ** 2) * (0.65 + 0.35 * np.exp(-(9 / AR) ** 2.3))
    assert float(k["CD2max"]) == pytest.approx(G, rel=1e-12) and 1.40 < G < 1.45
    assert float(k["CL2max"]) == pytest.approx(F, rel=1e-12) and 0.79 < F < 0.81
    cn90, ca90 = f(90.0)
    cl90 = -0.032 * (90 - 92) - (1.632 - F) * (2 / 51) ** (1 + F / (1.632 - F))
    assert cn90 == pytest.approx(G, abs=1e-9)
    assert abs(ca90) < abs(cl90)                      # joined across 90 deg: between -C_L(90) and +C_L(90)
    cl45 = -0.032 * (45 - 92) - (1.632 - F) * (47 / 51) ** (1 + F / (1.632 - F))
    ACD1 = float(k["ACD1"])
    cd45 = float(k["CD1max"]) + (G - float(k["CD1max"])) * np.sin((45 - ACD1) / (90 - ACD1) * np.pi / 2)
    cn45 = f(45.0)[0]
    assert cn45 == pytest.approx(max(cl45, -1) * np.cos(np.pi / 4) + cd45 * np.sin(np.pi / 4), rel=2e-3)
    A = float(k["ACL1"])
    d = 1e-4
    assert (f(A + d)[0] - f(A - d)[0]) / (2 * d) == pytest.approx(
        (f(A + 2 * d)[0] - f(A)[0]) / (2 * d), abs=0.01)         # smooth through the peak
    # odd/even in the local angle, the flat plate's symmetry about 90 deg
    for deg in (20.0, 50.0, 75.0):
        assert f(-deg)[0] == pytest.approx(-f(deg)[0], abs=1e-12) and f(-deg)[1] == pytest.approx(f(deg)[1], abs=1e-12)
        assert f(180 - deg)[0] == pytest.approx(f(deg)[0], abs=1e-12)
        assert f(180 - deg)[1] == pytest.approx(-f(deg)[1], abs=1e-12)
    # large aspect ratio: the 2-D maxima of eqs. 9-10
    k_inf, _ = _aerodas(case3, 1e6, tc)
    assert float(k_inf["CD2max"]) == pytest.approx(2.3 * np.exp(-(0.65 * tc) ** 0.9), rel=1e-6)


def test_exposed_span_removes_the_fuselage_covered_strips(cases_as_filed):
    """At w = 0 every strip of the rectangle sees alpha: the exposed wing's C_N is (1 - b_h/b) of the
    full one, b_h the fuselage width at the wing's mid chord; the fuselage is the same."""
    c3 = cases_as_filed[0].with_overrides({"wing.dihedral": "0 deg", "controls.aileron": "0 deg"})
    full = coefficients_at(c3.with_overrides({"wing_span": "full"}))
    exp = coefficients_at(c3)
    P = {k: ca.DM(c3[k]) for k in M._param_names()}
    g, *_ = M._geometry(P)
    bh = float(g["fus_width"](c3["wing.leading_edge_x"] + c3["wing.mean_chord"] / 2)[0])
    for a in (30, 90):
        _, pf = full(a, 0.0)
        _, pe = exp(a, 0.0)
        assert pe["wing"]["C_N"] == pytest.approx((1 - bh / c3["wing.span"]) * pf["wing"]["C_N"], rel=1e-10)
        assert pe["fuselage"]["C_N"] == pf["fuselage"]["C_N"]


def test_flap_effectiveness_thin_aerofoil():
    assert float(comp.flap_effectiveness(0.25)) == pytest.approx(1 - (2 * np.pi / 3 - np.sin(2 * np.pi / 3)) / np.pi,
                                                                 rel=1e-12)
    assert float(comp.flap_effectiveness(1.0)) == pytest.approx(1.0) and float(comp.flap_effectiveness(0.0)) == 0


def test_controls_shift_the_strip_angles_with_their_signs(case3):
    """Elevator: the tail's strips at alpha + tau K delta_e (exactly, at w = 0 where they all see
    alpha); aileron > 0 rolls right wing down, rudder > 0 yaws nose right (attached flow, low alpha)."""
    K, de = case3["controls.large_deflection_factor"], -10 * DEG
    tau = float(comp.flap_effectiveness(case3["controls.elevator_chord_ratio"]))
    base = coefficients_at(case3)
    el = coefficients_at(case3.with_overrides({"controls.elevator": f"{de / DEG} deg"}))
    for a in (5.0, 60.0):
        _, p_el = el(a, 0.0)
        _, p_sh = base(a + tau * K * de / DEG, 0.0)
        # the tail's strips at the shifted angle; its arm the same, only the immersion factor differs
        assert p_el["htail"]["C_N"] / max(float(samara_nlp.build(case3).eval_outputs([a * DEG, 0, 0, 30])
                                                ["htail_wake_factor"]), 1e-9) == pytest.approx(
            p_sh["htail"]["C_N"] / float(samara_nlp.build(case3).eval_outputs(
                [(a + tau * K * de / DEG) * DEG, 0, 0, 30])["htail_wake_factor"]), rel=1e-9)
    _, p0 = base(5.0, 0.0)
    _, pa = coefficients_at(case3.with_overrides({"controls.aileron": "10 deg"}))(5.0, 0.0)
    assert p0["wing"]["C_l"] == pytest.approx(0, abs=1e-14) and pa["wing"]["C_l"] > 1e-3
    _, pr = coefficients_at(case3.with_overrides({"controls.rudder": "10 deg"}))(5.0, 0.0)
    assert p0["vtail"]["C_n"] == pytest.approx(0, abs=1e-14) and pr["vtail"]["C_n"] > 1e-3


def test_dihedral_gives_the_wing_a_sideslip_rolling_moment(case3):
    """Without dihedral the wing's C_l at w = 0 does not depend on beta; with Gamma > 0 a
    positive sideslip raises the right wing's angle: C_l < 0 below the stall (the dihedral effect)."""
    flat = coefficients_at(case3)
    dih = coefficients_at(case3.with_overrides({"wing.dihedral": "5 deg"}))
    assert flat(8, 0.0, 6.0)[1]["wing"]["C_l"] == pytest.approx(0, abs=1e-14)
    assert dih(8, 0.0, 6.0)[1]["wing"]["C_l"] < -1e-3
    assert dih(8, 0.0, -6.0)[1]["wing"]["C_l"] == pytest.approx(-dih(8, 0.0, 6.0)[1]["wing"]["C_l"], rel=1e-10)


def test_fuselage_side_force_turns_at_the_reversal_angle(case3):
    """The side-force table read on the stretched axis: unchanged at the table's own reversal
    angle, and at 30 deg prospin (c_y > 0) to 30 deg and antispin beyond."""
    rev0 = tables.fuselage_side_force_reversal()
    phi = ca.SX.sym("phi")
    for rev in (rev0, 30 * DEG):
        f = ca.Function("f", [phi], [tables.fuselage_section()(comp.side_force_angle(phi, rev, rev0))[1]])
        cy = lambda d: float(f(d * DEG))  # noqa: E731
        if rev == rev0:
            for d in (5, 10, 25, 60):
                assert cy(d) == pytest.approx(float(tables.fuselage_section()(d * DEG)[1]), abs=1e-12)
        assert cy(rev / DEG - 1) > 0 and cy(rev / DEG + 1) < 0 and cy(-(rev / DEG - 1)) < 0


def test_cases_carry_the_prospin_controls_of_a_right_spin(cases_as_filed):
    """[spin-airplane]: the free-spin modes were measured with prospin controls: in a right spin
    (w > 0, the modes the cases search) elevator up, ailerons and rudder with the spin."""
    for c in cases_as_filed:
        assert c["controls.elevator"] < 0 and c["controls.aileron"] > 0 and c["controls.rudder"] > 0
        assert c.options["post_stall"] == "aerodas" and c.options["wing_span"] == "exposed"


def test_spin_start_selects_a_mode_without_a_new_graph(cli):
    """`--set spin_start=flat` starts the single solve in the flat band (uncertainty, sensitivity on
    one mode) and shares the case's graph (the option is not part of the structure)."""
    c = samara_nlp.load_case(TAIL4)
    assert M.template(*M._structure(c)) is M.template(*M._structure(c.with_overrides({"spin_start": "flat"})))
    r = cli("uncertainty", TAIL4, "--set", "spin_start=flat", "--samples", "0", "--outputs", "alpha_deg",
            "reduced_spin_rate", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    nominal = {row["output"]: row["nominal"] for row in doc["outputs"]}
    assert 65 <= nominal["alpha_deg"] <= 90 and nominal["reduced_spin_rate"] > 0


# --------------------------------------------------------------------------- c.p. and the tail's pitch balance
def test_flat_plate_centre_of_pressure_is_the_sources_law():
    """[flat-plate-cp]: C_m,c/4 = -C_N (0.25 - 0.175 (1 - 2 alpha/pi)), so x_cp/c = 0.5 - 0.175 (1 - 2 alpha/pi):
    0.3833 at 30 deg, 0.4125 at 45, 0.4417 at 60, 0.5 at 90; the plate's symmetry beyond 90 deg
    (x_cp(180 - a) = 1 - x_cp(a)), even in alpha; the section's c.p. below the stall."""
    a = ca.SX.sym("a")
    stall = 17.3 * DEG
    f = ca.Function("f", [a], [comp.chordwise_cp(a, tables.section()(a)[2], stall, "flat_plate")])
    at = lambda deg: float(f(deg * DEG))
    for deg, hand in ((30, 0.38333333), (45, 0.4125), (60, 0.44166667), (90, 0.5)):
        assert at(deg) == pytest.approx(0.5 - 0.175 * (1 - 2 * deg / 180), abs=1e-12)
        assert at(deg) == pytest.approx(hand, abs=1e-8)
        assert at(180 - deg) == pytest.approx(1 - at(deg), abs=1e-12) and at(-deg) == pytest.approx(at(deg), abs=1e-12)
    assert at(10) == pytest.approx(float(tables.section()(10 * DEG)[2]), abs=1e-12)
    g = ca.Function("g", [a], [comp.chordwise_cp(a, tables.section()(a)[2], stall, "section")])
    assert float(g(60 * DEG)) == pytest.approx(float(tables.section()(60 * DEG)[2]), abs=1e-15)


def test_wing_pitching_moment_uses_the_chosen_centre_of_pressure(cases_as_filed):
    """The rectangular wing at w = 0, beta = 0 (no dihedral, no ailerons: every strip at alpha):
    C_m = C_N (x_cg - x_cp)/c with x_cp the law of option chordwise_cp."""
    c3 = cases_as_filed[0].with_overrides({"wing.dihedral": "0 deg", "controls.aileron": "0 deg"})
    xcg = c3["cg.chord_fraction"]
    for law, xcp in (("flat_plate", lambda d: 0.5 - 0.175 * (1 - 2 * d / 180)),
                     ("section", lambda d: float(tables.section()(d * DEG)[2]))):
        at = coefficients_at(c3.with_overrides({"chordwise_cp": law}))
        for d in (40.0, 60.0, 85.0):
            _, parts = at(d, 0.0)
            assert parts["wing"]["C_m"] == pytest.approx(parts["wing"]["C_N"] * (xcg - xcp(d)), rel=1e-9)


def test_tail_rigid_body_kinematics_adds_the_pitch_rate(case3):
    """Option htail_kinematics: rigid_body: each tail strip moves at e + (Omega/V) e x r (omega = Omega e,
    r its position from the c.g., the mid chord's), computed here with numpy's cross product and the
    section polar; at beta = 0 there is no pitch rate and it equals the seed's strips. With beta < 0
    (the spin's) the pitch rate lowers the tail's local angle and dynamic pressure: its nose-down C_m shrinks."""
    a, w, b = 50 * DEG, 0.33, -14 * DEG
    rb_case = case3.with_overrides({"htail_kinematics": "rigid_body"})
    seed, rb = coefficients_at(case3), coefficients_at(rb_case)
    assert rb(50.0, w, 0.0)[1]["htail"]["C_N"] == pytest.approx(seed(50.0, w, 0.0)[1]["htail"]["C_N"], rel=1e-12)
    bw, cw = case3["wing.span"], case3["wing.mean_chord"]
    bt, ct = case3["htail.span"], case3["htail.mean_chord"]
    x_cg = case3["wing.leading_edge_x"] + case3["cg.chord_fraction"] * cw
    lx, lz = case3["htail.leading_edge_x"] + ct / 2 - x_cg, -case3["htail.height"]
    e = np.array([np.cos(a) * np.cos(b), np.sin(b), np.sin(a) * np.cos(b)])
    s = ca.SX.sym("s")
    polar = ca.Function("p", [s], [comp.section_normal_axial(s, case3["section.post_stall_normal_force_ratio"],
                                                             case3["section.stall_angle"])[0]])
    xg, wg = np.polynomial.legendre.leggauss(M.TAIL_STRIPS)
    eta, W = (xg + 1) / 2, wg / 2
    CN = 0.0
    for sg in (1, -1):
        for k in range(len(eta)):
            r = np.array([-lx, sg * eta[k] * bt / 2, lz])
            v = e + 2 * w / bw * np.cross(e, r)
            al = np.arctan2(v[2], v[0])
            CN += bt / (2 * bw * cw) * ct * W[k] * (v[0] ** 2 + v[2] ** 2) * float(polar(al))
    eta_t = samara_nlp.build(rb_case).eval_outputs([a, w, b, 30.0])["htail_wake_factor"]
    _, pr = rb(50.0, w, b / DEG)
    _, ps = seed(50.0, w, b / DEG)
    assert pr["htail"]["C_N"] == pytest.approx(eta_t * CN, rel=1e-10)
    assert 0 > pr["htail"]["C_m"] > ps["htail"]["C_m"] + 0.02


def test_exposed_tail_span_only_where_the_stabiliser_sits_on_the_tail_cone(cases_as_filed):
    """Option htail_span: exposed: tail 3's stabiliser (on the tail cone, below the fin root) loses the
    strips inside the cone's width at its mid chord (hand value: the straight cone from 1.0 m at the
    cabin's end, 2.6 m, to 0.15 m at 5.6 m, 0.273 m wide at 5.165 m: C_N times 1 - 0.273/2.495);
    tail 4's (raised on the fin) keeps its whole span."""
    for c, covered in zip(cases_as_filed, (True, False)):
        c = c.with_overrides({"controls.elevator": "0 deg", "htail_span": "full"})
        full = coefficients_at(c)(60.0, 0.0)[1]["htail"]["C_N"]
        exp = coefficients_at(c.with_overrides({"htail_span": "exposed"}))(60.0, 0.0)[1]["htail"]["C_N"]
        if covered:
            x = c["htail.leading_edge_x"] + c["htail.mean_chord"] / 2
            x0 = c["fuselage.nose_length"] + c["fuselage.cabin_length"]
            bmax, tail = c["fuselage.max_width"], c["fuselage.tail_width_ratio"] * c["fuselage.max_width"]
            width = bmax - (bmax - tail) * (x - x0) / (c["fuselage.length"] - x0)
            assert width == pytest.approx(0.273, abs=1e-3)
            assert exp == pytest.approx((1 - width / c["htail.span"]) * full, rel=1e-6)
        else:
            assert exp == pytest.approx(full, rel=1e-5)


def test_rotary_coefficients_at_zero_angle_of_attack_are_finite_and_continuous():
    """At alpha = 0 the tail's wake ellipse has no size (0/0, weighted by 0): the coefficients were NaN and
    `samara coefficients --alpha "0 deg"` refused a documented angle."""
    import numpy as np

    import samara_nlp
    from samara_nlp.interface.commands.coefficients import SIX, table

    case = samara_nlp.load_case("cases/spinning_airplane/model_a_tail3.yaml")
    df = table(case, np.radians([-1e-3, 0.0, 1e-3]), np.array([0.2]), 0.0)
    v = df[list(SIX)].to_numpy()
    assert np.all(np.isfinite(v))
    assert np.allclose(v[1], 0.5 * (v[0] + v[2]), rtol=1e-4, atol=1e-6)


def test_the_coefficients_table_in_blocks_is_the_whole_and_stops_for_a_ctrl_c(monkeypatch):
    """The rotary-balance grid is mapped in blocks with a Ctrl-C checked between them (one call over 160 000
    points ran 50 s past a Ctrl-C and exited 0): the blocks give the same table to the bit."""
    import numpy as np

    import samara_nlp
    from samara_nlp.interface.commands import coefficients as C
    from samara_nlp.numerics import interrupt

    case = samara_nlp.load_case(CASES / "spinning_airplane" / "model_a_tail3.yaml")
    alphas, omegas = np.radians(np.linspace(0, 90, 10)), np.linspace(-0.9, 0.9, 7)
    whole = C.table(case, alphas, omegas)
    monkeypatch.setattr(C, "BLOCK", 8)
    blocks = C.table(case, alphas, omegas)
    assert whole.equals(blocks)
    interrupt._STATE["flag"] = True
    try:
        with pytest.raises(KeyboardInterrupt):
            C.table(case, alphas, omegas)
    finally:
        interrupt._STATE["flag"] = False
