"""[samara-dyn] (seed 002): the controls model of the mechanical samaras and the unsteady-BEM drop.

Independent checks of the building blocks (section loads against the
appendix's sin/cos form, the held-roll equations of motion against Euler's
equations by differencing the body rates), exact Jacobians against finite
differences on every variant, the slides' claims (C_D0 != 0 is needed at
psi = 0; the C_D0 bound as an output), the drop from rest to autorotation and
its settling on the equilibrium ``samara solve`` gives, and the CLI contract.
"""
from __future__ import annotations

import json
from pathlib import Path

import casadi as ca
import numpy as np
import pandas as pd
import pytest

from samara_nlp import build, load_case, solve
from samara_nlp.aero import section_loads
from samara_nlp.mechanics import body_rates_321, held_roll_accelerations
from samara_nlp.numerics.checks import check_jacobian
from samara_nlp.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
CONTROLS = ROOT / "cases" / "samara_controls"
DROP = ROOT / "cases" / "samara_drop"
TABLE2 = {"A41": (9.64e-6, 4.99e-7, 1.01e-5, 0.168), "B41": (7.62e-6, 5.80e-7, 8.18e-6, 0.150),
          "C41": (1.00e-5, 5.16e-7, 1.05e-5, 0.168), "D41": (7.65e-6, 6.59e-7, 8.29e-6, 0.135)}


@pytest.fixture(scope="module")
def a41():
    s = build(load_case(CONTROLS / "A41.yaml"))
    sol = solve(s)
    assert sol.converged
    return s, sol


@pytest.fixture(scope="module")
def palmatum():
    s = build(load_case(DROP / "acer_palmatum.yaml"))
    sol = solve(s)
    assert sol.converged
    return s, sol


# ----------------------------------------------------------------------------- building blocks
def test_section_loads_equal_the_appendix_sin_cos_form():
    rng = np.random.default_rng(3)
    vy, vz = rng.normal(size=50) * 3, rng.normal(size=50) * 3
    chord, rho, cd0 = 0.02, 1.2, 0.07
    dFy, dFz, U = (np.asarray(v, float).ravel() for v in section_loads(ca.DM(vy), ca.DM(vz), chord, rho, cd0, eps=0))
    alpha = np.arctan2(-vz, vy)                       # |U| cos(alpha) = v_y, |U| sin(alpha) = -v_z
    CL = 2 * np.pi * np.sin(alpha)
    CD = CL * np.sin(alpha) + cd0
    q = 0.5 * rho * chord * (vy ** 2 + vz ** 2)
    assert np.allclose(dFy, q * (np.sin(alpha) * CL - np.cos(alpha) * CD), rtol=1e-12, atol=1e-14)
    assert np.allclose(dFz, q * (np.cos(alpha) * CL + np.sin(alpha) * CD), rtol=1e-12, atol=1e-14)


def test_roll_angle_is_the_negative_of_the_samara_flex_pitch():
    """The sign behind cases/samara_drop/acer_palmatum.yaml's roll angle: an element's thrust and spin
    moment at roll psi equal [samara-flex]'s dT = L cos(phi) + D sin(phi), dQ = (L sin(phi) - D cos(phi)) r
    (App. B) with alpha = theta_0 + phi at theta_0 = -psi (the same polar in both)."""
    UT, UP, cd0 = 3.0, 1.0, 0.05
    for psi in (0.12, -0.12, 0.4):
        vy = UP * np.sin(psi) + UT * np.cos(psi)        # the blade's velocity triangle at theta = theta_dot = 0
        vz = UP * np.cos(psi) - UT * np.sin(psi)
        dFy, dFz, _ = (float(v) for v in section_loads(vy, vz, 1.0, 2.0, cd0, eps=0))
        thrust = -(np.sin(psi) * dFy + np.cos(psi) * dFz)
        spin_moment = np.sin(psi) * (-dFz) + np.cos(psi) * dFy          # per unit radius
        phi = np.arctan2(UP, UT)
        a = -psi + phi
        CL = 2 * np.pi * np.sin(a)
        q = 0.5 * 2.0 * (UT ** 2 + UP ** 2)
        L, D = q * CL, q * (CL * np.sin(a) + cd0)
        assert thrust == pytest.approx(L * np.cos(phi) + D * np.sin(phi), rel=1e-12)
        assert spin_moment == pytest.approx(L * np.sin(phi) - D * np.cos(phi), rel=1e-12)


