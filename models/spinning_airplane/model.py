"""The steadily spinning airplane of [spin-airplane] (seed 003): its six aerodynamic
coefficients at zero spin radius, component by component, and the steady spin equilibrium
they balance.

Coefficients (see :mod:`.components` for every formula and misprint reading): wing strip
theory (eqs. 1-10) plus McCormick's rotational-flow increment (11-17); fuselage cross-flow
strips (21-33); horizontal tail strips (34-38) immersed or not in the wing's wake, plus its
increment (39-41); vertical tail with the horizontal tail's near wake shielding it (42-50)
and the wake's impingement (51-56). Beyond the seed, as options and parameters: the finite
wing's data past stall ([aerodas], option ``post_stall``), the stalled plate's chordwise
c.p. ([flat-plate-cp], option ``chordwise_cp``), the wing strips over the exposed
span only (``wing_span``), the dihedral in the strips' kinematics (sideslip in the wing's roll),
the control deflections (elevator, aileron, rudder: thin-aerofoil flap effectiveness times a
large-deflection factor), and the angle where the fuselage's side force turns antispin.

Steady spin (beyond the seed, which stops at the coefficients). Euler's equations for a
rigid body turning at constant body rates omega = Omega e, e = (cos a cos b, sin b,
sin a cos b), need M_aero = omega x (I omega), I = [[Ix, 0, -Ixz], [0, Iy, 0], [-Ixz, 0, Iz]]:
    L = Omega^2 sin b cos b [(Iz - Iy) sin a - Ixz cos a]
    M = Omega^2 cos^2 b [-(Iz - Ix)/2 sin 2a + Ixz cos 2a]
    N = Omega^2 sin b cos b [(Iy - Ix) cos a + Ixz sin a]
With Omega = 2 V w / b and mu = m / (rho S b) these are the coefficient forms the issue
quotes (checked in the tests):
    C_m = -4 mu (b/c) w^2 cos^2 b [(Iz - Ix)/(m b^2) sin 2a - 2 Ixz/(m b^2) cos 2a], ...
The weight balances the aerodynamic force along the spin axis (the descent direction e):
    q S (C_N sin a cos b + C_A cos a cos b - C_Y sin b) = m g,
which fixes V. Unknowns alpha, reduced_spin_rate (w), sideslip, descent_speed; residuals
pitch, roll, yaw (coefficients) and vertical_force [N].

Zero spin radius: the coefficients are those of the rotary balance at zero radius (as the
seed's). The aerodynamic force normal to the spin axis then sets the radius of the c.g.'s
helix, R = |F_perp| / (m Omega^2), an output; the helix angle Omega R / V it implies is
reported so its neglect can be judged, not fed back.
"""
from __future__ import annotations

import math

from functools import lru_cache

import casadi as ca
import numpy as np

from samara_nlp.core import (EquilibriumSystem, ModelSpec, OptionSpec, ParamSpec, Scan2D, SolveHints, SpinBalance,
                             UnknownSpec)
from samara_nlp.core.case import CaseError, require

from . import components as comp
from . import tables

COMPONENTS = ("wing", "wing_rotational", "fuselage", "htail", "htail_rotational", "vtail", "vtail_rotational")
SIX = comp.SIX
WING_STRIPS = 32          # Gauss points on each semi-span (quadrature error below 1e-5 in the coefficients)
TAIL_STRIPS = 16
FIN_STRIPS = 24           # Gauss strips over the fin height for the shielded area
DEG = np.pi / 180

