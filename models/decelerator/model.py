"""Samara-wing decelerator in steady lunar descent, [decelerator-FE] (seed 000).

Bodies and wing
    A cylindrical centerbody (mass m1, roll inertia about its axis z1, pitch
    inertia about x1 and y1, the latter with a relative error the case may
    allow) and a rod-shaped tip mass (m2, along the tip chord) joined by a
    fabric wing of ``Nc`` chordwise strips, each with a chord line of ``Ns``
    nodes. Spanwise lines run from the root attachment (along the root
    chord, at radial offset y_w and axial offset z_w from the centerbody
    c.g.) through the chord lines to the tip rod; the first and last
    segments are half a strip long.

The fabric (``fabric.membrane``, ``fabric.weights``; docs/decelerator.md)
    ``cord_net`` (default): the seed's net of cords. The spanwise line at
    chord node k carries the stiffness E_f c w_k, the nodes the mass
    M_f' (s/Nc) c w_k, the strips' loads are lumped with the same weights
    w_k: ``tributary`` (default) the trapezoidal weights (half a spacing at
    the edges), with the hems as explicit edge strips of width
    ``fabric.hem_width`` (stiffness E_f h, mass M_f' h per span, whatever
    N_s); ``seed`` the seed's equal weights 1/N_s (which it justifies by the
    hems; no hem is added). Chordwise cords E_f (s/Nc)/(c/(Ns-1)). Cords
    carry tension only, with a residual compressive stiffness
    ``fabric.compressive_stiffness_ratio`` (the relaxed energy of an
    elastic net), the switch smoothed over ``fabric.slack_strain_width``.
    ``woven`` and ``tension_field``: a membrane of constant-strain
    triangles (both diagonals of every cell, half thickness each) with a
    wrinkling energy (:mod:`samara_nlp.mechanics.membranes`): tension-only
    yarns along span and chord with a trellis shear stiffness, or an
    isotropic sheet with the tension-field (relaxed) energy of Pipkin,
    Steigmann and Zhang & Kiendl; the hems as edge cords.

Steady lunar rotation ([decelerator-FE] "Method of Solution")
    The centerbody's body-axis angular velocity (omega_x1, omega_y1, omega_z1)
    fixes its attitude: phi1 = atan2(omega_x1, omega_y1), theta1 from eq. 11
    (the cone angle), spin rate Omega = |omega| (eq. 12), the vertical being
    k = omega / Omega in body axes; psi1 = 0 at the instant. Everything turns
    about the vertical through (delta_X, delta_Y) at Omega and sinks at V_s.

Unknowns q (N_T = 3 N_f + 12), in the seed's order
    tip c.g. (x, y, z) and tip attitude (flap about x1, twist about y, yaw
    about z, relative to the centerbody axes); the fabric node positions;
    delta_X, delta_Y, V_s; omega_x1, omega_y1, omega_z1.
    Positions are in centerbody axes (the seed uses inertial coordinates of
    the nodes: the same physics; body axes keep the cords unstrained when the
    attitude changes). The tip attitude replaces the seed's Euler angles
    (psi2, theta2, phi2) by flap-twist-yaw angles relative to the centerbody,
    which are not singular for a flat wing. The output ``tip_flap_angle_deg``
    is the seed's flap angle as we read it (the wing's elevation from the
    root attachment to the tip c.g., centerbody axes); the rod's own roll
    is ``tip_rod_roll_deg``.

Residuals G (eq. 13), one name each
    tip mass: force X, Y (minus m2 times its centripetal acceleration), Z;
    moments about the tip axes x2, y2, z2 (with the gyroscopic terms);
    each node: force X, Y (minus m_f times centripetal acceleration), Z;
    centerbody: force X, Y, Z and moments about x1, y1, z1. Forces are
    resolved in inertial axes, moments in each body's axes.

Aerodynamics per strip ([decelerator-FE] "Force and Moment Evaluations")
    chord line from the leading- to the trailing-edge node; local normal
    from the spanwise neighbours (the edge nodes of the next chord lines, or
    the root and tip attachments); relative air velocity = (V_s - w_i + w_CB) up minus the
    velocity of the mid-chord (the average of the edge nodes' velocities),
    projected into the section plane; incidence alpha = the angle of that
    flow to the chord line (the seed's tau + atan((V_N - w_i + w_CB)/V_T));
    l, d = rho/2 V^2 c C_l, C_d per unit span on the nominal strip width
    s/Nc. Normal load as a linear pressure over the chord lumped by the
    weights, its resultant at the c.p.; in-plane load uniform.
    Sections (``section.table``): NACA 0012 0-180 deg from TN 3361
    (Critzos et al. 1955, the seed's Ref. 11) or Sheldahl & Klimas, turned
    round by 180 deg; c.p. law ``tn3361`` (the same TN 3361 rows) or
    ``khan_nahon`` x_cp/c = 0.5 - 0.175 (1 - 2|alpha|/pi) (flat plate).
    Inflow: windmill-brake momentum inflow with T = 0.9 W on the disc of
    radius y_w + s; centerbody interference w_CB / V_s = (R/r)^1.7 for
    r/R >= 1.8, held at its 1.8 value inboard (switch smoothed over 0.01 R),
    R = sqrt(y_w^2 + z_w^2), r the strip mid-chord's distance from the
    centerbody c.g.
    Centerbody: axial and normal force coefficients on the base area against
    the angle of attack from the cylinder axis, C_A = C_A0 f_A(alpha),
    C_N = eta C_dc (4/pi)(L/d) f_N(alpha), shapes from a table
    (``models/data/centerbody_flat_cylinder.csv``); the normal force acts at
    mid-length. The tip rod's own aerodynamic load is neglected.

Tip rod inertia (``tip_mass.inertia``)
    ``linear_density`` (default): a rod of the tip chord's length whose
    density varies linearly so that its c.g. is where Table 2 puts it (a
    triangle over 3 x_cg c from the nearer end when x_cg < 1/3);
    ``uniform_rod``: a uniform rod's inertia about the given c.g. (which a
    uniform rod cannot have unless it is at mid-chord).
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from samara_nlp.aero import interpolant, reversed_section, windmill_brake_inflow
from samara_nlp.mechanics import (centripetal_acceleration, cord_force, rot_x, rot_y, rot_z, steady_euler_residual,
                                  triangle_forces_function)
from samara_nlp.core import EquilibriumSystem, OptionSpec, ParamSpec, UnknownSpec

from .. import DATA

SECTION_TABLES = {"tn3361": DATA / "naca0012_tn3361.csv", "sheldahl_klimas": DATA / "naca0012_sheldahl_klimas.csv"}
CP_TABLE = DATA / "cp_naca0012_tn3361.csv"
CENTERBODY_TABLE = DATA / "centerbody_flat_cylinder.csv"
HOMOTOPY = ["homotopy.stiffness", "homotopy.aero", "homotopy.tension_only"]

PARAMETERS = [
    ParamSpec("centerbody.weight", "kg", "centerbody mass (Table 1 'weight', pounds as mass)", min=0),
    ParamSpec("centerbody.roll_inertia", "kg*m^2", "centerbody moment of inertia about its axis z1", min=0),
    ParamSpec("centerbody.pitch_inertia", "kg*m^2", "centerbody moment of inertia about the transverse axes", min=0),
    ParamSpec("centerbody.pitch_inertia_error", "", "relative error of the pitch inertia (the model uses I_pitch "
              "(1 + error)); the pitch-roll difference that drives the coning moment is a few per cent of it",
              min=-0.5, max=0.5),
    ParamSpec("centerbody.cg_height", "m", "axial c.g. position above the base", min=0),
    ParamSpec("centerbody.diameter", "m", "cylinder diameter d", min=0),
    ParamSpec("centerbody.length", "m", "cylinder length L", min=0),
    ParamSpec("centerbody.axial_force_coefficient", "", "C_A0: axial force coefficient at 0 deg (base area)", min=0),
    ParamSpec("centerbody.crossflow_drag_coefficient", "", "C_dc: 2-D cross-flow drag coefficient", min=0),
    ParamSpec("centerbody.crossflow_factor", "", "eta: finite-length factor of the cross-flow drag", min=0, max=1),
    ParamSpec("wing.chord", "m", "fabric wing chord c", min=0),
    ParamSpec("wing.span", "m", "fabric wing span s", min=0),
    ParamSpec("wing.attachment_radius", "m", "y_w: radial offset of the wing root from the centerbody axis", min=0,
              min_inclusive=True),
    ParamSpec("wing.attachment_height", "m", "z_w: axial offset of the wing root above the centerbody c.g."),
    ParamSpec("fabric.areal_mass", "kg/m^2", "M_f': fabric mass per unit area", min=0),
    ParamSpec("fabric.modulus", "N/m", "E_f: fabric modulus, force per unit length", min=0),
    ParamSpec("fabric.slack_strain_width", "", "strain over which the tension-only switch of a cord and the "
              "wrinkling switches of the membrane are smoothed", min=0),
    ParamSpec("fabric.hem_width", "m", "extra fabric width folded into each hemmed edge (leading and trailing): an "
              "edge strip of that width's stiffness and mass (not used with fabric.weights: seed)", min=0,
              min_inclusive=True, needed=lambda o: o.get("fabric.weights") != "seed"),
    ParamSpec("fabric.poisson_ratio", "", "Poisson ratio of the taut membrane (fabric.membrane: tension_field)",
              min=0, min_inclusive=True, max=0.5, max_inclusive=False,
              needed=lambda o: o.get("fabric.membrane") == "tension_field"),
    ParamSpec("fabric.shear_modulus_ratio", "", "in-plane (trellis) shear stiffness of the woven fabric, fraction of "
              "E_f (fabric.membrane: woven)", min=0, min_inclusive=True, max=1,
              needed=lambda o: o.get("fabric.membrane") == "woven"),
    ParamSpec("fabric.compressive_stiffness_ratio", "", "residual stiffness of a slack cord or a wrinkled or slack "
              "membrane, fraction of the taut one", min=0, min_inclusive=True, max=1),
    ParamSpec("tip_mass.weight", "kg", "tip mass (Table 2 'tip wt', pounds as mass)", min=0),
    ParamSpec("tip_mass.cg_chord_fraction", "", "tip mass c.g. behind the leading edge, fraction of chord",
              min=0, min_inclusive=True, max=1),
    ParamSpec("tip_mass.rod_radius", "m", "radius of the tip rod; the cords attach on its inboard surface", min=0),
    ParamSpec("tip_mass.crossflow_drag_coefficient", "", "cross-flow drag coefficient of the tip rod "
              "(0 neglects the rod's aerodynamic load, as the seed does)", min=0, min_inclusive=True),
    ParamSpec("inflow.thrust_fraction", "", "rotor thrust used for the inflow, fraction of total weight", min=0),
    ParamSpec("inflow.interference_exponent", "", "exponent n of w_CB/V_s = (R/r)^n", min=0),
    ParamSpec("inflow.interference_limit", "", "r/R inboard of which w_CB is held constant", min=0),
    ParamSpec("air_density", "kg/m^3", "air density", min=0),
    ParamSpec("gravity", "m/s^2", "gravitational acceleration", min=0),
    # upper limits: 4x the largest mesh benchmarked (80 x 40), so a typo cannot ask for a graph
    # of millions of unknowns (docs/limits.md)
    ParamSpec("mesh.strips", "", "N_c: number of chordwise strips", min=1, min_inclusive=True, max=320,
              integer=True, structural=True),
    ParamSpec("mesh.chord_nodes", "", "N_s: nodes per chord line", min=2, min_inclusive=True, max=160,
              integer=True, structural=True),
]

OPTIONS = [
    OptionSpec("cp_law", ("tn3361", "khan_nahon"), "tn3361",
               "centre-of-pressure law: NACA 0012 turned round, from TN 3361 (the data the seed names), or the flat-plate law of Khan & Nahon (2015)"),
    OptionSpec("section.table", ("tn3361", "sheldahl_klimas"), "tn3361",
               "section lift and drag: NACA 0012 0-180 deg from TN 3361 (Critzos et al. 1955, the data the seed "
               "names as its Ref. 11) or from Sheldahl & Klimas (SAND80-2114, 1981), turned round by 180 deg"),
    OptionSpec("fabric.membrane", ("cord_net", "woven", "tension_field"), "cord_net",
               "the fabric: the seed's net of tension-only cords (default; docs/decelerator.md says why), or, in "
               "constant-strain triangles, a woven fabric (tension-only yarns along span and chord, a small "
               "trellis shear stiffness) or an isotropic sheet that wrinkles (tension-field energy)"),
    OptionSpec("fabric.weights", ("tributary", "seed"), "tributary",
               "chordwise share of the fabric's stiffness (cord net), mass and load per node: trapezoidal "
               "(tributary) weights with the hems as explicit edge strips, or the seed's equal weights 1/N_s"),
    OptionSpec("tip_mass.inertia", ("linear_density", "uniform_rod"), "linear_density",
               "tip rod inertia consistent with its c.g. (a linear density along the rod) or a uniform rod's "
               "inertia about the given c.g. (inconsistent unless the c.g. is at mid-chord)"),
    OptionSpec("outer_unknowns", ("omega_components", "spin_cone_roll"), "omega_components",
               "the centerbody's rotation as the seed's body-axis rates (omega_x1, omega_y1, omega_z1) or as "
               "spin rate, cone angle and roll angle (the same three degrees of freedom)"),
]

UNKNOWNS = [
    UnknownSpec("omega_x1", "rad/s", "centerbody angular velocity, body x1 component"),
    UnknownSpec("omega_y1", "rad/s", "centerbody angular velocity, body y1 component"),
    UnknownSpec("omega_z1", "rad/s", "centerbody angular velocity, body z1 (axis) component"),
    UnknownSpec("sink_rate", "m/s", "sink rate V_s"),
    UnknownSpec("tip_flap", "rad", "estimated tip flap angle relative to the centerbody y1 axis (for the start)"),
    UnknownSpec("tip_twist", "rad", "estimated tip twist, leading edge up (for the start)"),
]

OUTPUTS = [
    "spin_rate_hz", "spin_rate_rad_s", "sink_rate_m_s", "sink_rate_ft_s", "cone_angle_deg", "precession_radius_m",
    "tip_flap_angle_deg", "tip_twist_angle_deg", "tip_rod_roll_deg", "omega_x1_rad_s", "omega_y1_rad_s", "omega_z1_rad_s",
    "roll_angle_deg", "total_thrust_n", "wing_thrust_n", "centerbody_drag_n", "inflow_m_s", "total_weight_n",
    "tip_radius_m", "max_chordwise_strain", "min_chordwise_strain", "max_spanwise_strain", "aero_force_X_n", "aero_force_Y_n",
    "aero_force_Z_n", "mass_center_X_m", "mass_center_Y_m", "total_mass_kg", "spin_axis_X_m", "spin_axis_Y_m",
]

STRIP_COLUMNS = ["strip", "span_position_m", "midchord_ordinate_m", "twist_deg", "tau_deg", "V_N_m_s", "V_T_m_s",
                 "alpha_deg",
                 "cl", "cd", "x_cp", "lift_per_span_n_m", "drag_per_span_n_m", "w_cb_m_s"]


# ----------------------------------------------------------------------------
def cp_khan_nahon(alpha):
    """Flat-plate c.p. from the leading edge, x_cp/c = 0.5 - 0.175 (1 - 2|alpha|/pi):
    W. Khan & M. Nahon, "Real-time modeling of agile fixed-wing UAV aerodynamics",
    ICUAS 2015 (0.325 c at 0 deg, mid-chord at 90 deg, 0.675 c at 180 deg)."""
    a = ca.sqrt(alpha * alpha + 1e-8)
    return 0.5 - 0.175 * (1 - 2 * a / ca.pi)


def _cp_tn3361():
    f = interpolant(str(CP_TABLE), "alpha_deg", "x_cp", np.pi / 180)
    lo, hi = np.radians(15.0), np.radians(165.0)

    def law(alpha):
        a = ca.sqrt(alpha * alpha + 1e-8)
        return f(ca.fmin(ca.fmax(a, lo), hi))
    return law


def _unit(v):
    return v / ca.sqrt(ca.dot(v, v))


def _smooth_max(a, b, width):
    return 0.5 * (a + b + ca.sqrt((a - b) ** 2 + width ** 2))


# ----------------------------------------------------------------------------
def chord_weights(Ns: int, rule: str) -> np.ndarray:
    """Share of a chord line's stiffness, mass and load carried by each of its ``Ns`` nodes (sums to 1).

    ``tributary``: the trapezoidal (consistent) weights of nodes spaced c/(Ns-1): half a spacing at the
    edges, one inside; ``seed``: [decelerator-FE]'s equal weights 1/Ns (its hemmed edges)."""
    if rule == "seed":
        return np.full(Ns, 1.0 / Ns)
    w = np.full(Ns, 1.0 / (Ns - 1))
    w[0] = w[-1] = 0.5 / (Ns - 1)
    return w