@pytest.mark.parametrize("inertia", [(0.0, 1.0, 1.0), (0.05, 1.0, 1.05), (0.3, 0.7, 1.2)])
def test_held_roll_accelerations_satisfy_euler_equations(inertia):
    """I dw/dt + w x I w = M in y and z, with dw/dt by differencing the 3-2-1 rates along the motion."""
    Ix, Iy, Iz = inertia
    yaw_rate, pitch, pitch_rate, roll, My, Mz = 2.1, 0.4, -0.7, 0.25, 0.3, -0.45
    s = ca.SX.sym("s", 9)
    acc = ca.Function("acc", [s], list(held_roll_accelerations(*[s[i] for i in range(9)])))
    pitch_acc, yaw_acc = (float(v) for v in acc([Ix, Iy, Iz, yaw_rate, pitch, pitch_rate, roll, My, Mz]))
    rates = ca.Function("w", [s[:4]], [body_rates_321(s[0], s[1], s[2], s[3])])

    def w(tau):
        return np.asarray(rates([yaw_rate + tau * yaw_acc, pitch + tau * pitch_rate + 0.5 * tau ** 2 * pitch_acc,
                                 pitch_rate + tau * pitch_acc, roll]), float).ravel()

    h = 1e-5
    wdot = (w(h) - w(-h)) / (2 * h)
    w0 = w(0.0)
    I = np.diag([Ix, Iy, Iz])
    lhs = I @ wdot + np.cross(w0, I @ w0)
    assert lhs[1] == pytest.approx(My, abs=1e-8) and lhs[2] == pytest.approx(Mz, abs=1e-8)


def test_table2_samaras_are_flat_laminae():
    """[samara-dyn] Table 2: I33 = I11 + I22 to 0.4 % for all four (why `lamina` is a meaningful option)."""
    for name, (i11, i22, i33, span) in TABLE2.items():
        case = load_case(CONTROLS / f"{name}.yaml")
        assert case["pitch_inertia"] == i11 and case["roll_inertia"] == i22 and case["normal_inertia"] == i33
        assert case["span"] == span
        assert abs(i33 - (i11 + i22)) / i33 < 4e-3


def test_i22_cannot_come_from_a_uniform_planform():
    """A uniform lamina of Table 2's mass and area has I22 >= m c^2 / 12 (c = area / span; Jensen's
    inequality makes the rectangle the minimum): about 5x the measured I22 for all four, so the
    mass is not spread like the planform and I22 cannot fix w(r); the planform is an assumption."""
    for name, (i11, i22, i33, span) in TABLE2.items():
        c = 1.24e-2 / span
        assert 0.00526 * c ** 2 / 12 > 3.5 * i22


# ----------------------------------------------------------------------------- controls model
def test_a41_steady_autorotation_satisfies_the_slides_three_equations(a41):
    s, sol = a41
    y, x, P = sol.outputs, sol.x, s.parameters()
    I, th, w, psi = P["pitch_inertia"], x["cone_angle"], x["spin_rate"], P["roll_angle"]
    assert sol.stable is True and x["cone_rate"] == 0.0
    assert y["thrust_n"] == pytest.approx(y["weight_n"], rel=1e-10)            # mg = vertical aerodynamic force
    assert abs(y["spin_moment_n_m"]) < 1e-12                                 # M_y3 sin psi + M_z3 cos psi = 0
    assert y["hinge_moment_n_m"] == pytest.approx(I * w ** 2 * np.sin(th) * np.cos(th), rel=1e-10)
    assert 0 < x["sink_rate"] < 5 and 0 < th < np.pi / 2
    assert y["form_factor"] == pytest.approx(3 * I / (P["mass"] * P["span"] ** 2))
    # the outputs the slides' claims are checked with
    lam = x["sink_rate"] / (P["span"] * w)
    b = lam / 0.9
    assert y["tip_speed_ratio"] == pytest.approx(lam)
    assert y["cd0_bound"] == pytest.approx(4 * np.pi * (np.sqrt(1 + b * b) + b * b / (2 * (1 + b * b)) - 1))
    delta = P["mass"] * P["gravity"] / (np.pi * P["span"] ** 2)
    assert y["intrinsic_number"] == pytest.approx(P["air_density"] * x["sink_rate"] ** 2 / (2 * delta))
    assert y["implied_cl"] == pytest.approx(1 / y["intrinsic_number"])


def test_zero_roll_tip_speed_ratio_depends_only_on_the_planform_shape_and_cd0(a41):
    """At psi = 0 every velocity scales with cos(theta) and the spin balance with cos^2(theta): it fixes
    lambda_e = v0 / (R phi_dot) alone, whatever the mass, span, inertia and coning. So A41-D41 (one
    planform shape) share lambda_e and alpha(0.75 R), while another shape or C_D0 moves them."""
    lam = {}
    for name in ("A41", "D41"):
        y = solve(build(load_case(CONTROLS / f"{name}.yaml"))).outputs
        lam[name] = (y["tip_speed_ratio"], y["alpha_75_deg"], y["cone_angle_deg"])
    assert lam["A41"][0] == pytest.approx(lam["D41"][0], rel=1e-9)
    assert lam["A41"][1] == pytest.approx(lam["D41"][1], rel=1e-9)
    assert abs(lam["A41"][2] - lam["D41"][2]) > 5                    # different coning, same lambda_e
    rect = solve(build(load_case(CONTROLS / "A41.yaml", {"planform": "rectangular"}))).outputs
    assert abs(rect["tip_speed_ratio"] / lam["A41"][0] - 1) > 0.03
    more_drag = solve(build(load_case(CONTROLS / "A41.yaml", {"profile_drag": "0.05"}))).outputs
    assert more_drag["tip_speed_ratio"] > 1.1 * lam["A41"][0]


