"""The steady "controls" model of [samara-dyn] ("Stability analysis", "Steady state
autorotation" and the appendix "Stability model details"), as a dynamic system.

States: sink rate v0, spin rate phi_dot, coning angle theta, coning rate
theta_dot; the right-hand side is the rigid blade's equations of motion
(:mod:`.blade`) with the roll angle psi held. Its equilibria are the
slides' three steady equations (M_y3, M_z3 and the weight) plus theta_dot = 0.

The slides have four unknowns (v0, phi_dot, theta, psi) and three
equations. Here psi is a case parameter (``roll_angle``), so the system is
square; the one-parameter family of steady autorotations is traced by
continuation in psi (and in the profile drag C_D0): ``samara continue
cases/samara_controls/A41.yaml --param roll_angle --to "0.2 rad"``. The
slides' "negligible roll" is psi = 0.

Options: ``planform`` (the chord distribution w(r), which the slides do not
give: ``samara_flex`` = the [samara-flex] A. palmatum planform scaled to the
span and area, ``rectangular`` = the constant chord of the same span and
area, ``samara_flex_law`` = that law in metres with its root chord);
``inertia`` (``rod``: the slides' I_y3y3 = I_z3z3, I_x3x3 = 0; ``lamina``:
three principal moments, as Table 2 gives them).
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from samara_nlp.core import (DynamicSystem, EquilibriumSystem, ModelSpec, OptionSpec, ParamSpec, Scan, SolveHints,
                             SpinBalance, UnknownSpec)
from samara_nlp.core.case import require

from .blade import OUTPUTS, Blade

_law = lambda o: o.get("planform") == "samara_flex_law"          # noqa: E731
_lamina = lambda o: o.get("inertia") == "lamina"                  # noqa: E731

PARAMETERS = [
    ParamSpec("mass", "kg", "samara mass m", min=0),
    ParamSpec("span", "m", "blade tip radius from the spin axis R", min=0),
    ParamSpec("area", "m^2", "blade planform area", min=0, needed=lambda o: not _law(o)),
    ParamSpec("root_chord", "m", "root chord of the [samara-flex] App. B chord law", min=0, needed=_law),
    ParamSpec("root_cutout", "", "blade root radius r0 as a fraction of R", min=0, min_inclusive=True, max=1,
              max_inclusive=False),
    ParamSpec("pitch_inertia", "kg m^2", "moment of inertia about the chordwise axis y3 (I_y3y3, Table 2 I11)", min=0),
    ParamSpec("roll_inertia", "kg m^2", "moment of inertia about the span axis x3 (Table 2 I22)", min=0,
              min_inclusive=True, needed=_lamina),
    ParamSpec("normal_inertia", "kg m^2", "moment of inertia about the blade normal z3 (Table 2 I33)", min=0,
              needed=_lamina),
    ParamSpec("roll_angle", "rad", "roll angle psi of the blade about its span (leading edge down > 0)",
              min=-np.pi / 2, max=np.pi / 2, min_inclusive=False, max_inclusive=False),
    ParamSpec("profile_drag", "", "profile drag coefficient C_D0 of the polar C_D = C_L sin(alpha) + C_D0", min=0,
              min_inclusive=True),
    ParamSpec("air_density", "kg/m^3", "air density rho", min=0),
    ParamSpec("gravity", "m/s^2", "gravitational acceleration g", min=0),
    # at most 1000 (25x the default 40; 100, 400 and 2000 give the same sink to 6 digits; 1e6 hung)
    ParamSpec("panels", "", "quadrature panels along the span (two Gauss points each)", min=1, min_inclusive=True,
              max=1000, integer=True,
              structural=True, required=False),
]

OPTIONS = [
    OptionSpec("planform", ("samara_flex", "rectangular", "samara_flex_law"), "samara_flex",
               "chord distribution w(r): the [samara-flex] samara shape scaled to span and area, a constant "
               "chord of the same span and area, or the App. B law in metres"),
    OptionSpec("inertia", ("rod", "lamina"), "rod",
               "rod: the slides' I_y3y3 = I_z3z3, I_x3x3 = 0; lamina: three principal moments"),
]

UNKNOWNS = [
    UnknownSpec("sink_rate", "m/s", "vertical descent rate v0 (positive down)"),
    UnknownSpec("spin_rate", "rad/s", "yaw (spin) rate phi_dot"),
    UnknownSpec("cone_angle", "rad", "coning angle theta (tip up > 0)"),
    UnknownSpec("cone_rate", "rad/s", "coning rate theta_dot"),
]
UNITS = {"sink_rate": "m/s", "spin_rate": "rad/s", "cone_angle": "rad", "cone_rate": "rad/s"}
DEFAULT_PANELS = 40


def parameter_names(options):
    return [p.name for p in PARAMETERS if not p.structural and p.is_needed(options)]


@lru_cache(maxsize=None)
def template(planform: str, inertia: str, n_panels: int) -> DynamicSystem:
    """The graph for one structure, built once; cases only bring numbers."""
    opts = {"planform": planform, "inertia": inertia}
    names = parameter_names(opts)
    p = ca.SX.sym("p", len(names))
    P = {n: p[i] for i, n in enumerate(names)}
    b = Blade(P, planform, inertia, n_panels)
    x = ca.SX.sym("x", 4)
    v0, spin, theta, theta_dot = x[0], x[1], x[2], x[3]
    L = b.loads(v0, spin, theta, theta_dot)
    v0_acc, spin_acc, th_acc = b.accelerations(spin, theta, theta_dot, L)
    f = ca.vertcat(v0_acc, spin_acc, theta_dot, th_acc)
    y = b.outputs(v0, spin, theta, theta_dot, L)
    # scales: a velocity from the weight on the blade area, a spin rate from it at the tip
    vs = ca.sqrt(2 * b.m * b.g / (b.rho * b.area))
    ws = vs / b.R
    prof = ca.horzcat(b.r, b.chord, L["alpha"] * 180 / np.pi, L["U"], L["dFy"], L["dFz"], L["dT"])
    return DynamicSystem(
        f"samara_controls[{planform},{inertia},{n_panels}]", x, p, f,
        xd_names=["sink_rate", "spin_rate", "cone_angle", "cone_rate"], p_names=names, p0=np.zeros(len(names)),
        units=UNITS, y=ca.vertcat(*y.values()), y_names=list(y),
        xd_scale=ca.vertcat(vs, ws, 0.3, ws), f_scale=ca.vertcat(b.g, ws * ws, ws, ws * ws),
        x_lb=[0.0, 0.0, -np.pi / 2, -np.inf], x_ub=[np.inf, np.inf, np.pi / 2, np.inf],
        profiles=prof, profile_columns=["r_m", "chord_m", "alpha_deg", "speed_m_s", "dFy_n_m", "dFz_n_m", "dT_n_m"],
        info={"planform": planform, "inertia": inertia, "panels": n_panels})


def estimate(case, names):
    """A start when the case gives none: the speed at which the blade area carries the
    weight at a force coefficient of one, a tip-speed ratio of 0.2, 0.3 rad of coning.
    Only a start: the solve decides (its scan in the spin rate brackets the roots)."""
    P = {n: case[n] for n in names}
    area = P.get("area", P["span"] * P.get("root_chord", 0.0))
    v = np.sqrt(2 * P["mass"] * P["gravity"] / (P["air_density"] * area))
    return {"sink_rate": v, "spin_rate": v / (0.2 * P["span"]), "cone_angle": 0.3, "cone_rate": 0.0}


# a plane lamina has I33 = I11 + I22 exactly; Table 2 gives each moment to three digits, so the sum of the
# rounded I11 and I22 may fall short of the rounded I33 by half a unit in the third digit of each
LAMINA_ROUNDING = 1e-2   # three digits each: up to 0.95 % off the equality (an audit's brute force)


def check_inertia(case, parameters, offset=0.0):
    """The blade's inertias against rigid-body mechanics (``parameters``: the model's specs, for which
    are used). The pitch inertia is about the chordwise axis y3 through the pivot (the mass centre at
    ``offset`` R from the root, 0 <= offset < 1): with every point of the blade within R of it (the span from
    root to tip, a thin blade), int r^2 dm <= m R^2."""
    used = {p.name for p in parameters if p.is_needed(case.options)}
    if "pitch_inertia" in used and offset >= 0:       # behind the root, the blade alone is not the whole body
        bound = case["mass"] * case["span"] ** 2
        require(case, case["pitch_inertia"] <= bound * (1 + 1e-12),
                f"pitch_inertia at most mass span^2 = {bound:.4g} kg m^2 (no point of the blade farther than the "
                "span from its pivot: int r^2 dm <= m R^2)", "pitch_inertia", "mass", "span")
    if case.options.get("inertia") == "lamina" and {"roll_inertia", "normal_inertia"} <= used:
        # any body: each of three moments about perpendicular axes at most the sum of the other two
        # (int (x^2 + y^2) dm <= int (y^2 + z^2) dm + int (x^2 + z^2) dm); equal for I33 of a plane lamina
        I = {"pitch_inertia": case["pitch_inertia"], "roll_inertia": case["roll_inertia"],
             "normal_inertia": case["normal_inertia"]}
        names = {"pitch_inertia": "I11", "roll_inertia": "I22", "normal_inertia": "I33"}
        for k in ("normal_inertia", "pitch_inertia", "roll_inertia"):
            others = [o for o in I if o != k]
            require(case, I[k] <= (I[others[0]] + I[others[1]]) * (1 + LAMINA_ROUNDING),
                    f"{k} at most {others[0]} + {others[1]} ({names[k]} <= {names[others[0]]} + "
                    f"{names[others[1]]}, to {100 * LAMINA_ROUNDING:g} % for rounding: the perpendicular-axis "
                    "relation of a lamina, the triangle inequality of any body)", k, *others)


def check(case):
    """Values each inside its bounds but impossible together (build calls it; so do show, continue, sweep)."""
    check_inertia(case, PARAMETERS)


def dynamics(case) -> DynamicSystem:
    check(case)
    opts = case.options
    n = int(case.get("panels", DEFAULT_PANELS))
    t = template(opts["planform"], opts["inertia"], n)
    p0 = np.array([case[k] for k in t.p_names])
    guess = estimate(case, t.p_names)
    guess.update({k: v.value for k, v in case.initial_guess.items()})
    x0 = np.array([guess[k] for k in t.xd_names], float)
    return t.replace(p0=p0, initial=x0, guess=x0, case=case, hints=HINTS)


def build(case) -> EquilibriumSystem:
    return dynamics(case).equilibrium()


# The robust fallback: prescribe the spin rate over 0.05..20 x its estimate, bracket its torque balance.
HINTS = SolveHints(spin=SpinBalance("spin_rate", "d/dt spin_rate"),
                   scan=Scan(hold="spin_rate", release="d/dt spin_rate", grid=tuple(np.geomspace(0.05, 20.0, 49)),
                             complete=False),
                   chain=("newton", "scan", "homotopy"))

MODEL = ModelSpec(
    name="samara_controls",
    title="Rigid samara blade, steady autorotation of the [samara-dyn] controls model",
    parameters=PARAMETERS, options=OPTIONS, unknowns=UNKNOWNS, outputs=OUTPUTS, build=build,
    citation="[samara-dyn] 'Stability analysis', 'Steady state autorotation', appendix 'Stability model details'",
    profile_x="r_m", check=check,
)
