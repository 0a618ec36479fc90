"""Blade-element-momentum equilibrium of a single-winged samara, [samara-flex].

Formulations (option ``formulation``):

``printed``
    The Appendix B MATLAB code exactly as printed, quirks included: section
    loads ``0.5 rho V c r C_L eta`` (speed V, not V^2, and radius r, not the
    element width dr), flapping rate ``beta/50`` in the up-flow, pi written
    as 3.14 (also in the degree conversion of the pitch angle), e = 2.71828,
    ``C_d = C_l tan(alpha)``, the thrust ``T = sum dT cos(beta)`` used again
    in the in-plane balance as ``T sin(beta)``.
``consistent``
    The report's equations 9-24 written dimensionally: ``0.5 rho U^2 c dr``
    with trapezoidal element widths, exact pi and e, no flapping rate in
    steady spin, in-plane thrust ``sum dT sin(beta)`` (eq. 22), and the tip
    loss of eq. 14 taken with |phi| (Prandtl's |sin phi|) so it stays real
    when the inflow reverses.

Torque: both use ``dQ = (dL sin(phi) - dD cos(phi)) r`` as the code does;
eq. 10 prints ``+ dD cos(phi)`` and no moment arm, which cannot balance.

Flexibility (option ``flexibility``), [samara-flex] section 3.4:

``rigid``     the four equilibria above.
``two_pass``  the report's procedure as one block-triangular system: the
              rigid solve (unknowns ``rigid.*`` and ``cone_angle``), the
              cantilever deflection under its loads, then the first three
              equilibria re-solved with the deflected coning distribution
              ``beta_i = beta + atan(delta_i / r_i)`` (eqs. 40-41).
``coupled``   beyond the report: the 80 deflections are unknowns and their
              beam equations are residuals, so the loads that bend the wing
              are those of the deflected wing; one solve, all four
              equilibria at the local coning angles.

Beam (both flexible variants): printed uses the report's superposition of
single-load cantilever formulas with the local stiffness (eqs. 37-39 as
coded), loads ``dT - m_i g`` and its second moment of area (rectangles plus
the code's "triangle" terms about the flat base); consistent uses an
Euler-Bernoulli cantilever integrated exactly from the root clamp, loads
``dT - m_i g cos(beta_i)`` (eq. 36) and the centroidal second moment of the
thickness strips (eq. 34 takes it about the flat base, which overstates the
stiffness). The centrifugal stiffening of the blade is neglected, as in the
report.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from samara_nlp.aero import lift_slope_3d, momentum_thrust_windmill, normal_force_coefficients, prandtl_tip_loss
from samara_nlp.mechanics import cantilever_deflection, report_superposition_deflection
from samara_nlp.core import EquilibriumSystem, ModelSpec, OptionSpec, ParamSpec, Scan, SolveHints, SpinBalance, \
    StartStep, UnknownSpec

from .. import DATA

N_STATIONS = 80       # [samara-flex] App. B: r = linspace(0.00001, span, 80)
N_CHORDWISE = 30      # [samara-flex] App. B: 30 chordwise sampling points
R_FIRST = 1e-5        # first station [m], App. B
THICKNESS_MAP = DATA / "acer_palmatum_thickness_map.csv"

_flexible = lambda o: o.get("flexibility", "rigid") != "rigid"  # noqa: E731

PARAMETERS = [
    ParamSpec("mass", "kg", "samara mass M", min=0),
    ParamSpec("span", "m", "wing span R (radius of the outermost blade element)", min=R_FIRST),
    ParamSpec("root_chord", "m", "chord at the wing root c_r", min=0),
    ParamSpec("pitch_angle", "rad", "datum blade pitch angle theta_0 relative to the plane of rotation",
              min=-np.pi / 2, max=np.pi / 2, min_inclusive=False, max_inclusive=False),
    ParamSpec("lift_slope_2d", "1/rad", "2-D lift-curve slope C_l_alpha_2d", min=0),
    ParamSpec("edge_correction", "", "Jones edge correction E of eq. 25", min=0),
    ParamSpec("induced_power_factor", "", "induced power factor k of eq. 25", min=0),
    ParamSpec("air_density", "kg/m^3", "air density rho", min=0),
    ParamSpec("gravity", "m/s^2", "gravitational acceleration g", min=0),
    ParamSpec("seed_arm_fraction", "", "radius of the seed-side centrifugal load as a fraction of R (eq. 21)",
              min=0, min_inclusive=True, max=1),
    ParamSpec("youngs_modulus", "Pa", "Young's modulus of the wing material E", min=0, needed=_flexible),
]

OPTIONS = [
    OptionSpec("formulation", ("printed", "consistent"), "consistent",
               "printed: the Appendix B code as printed; consistent: eqs. 9-24 written dimensionally"),
    OptionSpec("flexibility", ("rigid", "two_pass", "coupled"), "rigid",
               "rigid wing, the report's two-pass deflection, or deflection coupled into the residual"),
]

UNKNOWNS = [
    UnknownSpec("descent_velocity", "m/s", "vertical descent velocity V_d"),
    UnknownSpec("spin_rate", "rad/s", "angular velocity omega"),
    UnknownSpec("induced_velocity", "m/s", "induced (downwash) velocity v_i"),
    UnknownSpec("cone_angle", "rad", "coning angle beta relative to the datum plane"),
]

OUTPUTS = [
    "sink_rate_m_s", "spin_rate_rad_s", "spin_rate_hz", "induced_velocity_m_s", "cone_angle_rad",
    "cone_angle_deg", "thrust_n", "torque_n_m", "tip_speed_m_s", "lift_slope_3d_per_rad", "aspect_ratio",
    "tip_deflection_m", "tip_cone_angle_deg", "rigid_sink_rate_m_s", "rigid_spin_rate_rad_s",
    "rigid_induced_velocity_m_s",
]

# the naming rule of every written table: units in the names (element thrust dT [N], element torque dQ [N m];
# in the printed formulation both are in the code's units, as thrust_n and torque_n_m are)
PROFILE_COLUMNS = ["r_m", "chord_m", "mass_fraction", "local_cone_angle_deg", "upflow_m_s", "inplane_m_s",
                   "inflow_angle_deg", "alpha_deg", "tip_loss", "cl", "cd", "thrust_element_n", "torque_element_n_m",
                   "deflection_m"]


# ----------------------------------------------------------------------------
def _header_lines(path):
    with open(path, encoding="utf-8") as fh:
        return sum(1 for line in fh if line.startswith("#"))


def thickness_map() -> np.ndarray:
    """30 x 80 map in units of 0.1 x mean chord ([samara-flex] App. B ``thick``)."""
    # read through an open file: given a path, numpy's DataSource calls os.path.abspath, which fails in a
    # working folder that has been deleted (a traceback on every solve of this model)
    with open(THICKNESS_MAP, encoding="utf-8") as fh:
        m = np.genfromtxt(fh, delimiter=",", comments="#", skip_header=_header_lines(THICKNESS_MAP) + 1,
                          dtype=float)[:, 1:]       # first column: the row label
    assert m.shape == (N_CHORDWISE, N_STATIONS)
    return m


def chord_distribution(r, root_chord):
    """[samara-flex] App. B chord law (Fig. 7), stations 1..80 (1-based in the report):
    c_r + 0.24 r up to station 41, constant to 52, then two linear tapers
    using r at stations 2..21 and 2..9 as the code writes them."""
    c = [None] * N_STATIONS
    for i in range(41):
        c[i] = root_chord + 0.24 * r[i]
    for i in range(41, 52):
        c[i] = c[40]
    for i in range(52, 72):                   # chord(i) = chord(41) - 0.6 r(i-51), i = 53..72
        c[i] = c[40] - 0.6 * r[i - 51]
    for i in range(72, 80):                   # chord(i) = chord(72) - 1.1 r(i-71), i = 73..80
        c[i] = c[71] - 1.1 * r[i - 71]
    return ca.vertcat(*c)


def _section_moments(thick):
    """Per-station constants K such that I = b (0.1 c_avg)^3 K, b = c_max / 29."""
    t = thick
    dt = t[1:] - t[:-1]
    # App. B: rectangle about its base + the code's "triangle" term, j = 1..29
    printed = (t[:-1] ** 3 / 3 + dt ** 3 / 6 + 0.5 * dt * t[:-1] ** 2).sum(axis=0)
    # consistent: strips of height t_j on a flat base, about their common centroid
    area = t.sum(axis=0)
    first = (t ** 2 / 2).sum(axis=0)
    centroidal = (t ** 3 / 3).sum(axis=0) - first ** 2 / area
    return printed, centroidal


# ----------------------------------------------------------------------------
class _Formulation:
    def __init__(self, name, p):
        self.name = name
        self.printed = name == "printed"
        self.pi = 3.14 if self.printed else ca.pi
        self.exp = (lambda v: ca.power(2.71828, v)) if self.printed else ca.exp
        P = p
        self.M, self.R, self.cr = P["mass"], P["span"], P["root_chord"]
        self.theta = P["pitch_angle"] * (3.14 / np.pi) if self.printed else P["pitch_angle"]
        self.rho, self.g = P["air_density"], P["gravity"]
        s = np.linspace(0.0, 1.0, N_STATIONS)
        self.r = R_FIRST + (self.R - R_FIRST) * ca.DM(s)
        self.dr = (self.R - R_FIRST) / (N_STATIONS - 1)
        w = np.ones(N_STATIONS)
        w[0] = w[-1] = 0.5
        self.width = self.dr * ca.DM(w)          # trapezoidal element widths (consistent)
        self.chord = chord_distribution(self.r, self.cr)
        self.c_avg = ca.sum1(self.chord) / N_STATIONS
        self.aspect_ratio = self.R ** 2 / (self.R * self.c_avg)
        self.lift_slope = lift_slope_3d(P["lift_slope_2d"], P["edge_correction"], P["induced_power_factor"],
                                        self.aspect_ratio, pi=self.pi)
        thick = thickness_map()
        col = thick.sum(axis=0)
        self.mass_fraction = ca.DM(col / col.sum())               # eq. 19
        self.mass_r = (self.M / 2) * self.mass_fraction           # eq. 20: half the mass on the wing side
        self.seed_arm = P["seed_arm_fraction"] * self.R           # eq. 21
        self.disc_area = self.pi * self.R ** 2
        k_printed, k_centroid = _section_moments(thick)
        b = self.chord[40] / (N_CHORDWISE - 1)                     # App. B chord_distance
        h3 = (0.1 * self.c_avg) ** 3
        self.second_moment = b * h3 * ca.DM(k_printed if self.printed else k_centroid)
        self.E = P.get("youngs_modulus")

    # per-station aerodynamics ------------------------------------------------
    def stations(self, Vd, om, vi, beta, flapping=True):
        """Section quantities at coning angles ``beta`` (scalar or per station)."""
        r, R = self.r, self.R
        beta_rate = beta / 50 if (self.printed and flapping) else 0 * beta   # App. B "beta/50"
        U_T = om * r
        U_P = (Vd - vi) * ca.cos(beta) - beta_rate * r
        if self.printed:
            U = ca.sqrt(U_P ** 2 + U_T ** 2)
            phi = ca.atan(U_P / U_T)
        else:
            phi = ca.atan2(U_P, U_T)
        alpha = self.theta + phi
        xi = r / R
        # tip loss: eq. 14 everywhere but the tip, where it is exactly zero
        inner = prandtl_tip_loss(xi[:-1], phi[:-1] if self.printed else ca.fabs(phi[:-1]),
                                 pi=self.pi, exp=self.exp)
        eta = ca.vertcat(inner, 0)
        cl, cd = normal_force_coefficients(alpha, self.lift_slope)
        if self.printed:
            q = 0.5 * self.rho * U * self.chord * r             # as printed: V, not V^2; r, not dr
        else:
            q = 0.5 * self.rho * (U_P ** 2 + U_T ** 2) * self.chord * self.width
        L = q * cl * eta
        D = q * cd
        dT = L * ca.cos(phi) + D * ca.sin(phi)                 # eq. 9
        dQ = (L * ca.sin(phi) - D * ca.cos(phi)) * r           # App. B (eq. 10 with the code's sign and arm)
        return dict(U_T=U_T, U_P=U_P, phi=phi, alpha=alpha, eta=eta, cl=cl, cd=cd, dT=dT, dQ=dQ)

    def equilibria(self, Vd, om, vi, beta_root, beta_local):
        s = self.stations(Vd, om, vi, beta_local)
        T = ca.sum1(s["dT"] * ca.cos(beta_local))              # eq. 7
        Q = ca.sum1(s["dQ"])                                   # eq. 8
        Tm = momentum_thrust_windmill(self.rho, self.disc_area, Vd, vi)
        Fc = ca.sum1(self.mass_r * om ** 2 * self.r)           # eq. 20
        Fcs = self.seed_arm * (self.M / 2) * om ** 2           # eq. 21
        if self.printed:
            FcT = ca.sum1(s["dT"] * ca.cos(beta_local) * ca.sin(beta_local))  # App. B: T sin(beta), T = sum dT cos(beta)
        else:
            FcT = ca.sum1(s["dT"] * ca.sin(beta_local))        # eq. 22
        res = ca.vertcat(T - Tm, T - self.M * self.g, Q, Fc - FcT - Fcs)
        return res, T, Q, s

    def deflection(self, s, beta_local):
        """Wing deflection [m] under the section thrust minus weight (eqs. 32-41)."""
        if self.printed:
            F = s["dT"] - self.mass_r * self.g
            return report_superposition_deflection(self.r, self.E * self.second_moment, F)
        F = s["dT"] - self.mass_r * self.g * ca.cos(beta_local)
        return cantilever_deflection(self.r, self.E * self.second_moment, F)


# ----------------------------------------------------------------------------
@lru_cache(maxsize=None)
def template(formulation: str, flexibility: str) -> EquilibriumSystem:
    """The graph for one structure, built once; cases only bring numbers."""
    names = [p.name for p in PARAMETERS if flexibility != "rigid" or p.name != "youngs_modulus"]
    p = ca.SX.sym("p", len(names))
    P = {n: p[i] for i, n in enumerate(names)}
    f = _Formulation(formulation, P)
    vh = ca.sqrt(f.M * f.g / (2 * f.rho * f.disc_area))      # hover induced velocity: a velocity scale
    W = f.M * f.g
    base_x = ["descent_velocity", "spin_rate", "induced_velocity", "cone_angle"]
    base_r = ["momentum_thrust", "weight_support", "torque", "inplane_force"]
    x_scale_4 = [vh, vh / f.R, vh, 0.3]
    r_scale_4 = [W, W, W * f.R, W]
    lb4 = [0.0, 0.0, -np.inf, -1.5]
    ub4 = [np.inf, np.inf, np.inf, 1.5]
    zeros = ca.DM.zeros(N_STATIONS)

    if flexibility == "rigid":
        x = ca.SX.sym("x", 4)
        Vd, om, vi, beta = x[0], x[1], x[2], x[3]
        res, T, Q, s = f.equilibria(Vd, om, vi, beta, beta * ca.DM.ones(N_STATIONS))
        delta, beta_loc, extra = zeros, beta * ca.DM.ones(N_STATIONS), {}
        x_names, r_names = base_x, base_r
        x_scale, r_scale, lb, ub = x_scale_4, r_scale_4, lb4, ub4
    elif flexibility == "two_pass":
        x = ca.SX.sym("x", 7)
        V1, w1, v1, beta = x[0], x[1], x[2], x[3]
        Vd, om, vi = x[4], x[5], x[6]
        ones = ca.DM.ones(N_STATIONS)
        res1, _, _, s1 = f.equilibria(V1, w1, v1, beta, beta * ones)
        # loads that bend the wing: App. B recomputes them after the solve without the flapping term
        s_load = f.stations(V1, w1, v1, beta * ones, flapping=False)
        delta = f.deflection(s_load, beta * ones)
        beta_loc = beta + ca.atan(delta / f.r)                  # eqs. 40-41
        res2, T, Q, s = f.equilibria(Vd, om, vi, beta, beta_loc)
        res = ca.vertcat(res1, res2[:3])
        extra = {"rigid_sink_rate_m_s": V1, "rigid_spin_rate_rad_s": w1, "rigid_induced_velocity_m_s": v1}
        x_names = ["rigid.descent_velocity", "rigid.spin_rate", "rigid.induced_velocity", "cone_angle",
                   "descent_velocity", "spin_rate", "induced_velocity"]
        r_names = ["rigid.momentum_thrust", "rigid.weight_support", "rigid.torque", "inplane_force",
                   "momentum_thrust", "weight_support", "torque"]
        x_scale = x_scale_4 + x_scale_4[:3]
        r_scale = r_scale_4 + r_scale_4[:3]
        lb, ub = lb4 + lb4[:3], ub4 + ub4[:3]
    else:  # coupled
        x = ca.SX.sym("x", 4 + N_STATIONS)
        Vd, om, vi, beta = x[0], x[1], x[2], x[3]
        delta = x[4:]
        beta_loc = beta + ca.atan(delta / f.r)
        res4, T, Q, s = f.equilibria(Vd, om, vi, beta, beta_loc)
        res = ca.vertcat(res4, delta - f.deflection(s, beta_loc))
        extra = {}
        x_names = base_x + [f"deflection[{i + 1}]" for i in range(N_STATIONS)]
        r_names = base_r + [f"beam[{i + 1}]" for i in range(N_STATIONS)]
        dscale = 1e-3 * f.R
        x_scale = x_scale_4 + [dscale] * N_STATIONS
        r_scale = r_scale_4 + [dscale] * N_STATIONS
        lb, ub = lb4 + [-np.inf] * N_STATIONS, ub4 + [np.inf] * N_STATIONS

    outputs = {
        "sink_rate_m_s": Vd, "spin_rate_rad_s": om, "spin_rate_hz": om / (2 * np.pi),
        "induced_velocity_m_s": vi, "cone_angle_rad": beta, "cone_angle_deg": beta * 180 / np.pi,
        "thrust_n": T, "torque_n_m": Q, "tip_speed_m_s": om * f.R, "lift_slope_3d_per_rad": f.lift_slope,
        "aspect_ratio": f.aspect_ratio,
    }
    if flexibility != "rigid":
        outputs["tip_deflection_m"] = delta[-1]
        outputs["tip_cone_angle_deg"] = beta_loc[-1] * 180 / np.pi
    outputs.update(extra)
    deg = 180 / np.pi
    prof = ca.horzcat(f.r, f.chord, f.mass_fraction, beta_loc * deg, s["U_P"], s["U_T"], s["phi"] * deg,
                      s["alpha"] * deg, s["eta"], s["cl"], s["cd"], s["dT"], s["dQ"], delta)
    return EquilibriumSystem(
        f"samara_seed[{formulation},{flexibility}]", x, p, res,
        x_names=x_names, p_names=names, r_names=r_names,
        y=ca.vertcat(*outputs.values()), y_names=list(outputs),
        x_scale=ca.vertcat(*x_scale), r_scale=ca.vertcat(*r_scale), x_lb=lb, x_ub=ub,
        x0=np.zeros(len(x_names)), p0=np.zeros(len(names)),
        profiles=prof, profile_columns=PROFILE_COLUMNS,
        info={"formulation": formulation, "flexibility": flexibility})


def estimate(case) -> dict:
    """A start when the case gives none: momentum theory for a rotor of the
    samara's disc in the windmill-brake state (V_d = 2 v_h, v_i = v_h / 2,
    with v_h the hover induced velocity), a tip speed equal to V_d, 0.2 rad
    of coning. Only a start: the solve decides."""
    M, g, rho, R = case["mass"], case["gravity"], case["air_density"], case["span"]
    vh = np.sqrt(M * g / (2 * rho * np.pi * R ** 2))
    return {"descent_velocity": 2 * vh, "spin_rate": 2 * vh / R, "induced_velocity": 0.5 * vh, "cone_angle": 0.2}


def build(case) -> EquilibriumSystem:
    form, flex = case.options["formulation"], case.options["flexibility"]
    t = template(form, flex)
    p0 = np.array([case[n] for n in t.p_names])
    guess = estimate(case)
    guess.update({k: v.value for k, v in case.initial_guess.items()})
    base = [guess[n] for n in ("descent_velocity", "spin_rate", "induced_velocity", "cone_angle")]
    if flex == "rigid":
        x0 = base
    elif flex == "two_pass":
        x0 = base + base[:3]
    else:
        x0 = base + [0.0] * N_STATIONS
    return t.replace(p0=p0, x0=np.array(x0, float), case=case, hints=_hints(flex))


# The robust fallback: prescribe the spin rate over 0.05..10 x its estimate, bracket the torque balance.
SPIN_SCAN = Scan(hold="spin_rate", release="torque", grid=tuple(np.geomspace(0.05, 10.0, 41)), complete=True)


def _hints(flex):
    start = ()
    if flex != "rigid":
        # the report's procedure starts the flexible pass from the rigid solution ([samara-flex] section 3.4)
        start = (StartStep("variant", options={"flexibility": "rigid"}, transfer=_from_rigid,
                           label="the rigid wing first"),)
    return SolveHints(spin=SpinBalance("spin_rate", "torque"), scan=SPIN_SCAN, start=start,
                      chain=("newton", "scan", "ipopt"))


def _from_rigid(x_rigid, system):
    x1 = np.asarray(x_rigid, float)
    if system.info["flexibility"] == "two_pass":
        return np.concatenate([x1, x1[:3]])
    return np.concatenate([x1, np.zeros(N_STATIONS)])


MODEL = ModelSpec(
    name="samara_seed",
    title="Samara seed blade-element momentum model (rigid and flexible)",
    parameters=PARAMETERS, options=OPTIONS, unknowns=UNKNOWNS, outputs=OUTPUTS, build=build,
    citation="[samara-flex] sections 2.2, 3, 4 and Appendix B",
    profile_x="r_m",
)