@pytest.mark.parametrize("opts", [{}, {"planform": "rectangular"}, {"inertia": "lamina"},
                                  {"planform": "samara_flex_law", "root_chord": "40 mm"}])
def test_controls_jacobians_match_finite_differences(opts, a41):
    case = load_case(CONTROLS / "A41.yaml", opts)
    s = build(case)
    x = a41[1].x_vec.copy()
    for xx in (x, x + np.array([0.3, -5.0, 0.1, 0.4])):          # at the equilibrium and off it
        err, _, _ = check_jacobian(s, xx)
        assert err < 1e-6
    _check_parameter_jacobian(s, x)


def _check_parameter_jacobian(s, x):
    """dr/dp against central differences with steps relative to each parameter (Table 2's 1e-6 kg m^2
    inertias need relative steps: the engine's check uses absolute ones of at least 1e-7)."""
    p = s.p0
    J = np.asarray(s.jacobian_p(x, p).full())
    _, rs = s.scales()
    for j in range(p.size):
        h = 1e-6 * max(abs(p[j]), 1e-3)
        e = np.zeros_like(p)
        e[j] = h
        fd = (s.eval_residual(x, p + e) - s.eval_residual(x, p - e)) / (2 * h)
        assert np.allclose(J[:, j] / rs, fd / rs, rtol=1e-5, atol=1e-6 * max(1.0, np.abs(J[:, j] / rs).max())), \
            s.p_names[j]


def test_lamina_differs_from_rod_only_with_roll(a41):
    """At psi = 0 the lamina's steady coning balance is M_y3 = (I33 - I22) phi_dot^2 sin cos: the rod's with
    I_y3y3 = I33 - I22 (= I11 for an exact lamina; Table 2's differ by 0.4 %). With roll they differ more."""
    s, sol = a41
    lam = build(load_case(CONTROLS / "A41.yaml", {"inertia": "lamina"}))
    P = s.parameters()
    at0 = solve(lam, x0=sol.x_vec)
    i_eff = load_case(CONTROLS / "A41.yaml")["normal_inertia"] - load_case(CONTROLS / "A41.yaml")["roll_inertia"]
    rod_eff = solve(s.with_parameters({"pitch_inertia": i_eff}), x0=sol.x_vec)
    assert np.allclose(at0.x_vec, rod_eff.x_vec, rtol=1e-9, atol=1e-12)
    assert abs(at0.x["spin_rate"] / sol.x["spin_rate"] - 1) < 0.01
    assert P["roll_angle"] == 0.0
    rod = solve(s.with_parameters({"roll_angle": 0.1}), x0=sol.x_vec)
    lam1 = solve(lam.with_parameters({"roll_angle": 0.1}), x0=sol.x_vec)
    assert rod.converged and lam1.converged
    assert abs(lam1.x["spin_rate"] / rod.x["spin_rate"] - 1) > 1e-4


def test_cd0_is_needed_at_zero_roll(a41):
    """[samara-dyn] 'Model limitations': at psi = 0 the equilibrium needs C_D0 != 0. With C_D0 = 0 the
    spin moment is positive at every state (the polar's chordwise force 2 pi sin^2 a (1 - cos a) drives
    every element), so nothing stops the spin-up; as C_D0 -> 0 the branch runs off to infinite spin."""
    s, sol = a41
    zero = s.with_parameters({"profile_drag": 0.0, "roll_angle": 0.0})
    rng = np.random.default_rng(0)
    k = s.y_names.index("spin_moment_n_m")
    for _ in range(200):
        x = [rng.uniform(0.01, 20), rng.uniform(0.1, 2000), rng.uniform(-1.4, 1.4), 0.0]
        assert zero.eval_outputs(x)["spin_moment_n_m"] > 0
    assert k >= 0
    from samara_nlp.continuation.systems import continue_parameter

    br, _ = continue_parameter(s, "profile_drag", 1e-6, max_steps=60, outputs=["spin_rate_rad_s", "sink_rate_m_s"])
    pts = br.points
    assert pts["spin_rate_rad_s"].iloc[-1] > 1.4 * pts["spin_rate_rad_s"].iloc[0]
    assert pts["sink_rate_m_s"].iloc[-1] < 0.5 * pts["sink_rate_m_s"].iloc[0]
    assert pts["stable"].all() and not br.special_points


# ----------------------------------------------------------------------------- the drop
@pytest.mark.parametrize("inflow", ["dynamic", "quasi_steady"])
def test_drop_jacobians_match_finite_differences(inflow, palmatum):
    s = build(load_case(DROP / "acer_palmatum.yaml", {"inflow": inflow}))
    x = palmatum[1].x_vec.copy()
    assert check_jacobian(s, x)[0] < 1e-6
    x2 = x.copy()
    x2[:4] = [0.8, 30.0, 0.6, 2.0]                  # mid-drop: slower, coned, coning up
    assert check_jacobian(s, x2)[0] < 1e-6
    _check_parameter_jacobian(s, x2)


