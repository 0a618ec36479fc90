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

Assembly
    The residual is the sum of element contributions and its exact Jacobian
    the sum of the element Jacobians (:mod:`.components`, one kernel per
    kind of element on the frozen :class:`.structure.Structure`;
    :func:`samara_nlp.core.assembly.assemble`): the graph of a mesh is
    built in a time that grows with its index maps only.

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

from samara_nlp.core import EquilibriumSystem, OptionSpec, ParamSpec, UnknownSpec
from samara_nlp.core.assembly import assemble
from samara_nlp.core.case import require

from .components import (Params, centerbody_aero, element_groups, normal_load_shares, rod_variance,
                         segment_strain_groups, strip_table_groups, tip_rod_aero)
from .structure import Frame, Structure, chord_weights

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

PARAMETERS_BY_NAME = {p.name: p for p in PARAMETERS}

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


def check(case):
    """Values each inside its bounds but impossible together: one line naming the one set on the command line."""
    # the c.g. lies in the body's convex hull: on the cylinder's axis between its base and its top
    require(case, case["centerbody.cg_height"] <= case["centerbody.length"] * (1 + 1e-9),    # 169.4942 mm = 6.673 in
            "centerbody.cg_height at most centerbody.length (the c.g. lies within the body)",
            "centerbody.cg_height", "centerbody.length")
    # a rigid body's principal moments satisfy I_roll <= 2 I_pitch (int (x^2 + y^2) dm <= int (y^2 + z^2) dm
    # + int (x^2 + z^2) dm, equal for a flat disk); I_pitch <= I_pitch + I_roll always holds
    ip = case["centerbody.pitch_inertia"] * (1 + case["centerbody.pitch_inertia_error"])
    require(case, case["centerbody.roll_inertia"] <= 2 * ip * (1 + 1e-2),      # equal for a disk; three digits
            "centerbody.roll_inertia at most twice centerbody.pitch_inertia (1 + pitch_inertia_error) (the "
            "triangle inequality of a rigid body's principal moments)",
            "centerbody.roll_inertia", "centerbody.pitch_inertia", "centerbody.pitch_inertia_error")
    if PARAMETERS_BY_NAME["fabric.hem_width"].is_needed(case.options):
        # the leading- and the trailing-edge hem are edge strips of the chord: both fit on it
        require(case, 2 * case["fabric.hem_width"] < case["wing.chord"] * (1 - 1e-9),
                "2 fabric.hem_width less than wing.chord (a hem at the leading and one at the trailing edge)",
                "fabric.hem_width", "wing.chord")


# ----------------------------------------------------------------------------
def _summary_function(st):
    """The scalar outputs from the tip's and the rigid unknowns, the strips' resultant, the fabric nodes
    summed per chord node, and the strain extremes (one SX Function per structure)."""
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
def template(Nc: int, Ns: int, cp_law: str = "tn3361", outer: str = "omega_components",
                       section: str = "tn3361", weights: str = "tributary", membrane: str = "tension_field",
                       rod: str = "linear_density") -> EquilibriumSystem:
    """The decelerator's system assembled from its components' element kernels (:mod:`.components`):
    residual and exact Jacobian as sums over elements (:func:`samara_nlp.core.assembly.assemble`)."""
    names = [q.name for q in PARAMETERS if not q.structural] + HOMOTOPY
    st = Structure(Nc, Ns, cp_law, outer, section, weights, membrane, rod, tuple(names))
    nf, nx = st.nf, st.nx
    x = ca.MX.sym("q", nx)
    p = ca.MX.sym("p", len(names))
    r, J, r_J = assemble(x, p, element_groups(st), nx)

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
        st.name(), x, p, r, jacobian=J, jacobian_residual=r_J,
        x_names=unknown_names(st), p_names=names, r_names=residual_names(st), y=y, y_names=OUTPUTS,
        x_scale=xsc, r_scale=rsc, x0=np.zeros(nx), p0=np.zeros(len(names)),
        profiles=prof, profile_columns=STRIP_COLUMNS, tables={"nodes": (node_table, node_columns)},
        info={"Nc": Nc, "Ns": Ns, "cp_law": cp_law, "outer": outer, "section": section, "weights": weights,
              "membrane": membrane, "rod": rod, "structure": st})