_pos = dict(min=0)
PARAMETERS = [
    ParamSpec("mass", "kg", "airplane mass m", **_pos),
    ParamSpec("inertia.Ix", "kg*m^2", "moment of inertia about the body x (roll) axis", **_pos),
    ParamSpec("inertia.Iy", "kg*m^2", "moment of inertia about the body y (pitch) axis", **_pos),
    ParamSpec("inertia.Iz", "kg*m^2", "moment of inertia about the body z (yaw) axis", **_pos),
    ParamSpec("inertia.Ixz", "kg*m^2", "product of inertia int x z dm (body axes, z down)"),
    ParamSpec("inertia.fuselage_ballast", "kg*m^2",
              "inertia added equally to Iy and Iz (mass moved along the fuselage): moves (Iz - Ix)/(m b^2) "
              "at fixed (Iz - Iy)"),
    ParamSpec("air_density", "kg/m^3", "air density rho", **_pos),
    ParamSpec("gravity", "m/s^2", "gravitational acceleration", **_pos),
    ParamSpec("cg.chord_fraction", "", "c.g. behind the wing leading edge, fraction of the mean chord (x_cg bar)"),
    # wing
    ParamSpec("wing.span", "m", "wing span b", **_pos),
    ParamSpec("wing.mean_chord", "m", "wing mean geometric chord c = S/b (the reference chord)", **_pos),
    ParamSpec("wing.taper_ratio", "", "tip chord / root chord (leading edge unswept)", min=0, max=1),
    ParamSpec("wing.leading_edge_x", "m", "wing leading edge behind the fuselage nose", **_pos),
    ParamSpec("wing.height", "m", "wing chord plane above the c.g. (negative below)"),
    ParamSpec("section.stall_angle", "rad", "section stall angle alpha_stall (maximum lift)", min=0, max=np.pi / 4),
    ParamSpec("section.post_stall_normal_force_ratio", "",
              "finite-span post-stall normal force / the 2-D section's (1: the 2-D section)", min=0, max=1.5),
    ParamSpec("section.max_lift_coefficient", "", "section c_l max (at section.stall_angle): AERODAS' CL1max'", **_pos),
    ParamSpec("section.drag_at_stall", "", "section c_d at the stall: AERODAS' CD1max'", **_pos),
    ParamSpec("section.zero_lift_drag", "", "section c_d at zero lift: AERODAS' CD0", min=0, min_inclusive=True),
    ParamSpec("section.lift_slope", "1/rad", "section lift-curve slope: AERODAS' S1'", **_pos),
    ParamSpec("wing.thickness_ratio", "", "wing section thickness t/c (AERODAS' post-stall maxima)", min=0, max=0.3),
    ParamSpec("wing.dihedral", "rad", "wing dihedral Gamma (tips up > 0)", min=-np.pi / 12, max=np.pi / 12),
    ParamSpec("htail.thickness_ratio", "", "horizontal tail section thickness t/c", min=0, max=0.3),
    ParamSpec("controls.elevator", "rad", "elevator deflection, trailing edge down > 0 (prospin: up, < 0)",
              min=-np.pi / 4, max=np.pi / 4),
    ParamSpec("controls.aileron", "rad", "aileron deflection, right aileron trailing edge up and left down > 0 "
              "(right wing down: with a right spin)", min=-np.pi / 4, max=np.pi / 4),
    ParamSpec("controls.rudder", "rad", "rudder deflection, trailing edge right > 0 (nose right: with a right spin)",
              min=-np.pi / 4, max=np.pi / 4),
    ParamSpec("controls.elevator_chord_ratio", "", "elevator chord / horizontal tail chord", min=0, max=1),
    ParamSpec("controls.aileron_chord_ratio", "", "aileron chord / wing chord", min=0, max=1),
    ParamSpec("controls.rudder_chord_ratio", "", "rudder chord / fin chord", min=0, max=1),
    ParamSpec("controls.aileron_inboard", "", "aileron inboard end, fraction of the semi-span", min=0, max=1,
              min_inclusive=True),
    ParamSpec("controls.aileron_outboard", "", "aileron outboard end, fraction of the semi-span", min=0, max=1),
    ParamSpec("controls.large_deflection_factor", "", "K': effectiveness of a large deflection / the thin-aerofoil "
              "tau", min=0, max=1),
    ParamSpec("rotational_flow.center_of_pressure", "", "chordwise c.p. of the rotational-flow increments (x_cp bar)",
              min=0, max=1, min_inclusive=True),
    # fuselage
    ParamSpec("fuselage.length", "m", "fuselage length l", **_pos),
    ParamSpec("fuselage.max_width", "m", "maximum width b_h of the idealised constant section", **_pos),
    ParamSpec("fuselage.nose_length", "m", "length of the (parabolic) nose to the maximum section", **_pos),
    ParamSpec("fuselage.cabin_length", "m", "length of the constant maximum section", min=0, min_inclusive=True),
    ParamSpec("fuselage.nose_width_ratio", "", "width at the nose / maximum width", min=0, max=1, min_inclusive=True),
    ParamSpec("fuselage.tail_width_ratio", "", "width at the tail end / maximum width", min=0, max=1,
              min_inclusive=True),
    ParamSpec("fuselage.corner_radius_ratio", "", "radius of the rounded top corners / width", min=0, max=0.5,
              min_inclusive=True),
    ParamSpec("fuselage.apparent_mass_factor", "", "C1: apparent mass of the section / that of a circle", **_pos),
    ParamSpec("fuselage.crossflow_normal_scale", "", "factor on the tabulated cross-flow normal force C_xc", **_pos),
    ParamSpec("fuselage.crossflow_side_scale", "", "factor on the tabulated cross-flow side force C_yc", **_pos),
    ParamSpec("fuselage.side_force_reversal_angle", "rad", "cross-flow angle where the side force turns antispin "
              "(the table's phi axis stretched to it)", min=5 * np.pi / 180, max=80 * np.pi / 180),
    ParamSpec("fuselage.strips", "", "axial strips of the spinning fuselage (over nose, cabin and tail cone)", min=3, min_inclusive=True, max=400, max_inclusive=True,
              integer=True, structural=True),
    # horizontal tail
    ParamSpec("htail.span", "m", "horizontal tail span b_t", **_pos),
    ParamSpec("htail.mean_chord", "m", "horizontal tail mean chord c_t", **_pos),
    ParamSpec("htail.taper_ratio", "", "tip chord / root chord", min=0, max=1),
    ParamSpec("htail.leading_edge_x", "m", "horizontal tail leading edge behind the nose", **_pos),
    ParamSpec("htail.height", "m", "horizontal tail plane above the c.g."),
    ParamSpec("htail.wake_edge_width", "m", "smoothing width of the wing-wake immersion rule", **_pos),
    # vertical tail
    ParamSpec("vtail.root_chord", "m", "fin (with rudder) root chord", **_pos),
    ParamSpec("vtail.tip_chord", "m", "fin tip chord", min=0, min_inclusive=True),
    ParamSpec("vtail.height", "m", "fin height b_v", **_pos),
    ParamSpec("vtail.root_leading_edge_x", "m", "fin root leading edge behind the nose", **_pos),
    ParamSpec("vtail.root_height", "m", "fin root above the c.g."),
    ParamSpec("vtail.sweep", "rad", "fin leading-edge sweep", min=-np.pi / 3, max=np.pi / 3),
    ParamSpec("vtail.lift_slope", "1/rad", "side-force slope of the fin below its stall (Datcom)", **_pos),
    ParamSpec("vtail.stall_angle", "rad", "fin stall sideslip beyond which the square-plate law holds", **_pos),
    ParamSpec("vtail.efficiency", "", "fin dynamic-pressure ratio eta_v", **_pos),
    ParamSpec("wake.center_offset", "", "a_1(90 deg)/c_f: near-wake ellipse centre behind the plate", min=0,
              min_inclusive=True),
    ParamSpec("wake.length", "", "a(90 deg)/c_f: near-wake ellipse length", **_pos),
    ParamSpec("wake.width", "", "d_f(90 deg)/c_f: near-wake ellipse width", **_pos),
    ParamSpec("wake.full_model_angle", "rad", "angle of attack above which eqs. 42-44 hold (below: linear)",
              min=0, max=np.pi / 2),
    ParamSpec("wake.shield_width", "m", "smoothing width of the shielded-area geometry", **_pos),
    # smoothing
    ParamSpec("smoothing.stall_extent_exponent", "", "k of eta_s = (1 + (w/t)^k)^(-1/k), the smooth min(1, t/w)",
              min=2, min_inclusive=True),
    ParamSpec("smoothing.angle_width", "rad", "width of the smooth switches in angle (stall onsets, A_s ramp, fin stall)",
              **_pos),
]