@pytest.mark.parametrize("path, over", [(DROP / "A41.yaml", None), (DROP / "A41.yaml", {"inflow": "quasi_steady"}),
                                        (DROP / "rabault_flat_psi35.yaml", None),
                                        (DROP / "rabault_flat_psi35.yaml", {"inflow": "quasi_steady"})])
def test_drop_jacobians_match_finite_differences_offset_and_held(path, over):
    """The mass-centre offset (a case parameter for A41) and the held cone with two blades: exact
    Jacobians in x and p against differences, at the equilibrium and at a mid-drop state."""
    s = build(load_case(path, over))
    sol = solve(s)
    assert sol.converged
    x = sol.x_vec.copy()
    assert check_jacobian(s, x)[0] < 1e-6
    x[0] *= 0.5                                    # mid-drop: slower, the inflow still the settled one
    x[1] *= 0.7
    assert check_jacobian(s, x)[0] < 1e-6
    _check_parameter_jacobian(s, x)


def test_quasi_steady_inflow_has_the_same_equilibrium(palmatum):
    s, sol = palmatum
    qs = build(load_case(DROP / "acer_palmatum.yaml", {"inflow": "quasi_steady"}))
    assert qs.dynamics.nz == 20 and list(qs.dynamics.mass[:4]) == [1, 1, 1, 1] and qs.dynamics.mass[4:].sum() == 0
    sq = solve(qs, x0=sol.x_vec)
    assert sq.converged and np.allclose(sq.x_vec, sol.x_vec, rtol=1e-9)
    # the 20 inflow modes are gone; the slowest (the spin-up) is the same to 1 %
    assert sq.eigenvalues.size == 4 and sol.eigenvalues.size == 24
    assert sq.eigenvalues.real.max() == pytest.approx(sol.eigenvalues.real.max(), rel=0.01)


def test_drop_equilibrium_does_not_depend_on_the_smoothing(palmatum):
    s, sol = palmatum
    fine = solve(s.with_parameters({"inflow_smoothing": 1e-5}), x0=sol.x_vec)
    assert fine.converged
    assert np.allclose(fine.x_vec, sol.x_vec, rtol=1e-5)
    y = sol.outputs
    assert y["windmill_brake"] == 1.0 and 0 < y["wake_ratio"] < 1          # [samara-dyn]: v_i < v_d


def test_drop_from_rest_ends_in_autorotation(palmatum):
    s, sol = palmatum
    ds = s.dynamics
    assert list(ds.initial[:4]) == [0.0, 0.0, 0.0, 0.0]                   # from rest, wing level
    tb = simulate(ds, 6.0, n_out=300)
    assert tb.attrs["status"] == "completed"
    for c in ("t_s", "sink_rate_m_s", "spin_rate_rad_s", "cone_angle_deg", "inflow_1_m_s", "wake_ratio"):
        assert c in tb.columns
    out, summary = s.case.spec.trajectory(tb, ds, sol.outputs)
    t_ff, t_auto = summary["free_fall_end_s"], summary["transition_time_s"]
    assert 0 < t_ff < t_auto < 6.0
    assert list(dict.fromkeys(out["stage"])) == ["free_fall", "flip", "autorotation"]
    # free fall: the first 0.05 s fall at g
    early = tb[tb["t_s"] <= 0.05]
    assert np.allclose(early["sink_rate_m_s"], 9.81 * early["t_s"], rtol=0.02, atol=1e-3)
    assert set(out["wake_state"].iloc[-10:]) == {"windmill_brake"}


def test_perturbed_equilibrium_settles_back_to_the_integrator_tolerance(palmatum):
    """The equilibrium `samara solve` gives is where the simulation of the same right-hand side comes to rest."""
    s, sol = palmatum
    xs, _ = s.scales()
    x0 = sol.x_vec * (1 + 0.01 * np.cos(np.arange(sol.x_vec.size)))       # 1 % off, every state
    tb = simulate(s.dynamics, 20.0, x0=x0, n_out=20, rtol=1e-10, atol=1e-10)
    x_end = tb.iloc[-1, 1:1 + s.nx].to_numpy(float)
    # slowest decay exp(-1.14 t): 1e-2 e^-23 ~ 1e-12 at 20 s, below the tolerance
    assert np.max(np.abs(x_end - sol.x_vec) / xs) < 1e-8


@pytest.mark.slow
def test_drop_settles_on_the_equilibrium_to_the_integrator_tolerance(palmatum):
    s, sol = palmatum
    tb = simulate(s.dynamics, 30.0, n_out=300, rtol=1e-10, atol=1e-10)
    last = tb.iloc[-1]
    xs, _ = s.scales()
    x_end = np.array([last["sink_rate_m_s"], last["spin_rate_rad_s"], last["cone_angle_rad"], last["cone_rate_rad_s"]]
                     + [last[f"inflow_{k + 1}_m_s"] for k in range(20)])
    # the slowest mode decays as exp(-1.14 t): e^-34 at 30 s, far below the tolerance
    assert np.max(np.abs(x_end - sol.x_vec) / xs) < 1e-7


