"""samara_nlp/aero and samara_nlp/mechanics against closed forms (issue 25 item 10).

Each building block is evaluated through CasADi, as the models use it, and compared with a result
derived independently (a textbook formula, an integral done numerically, or a balance law)."""
import casadi as ca
import numpy as np
import pytest

from samara_nlp.aero import (annulus_apparent_mass, lift_coefficient, lift_slope_3d, momentum_thrust_annulus,
                             momentum_thrust_windmill, normal_force_coefficients, prandtl_tip_loss,
                             prandtl_tip_loss_sin, section_loads, windmill_brake_inflow)
from samara_nlp.mechanics import (body_rates_321, cantilever_deflection, centripetal_acceleration, cord_force,
                                  report_superposition_deflection, rod_inertia, rot_x, rot_y, rot_z, smooth_ramp,
                                  steady_euler_residual)


def num(e):
    return np.asarray(ca.DM(e), float).squeeze()


# -- cords ---------------------------------------------------------------------------
def test_taut_cord_stiffness_is_axial_plus_geometric():
    """The tangent stiffness of a taut cord, dF_to/dx_to = k n n^T + (T/L)(I - n n^T) (axial stiffness plus
    the geometric stiffness of the tension), from CasADi's derivative of the cord's force."""
    a, b = ca.SX.sym("a", 3), ca.SX.sym("b", 3)
    L0, k = 0.8, 2.5e4
    f, T, L = cord_force(a, b, L0, k, 1e-12)                  # a sharp tension-only switch
    K = ca.Function("K", [a, b], [-ca.jacobian(f, b), T, L])  # -f is the force on the end b
    pa, pb = np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.4, 0.9])
    Kn, Tn, Ln = (num(v) for v in K(pa, pb))
    d = pb - pa
    Lx = np.linalg.norm(d)
    n = d / Lx
    T_exact = k * (Lx - L0)
    assert float(Ln) == pytest.approx(Lx, rel=1e-15) and float(Tn) == pytest.approx(T_exact, rel=1e-12)
    K_exact = -(k * np.outer(n, n) + T_exact / Lx * (np.eye(3) - np.outer(n, n)))   # restoring: F_b = -T n
    np.testing.assert_allclose(Kn, K_exact, rtol=1e-9, atol=1e-9 * k)


def test_slack_cord_carries_its_residual_stiffness_only_and_the_blend_is_a_spring():
    a, b = ca.SX.sym("a", 3), ca.SX.sym("b", 3)
    L0, k = 1.0, 100.0
    pa, pb = np.zeros(3), np.array([0.0, 0.9, 0.0])       # 10 % shorter than its rest length
    for blend, eta, T_exact in ((1.0, 0.0, 0.0), (1.0, 0.01, 0.01 * k * -0.1), (0.0, 0.0, k * -0.1)):
        _, T, _ = cord_force(a, b, L0, k, 1e-9, blend, eta)
        assert float(num(ca.Function("T", [a, b], [T])(pa, pb))) == pytest.approx(T_exact, rel=1e-7, abs=1e-9)


def test_smooth_ramp_is_max_smoothed_over_its_width():
    e = ca.SX.sym("e")
    f = ca.Function("f", [e], [smooth_ramp(e, 1e-3)])
    assert float(num(f(0))) == pytest.approx(0.5e-3, rel=1e-15)                # width / 2 at the switch
    assert float(num(f(0.1))) == pytest.approx(0.1, rel=1e-4)                 # e far above: e
    assert abs(float(num(f(-0.1)))) < 3e-6                                    # far below: 0 (w^2 / 4|e|)
    assert float(num(f(-0.1))) == pytest.approx(1e-6 / (4 * 0.1), rel=1e-3)


# -- rigid bodies --------------------------------------------------------------------------
def test_rotations_are_proper_and_turn_counterclockwise():
    for rot, axis in ((rot_x, 0), (rot_y, 1), (rot_z, 2)):
        R = num(rot(0.7))
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-15)
        e = np.eye(3)[(axis + 1) % 3]                                        # the next axis, cyclically
        np.testing.assert_allclose(R @ e, np.cos(0.7) * e + np.sin(0.7) * np.eye(3)[(axis + 2) % 3], atol=1e-15)