def normal_load_shares(weights, xi, xcp):
    """Shares a_k of a chord line's normal load at its nodes (chord fractions ``xi``): a linear pressure
    over the chord lumped by the ``weights``, sum a_k = 1 and its resultant at the c.p., sum a_k xi_k = xcp
    ([decelerator-FE] "Force and Moment Evaluations"; with the seed's equal weights its own rule)."""
    w = np.asarray(weights, float)
    xi = np.asarray(xi, float)
    xbar = float(w @ xi)
    m2 = float(w @ (xi - xbar) ** 2)
    return [w[k] * (1 + (xcp - xbar) * (xi[k] - xbar) / m2) for k in range(len(w))]


def rod_variance(xcg):
    """Axial second moment about its c.g., over m c^2, of the tip rod (``tip_mass.inertia: linear_density``).

    The rod spans the tip chord with a linear density placing its c.g. at ``xcg`` c from the leading
    edge (1/3 <= xcg <= 2/3): variance xcg - 1/6 - xcg^2. Nearer an end than c/3, the density is a
    triangle from that end over a length 3 xcg c (or 3 (1 - xcg) c): variance xcg^2/2 (or (1 - xcg)^2/2).
    Continuous with its slope at 1/3 and 2/3; 1/12 (the uniform rod) at mid-chord."""
    mid = xcg - 1.0 / 6.0 - xcg * xcg
    lo = 0.5 * xcg * xcg
    hi = 0.5 * (1 - xcg) * (1 - xcg)
    return ca.if_else(xcg < 1.0 / 3.0, lo, ca.if_else(xcg > 2.0 / 3.0, hi, mid))