# ----------------------------------------------------------------------------- drop physics of issue 28
def test_coned_annuli_sweep_cos2_of_the_span_disk(palmatum):
    """The momentum thrust of every annulus on the coned radius is the span annulus' times cos^2(theta)
    (area pi (r2^2 - r1^2) cos^2 theta, same v_i and V), at a coned mid-drop state."""
    s, sol = palmatum
    span = build(load_case(DROP / "acer_palmatum.yaml", {"annulus_radius": "span"}))
    x = sol.x_vec.copy()
    x[:4] = [0.8, 30.0, 0.9, 0.0]
    a, b = s.profile_table(x), span.profile_table(x)
    assert np.allclose(a["dT_momentum_n"] / a["tip_loss"], np.cos(0.9) ** 2 * b["dT_momentum_n"] / b["tip_loss"],
                       rtol=1e-12)
    assert np.allclose(a["dT_bet_n"], b["dT_bet_n"], rtol=1e-12)          # the blade elements do not change


def test_samara_flex_mass_centre_and_inertia_from_the_point_masses():
    """[samara-flex] eqs. 19-21 as point masses (half the mass on the 80 wing stations by thickness,
    half at 0.15822 R behind the centre of rotation): their centre is 0.100 R outboard, and the
    model's I about it is their second moment about it (not the report's centre of rotation)."""
    from samara_nlp.models.samara_controls.drop import samara_flex_mass_centre, samara_flex_pitch_inertia
    from samara_nlp.models.samara_seed.model import thickness_map

    case = load_case(DROP / "acer_palmatum.yaml")
    P = {k: case[k] for k in ("mass", "span", "seed_arm_fraction")}
    M, R = P["mass"], P["span"]
    col = thickness_map().sum(axis=0)
    x = np.concatenate([np.linspace(0, R, col.size), [-P["seed_arm_fraction"] * R]])
    m = np.concatenate([0.5 * M * col / col.sum(), [0.5 * M]])
    xc = float(np.sum(m * x) / M)
    assert xc / R == pytest.approx(samara_flex_mass_centre(P), rel=1e-12)
    assert 0.09 < xc / R < 0.11
    assert samara_flex_pitch_inertia(P, about_mass_centre=True) == pytest.approx(float(np.sum(m * (x - xc) ** 2)),
                                                                                  rel=1e-12)
    assert samara_flex_pitch_inertia(P) == pytest.approx(float(np.sum(m * x ** 2)), rel=1e-12)


@pytest.mark.parametrize("name", list(TABLE2))
def test_table2_mass_centre_offset_follows_the_two_mass_rule(name):
    """The case's mass-centre offset d: a point mass at the root plus a uniform wing of mass fraction
    b = 2 d / L has Table 2's I11 about its mass centre, m L^2 (b / 3 - b^2 / 4)."""
    i11, _, _, span = TABLE2[name]
    case = load_case(DROP / f"{name}.yaml")
    b = 2 * case["mass_centre_offset"]
    assert case["mass"] * span ** 2 * (b / 3 - b * b / 4) == pytest.approx(i11, rel=2e-3)


def test_a41_drop_moments_are_taken_about_the_mass_centre():
    """With the axis through the mass centre the steady hinge moment (element arms r - d) balances
    the centrifugal I phi_dot^2 sin(theta) cos(theta) with Table 2's I11 (about the mass centre); the
    drop equilibrium is stable and its spin is slower than with the pivot at the root (the tip is
    0.88 R from the axis)."""
    s = build(load_case(DROP / "A41.yaml"))
    sol = solve(s)
    assert sol.converged and sol.stable
    y, x = sol.outputs, sol.x
    I = s.parameters()["pitch_inertia"]
    assert y["hinge_moment_n_m"] == pytest.approx(I * x["spin_rate"] ** 2 * np.sin(x["cone_angle"])
                                                  * np.cos(x["cone_angle"]), rel=1e-8)
    assert y["thrust_n"] == pytest.approx(y["weight_n"], rel=1e-10)
    root = solve(build(load_case(DROP / "A41.yaml", {"mass_centre": "axis"})))
    assert root.converged and x["spin_rate"] < 0.9 * root.x["spin_rate"]


def test_drop_settling_is_the_slowest_eigenvalue(palmatum):
    """Why the drop settles in seconds: after the flip the distance from the equilibrium decays at
    the rate of the equilibrium's slowest eigenvalue (the spin-up; measured here on the trajectory's
    spin deficit between 2 and 5 s, against `samara solve`'s eigenvalue)."""
    s, sol = palmatum
    tb = simulate(s.dynamics, 5.0, n_out=500)
    w_eq = sol.outputs["spin_rate_rad_s"]
    t = tb["t_s"].to_numpy()
    k = (t >= 2.0) & (t <= 5.0)
    rate = np.polyfit(t[k], np.log(np.abs(w_eq - tb["spin_rate_rad_s"].to_numpy()[k])), 1)[0]
    slow = float(np.max(sol.eigenvalues.real))
    assert rate == pytest.approx(slow, rel=0.03)