OPTIONS = [
    OptionSpec("fuselage_dynamic_pressure", ("seed", "crossflow"), "seed",
               "seed: the normal cross-flow term on q_l sin^2(alpha_l) (eqs. 29, 33); crossflow: on the cross-flow "
               "dynamic pressure, as the side term"),
    OptionSpec("htail_rotational", ("consistent", "printed"), "consistent",
               "consistent: the tail's rotational increment with its own span (a factor (b_t/b)^2 on eqs. 39-40); "
               "printed: eqs. 39-40 as printed, with the wing's reduced spin rate"),
    OptionSpec("fin_kinematics", ("seed", "rigid_body"), "seed",
               "seed: the fin's sideways velocity from the yaw rate only (eq. 45); rigid_body: with the roll rate's "
               "share Omega cos(alpha) h_v"),
    OptionSpec("post_stall", ("section", "aerodas"), "section",
               "section: the 2-D section (NACA 0012 to 180 deg) with its normal force past stall times "
               "section.post_stall_normal_force_ratio; aerodas: the finite wing of the surface's aspect ratio from "
               "Spera's AERODAS model ([aerodas], fitted to Ostowari & Naik's rectangular wings) at every strip angle"),
    OptionSpec("wing_span", ("full", "exposed"), "full",
               "full: wing strips over the whole span (the fuselage added on top counts its covered part twice); "
               "exposed: strips outboard of the fuselage's side at the wing"),
    OptionSpec("htail_kinematics", ("seed", "rigid_body"), "seed",
               "seed: the horizontal tail's strips see the wing's kinematics (the spin about the spin axis through "
               "the c.g.; the pitch rate Omega sin(beta) of a spin with sideslip ignored, as eqs. 34-38 at beta = 0); "
               "rigid_body: its mid chord's velocity from the pitch rate too (Omega sin(beta) times its arm)"),
    OptionSpec("htail_span", ("full", "exposed"), "full",
               "full: tail strips over the whole tail span; exposed: outboard of the tail cone where the stabiliser "
               "sits on it (below the fin root), the wing's rule for wing_span: exposed"),
    OptionSpec("chordwise_cp", ("section", "flat_plate"), "section",
               "the strips' chordwise centre of pressure: section: the NACA 0012's (TN 3361) at every angle; "
               "flat_plate: past each surface's stall the stalled plate's x_cp/c = 0.5 - 0.175 (1 - 2|a|/pi) "
               "([flat-plate-cp])"),
    OptionSpec("spin_start", ("estimate", "steep", "flat"), "estimate",
               "the start of a single solve (not of roots): estimate (60 deg), steep (the middle of the steep-or-"
               "moderate band 25-60 deg) or flat (the middle of the flat band 65-90 deg), for uncertainty and "
               "sensitivity on one mode"),
]
START_OPTIONS = ("spin_start",)     # options that change only the start, not the graph

UNKNOWNS = [
    UnknownSpec("alpha", "rad", "angle of attack"),
    UnknownSpec("reduced_spin_rate", "", "w = Omega b / 2V, positive for a right spin"),
    UnknownSpec("sideslip", "rad", "sideslip angle beta"),
    UnknownSpec("descent_speed", "m/s", "speed along the spin axis V"),
]
RESIDUALS = ["pitch", "roll", "yaw", "vertical_force"]

OUTPUTS = (["alpha_deg", "reduced_spin_rate", "spin_rate_rad_s", "spin_rate_deg_s", "sideslip_deg",
            "descent_speed_m_s", "spin_radius_m", "helix_angle_deg", "turn_period_s"]
           + list(SIX) + [f"{k}_{c}" for c in COMPONENTS for k in SIX]
           + [f"{k}_inertial" for k in ("C_m", "C_l", "C_n")]
           + ["relative_density", "inertia_iz_minus_ix", "inertia_iz_minus_iy", "inertia_ix_minus_iy",
              "shielded_area_m2", "shielded_fraction", "htail_wake_factor", "fin_sideslip_deg",
              "wing_stall_extent", "fuselage_apparent_mass", "fuselage_eta"])