def test_rod_inertia_is_the_solid_cylinders():
    """A uniform solid cylinder, I_axis = m a^2/2 and I_t = m (L^2/12 + a^2/4), checked against the
    inertia integrals done numerically (midpoint rule in r, theta, x)."""
    m, L, a = 2.0, 0.6, 0.05
    I = num(rod_inertia(m, L, a))
    nr, nt, nx = 200, 64, 200
    r = (np.arange(nr) + 0.5) / nr * a
    t = (np.arange(nt) + 0.5) / nt * 2 * np.pi
    x = (np.arange(nx) + 0.5) / nx * L - L / 2
    R, Tt, X = np.meshgrid(r, t, x, indexing="ij")
    dm = m / (np.pi * a ** 2 * L) * R * (a / nr) * (2 * np.pi / nt) * (L / nx)   # rho r dr dtheta dx
    y, z = R * np.cos(Tt), R * np.sin(Tt)
    I_axis, I_t = np.sum(dm * (y ** 2 + z ** 2)), np.sum(dm * (X ** 2 + z ** 2))
    np.testing.assert_allclose(np.diag(I), [I_axis, I_t, I_t], rtol=1e-4)
    np.testing.assert_allclose(np.diag(I), [m * a ** 2 / 2, m * (L ** 2 / 12 + a ** 2 / 4)] + [m * (L ** 2 / 12 + a ** 2 / 4)],
                               rtol=1e-14)
    assert np.count_nonzero(I - np.diag(np.diag(I))) == 0


def test_steady_coning_moment_of_an_axisymmetric_body():
    """A body of inertias (A, A, C) spinning at Omega about a vertical tilted by theta from its axis:
    the moment that holds it steady is (C - A) Omega^2 sin(theta) cos(theta) about x (M = -h x omega)."""
    A, C, Om, th = 1.3, 0.4, 7.0, 0.3
    w = Om * np.array([0.0, np.sin(th), np.cos(th)])
    res = num(steady_euler_residual(ca.DM(np.diag([A, A, C])), ca.DM(w), ca.DM.zeros(3))).ravel()
    np.testing.assert_allclose(-res, [(C - A) * Om ** 2 * np.sin(th) * np.cos(th), 0, 0], atol=1e-13)


def test_centripetal_acceleration_points_at_the_axis():
    Om, r = 3.0, 0.25
    acc = num(centripetal_acceleration(ca.DM([r, 0, 5.0]), ca.DM.zeros(3), ca.DM([0, 0, 1]), Om)).ravel()
    np.testing.assert_allclose(acc, [-Om ** 2 * r, 0, 0], atol=1e-15)


def test_euler_rates_of_a_pure_yaw_and_a_pure_roll():
    np.testing.assert_allclose(num(body_rates_321(2.0, 0.0, 0.0, 0.0)).ravel(), [0, 0, 2.0], atol=1e-15)
    np.testing.assert_allclose(num(body_rates_321(0.0, 0.3, 0.0, 0.2, roll_rate=1.5)).ravel(), [1.5, 0, 0],
                               atol=1e-15)
    # a yaw rate at pitch theta: roll rate -psi' sin(theta) seen by the body
    np.testing.assert_allclose(num(body_rates_321(2.0, 0.5, 0.0, 0.0)).ravel(),
                               [-2.0 * np.sin(0.5), 0, 2.0 * np.cos(0.5)], atol=1e-15)


# -- beams -----------------------------------------------------------------------------------
def test_cantilever_tip_load_gives_fl3_over_3ei():
    n, L, EI, F = 11, 2.0, 3.0e3, 5.0
    r = ca.DM(np.linspace(0, L, n))
    loads = np.zeros(n)
    loads[-1] = F
    w = num(cantilever_deflection(r, ca.DM(np.full(n, EI)), ca.DM(loads))).ravel()
    x = np.linspace(0, L, n)
    np.testing.assert_allclose(w, F * x ** 2 * (3 * L - x) / (6 * EI), rtol=1e-12, atol=1e-15)
    assert w[-1] == pytest.approx(F * L ** 3 / (3 * EI), rel=1e-12)
    w2 = num(report_superposition_deflection(r, ca.DM(np.full(n, EI)), ca.DM(loads))).ravel()
    np.testing.assert_allclose(w2, w, rtol=1e-12, atol=1e-15)


# -- aerodynamics ----------------------------------------------------------------------------
def test_thin_airfoil_lift_slope_is_two_pi():
    for a in (1e-3, 1e-2):
        assert float(num(lift_coefficient(a))) == pytest.approx(2 * np.pi * a, rel=a * a)
    a = ca.SX.sym("a")
    slope = ca.Function("s", [a], [ca.jacobian(lift_coefficient(a), a)])
    assert float(num(slope(0))) == pytest.approx(2 * np.pi, rel=1e-15)