def _spin_torque_slope(system, x, p):
    """dQ/dphi_dot about the vertical at fixed sink, cone and inflow: cos(theta) d(M_spin)/d(phi_dot)."""
    d = system.dynamics
    g = d.graph
    k = d.y_names.index("spin_moment_n_m")
    return float(ca.Function("dq", [g.xd, g.p], [ca.jacobian(g.y[k], g.xd)[1]])(x, p)) * np.cos(x[2])


def _state_jacobian(system, sol):
    g = system.dynamics.graph
    return np.asarray(ca.Function("J", [g.xd, g.p], [ca.jacobian(g.f, g.xd)])(sol.x_vec, sol.p_vec))


def test_spin_up_rate_is_the_torque_slope_over_the_point_masses_spin_inertia(palmatum):
    """Issue 28 lead (a): the spin equation's own rate d(phi'')/d(phi_dot) is dQ/dphi_dot over
    I_spin = I cos^2(theta), with I the [samara-flex] point masses' second moment about their mass
    centre (computed here from the thickness map, not by the model's function): no inertia about the
    root, no parallel-axis term counted twice. With the other states balanced the same rate is the
    slowest eigenvalue (the spin-up mode)."""
    from samara_nlp.models.samara_seed.model import thickness_map

    s, sol = palmatum
    P = s.parameters()
    M, R = P["mass"], P["span"]
    col = thickness_map().sum(axis=0)
    x = np.concatenate([np.linspace(0, R, col.size), [-P["seed_arm_fraction"] * R]])
    m = np.concatenate([0.5 * M * col / col.sum(), [0.5 * M]])
    I_cg = float(np.sum(m * (x - np.sum(m * x) / M) ** 2))
    I_spin = I_cg * np.cos(sol.x["cone_angle"]) ** 2
    J = _state_jacobian(s, sol)
    dq = _spin_torque_slope(s, sol.x_vec, sol.p_vec)
    assert dq < 0
    assert J[1, 1] == pytest.approx(dq / I_spin, rel=1e-8)
    rest = [i for i in range(J.shape[0]) if i != 1]
    reduced = J[1, 1] - J[1, rest] @ np.linalg.solve(J[np.ix_(rest, rest)], J[rest, 1])
    assert reduced == pytest.approx(float(np.max(sol.eigenvalues.real)), rel=0.01)


def test_spin_up_rate_scales_as_the_inverse_spin_inertia(palmatum):
    """The same blade as a rod with the derived I and mass centre reproduces the case; with a fifth of
    that inertia (a sensitivity, not a case value) the spin-up mode is five times faster (+-10 %: the
    coning, which the inertia also sets, moves a few degrees)."""
    from samara_nlp.models.samara_controls.drop import samara_flex_mass_centre, samara_flex_pitch_inertia

    s, sol = palmatum
    P = s.parameters()
    I = samara_flex_pitch_inertia(P, about_mass_centre=True)
    rod = {"inertia": "rod", "pitch_inertia": f"{I!r} kg*m^2", "mass_centre_offset": samara_flex_mass_centre(P)}
    same = solve(build(load_case(DROP / "acer_palmatum.yaml", rod)))
    assert same.converged and np.allclose(same.x_vec, sol.x_vec, rtol=1e-8, atol=1e-12)
    slow = float(np.max(sol.eigenvalues.real))
    assert float(np.max(same.eigenvalues.real)) == pytest.approx(slow, rel=1e-8)
    light = solve(build(load_case(DROP / "acer_palmatum.yaml", dict(rod, pitch_inertia=f"{I / 5!r} kg*m^2"))))
    assert light.converged and light.stable
    assert float(np.max(light.eigenvalues.real)) / slow == pytest.approx(5.0, rel=0.1)


def test_seed001_torque_slope_belongs_to_its_flat_plate_state(palmatum):
    """Why [samara-flex]'s steady model has a 6x steeper torque slope than the drop with the same
    inertia: the state, not the inertia. At its own equilibrium (76-83 deg incidence, 7.6 rad/s) its
    slope is -3.8e-7 N m s and the drop's graph gives even more there; at the drop's equilibrium
    (287.8 rad/s) the seed-001 graph's slope is over 10x smaller than the drop's."""
    s, sol = palmatum
    seed = build(load_case(ROOT / "cases" / "seed001" / "acer_palmatum.yaml"))
    ss = solve(seed)
    assert ss.converged
    k, j = seed.y_names.index("torque_n_m"), seed.x_names.index("spin_rate")

    def seed_slope(x):
        return float(np.asarray(seed.graph.outputs_jacobians(x, ss.p_vec)[0])[k, j])

    own_seed = seed_slope(ss.x_vec)
    own_drop = _spin_torque_slope(s, sol.x_vec, sol.p_vec)
    assert own_seed < 5 * own_drop < 0                                   # seed 001 at least 5x steeper
    V, w, vi, beta = ss.x_vec
    drop_at_seed = _spin_torque_slope(s, np.concatenate([[V, w, beta, 0.0], vi * np.ones(sol.x_vec.size - 4)]),
                                      sol.p_vec)
    assert drop_at_seed < own_seed
    seed_at_drop = seed_slope(np.array([sol.x_vec[0], sol.x_vec[1], sol.outputs["inflow_mean_m_s"], sol.x_vec[2]]))
    assert abs(seed_at_drop) < 0.1 * abs(own_drop)