# --------------------------------------------------------------------------- geometry from p
def _geometry(P):
    b, c = P["wing.span"], P["wing.mean_chord"]
    x_cg = P["wing.leading_edge_x"] + P["cg.chord_fraction"] * c
    lam_w, lam_t = P["wing.taper_ratio"], P["htail.taper_ratio"]
    ct = P["htail.mean_chord"]
    cvr, cvt, bv = P["vtail.root_chord"], P["vtail.tip_chord"], P["vtail.height"]
    fin_area = bv * (cvr + cvt) / 2
    # fin area centroid (exact with 2 Gauss points: the integrands are quadratic in z)
    zq, wq = comp.gauss(2)
    zz = bv * ca.DM(zq)
    cz = cvr + (cvt - cvr) * zz / bv
    xmid = P["vtail.root_leading_edge_x"] + zz * ca.tan(P["vtail.sweep"]) + cz / 2
    fin_x = ca.sum1(ca.DM(wq) * cz * xmid) * bv / fin_area
    fin_zc = ca.sum1(ca.DM(wq) * cz * zz) * bv / fin_area
    fineness = P["fuselage.length"] / P["fuselage.max_width"]
    rc = P["fuselage.corner_radius_ratio"]
    g = {
        "x_cg": x_cg,
        "wing_le_x": P["wing.leading_edge_x"], "wing_z": P["wing.height"], "wing_chord": c,
        "htail_chord": ct, "htail_mid_x": P["htail.leading_edge_x"] + ct / 2, "htail_z": P["htail.height"],
        "htail_stall": P["section.stall_angle"],
        "wake_edge_width": P["htail.wake_edge_width"],
        "fus_length": P["fuselage.length"], "fus_max_width": P["fuselage.max_width"],
        "fus_nose_length": P["fuselage.nose_length"], "fus_cabin_length": P["fuselage.cabin_length"],
        "fus_nose_ratio": P["fuselage.nose_width_ratio"], "fus_tail_ratio": P["fuselage.tail_width_ratio"],
        "fus_area_factor": 1 - 2 * (1 - np.pi / 4) * rc ** 2,       # two rounded (top) corners
        "fus_c1": P["fuselage.apparent_mass_factor"],
        "fus_k": comp.apparent_mass(fineness), "fus_eta": tables.jorgensen_eta(fineness), "fineness": fineness,
        "fus_cn_scale": P["fuselage.crossflow_normal_scale"], "fus_cy_scale": P["fuselage.crossflow_side_scale"],
        "fin_root_chord": cvr, "fin_tip_chord": cvt, "fin_height": bv, "fin_root_x": P["vtail.root_leading_edge_x"],
        "fin_root_z": P["vtail.root_height"], "fin_sweep": P["vtail.sweep"], "fin_area": fin_area,
        "fin_arm": fin_x - x_cg, "fin_cp_height": P["vtail.root_height"] + fin_zc,
        "fin_lift_slope": P["vtail.lift_slope"], "fin_stall": P["vtail.stall_angle"],
        "fin_efficiency": P["vtail.efficiency"],
        "wake_offset": P["wake.center_offset"], "wake_length": P["wake.length"], "wake_width": P["wake.width"],
        "wake_full_angle": P["wake.full_model_angle"], "shield_width": P["wake.shield_width"],
        "fus_cy_reversal": P["fuselage.side_force_reversal_angle"], "angle_width": P["smoothing.angle_width"],
        "rudder_increment": comp.flap_effectiveness(P["controls.rudder_chord_ratio"])
        * P["controls.large_deflection_factor"] * P["controls.rudder"],
    }
    g["fus_width"] = comp.fuselage_width(g)
    ref = {"S": b * c, "b": b, "c": c}
    wing = {"span": b, "root_chord": 2 * c / (1 + lam_w), "taper": lam_w,
            "x_arm": x_cg - P["wing.leading_edge_x"], "kappa": P["section.post_stall_normal_force_ratio"],
            "stall": P["section.stall_angle"]}
    htail = {"span": P["htail.span"], "root_chord": 2 * ct / (1 + lam_t), "taper": lam_t,
             "x_arm": x_cg - P["htail.leading_edge_x"], "kappa": P["section.post_stall_normal_force_ratio"],
             "stall": P["section.stall_angle"]}
    sm = {"sharpness": P["smoothing.stall_extent_exponent"], "angle_width": P["smoothing.angle_width"]}
    # finite-wing data ([aerodas]) from the section's stall and each surface's aspect ratio
    sec = {"cl_max": P["section.max_lift_coefficient"], "stall_deg": P["section.stall_angle"] / DEG,
           "cd_stall": P["section.drag_at_stall"], "cd0": P["section.zero_lift_drag"],
           "slope_deg": P["section.lift_slope"] * DEG}
    wing["aerodas"] = comp.aerodas_constants({**sec, "AR": b / c, "tc": P["wing.thickness_ratio"]})
    htail["aerodas"] = comp.aerodas_constants({**sec, "AR": P["htail.span"] / ct, "tc": P["htail.thickness_ratio"]})
    for surf in (wing, htail):
        surf["width"] = sm["angle_width"]
    wing["dihedral"] = P["wing.dihedral"]
    # the fuselage's half width at the wing's mid chord, on the semi-span: where exposed strips start
    wing["eta_fuselage"] = g["fus_width"](P["wing.leading_edge_x"] + c / 2)[0] / b
    # the tail cone's width at the tail's mid chord, where the stabiliser sits on it (below the
    # fin root, the top of the tail cone; a logistic step of 5 mm), on the tail span
    on_cone = 1 / (1 + ca.exp((P["htail.height"] - P["vtail.root_height"]) / 0.005))
    htail["eta_fuselage"] = on_cone * g["fus_width"](g["htail_mid_x"])[0] / P["htail.span"]
    # controls: the strips' local angle moves by tau K' delta (thin-aerofoil flap effectiveness)
    K = P["controls.large_deflection_factor"]
    d_a = comp.flap_effectiveness(P["controls.aileron_chord_ratio"]) * K * P["controls.aileron"]
    lo, hi = P["controls.aileron_inboard"], P["controls.aileron_outboard"]
    wing["d_R"] = lambda eta: -d_a * comp.window(eta, lo, hi)       # right trailing edge up
    wing["d_L"] = lambda eta: d_a * comp.window(eta, lo, hi)
    d_e = comp.flap_effectiveness(P["controls.elevator_chord_ratio"]) * K * P["controls.elevator"]
    htail["d_R"] = htail["d_L"] = lambda eta: d_e + 0 * eta
    return g, ref, wing, htail, sm