@lru_cache(maxsize=None)
def template(Nc: int, Ns: int, cp_law: str = "tn3361", outer: str = "omega_components",
             section: str = "tn3361", weights: str = "tributary", membrane: str = "tension_field",
             rod: str = "linear_density") -> EquilibriumSystem:
    names = [p.name for p in PARAMETERS if not p.structural] + HOMOTOPY
    p = ca.SX.sym("p", len(names))
    P = {n: p[i] for i, n in enumerate(names)}
    nf = Nc * Ns
    nx = 3 * nf + 12
    x = ca.SX.sym("q", nx)

    m1, m2 = P["centerbody.weight"], P["tip_mass.weight"]
    c, s = P["wing.chord"], P["wing.span"]
    yw, zw = P["wing.attachment_radius"], P["wing.attachment_height"]
    g, rho = P["gravity"], P["air_density"]
    Ef = P["fabric.modulus"] * P["homotopy.stiffness"]
    width, blend, aero_on = P["fabric.slack_strain_width"], P["homotopy.tension_only"], P["homotopy.aero"]
    xi = [k / (Ns - 1) for k in range(Ns)]
    wk = chord_weights(Ns, weights)
    # the hems: explicit edge strips of extra fabric (not with the seed's rule, which stands for them)
    hem = 0 if weights == "seed" else P["fabric.hem_width"]
    edge = [1.0 if k in (0, Ns - 1) else 0.0 for k in range(Ns)]
    mf = [P["fabric.areal_mass"] * (s / Nc) * (c * wk[k] + hem * edge[k]) for k in range(Ns)]

    # unknowns (seed order)
    tip = x[0:3]
    flap, twist, yaw = x[3], x[4], x[5]
    nodes = [[x[6 + 3 * (j * Ns + k): 9 + 3 * (j * Ns + k)] for k in range(Ns)] for j in range(Nc)]
    dX, dY, Vs = x[3 * nf + 6], x[3 * nf + 7], x[3 * nf + 8]
    if outer == "omega_components":
        # attitude of the centerbody from its angular velocity (eqs. 10-12)
        w = x[3 * nf + 9: 3 * nf + 12]
        Om = ca.sqrt(ca.dot(w, w))
        wxy = ca.sqrt(w[0] ** 2 + w[1] ** 2)
        sth, cth = wxy / Om, w[2] / Om
        sph, cph = w[0] / wxy, w[1] / wxy
    else:
        # the same rotation written with spin rate, cone angle theta1 and roll angle phi1 (eqs. 10-12 solved)
        Om, th1, ph1 = x[3 * nf + 9], x[3 * nf + 10], x[3 * nf + 11]
        sth, cth, sph, cph = ca.sin(th1), ca.cos(th1), ca.sin(ph1), ca.cos(ph1)
        w = Om * ca.vertcat(sth * sph, sth * cph, cth)
        wxy = Om * sth
    k_up = w / Om                                           # the vertical in body axes
    Rz = ca.vertcat(ca.horzcat(cph, -sph, 0), ca.horzcat(sph, cph, 0), ca.horzcat(0, 0, 1))
    Rx = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, cth, -sth), ca.horzcat(0, sth, cth))
    R1 = ca.mtimes(Rx, Rz)                                  # body -> inertial (psi1 = 0)
    centre = ca.mtimes(R1.T, ca.vertcat(dX, dY, 0))         # a point of the rotation axis, body axes

    def velocity(pt):
        return Om * ca.cross(k_up, pt - centre) - Vs * k_up

    def accel(pt):
        return centripetal_acceleration(pt, centre, k_up, Om)

    # attachments
    root = [ca.vertcat(-c / 2 + xi[k] * c, yw, zw) for k in range(Ns)]
    R2 = ca.mtimes(ca.mtimes(rot_x(flap), rot_y(twist)), rot_z(yaw))    # tip axes -> body axes; +twist = LE up
    xcg = P["tip_mass.cg_chord_fraction"]
    a_rod = P["tip_mass.rod_radius"]
    tip_local = [ca.vertcat((xi[k] - xcg) * c, -a_rod, 0) for k in range(Ns)]
    tip_att = [tip + ca.mtimes(R2, tip_local[k]) for k in range(Ns)]

    # the fabric grid: row 0 the root attachments, rows 1..Nc the chord lines (at the strip mid-spans),
    # row Nc + 1 the tip attachments; reference positions (span, chord) in the flat wing
    grid = [root] + nodes + [tip_att]
    span_ref = [0 * s] + [(j + 0.5) * s / Nc for j in range(Nc)] + [s]
    F_grid = [[ca.SX.zeros(3) for _ in range(Ns)] for _ in range(Nc + 2)]

    def add(r, k, f):
        F_grid[r][k] = F_grid[r][k] + f

    eta = P["fabric.compressive_stiffness_ratio"]

    def cord(r0, k0, r1, k1, L0, stiffness):
        f, T, L = cord_force(grid[r0][k0], grid[r1][k1], L0, stiffness, width, blend, eta)
        add(r0, k0, f)
        add(r1, k1, -f)

    if membrane == "cord_net":
        # spanwise cords carry the chord's stiffness E_f c by the weights; chordwise cords E_f per strip
        kc = Ef * (s / Nc) / (c / (Ns - 1))
        for k in range(Ns):
            for r in range(Nc + 1):
                L0 = span_ref[r + 1] - span_ref[r]
                cord(r, k, r + 1, k, L0, Ef * (c * wk[k] + hem * edge[k]) / L0)
        for j in range(1, Nc + 1):
            for k in range(Ns - 1):
                cord(j, k, j, k + 1, c / (Ns - 1), kc)
    else:
        # constant-strain triangles, both diagonals of every cell (four triangles of half thickness:
        # no diagonal bias); the hems as edge cords
        tri = triangle_forces_function(membrane)
        q = ca.vertcat(0.5 * Ef, P["fabric.poisson_ratio"], width, eta, blend,
                       P["fabric.shear_modulus_ratio"] if membrane == "woven" else 0)
        cx = [xi[k] * c for k in range(Ns)]
        for r in range(Nc + 1):
            for k in range(Ns - 1):
                cell = [(r, k), (r + 1, k), (r + 1, k + 1), (r, k + 1)]          # counter-clockwise in (span, chord)
                for t in ((0, 1, 2), (0, 2, 3), (0, 1, 3), (1, 2, 3)):
                    corners = [cell[i] for i in t]
                    xs = ca.vertcat(*[grid[a][b] for a, b in corners])
                    Xs = ca.vertcat(*[ca.vertcat(span_ref[a], cx[b]) for a, b in corners])
                    f = tri(xs, Xs, q)
                    for i, (a, b) in enumerate(corners):
                        add(a, b, f[3 * i: 3 * i + 3])
        for k in (0, Ns - 1):
            for r in range(Nc + 1):
                L0 = span_ref[r + 1] - span_ref[r]
                cord(r, k, r + 1, k, L0, Ef * hem / L0)

    # forces
    F_node = [[-mf[k] * g * k_up + F_grid[j + 1][k] for k in range(Ns)] for j in range(Nc)]
    F_cb = -m1 * g * k_up
    M_cb = ca.SX.zeros(3)
    F_tip = -m2 * g * k_up
    M_tip = ca.SX.zeros(3)                                  # tip axes
    for k in range(Ns):
        F_cb = F_cb + F_grid[0][k]
        M_cb = M_cb + ca.cross(root[k], F_grid[0][k])
        F_tip = F_tip + F_grid[Nc + 1][k]
        M_tip = M_tip + ca.cross(tip_local[k], ca.mtimes(R2.T, F_grid[Nc + 1][k]))
    # geometric strains of the chordwise and spanwise segments (outputs)
    chord_strain = [ca.norm_2(grid[j][k + 1] - grid[j][k]) / (c / (Ns - 1)) - 1
                    for j in range(1, Nc + 1) for k in range(Ns - 1)]
    span_strain = [ca.norm_2(grid[r + 1][k] - grid[r][k]) / (span_ref[r + 1] - span_ref[r]) - 1
                   for r in range(Nc + 1) for k in range(Ns)]

    # inflow
    m_fab = sum(mf) * Nc
    W_total = (m1 + m2 + m_fab) * g
    wi = windmill_brake_inflow(Vs, P["inflow.thrust_fraction"] * W_total, rho, yw + s)
    R_cb = ca.sqrt(yw ** 2 + zw ** 2)
    n_cb, lim = P["inflow.interference_exponent"], P["inflow.interference_limit"]
    cl_f, cd_f = reversed_section(str(SECTION_TABLES[section]))
    cp_f = cp_khan_nahon if cp_law == "khan_nahon" else _cp_tn3361()

    strip_rows = []
    wing_force = ca.SX.zeros(3)
    for j in range(Nc):
        le, te = nodes[j][0], nodes[j][Ns - 1]
        e_c = _unit(te - le)
        prev = root if j == 0 else nodes[j - 1]
        nxt = tip_att if j == Nc - 1 else nodes[j + 1]
        # spanwise direction from the neighbouring chord lines' edge nodes (keeps the Jacobian local)
        e_s = (nxt[0] + nxt[Ns - 1]) - (prev[0] + prev[Ns - 1])
        n_vec = _unit(ca.cross(e_c, e_s))
        e_3 = ca.cross(e_c, n_vec)
        mid = 0.5 * (le + te)
        r_mid = ca.sqrt(ca.dot(mid, mid))
        w_cb = Vs * (R_cb / _smooth_max(r_mid, lim * R_cb, 0.01 * R_cb)) ** n_cb
        u = (w_cb - wi) * k_up - velocity(mid)
        u_p = u - ca.dot(u, e_3) * e_3
        V2 = ca.dot(u_p, u_p)
        alpha = ca.atan2(ca.dot(u_p, n_vec), ca.dot(u_p, e_c))
        cl, cd = cl_f(alpha), cd_f(alpha)
        qc = 0.5 * rho * V2 * c
        lift, drag = qc * cl, qc * cd                        # per unit span
        e_D = u_p / ca.sqrt(V2)
        e_L = ca.cross(e_3, e_D)
        Fs = aero_on * (s / Nc) * (lift * e_L + drag * e_D)
        wing_force = wing_force + Fs
        Fn, Fc = ca.dot(Fs, n_vec), ca.dot(Fs, e_c)
        xcp = cp_f(alpha)
        # the normal load as a linear pressure over the chord, lumped by the weights, its resultant at the
        # c.p.; the in-plane load uniform
        shares = normal_load_shares(wk, xi, xcp)
        for k in range(Ns):
            F_node[j][k] = F_node[j][k] + (Fn * shares[k]) * n_vec + (wk[k] * Fc) * e_c
        # per-strip table (Figs. 5-7): section velocity components in the section plane
        vs_p = velocity(mid)
        vs_p = vs_p - ca.dot(vs_p, e_3) * e_3
        horiz = ca.cross(k_up, e_3)
        horiz = horiz / ca.sqrt(ca.dot(horiz, horiz))
        vert = ca.cross(e_3, horiz)
        tau = ca.atan2(-ca.dot(e_c, vert), ca.dot(e_c, horiz))     # chord inclination tau, LE up positive
        n_flat = _unit(ca.cross(ca.vertcat(1, 0, 0), e_s))         # normal of the untwisted section
        twist_rel = ca.atan2(-ca.dot(e_c, n_flat), e_c[0])         # relative to the root chord, LE up
        strip_rows.append(ca.horzcat(j + 1, mid[1] - yw, mid[2] - zw, twist_rel * 180 / np.pi, tau * 180 / np.pi,
                                     -ca.dot(vs_p, vert), -ca.dot(vs_p, horiz), alpha * 180 / np.pi, cl, cd, xcp,
                                     aero_on * lift, aero_on * drag, w_cb))

    # tip rod: cross-flow drag on its projected area 2 a c (beyond the seed, which gives the rod no load)
    u_tip = (-wi) * k_up - velocity(tip)
    rod_axis = ca.mtimes(R2, ca.vertcat(1, 0, 0))
    u_tip_perp = u_tip - ca.dot(u_tip, rod_axis) * rod_axis
    F_tip_aero = 0.5 * rho * P["tip_mass.crossflow_drag_coefficient"] * 2 * a_rod * c * \
        ca.sqrt(ca.dot(u_tip_perp, u_tip_perp) + 1e-12) * u_tip_perp
    F_tip = F_tip + aero_on * F_tip_aero

    # centerbody aerodynamics
    d_cb, L_cb = P["centerbody.diameter"], P["centerbody.length"]
    Ab = np.pi * d_cb ** 2 / 4
    u_cb = -velocity(ca.SX.zeros(3))                       # relative wind at the c.g. (the body is bluff: no w_i)
    ez = ca.vertcat(0, 0, 1)
    u_ax = ca.dot(u_cb, ez)
    u_perp = u_cb - u_ax * ez
    up_n = ca.sqrt(ca.dot(u_perp, u_perp) + 1e-12)
    a_cb = ca.atan2(up_n, u_ax)
    fA = interpolant(str(CENTERBODY_TABLE), "alpha_deg", "axial_shape", np.pi / 180)
    fN = interpolant(str(CENTERBODY_TABLE), "alpha_deg", "normal_shape", np.pi / 180)
    q_cb = 0.5 * rho * ca.dot(u_cb, u_cb) * Ab
    CN90 = P["centerbody.crossflow_factor"] * P["centerbody.crossflow_drag_coefficient"] * 4 / np.pi * L_cb / d_cb
    F_ax = q_cb * P["centerbody.axial_force_coefficient"] * fA(a_cb) * ez
    F_nm = q_cb * CN90 * fN(a_cb) * u_perp / up_n
    arm = (L_cb / 2 - P["centerbody.cg_height"]) * ez        # normal force at mid-length
    F_cb = F_cb + aero_on * (F_ax + F_nm)
    M_cb = M_cb + aero_on * ca.cross(arm, F_nm)

    # residuals G (eq. 13)
    # the centerbody's transverse inertia: Table 1's pitch inertia, with the error the case allows for
    Ip = P["centerbody.pitch_inertia"] * (1 + P["centerbody.pitch_inertia_error"])
    I1 = ca.diag(ca.vertcat(Ip, Ip, P["centerbody.roll_inertia"]))
    k2 = (1.0 / 12.0) if rod == "uniform_rod" else rod_variance(xcg)
    I_tr = m2 * (k2 * c ** 2 + a_rod ** 2 / 4)
    I2 = ca.diag(ca.vertcat(m2 * a_rod ** 2 / 2, I_tr, I_tr))
    w2 = ca.mtimes(R2.T, w)
    res, rnames = [], []

    def force_res(F, m, pt, label):
        Gb = F - m * accel(pt)
        GI = ca.mtimes(R1, Gb)
        res.extend([GI[0], GI[1], GI[2]])
        rnames.extend([f"{label}.force_X", f"{label}.force_Y", f"{label}.force_Z"])

    force_res(F_tip, m2, tip, "tip")
    Mt = steady_euler_residual(I2, w2, M_tip)
    res.extend([Mt[0], Mt[1], Mt[2]])
    rnames.extend(["tip.moment_x2", "tip.moment_y2", "tip.moment_z2"])
    for j in range(Nc):
        for k in range(Ns):
            force_res(F_node[j][k], mf[k], nodes[j][k], f"node[{j + 1},{k + 1}]")
    force_res(F_cb, m1, ca.SX.zeros(3), "centerbody")
    Mc = steady_euler_residual(I1, w, M_cb)
    res.extend([Mc[0], Mc[1], Mc[2]])
    rnames.extend(["centerbody.moment_x1", "centerbody.moment_y1", "centerbody.moment_z1"])

    xnames = ["tip.x1", "tip.y1", "tip.z1", "tip.flap", "tip.twist", "tip.yaw"]
    for j in range(Nc):
        for k in range(Ns):
            xnames += [f"node[{j + 1},{k + 1}].{a}" for a in ("x1", "y1", "z1")]
    xnames += ["delta_X", "delta_Y", "sink_rate"] + (["omega_x1", "omega_y1", "omega_z1"]
                                                    if outer == "omega_components"
                                                    else ["spin_rate", "cone_angle", "roll_angle"])

    # scales: positions by the span, angles by a radian, rates by their estimate
    W = W_total
    Om_ref = ca.sqrt(W / (m2 * (yw + s))) * 3
    xsc = [s, s, s, 1, 1, 1] + [s] * (3 * nf) + [s, s, ca.sqrt(W / (rho * s * c))] + \
        ([Om_ref] * 3 if outer == "omega_components" else [Om_ref, 0.3, 0.3])
    F_ref = W
    rsc = [F_ref] * 3 + [F_ref * c] * 3 + [F_ref] * (3 * nf) + [F_ref] * 3 + [F_ref * s] * 3

    T_up = ca.dot(wing_force, k_up)
    outputs = {
        "spin_rate_hz": Om / (2 * np.pi), "spin_rate_rad_s": Om, "sink_rate_m_s": Vs, "sink_rate_ft_s": Vs / 0.3048,
        "cone_angle_deg": ca.atan2(wxy, w[2]) * 180 / np.pi,
        "precession_radius_m": ca.sqrt(dX ** 2 + dY ** 2),
        # [decelerator-FE]'s flap angle (believed): the wing's elevation from the root attachment to the tip
        # mass c.g. above the centerbody's y1 axis, in centerbody axes
        "tip_flap_angle_deg": ca.atan2(tip[2] - zw, tip[1] - yw) * 180 / np.pi,
        "tip_twist_angle_deg": twist * 180 / np.pi,
        "tip_rod_roll_deg": flap * 180 / np.pi,
        "omega_x1_rad_s": w[0], "omega_y1_rad_s": w[1], "omega_z1_rad_s": w[2],
        "roll_angle_deg": ca.atan2(w[0], w[1]) * 180 / np.pi,
        "total_thrust_n": T_up + aero_on * ca.dot(F_ax + F_nm, k_up), "wing_thrust_n": T_up,
        "centerbody_drag_n": aero_on * ca.dot(F_ax + F_nm, k_up), "inflow_m_s": wi, "total_weight_n": W_total,
        "tip_radius_m": ca.sqrt(ca.dot(tip - centre, tip - centre) - ca.dot(tip - centre, k_up) ** 2),
        "max_chordwise_strain": ca.mmax(ca.vertcat(*chord_strain)),
        "min_chordwise_strain": ca.mmin(ca.vertcat(*chord_strain)),   # < 0: shortened (slack or wrinkled)
        "max_spanwise_strain": ca.mmax(ca.vertcat(*span_strain)),
    }
    # global balance: external forces (inertial axes) and the mass centre, for checks
    F_aero = ca.mtimes(R1, aero_on * (wing_force + F_ax + F_nm + F_tip_aero))
    m_tot = m1 + m2 + m_fab
    cm = (m2 * tip + sum((mf[k] * nodes[j][k] for j in range(Nc) for k in range(Ns)), ca.SX.zeros(3))) / m_tot
    cm_I = ca.mtimes(R1, cm)
    outputs.update({"aero_force_X_n": F_aero[0], "aero_force_Y_n": F_aero[1], "aero_force_Z_n": F_aero[2],
                    "mass_center_X_m": cm_I[0], "mass_center_Y_m": cm_I[1], "total_mass_kg": m_tot,
                    "spin_axis_X_m": dX, "spin_axis_Y_m": dY})
    node_rows = [ca.horzcat(j + 1, k + 1, nodes[j][k].T) for j in range(Nc) for k in range(Ns)]
    node_columns = ["strip", "chord_node", "x1_m", "y1_m", "z1_m"]     # centerbody axes
    system = EquilibriumSystem(
        f"decelerator[{Nc}x{Ns},{cp_law},{outer},{section},{weights},{membrane},{rod}]", x, p, ca.vertcat(*res),
        x_names=xnames, p_names=names, r_names=rnames,
        y=ca.vertcat(*outputs.values()), y_names=list(outputs),
        x_scale=ca.vertcat(*xsc), r_scale=ca.vertcat(*rsc),
        x0=np.zeros(nx), p0=np.zeros(len(names)),
        profiles=ca.vertcat(*strip_rows), profile_columns=STRIP_COLUMNS,
        tables={"nodes": (ca.vertcat(*node_rows), node_columns)},
        info={"Nc": Nc, "Ns": Ns, "cp_law": cp_law, "outer": outer, "section": section, "weights": weights,
              "membrane": membrane, "rod": rod})
    return system