def test_turbulent_wake_thrust_joins_momentum_theory_and_reaches_ct_2():
    """Buhl's (2005) correction: momentum theory F 4 a (1 - a) up to a = 0.4, then a parabola with the
    same value and slope there and C_T = 2 at a = 1 (F = 1), where momentum theory gives 0."""
    from samara_nlp.aero import momentum_thrust_annulus, turbulent_wake_thrust_annulus

    rho, dA, V = 1.2, 0.01, 2.0
    v, F = ca.SX.sym("v"), ca.SX.sym("F")
    T = turbulent_wake_thrust_annulus(rho, dA, v, V, F)
    f = ca.Function("f", [v, F], [T, ca.jacobian(T, v)])
    q = 0.5 * rho * dA * V ** 2
    for Fk in (1.0, 0.7):
        lo, hi = (np.array([float(c) for c in f(a * V, Fk)]) for a in (0.4 - 1e-9, 0.4 + 1e-9))
        assert lo == pytest.approx(hi, rel=1e-6)
        assert lo[0] == pytest.approx(q * Fk * 4 * 0.4 * 0.6, rel=1e-6)
        for a in (0.1, 0.3):
            assert float(f(a * V, Fk)[0]) == pytest.approx(Fk * float(momentum_thrust_annulus(rho, dA, a * V, V)), rel=1e-12)
    assert float(f(V, 1.0)[0]) == pytest.approx(2 * q, rel=1e-12)
    assert float(momentum_thrust_annulus(rho, dA, V, V)) == 0.0


def test_drop_without_inflow_is_the_controls_model():
    """Why the settled drop and the controls model differ: with the pivot at the root (mass_centre:
    axis) and no induced velocity (v_i = 0 in every annulus), the drop's rigid-body equations vanish at
    the controls model's equilibrium (same blade, same quadrature): the inflow is the only difference."""
    c = build(load_case(CONTROLS / "A41.yaml", {"panels": 20}))
    cs = solve(c)
    d = build(load_case(DROP / "A41.yaml", {"mass_centre": "axis"}))
    x = np.concatenate([cs.x_vec, np.zeros(20)])
    r = d.eval_residual(x)[:4]
    _, fs = d.scales()
    assert np.max(np.abs(r / np.asarray(fs).ravel()[:4])) < 1e-9
    assert np.max(np.abs(d.eval_residual(x)[4:])) > 1e-3          # ... but the annuli are not in balance there


RABAULT = DROP / "rabault_flat_psi35.yaml"


def test_rabault_seed_two_rigid_blades_carry_the_weight():
    """The double-winged seed (coning held, 2 blades): states sink, spin and the inflow only; the two
    blades' thrust carries the net weight, the spin moment vanishes, the equilibrium is stable and does
    not depend on the spin inertia (only the transient does)."""
    s = build(load_case(RABAULT))
    assert list(s.dynamics.xd_names[:2]) == ["sink_rate", "spin_rate"] and s.nx == 2 + 20
    sol = solve(s)
    assert sol.converged and sol.stable
    y = sol.outputs
    assert y["thrust_n"] == pytest.approx(y["weight_n"], rel=1e-10)
    assert y["cone_angle_deg"] == pytest.approx(55.0)
    one = solve(build(load_case(RABAULT, {"blades": 1})))
    assert one.converged and one.outputs["sink_rate_m_s"] > 1.2 * y["sink_rate_m_s"]   # one wing carries it all
    heavy = solve(s.with_parameters({"spin_inertia": 10 * s.parameters()["spin_inertia"]}), x0=sol.x_vec)
    assert np.allclose(heavy.x_vec, sol.x_vec, rtol=1e-9)
    assert heavy.eigenvalues.real.max() > sol.eigenvalues.real.max()               # slower spin-up


def test_rigid_seed_sink_and_spin_scale_as_the_root_of_the_mass():
    """A rigid seed (no coning freedom) at fixed geometry: every force is rho U^2 times a function of
    the velocity ratios, so mass m -> k m scales sink and spin by sqrt(k) (the model's exponent 1/2,
    against the drops' 0.31 and the slides' +-15 % for +-70 %; docs/samara_dynamics.md)."""
    s = build(load_case(RABAULT))
    sol = solve(s)
    m = s.parameters()["mass"]
    for k in (0.3, 1.7, 3.5):
        sk = solve(s.with_parameters({"mass": k * m}), x0=sol.x_vec)
        assert sk.converged
        for name in ("sink_rate_m_s", "spin_rate_rad_s"):
            assert sk.outputs[name] / sol.outputs[name] == pytest.approx(np.sqrt(k), rel=2e-3)


def test_rabault_drop_from_rest_reaches_the_equilibrium():
    s = build(load_case(RABAULT))
    sol = solve(s)
    tb = simulate(s.dynamics, 20.0, n_out=200)
    assert tb.attrs["status"] == "completed"
    last = tb.iloc[-1]
    assert last["sink_rate_m_s"] == pytest.approx(sol.outputs["sink_rate_m_s"], rel=1e-3)
    assert last["spin_rate_rad_s"] == pytest.approx(sol.outputs["spin_rate_rad_s"], rel=1e-3)