def coefficient_parts(alpha, w, beta, P, options, n_fuselage):
    """The seven components' coefficients (dicts of the six) and diagnostics."""
    g, ref, wing, htail, sm = _geometry(P)
    xrot = P["rotational_flow.center_of_pressure"]
    for surf in (wing, htail):
        surf["data"] = options["post_stall"]
        if options["post_stall"] == "aerodas":
            # the rotational-flow increments start where the data stall: the finite wing's A_CL1 (eq. 5a)
            surf["stall"] = surf["aerodas"]["ACL1"] * DEG
    if options["post_stall"] == "aerodas":
        g["htail_stall"] = htail["stall"]
    for surf in (wing, htail):
        surf["cp"] = options["chordwise_cp"]
    if options["htail_kinematics"] == "rigid_body":
        htail["lx"], htail["lz"] = g["htail_mid_x"] - g["x_cg"], -g["htail_z"]
    if options["htail_span"] == "exposed":
        htail["eta_root"] = htail["eta_fuselage"]
    wing["eta_root"] = wing["eta_fuselage"] if options["wing_span"] == "exposed" else 0
    parts = {}
    parts["wing"] = comp.lifting_surface(alpha, w, beta, wing, ref, WING_STRIPS)
    parts["wing_rotational"] = comp.rotational_increment(alpha, w, wing, ref, sm, xrot)
    parts["fuselage"] = comp.fuselage(alpha, w, beta, g, ref, n_fuselage, options["fuselage_dynamic_pressure"])
    eta_t = comp.wake_immersion(alpha, g)
    parts["htail"] = comp.scale(comp.lifting_surface(alpha, w, beta, htail, ref, TAIL_STRIPS), eta_t)
    rot_t = comp.rotational_increment(alpha, w, htail, ref, sm, xrot)
    if options["htail_rotational"] == "printed":
        rot_t = comp.scale(rot_t, (ref["b"] / htail["span"]) ** 2)     # eqs. 39-40 with the wing's w
    parts["htail_rotational"] = comp.scale(rot_t, eta_t)
    A_s = comp.shielded_area(alpha, g, FIN_STRIPS, sm)
    parts["vtail"], beta_v = comp.vertical_tail(alpha, w, beta, g, ref, sm, A_s, options["fin_kinematics"])
    parts["vtail_rotational"] = comp.vertical_tail_rotational(alpha, w, beta, g, ref, A_s)
    t = ca.tan(tables.clamp(alpha - wing["stall"], 1e-3, 1.4))
    diag = {"shielded_area_m2": A_s, "shielded_fraction": A_s / g["fin_area"], "htail_wake_factor": eta_t,
            "fin_sideslip_deg": beta_v / DEG,
            "wing_stall_extent": comp.stall_extent(ca.fabs(w), t, sm["sharpness"]),
            "fuselage_apparent_mass": g["fus_k"], "fuselage_eta": g["fus_eta"]}
    return parts, diag, g, ref


def inertial_coefficients(alpha, w, beta, P, ref):
    """C_m, C_l, C_n the aerodynamic moments must equal: (omega x I omega) / (q S c|b|b),
    with Omega/V = 2 w / b (Euler's equations at constant body rates)."""
    Ix = P["inertia.Ix"]
    Iy = P["inertia.Iy"] + P["inertia.fuselage_ballast"]
    Iz = P["inertia.Iz"] + P["inertia.fuselage_ballast"]
    Ixz = P["inertia.Ixz"]
    e = ca.vertcat(ca.cos(alpha) * ca.cos(beta), ca.sin(beta), ca.sin(alpha) * ca.cos(beta))
    I = ca.vertcat(ca.horzcat(Ix, 0, -Ixz), ca.horzcat(0, Iy, 0), ca.horzcat(-Ixz, 0, Iz))
    M = ca.cross(e, ca.mtimes(I, e)) * (2 * w / ref["b"]) ** 2      # omega x I omega / V^2 (Omega/V = 2w/b)
    k = 0.5 * P["air_density"] * ref["S"]                             # q S / V^2
    return {"C_l": M[0] / (k * ref["b"]), "C_m": M[1] / (k * ref["c"]), "C_n": M[2] / (k * ref["b"])}, (Ix, Iy, Iz, Ixz)