# ----------------------------------------------------------------------------
def _summary_function(st):
    """The scalar outputs from the tip's and the rigid unknowns, the strips' resultant, the fabric nodes
    summed per chord node, and the strain extremes (one SX Function per structure)."""
    from .components import Params, centerbody_aero, tip_rod_aero
    from .structure import Frame

    t, g = ca.SX.sym("tip", 6), ca.SX.sym("g", 6)
    wing_force, S = ca.SX.sym("wing_force", 3), ca.SX.sym("node_sums", 3 * st.Ns)
    strains = ca.SX.sym("strains", 3)
    p = ca.SX.sym("p", len(st.p_names))
    P = Params(st, p)
    fr = Frame(g, st.outer)
    aero_on = P["homotopy.aero"]
    yw, zw = P["wing.attachment_radius"], P["wing.attachment_height"]
    tip = t[0:3]
    F_ax, F_nm, _ = centerbody_aero(P, fr)
    F_tip_aero = tip_rod_aero(P, fr, t)
    w = fr.w
    T_up = ca.dot(wing_force, fr.k_up)
    outputs = {
        "spin_rate_hz": fr.Om / (2 * np.pi), "spin_rate_rad_s": fr.Om, "sink_rate_m_s": fr.Vs,
        "sink_rate_ft_s": fr.Vs / 0.3048,
        "cone_angle_deg": ca.atan2(fr.wxy, w[2]) * 180 / np.pi,
        "precession_radius_m": ca.sqrt(fr.dX ** 2 + fr.dY ** 2),
        # [decelerator-FE]'s flap angle (believed): the wing's elevation from the root attachment to the tip
        # mass c.g. above the centerbody's y1 axis, in centerbody axes
        "tip_flap_angle_deg": ca.atan2(tip[2] - zw, tip[1] - yw) * 180 / np.pi,
        "tip_twist_angle_deg": t[4] * 180 / np.pi,
        "tip_rod_roll_deg": t[3] * 180 / np.pi,
        "omega_x1_rad_s": w[0], "omega_y1_rad_s": w[1], "omega_z1_rad_s": w[2],
        "roll_angle_deg": ca.atan2(w[0], w[1]) * 180 / np.pi,
        "total_thrust_n": T_up + aero_on * ca.dot(F_ax + F_nm, fr.k_up), "wing_thrust_n": T_up,
        "centerbody_drag_n": aero_on * ca.dot(F_ax + F_nm, fr.k_up), "inflow_m_s": P.induced_inflow(fr.Vs),
        "total_weight_n": P.W_total,
        "tip_radius_m": ca.sqrt(ca.dot(tip - fr.centre, tip - fr.centre) - ca.dot(tip - fr.centre, fr.k_up) ** 2),
        "max_chordwise_strain": strains[0],
        "min_chordwise_strain": strains[1],   # < 0: shortened (slack or wrinkled)
        "max_spanwise_strain": strains[2],
    }
    # global balance: external forces (inertial axes) and the mass centre, for checks
    F_aero = ca.mtimes(fr.R1, aero_on * (wing_force + F_ax + F_nm + F_tip_aero))
    m_tot = P["centerbody.weight"] + P["tip_mass.weight"] + P.m_fab
    cm = (P["tip_mass.weight"] * tip + sum((P.mf[k] * S[3 * k: 3 * k + 3] for k in range(st.Ns)),
                                           ca.SX.zeros(3))) / m_tot
    cm_I = ca.mtimes(fr.R1, cm)
    outputs.update({"aero_force_X_n": F_aero[0], "aero_force_Y_n": F_aero[1], "aero_force_Z_n": F_aero[2],
                    "mass_center_X_m": cm_I[0], "mass_center_Y_m": cm_I[1], "total_mass_kg": m_tot,
                    "spin_axis_X_m": fr.dX, "spin_axis_Y_m": fr.dY})
    assert list(outputs) == OUTPUTS
    return ca.Function("summary", [t, g, wing_force, S, strains, p], [ca.vertcat(*outputs.values())])