def test_section_loads_are_lift_and_drag_resolved_into_blade_axes():
    """With the flow at incidence alpha, |U| cos(alpha) = v_y, |U| sin(alpha) = -v_z: the loads are
    q c (C_L sin - C_D cos, C_L cos + C_D sin) with C_L = 2 pi sin(alpha), C_D = C_L sin(alpha) + C_D0."""
    U, alpha, c, rho, cd0 = 12.0, 0.2, 0.03, 1.2, 0.05
    Fy, Fz, Un = (float(num(v)) for v in section_loads(U * np.cos(alpha), -U * np.sin(alpha), c, rho, cd0, eps=0))
    CL = 2 * np.pi * np.sin(alpha)
    CD = CL * np.sin(alpha) + cd0
    q = 0.5 * rho * U ** 2 * c
    assert Un == pytest.approx(U, rel=1e-15)
    assert Fy == pytest.approx(q * (CL * np.sin(alpha) - CD * np.cos(alpha)), rel=1e-12)
    assert Fz == pytest.approx(q * (CL * np.cos(alpha) + CD * np.sin(alpha)), rel=1e-12)


def test_lifting_line_slope_of_an_elliptic_wing():
    """Prandtl: a = 2 pi / (1 + 2 / AR) for an elliptic wing (edge correction 1, induced factor 1)."""
    for AR in (4.0, 8.0):
        assert float(num(lift_slope_3d(2 * np.pi, 1.0, 1.0, AR))) == pytest.approx(2 * np.pi / (1 + 2 / AR), rel=1e-14)
    CL, CD = (float(num(v)) for v in normal_force_coefficients(np.radians(30), 4.0))
    assert CL == pytest.approx(4.0 * np.sin(np.radians(30)) * np.cos(np.radians(30)), rel=1e-14)
    assert CD / CL == pytest.approx(np.tan(np.radians(30)), rel=1e-14)          # the resultant is normal to the plate


def test_windmill_inflow_satisfies_the_momentum_balance():
    """w from windmill_brake_inflow gives back T = 2 rho A w (V - w), and w -> T / (2 rho A V) for light loads."""
    rho, R, V = 1.225, 0.7, 30.0
    A = np.pi * R ** 2
    for T in (50.0, 400.0, 840.0):                  # below 2 rho A (V/2)^2 = 848 N: the windmill-brake state
        w = float(num(windmill_brake_inflow(V, T, rho, R)))
        assert 0 < w < V / 2
        assert float(num(momentum_thrust_windmill(rho, A, V, w))) == pytest.approx(T, rel=1e-12)
    w_light = float(num(windmill_brake_inflow(V, 1e-3, rho, R)))
    assert w_light == pytest.approx(1e-3 / (2 * rho * A * V), rel=1e-6)
    # in vertical descent the annulus form is the same balance: 2 rho dA v |V - v|
    assert float(num(momentum_thrust_annulus(rho, 0.1, 2.0, V))) == pytest.approx(2 * rho * 0.1 * 2.0 * (V - 2.0),
                                                                                    rel=1e-14)
    assert float(num(annulus_apparent_mass(rho, 0.0, R))) == pytest.approx(8 / 3 * rho * R ** 3, rel=1e-15)


def test_prandtl_tip_loss_vanishes_at_the_tip_and_tends_to_one_inboard():
    assert float(num(prandtl_tip_loss(1.0, 0.1))) == pytest.approx(0.0, abs=1e-15)
    assert float(num(prandtl_tip_loss(0.2, 0.05))) == pytest.approx(1.0, abs=1e-12)
    # f = (N/2)(1 - r/R)/((r/R) phi): one blade at r/R = 0.9, phi = 0.1 gives f = 5/9
    f = 0.5 * (1 - 0.9) / (0.9 * 0.1)
    assert float(num(prandtl_tip_loss(0.9, 0.1))) == pytest.approx(2 / np.pi * np.arccos(np.exp(-f)), rel=1e-14)
    # [samara-dyn]'s form, f = (N/2)(R - r)/(R |sin phi|): r = 0.9 R, phi = 0.3
    f = 0.5 * 0.1 / np.sin(0.3)
    assert float(num(prandtl_tip_loss_sin(0.9, 1.0, np.sin(0.3), smoothing=0))) == pytest.approx(
        2 / np.pi * np.arccos(np.exp(-f)), rel=1e-14)