# --------------------------------------------------------------------------- the graphs
def _param_names():
    return [p.name for p in PARAMETERS if not p.structural]


def _options_key(options):
    return tuple(options[o.name] for o in OPTIONS if o.name not in START_OPTIONS)


def _graph_options():
    return [o.name for o in OPTIONS if o.name not in START_OPTIONS]


@lru_cache(maxsize=None)
def coefficients_function(options_key: tuple, n_fuselage: int) -> ca.Function:
    """``coefficients(alpha, w, beta, p) -> (totals[6], components[7 x 6])``, built once per
    structure: the rotary-balance table of the seed's Figs. 7-10."""
    options = dict(zip(_graph_options(), options_key))
    names = _param_names()
    p = ca.SX.sym("p", len(names))
    P = {n: p[i] for i, n in enumerate(names)}
    a, w, b = ca.SX.sym("alpha"), ca.SX.sym("w"), ca.SX.sym("beta")
    parts, _, _, _ = coefficient_parts(a, w, b, P, options, n_fuselage)
    total = comp.add(*parts.values())
    tot = ca.vertcat(*[total[k] for k in SIX])
    mat = ca.vertcat(*[ca.horzcat(*[parts[c][k] for k in SIX]) for c in COMPONENTS])
    return ca.Function("coefficients", [a, w, b, p], [tot, mat], ["alpha", "w", "beta", "p"],
                       ["totals", "components"])


@lru_cache(maxsize=None)
def template(options_key: tuple, n_fuselage: int) -> EquilibriumSystem:
    """The steady-spin equilibrium for one structure; cases only bring numbers."""
    options = dict(zip(_graph_options(), options_key))
    names = _param_names()
    p = ca.SX.sym("p", len(names))
    P = {n: p[i] for i, n in enumerate(names)}
    x = ca.SX.sym("x", 4)
    alpha, w, beta, V = x[0], x[1], x[2], x[3]
    parts, diag, g, ref = coefficient_parts(alpha, w, beta, P, options, n_fuselage)
    total = comp.add(*parts.values())
    inert, (Ix, Iy, Iz, Ixz) = inertial_coefficients(alpha, w, beta, P, ref)
    m, rho, grav = P["mass"], P["air_density"], P["gravity"]
    W = m * grav
    sa, cs, sb, cb = ca.sin(alpha), ca.cos(alpha), ca.sin(beta), ca.cos(beta)
    C_axis = total["C_N"] * sa * cb + total["C_A"] * cs * cb - total["C_Y"] * sb   # drag along the spin axis
    q = 0.5 * rho * V ** 2
    res = ca.vertcat(total["C_m"] - inert["C_m"], total["C_l"] - inert["C_l"], total["C_n"] - inert["C_n"],
                     q * ref["S"] * C_axis - W)
    Omega = 2 * V * w / ref["b"]
    C2 = total["C_N"] ** 2 + total["C_A"] ** 2 + total["C_Y"] ** 2
    F_perp = q * ref["S"] * ca.sqrt(ca.fmax(C2 - C_axis ** 2, 0) + 1e-18)
    radius = F_perp / (m * Omega ** 2 + 1e-300)
    mb2 = m * ref["b"] ** 2
    out = {
        "alpha_deg": alpha / DEG, "reduced_spin_rate": w, "spin_rate_rad_s": Omega, "spin_rate_deg_s": Omega / DEG,
        "sideslip_deg": beta / DEG, "descent_speed_m_s": V, "spin_radius_m": radius,
        "helix_angle_deg": ca.atan(Omega * radius / V) / DEG, "turn_period_s": 2 * np.pi / ca.fabs(Omega),
    }
    out.update({k: total[k] for k in SIX})
    out.update({f"{k}_{c}": parts[c][k] for c in COMPONENTS for k in SIX})
    out.update({f"{k}_inertial": inert[k] for k in ("C_m", "C_l", "C_n")})
    out.update({"relative_density": m / (rho * ref["S"] * ref["b"]), "inertia_iz_minus_ix": (Iz - Ix) / mb2,
                "inertia_iz_minus_iy": (Iz - Iy) / mb2, "inertia_ix_minus_iy": (Ix - Iy) / mb2})
    out.update(diag)
    assert list(out) == OUTPUTS, set(out) ^ set(OUTPUTS)
    out = {k: v if isinstance(v, ca.SX) else ca.SX(v) for k, v in out.items()}
    v_scale = ca.sqrt(2 * W / (rho * ref["S"]))             # the speed at unit axial force coefficient
    return EquilibriumSystem(
        f"spinning_airplane[{','.join(options_key)},{n_fuselage}]", x, p, res,
        x_names=[u.name for u in UNKNOWNS], p_names=names, r_names=RESIDUALS,
        y=ca.vertcat(*out.values()), y_names=list(out),
        x_scale=ca.vertcat(0.3, 0.3, 0.1, v_scale), r_scale=ca.vertcat(0.1, 0.01, 0.01, W),
        x_lb=[2 * DEG, -2.0, -45 * DEG, 0.0], x_ub=[120 * DEG, 2.0, 45 * DEG, np.inf],
        x0=np.zeros(4), p0=np.zeros(len(names)), info={"options": options})