def _scales_function(st):
    """Scales: positions by the span, angles by a radian, rates by their estimate; forces by the weight,
    moments by weight x chord (tip) or x span (centerbody)."""
    from .components import Params

    p = ca.SX.sym("p", len(st.p_names))
    P = Params(st, p)
    s, c, rho, m2 = P["wing.span"], P["wing.chord"], P["air_density"], P["tip_mass.weight"]
    W = P.W_total
    Om_ref = ca.sqrt(W / (m2 * (P["wing.attachment_radius"] + s))) * 3
    nf = st.nf
    xsc = [s, s, s, 1, 1, 1] + [s] * (3 * nf) + [s, s, ca.sqrt(W / (rho * s * c))] + \
        ([Om_ref] * 3 if st.outer == "omega_components" else [Om_ref, 0.3, 0.3])
    rsc = [W] * 3 + [W * c] * 3 + [W] * (3 * nf) + [W] * 3 + [W * s] * 3
    return ca.Function("scales", [p], [ca.vertcat(*xsc), ca.vertcat(*rsc)])


def residual_names(st):
    rnames = ["tip.force_X", "tip.force_Y", "tip.force_Z", "tip.moment_x2", "tip.moment_y2", "tip.moment_z2"]
    for j in range(st.Nc):
        for k in range(st.Ns):
            rnames += [f"node[{j + 1},{k + 1}].force_{a}" for a in "XYZ"]
    return rnames + ["centerbody.force_X", "centerbody.force_Y", "centerbody.force_Z",
                     "centerbody.moment_x1", "centerbody.moment_y1", "centerbody.moment_z1"]