# ----------------------------------------------------------------------------- the CLI
class _Run:
    def __init__(self, code, out, err):
        self.returncode, self.stdout, self.stderr = code, out, err


@pytest.fixture
def _samara(capsys):
    """The CLI in this process (a fresh interpreter costs seconds of imports per call)."""
    from samara_nlp.interface.cli import main

    def run(*args):
        capsys.readouterr()
        code = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return _Run(code, out, err)

    return run


def test_cli_simulate_writes_the_trajectory_and_the_stages(tmp_path, _samara):
    out = tmp_path / "drop.parquet"
    r = _samara("simulate", DROP / "acer_palmatum.yaml", "--t-end", "5 s", "--n-out", "250", "--out", out, "--json")
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["status"] == "completed" and res["equilibrium"]["converged"] and res["equilibrium"]["stable"]
    assert 0 < res["stages"]["free_fall_end_s"] < res["stages"]["transition_time_s"] < 5
    df = pd.read_parquet(out)
    assert {"t_s", "sink_rate_m_s", "spin_rate_rad_s", "cone_angle_deg", "stage", "wake_state"} <= set(df.columns)
    assert len(df) == 251 and df["t_s"].iloc[-1] == pytest.approx(5.0)
    assert r.stderr == ""                      # no progress bar off a terminal
    assert not list(tmp_path.glob(".drop.parquet.*"))


@pytest.mark.parametrize("t_end, words", [
    ("0.1 s", "free fall to the end of the run"),
    ("0.3 s", "flip to the end of the run: autorotation not reached"),
])
def test_cli_simulate_says_a_stage_not_reached(tmp_path, t_end, words, _samara):
    """A run that ends before a stage begins says so in words (it printed "flip until nan s"); the JSON holds
    null there, and the run itself completed (exit 0)."""
    r = _samara("simulate", DROP / "acer_palmatum.yaml", "--t-end", t_end, "--out", tmp_path / "d.parquet")
    assert r.returncode == 0, r.stderr
    assert words in r.stdout and "nan" not in r.stdout
    r = _samara("simulate", DROP / "acer_palmatum.yaml", "--t-end", t_end, "--out", tmp_path / "e.parquet", "--json")
    assert json.loads(r.stdout)["stages"]["autorotation_start_s"] is None


@pytest.mark.parametrize("args, words", [
    (["--t-end", "3 kg"], "--t-end: 3 kg: a time"),
    (["--t-end", "-1 s"], "a positive time"),
    (["--t-end", "1 s", "--set", "mass=-1 g"], "mass"),
    (["--t-end", "1 s", "--n-out", "0"], "--n-out"),
])
def test_cli_simulate_bad_input_exits_2_with_one_line(tmp_path, args, words, _samara):
    out = tmp_path / "x.parquet"
    r = _samara("simulate", DROP / "acer_palmatum.yaml", "--out", out, *args)
    assert r.returncode == 2
    assert words in r.stderr and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not out.exists()


def test_cli_simulate_refuses_models_without_dynamics(tmp_path, _samara):
    r = _samara("simulate", ROOT / "cases" / "seed001" / "acer_palmatum.yaml", "--t-end", "1 s", "--out",
                tmp_path / "x.csv")
    assert r.returncode == 2 and "has no dynamics" in r.stderr


def test_cli_continue_refuses_the_release_state(_samara):
    r = _samara("continue", DROP / "acer_palmatum.yaml", "--param", "release.cone_angle", "--to", "10 deg")
    assert r.returncode == 2 and "a parameter of the equilibrium" in r.stderr and "Traceback" not in r.stderr


def test_cli_solve_json_reports_stability(_samara):
    r = _samara("solve", CONTROLS / "A41.yaml", "--json")
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["converged"] and res["stable"] is True
    assert len(res["eigenvalues"]) == 4 and all(e["re"] < 0 for e in res["eigenvalues"])
    assert res["stability"]["criterion"] == "eigenvalues" and res["stability"]["value"] < 0
    # a steady model: stability from its reduced spin-torque slope, no eigenvalues
    r = _samara("solve", ROOT / "cases" / "seed001" / "acer_palmatum.yaml", "--json")
    res = json.loads(r.stdout)
    assert res["eigenvalues"] is None and res["stability"]["criterion"] == "spin torque slope"
    assert res["stable"] is True and res["stability"]["value"] < 0


def test_cli_simulate_writes_no_inf(tmp_path):
    from samara_nlp.interface.cli import main

    out = tmp_path / "drop.csv"
    assert main(["simulate", str(DROP / "acer_palmatum.yaml"), "--t-end", "0.2 s", "--n-out", "20", "--out",
                 str(out), "--no-progress"]) == 0
    df = pd.read_csv(out)
    # implied_cl was inf at rest: the table is samara fit's input, which refuses inf
    assert not np.isinf(df.select_dtypes("number").to_numpy(float)).any()
    assert df["implied_cl"].isna().iloc[0]