# --------------------------------------------------------------------------- cases
def _structure(case):
    return _options_key(case.options), int(case["fuselage.strips"])


def parameter_vector(case) -> np.ndarray:
    return np.array([case[n] for n in _param_names()])


def estimate(case) -> dict:
    """A start when the case gives none: a moderately flat spin, alpha = 60 deg,
    w = 0.4, no sideslip, V from the weight on an axial force coefficient of 1.
    Only a start: `samara roots` finds every mode."""
    V = np.sqrt(2 * case["mass"] * case["gravity"] / (case["air_density"] * case["wing.span"] *
                                                        case["wing.mean_chord"]))
    alpha = {"estimate": 60, "steep": 42.5, "flat": 77.5}[case.options.get("spin_start", "estimate")] * DEG
    return {"alpha": alpha, "reduced_spin_rate": 0.4, "sideslip": 0.0, "descent_speed": V}


ROOT_SEARCH = {"alpha": (20 * DEG, 90 * DEG), "reduced_spin_rate": (0.0, 1.2)}


def search_grid(n_alpha=36, n_w=30):
    """The (alpha, w) grid `samara roots` scans: alpha in [20, 90] deg, w in (0, 1.2]."""
    (a0, a1), (w0, w1) = ROOT_SEARCH["alpha"], ROOT_SEARCH["reduced_spin_rate"]
    return np.linspace(a0, a1, n_alpha), np.linspace(w1 / n_w, w1, n_w)


INERTIA_ROUNDING = 1e-2     # moments of inertia given to three digits (the triangle inequalities' allowance)


def check(case):
    """Geometry the formulas need and an inertia a body can have, beyond each parameter's own bounds: one
    line per problem, naming the value set on the command line if one of those involved was."""
    def need(ok, relation, key, *others):
        require(case, ok, relation, key, *others)
    need(case["fuselage.nose_length"] + case["fuselage.cabin_length"] < case["fuselage.length"] * (1 - 1e-9),
         "fuselage.nose_length + cabin_length shorter than fuselage.length (the tail cone needs a length)",
         "fuselage.cabin_length", "fuselage.nose_length", "fuselage.length")
    need(case["fuselage.length"] > case["fuselage.max_width"],
         "fuselage.max_width less than fuselage.length (Allen's apparent mass needs a body longer than wide)",
         "fuselage.max_width", "fuselage.length")
    need(case["wake.full_model_angle"] > case["section.stall_angle"],
         "wake.full_model_angle above section.stall_angle (the shielded area is extrapolated between them)",
         "wake.full_model_angle", "section.stall_angle")
    need(case["vtail.tip_chord"] <= 2 * case["vtail.root_chord"], "vtail.tip_chord up to twice vtail.root_chord",
         "vtail.tip_chord", "vtail.root_chord")
    need(case["controls.aileron_inboard"] < case["controls.aileron_outboard"],
         "controls.aileron_inboard a span fraction inboard of controls.aileron_outboard",
         "controls.aileron_inboard", "controls.aileron_outboard")
    need(case["fuselage.max_width"] < case["wing.span"],
         "fuselage.max_width less than wing.span (the exposed wing starts at the fuselage's side)",
         "fuselage.max_width", "wing.span")
    # the inertia tensor the equations use (fuselage_ballast added to Iy and Iz): with r = (x, y, z) from the
    # c.g., Ix = int(y^2 + z^2) dm etc., so each moment is at most the sum of the other two (equal for a plane
    # body), the tensor is positive definite (Ixz^2 < Ix Iz) and, by Cauchy-Schwarz,
    # Ixz^2 = (int xz dm)^2 <= int x^2 dm int z^2 dm = (Iy + Iz - Ix)(Ix + Iy - Iz) / 4
    b = case["inertia.fuselage_ballast"]
    Ix, Iy, Iz, Ixz = case["inertia.Ix"], case["inertia.Iy"] + b, case["inertia.Iz"] + b, case["inertia.Ixz"]
    ballast = ("inertia.fuselage_ballast",) if b != 0 else ()
    plus = " (Iy and Iz each with inertia.fuselage_ballast added)" if b != 0 else ""   # the values printed
    need(Iy > 0 and Iz > 0, "inertia.Iy and Iz plus inertia.fuselage_ballast positive (a moment of inertia)",
         "inertia.fuselage_ballast", "inertia.Iy", "inertia.Iz")
    # equal for a plane body: moments given to three digits may break the equality by up to 1 % (0.95 % worst
    # case, measured by an audit's brute force); 808.06 + 1011.43 - 1819.49 = -2.3e-13 refused a plane body
    slack = INERTIA_ROUNDING * (Ix + Iy + Iz) / 2
    need(Iz <= Ix + Iy + slack, "inertia.Iz at most inertia.Ix + Iy (the yaw moment of a body: int (x^2 + y^2) dm "
         "<= int (y^2 + z^2) dm + int (x^2 + z^2) dm)" + plus, "inertia.Iz", "inertia.Ix", "inertia.Iy", *ballast)
    need(Iy <= Ix + Iz + slack, "inertia.Iy at most inertia.Ix + Iz (the triangle inequality of the principal "
         "moments of a body)" + plus, "inertia.Iy", "inertia.Ix", "inertia.Iz", *ballast)
    need(Ix <= Iy + Iz + slack, "inertia.Ix at most inertia.Iy + Iz (the triangle inequality of the principal "
         "moments of a body)" + plus, "inertia.Ix", "inertia.Iy", "inertia.Iz", *ballast)
    need(Ixz ** 2 < Ix * Iz, "inertia.Ixz^2 below inertia.Ix Iz (a positive definite inertia tensor)",
         "inertia.Ixz", "inertia.Ix", "inertia.Iz", *ballast)
    need(abs(Ixz) <= math.sqrt(max(Iy + Iz - Ix, 0.0) * max(Ix + Iy - Iz, 0.0)) / 2
         + INERTIA_ROUNDING * math.sqrt(Ix * Iz),
         "inertia.Ixz^2 at most (Iy + Iz - Ix)(Ix + Iy - Iz) / 4 (int xz dm bounded by int x^2 dm and int z^2 dm, "
         "Cauchy-Schwarz)", "inertia.Ixz", "inertia.Ix", "inertia.Iy", "inertia.Iz", *ballast)
    if case.options.get("post_stall") == "aerodas":
        sec = {"cl_max": case["section.max_lift_coefficient"], "stall_deg": case["section.stall_angle"] / DEG,
               "cd_stall": case["section.drag_at_stall"], "cd0": case["section.zero_lift_drag"],
               "slope_deg": case["section.lift_slope"] * DEG}
        section = ("section.max_lift_coefficient", "section.stall_angle", "section.lift_slope")
        for surf, AR, tc in (("wing", case["wing.span"] / case["wing.mean_chord"], case["wing.thickness_ratio"]),
                             ("htail", case["htail.span"] / case["htail.mean_chord"], case["htail.thickness_ratio"])):
            k = {n: float(v) for n, v in comp.aerodas_constants({**sec, "AR": AR, "tc": tc}).items()}
            need(k["RCL1"] > 0, f"{surf}.span at an aspect ratio at which AERODAS' finite-wing lift peaks (eq. 6c: "
                 f"S1 A_CL1 > C_L1max; here {k['S1'] * k['ACL1']:.3g} <= {k['CL1max']:.3g})",
                 f"{surf}.span", f"{surf}.mean_chord", *section)
            if surf == "htail":
                need(case["wake.full_model_angle"] / DEG > k["ACL1"], "wake.full_model_angle above the tail's "
                     f"finite-wing stall A_CL1 = {k['ACL1']:.3g} deg (AERODAS eq. 5a)",
                     "wake.full_model_angle", "htail.span", "htail.mean_chord", *section)