def unknown_names(st):
    xnames = ["tip.x1", "tip.y1", "tip.z1", "tip.flap", "tip.twist", "tip.yaw"]
    for j in range(st.Nc):
        for k in range(st.Ns):
            xnames += [f"node[{j + 1},{k + 1}].{a}" for a in ("x1", "y1", "z1")]
    return xnames + ["delta_X", "delta_Y", "sink_rate"] + (["omega_x1", "omega_y1", "omega_z1"]
                                                          if st.outer == "omega_components"
                                                          else ["spin_rate", "cone_angle", "roll_angle"])


@lru_cache(maxsize=None)
def assembled_template(Nc: int, Ns: int, cp_law: str = "tn3361", outer: str = "omega_components",
                       section: str = "tn3361", weights: str = "tributary", membrane: str = "tension_field",
                       rod: str = "linear_density") -> EquilibriumSystem:
    """The decelerator's system assembled from its components' element kernels (:mod:`.components`):
    residual and exact Jacobian as sums over elements (:func:`samara_nlp.core.assembly.assemble`)."""
    from samara_nlp.core.assembly import assemble

    from .components import element_groups, segment_strain_groups, strip_table_groups
    from .structure import Structure

    names = [q.name for q in PARAMETERS if not q.structural] + HOMOTOPY
    st = Structure(Nc, Ns, cp_law, outer, section, weights, membrane, rod, tuple(names))
    nf, nx = st.nf, st.nx
    x = ca.MX.sym("q", nx)
    p = ca.MX.sym("p", len(names))
    r, J = assemble(x, p, element_groups(st), nx)

    # outputs: the strips' table rows and resultants, the strain extremes, the node sums per chord node
    rows = [(g, g.evaluate(x, p)) for g in strip_table_groups(st)]
    order = np.argsort(np.concatenate([g.data[:, 0] for g, _ in rows]))
    table = ca.horzcat(*[v for _, v in rows])[:, [int(i) for i in order]]
    wing_force = ca.sum2(table[14:17, :])
    prof = table[0:14, :].T

    def strains(direction):
        return ca.vertcat(*[ca.vec(g.evaluate(x, p)) for g in segment_strain_groups(st, direction)])
    chord, span = strains("chord"), strains("span")
    Nmat = ca.reshape(x[6:6 + 3 * nf], 3, nf)
    sel = np.zeros((nf, Ns))
    sel[np.arange(nf), np.arange(nf) % Ns] = 1.0
    S = ca.vec(ca.mtimes(Nmat, ca.DM(sel)))
    y = _summary_function(st)(x[0:6], x[nx - 6:nx], wing_force, S,
                              ca.vertcat(ca.mmax(chord), ca.mmin(chord), ca.mmax(span)), p)
    xsc, rsc = _scales_function(st)(p)
    jk = np.array([[j + 1, k + 1] for j in range(Nc) for k in range(Ns)], float)
    node_table = ca.horzcat(ca.DM(jk), Nmat.T)
    node_columns = ["strip", "chord_node", "x1_m", "y1_m", "z1_m"]     # centerbody axes
    return EquilibriumSystem(
        st.name(), x, p, r, jacobian=J,
        x_names=unknown_names(st), p_names=names, r_names=residual_names(st), y=y, y_names=OUTPUTS,
        x_scale=xsc, r_scale=rsc, x0=np.zeros(nx), p0=np.zeros(len(names)),
        profiles=prof, profile_columns=STRIP_COLUMNS, tables={"nodes": (node_table, node_columns)},
        info={"Nc": Nc, "Ns": Ns, "cp_law": cp_law, "outer": outer, "section": section, "weights": weights,
              "membrane": membrane, "rod": rod, "structure": st})