def build(case) -> EquilibriumSystem:
    check(case)
    t = template(*_structure(case))
    guess = estimate(case)
    guess.update({k: v.value for k, v in case.initial_guess.items()})
    x0 = np.array([guess[u.name] for u in UNKNOWNS], float)
    return t.replace(p0=parameter_vector(case), x0=x0, case=case, hints=HINTS)


# Every spin mode of the rectangle (samara roots): alpha and w prescribed on a grid, sideslip and
# speed solved from the roll and vertical-force balances, pitch and yaw released; spin stability
# as the engine reads it: the yaw balance released against w held.
HINTS = SolveHints(spin=SpinBalance("reduced_spin_rate", "yaw"),
                   scan2d=Scan2D(("alpha", "reduced_spin_rate"), ("pitch", "yaw"), search_grid()),
                   chain=("newton", "scan", "ipopt"))


def coefficients(case):
    """``(function, p, component names)``: the case's rotary-balance coefficient Function
    ``(alpha, w, beta, p) -> (totals[6], components[7 x 6])`` and its parameters."""
    return coefficients_function(*_structure(case)), parameter_vector(case), COMPONENTS


BANDS = {"steep": (25.0, 60.0), "flat": (65.0, 90.0)}     # deg, the spin_start option's bands


def notes(case, outputs):
    """A start aimed at one band of spin modes that converged outside it says so (the option chooses the
    start, not the root)."""
    start = case.options.get("spin_start", "estimate")
    a = outputs.get("alpha_deg")
    if start not in BANDS or a is None:
        return []
    lo, hi = BANDS[start]
    if lo <= a <= hi:
        return []
    return [f"spin_start: {start} aims at the {start} band ({lo:g}-{hi:g} deg) but the root reached is at alpha "
            f"= {a:.4g} deg, outside it: no {start} spin mode was reached from this start (samara roots lists "
            "the modes)"]


MODEL = ModelSpec(
    name="spinning_airplane",
    title="Steadily spinning airplane: strip-theory coefficients and steady spin modes",
    parameters=PARAMETERS, options=OPTIONS, unknowns=UNKNOWNS, outputs=OUTPUTS, build=build,
    citation="[spin-airplane] eqs. 1-56, 'Input Data', 'Results and Discussion'",
    rotary_coefficients=coefficients, check=check, notes=notes, start_options=START_OPTIONS,
    shown_outputs=("alpha_deg", "reduced_spin_rate", "sideslip_deg", "descent_speed_m_s", "spin_rate_deg_s",
                   "spin_radius_m"),
)
