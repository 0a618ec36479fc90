"""The unsteady drop of [samara-dyn] "Monocopter model using unsteady BEM theory":
the rigid blade of the controls model (:mod:`.blade`) with a dynamic inflow per annulus.

States: sink rate v0, spin rate phi_dot, coning angle theta, coning rate
theta_dot and the induced velocity v_i of each of the N annuli (the blade's
quadrature panels, so each blade element sits in one annulus). Per annulus
[r1, r2] ([samara-dyn] "Monocopter model", "Momentum theory thrust",
"Prandtl tip loss function", "Apparent mass"):

    v_i' = (dT_BET - F_P dT_MT) / dm_A
    dT_BET = the blade elements' upward force in the annulus (N_b blades, ``blades``, default 1)
    dT_MT  = 2 rho dA v_i sqrt(V^2 + 2 V v_i sin(alpha_d) + v_i^2),  V = v0, alpha_d = -90 deg
    F_P    = (2/pi) acos(exp(-f)),  f = (N_b/2) (R - r) / (R sin(phi)),  at the annulus midpoint
    dm_A   = (8/3) rho (r2^3 - r1^3) cos^3(theta),  dA = pi (r2^2 - r1^2) cos^2(theta)

with the inflow angle phi of the element's velocity triangle and the
elements seeing the descent relative to the air the annulus moves down,
v0 - v_i. The slides print F_P dT_MT / dT_MT once ("Momentum theory
thrust") and dT_MT without it elsewhere: dT_MT is used.

Issue 28's terms, each an option so that it can be switched off (the slides'
model is ``annulus_radius: span``, ``mass_centre: axis``, ``wake: momentum``):

* ``annulus_radius: coned``: r1, r2 are the radii the coned blade sweeps,
  |arm| cos(theta) (the slides write the span coordinate, 1/cos^2 the disk);
* ``mass_centre: offset``: the spin axis through the mass centre, d along the
  span from the root (derived from the [samara-flex] masses for
  ``samara_flex_mass``, else the ``mass_centre_offset`` parameter); arms are
  r - d and the inertia is about the mass centre, so the weight has no moment;
* ``wake: turbulent``: Buhl's (2005) turbulent-wake thrust above an induction
  v_i / V of 0.4, where momentum theory's thrust turns down.

Option ``coning: held`` with ``blades: N`` is a rigid seed of N identical
wings (the Rabault double-winged seed): the cone is ``held_cone_angle``, the
states are v0, phi_dot and the inflow, and I_spin phi'' = N cos(theta) M_spin.

Option ``inflow``: ``dynamic`` (the slides' ODE, integrated by CVODES) or
``quasi_steady`` (v_i algebraic, dT_BET = F_P dT_MT at every instant: a DAE,
integrated by IDAS). Both have the same equilibria: the steady BEM autorotation.

Non-smooth terms are smoothed with documented widths: |v0 - v_i| in dT_MT
with 1e-3 m/s (``inflow_smoothing``), |sin phi| in F_P with 1e-3, and the
section speed with 1e-6 m/s (:func:`samara_nlp.aero.section_loads`); a test
shows the equilibrium does not depend on them.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from samara_nlp.aero import (annulus_apparent_mass, momentum_thrust_annulus, prandtl_tip_loss_sin,
                             turbulent_wake_thrust_annulus)
from samara_nlp.core import DynamicSystem, EquilibriumSystem, ModelSpec, OptionSpec, ParamSpec, UnknownSpec

from . import model as controls
from .blade import OUTPUTS as BLADE_OUTPUTS
from .blade import Blade, samara_flex_chord

DEFAULT_ANNULI = 20
STATES = ["sink_rate", "spin_rate", "cone_angle", "cone_rate"]
N_BLADES = 1
SIN_SMOOTHING = 1e-3

_law = lambda o: o.get("planform") == "samara_flex_law"          # noqa: E731

PARAMETERS = [p for p in controls.PARAMETERS if p.name != "panels"] + [
    ParamSpec("seed_arm_fraction", "", "radius of the seed's half of the mass behind the axis, as a fraction of R "
              "([samara-flex] eq. 21)", min=0, min_inclusive=True, max=1,
              needed=lambda o: o.get("inertia") == "samara_flex_mass"),
    ParamSpec("mass_centre_offset", "", "distance of the mass centre (the spin axis) from the blade's root along the "
              "span, as a fraction of R", min=-1, max=1, max_inclusive=False,
              needed=lambda o: o.get("mass_centre", "offset") == "offset" and o.get("inertia") != "samara_flex_mass"),
    ParamSpec("inflow_smoothing", "m/s", "width of the smoothed |v0 - v_i| in the momentum thrust", min=0,
              required=False),
    # at most 200 annuli (10x the default: 20 -> 200 moves the sink at 0.3 s by 0.05 %; 400 built in 11 s, 1e6 hung)
    ParamSpec("annuli", "", "annuli of the dynamic inflow (blade quadrature panels)", min=1, min_inclusive=True,
              max=200, integer=True,
              structural=True, required=False),
    ParamSpec("blades", "", "identical blades (wings) spaced evenly around the spin axis", min=1, min_inclusive=True,
              max=64, integer=True,                   # as samara kinematics --blades (1e6 blades ran, exit 0)
              structural=True, required=False),
    ParamSpec("held_cone_angle", "rad", "coning angle the seed's rigid shape holds (coning: held)", min=-np.pi / 2,
              max=np.pi / 2, min_inclusive=False, max_inclusive=False, needed=lambda o: o.get("coning") == "held"),
    ParamSpec("spin_inertia", "kg m^2", "moment of inertia of the whole seed about the spin axis (coning: held)",
              min=0, needed=lambda o: o.get("coning") == "held"),
    ParamSpec("release.cone_angle", "rad", "coning angle at release", min=-np.pi / 2, max=np.pi / 2,
              min_inclusive=False, max_inclusive=False, needed=lambda o: o.get("coning", "free") == "free"),
    ParamSpec("release.spin_rate", "rad/s", "spin rate at release", required=False),
    ParamSpec("release.sink_rate", "m/s", "sink rate at release", required=False),
]
# the pitch inertia of the samara_flex_mass option comes from the [samara-flex] mass model instead
_free = lambda o: o.get("coning", "free") == "free"               # noqa: E731
PARAMETERS = [p if p.name != "pitch_inertia" else ParamSpec(
    "pitch_inertia", "kg m^2", p.description, min=0, needed=lambda o: o.get("inertia") != "samara_flex_mass" and _free(o))
    for p in PARAMETERS]

OPTIONS = [
    OptionSpec("planform", ("samara_flex", "rectangular", "samara_flex_law"), "samara_flex",
               controls.OPTIONS[0].description),
    OptionSpec("inertia", ("rod", "lamina", "samara_flex_mass"), "rod",
               "rod: the slides' I_y3y3 = I_z3z3, I_x3x3 = 0; lamina: three principal moments; samara_flex_mass: a "
               "rod whose I_y3y3 is that of the [samara-flex] mass model (eqs. 19-21: half the mass spread by the "
               "App. B thickness map, half at seed_arm_fraction R behind the axis)"),
    OptionSpec("inflow", ("dynamic", "quasi_steady"), "dynamic",
               "dynamic: the slides' apparent-mass ODE per annulus; quasi_steady: dT_BET = F_P dT_MT (a DAE)"),
    OptionSpec("annulus_radius", ("coned", "span"), "coned",
               "coned: the annuli the coned blade sweeps (radius r cos(theta), area and apparent mass with it); span: "
               "the annuli in the span coordinate, as the slides write dm_A (over-counts the disk by 1/cos^2(theta))"),
    OptionSpec("wake", ("turbulent", "momentum"), "turbulent",
               "turbulent: momentum theory up to an induction v_i / V of 0.4, Buhl's (2005) turbulent-wake-state thrust "
               "beyond; momentum: the slides' dT_MT alone (its thrust peaks at v_i = V / 2 and falls to 0 at v_i = V)"),
    OptionSpec("coning", ("free", "held"), "free",
               "free: each blade cones about the mass centre (the slides' hinge equation); held: a rigid seed whose "
               "shape holds the cone (held_cone_angle), turning with spin_inertia (a double-winged seed)"),
    OptionSpec("mass_centre", ("offset", "axis"), "offset",
               "offset: the spin axis through the mass centre the seed's mass model places along the span "
               "(samara_flex_mass: derived from [samara-flex] eqs. 19-21; rod, lamina: mass_centre_offset); axis: the "
               "slides' pivot at the blade root taken as the mass centre"),
]

UNKNOWNS = controls.UNKNOWNS + [UnknownSpec("inflow", "m/s", "induced velocity of every annulus (one start value)")]

OUTPUTS = BLADE_OUTPUTS + ["wake_ratio", "windmill_brake", "inflow_mean_m_s", "tip_loss_75"]
NOT_IN_P = ("release.cone_angle", "release.spin_rate", "release.sink_rate")
HELD_STATES = ["sink_rate", "spin_rate"]


def parameter_names(options):
    return [p.name for p in PARAMETERS if not p.structural and p.name not in NOT_IN_P and p.is_needed(options)
            and p.name != "inflow_smoothing"] + ["inflow_smoothing"]


def samara_flex_mass_moments():
    """First and second moments (in R, R^2) of the wing's mass fractions of the [samara-flex]
    mass model (eq. 19: thickness per radial station over the summed thickness)."""
    from samara_nlp.models.samara_seed.model import thickness_map   # the report's map itself, by reference

    t = thickness_map()
    col = t.sum(axis=0)
    mp = col / col.sum()
    s = np.linspace(0.0, 1.0, mp.size)
    return float(np.sum(mp * s)), float(np.sum(mp * s ** 2))


def samara_flex_mass_centre(P):
    """Mass centre of the [samara-flex] mass model, as a fraction of R from its centre of rotation:
    half the mass on the wing (eqs. 19-20, first moment s1 R) and half at seed_arm_fraction R behind
    (eq. 21), so d = (s1 - seed_arm_fraction) / 2. The report takes its centre of rotation as the
    mass centre, which its own masses put 0.10 R outboard."""
    s1, _ = samara_flex_mass_moments()
    return 0.5 * (s1 - P["seed_arm_fraction"])


def samara_flex_pitch_inertia(P, about_mass_centre=False):
    """I_y3y3 of the [samara-flex] mass model (eqs. 19-21) about its centre of rotation, or about
    the mass centre (parallel axes: minus M d^2)."""
    _, s2 = samara_flex_mass_moments()
    M, R = P["mass"], P["span"]
    I = 0.5 * M * R ** 2 * (s2 + P["seed_arm_fraction"] ** 2)
    if about_mass_centre:
        I = I - M * (samara_flex_mass_centre(P) * R) ** 2
    return I


@lru_cache(maxsize=None)
def template(planform: str, inertia: str, inflow: str, n_annuli: int, annulus_radius: str = "coned",
             mass_centre: str = "offset", coning: str = "free", n_blades: int = N_BLADES,
             wake: str = "turbulent") -> DynamicSystem:
    opts = {"planform": planform, "inertia": inertia, "inflow": inflow, "annulus_radius": annulus_radius,
            "mass_centre": mass_centre, "coning": coning, "wake": wake}
    names = parameter_names(opts)
    p = ca.SX.sym("p", len(names))
    P = {n: p[i] for i, n in enumerate(names)}
    held = coning == "held"
    if held:      # the per-blade rod inertia with the seed's spin inertia (only the form_factor output reads it)
        P["pitch_inertia"] = P["spin_inertia"] / (n_blades * ca.cos(P["held_cone_angle"]) ** 2)
    offset = mass_centre == "offset"
    if inertia == "samara_flex_mass":
        P["pitch_inertia"] = samara_flex_pitch_inertia(P, about_mass_centre=offset)
        if offset:
            P["mass_centre_offset"] = samara_flex_mass_centre(P)
    b = Blade(P, planform, "rod" if inertia == "samara_flex_mass" else inertia, n_annuli)
    if held:
        x = ca.SX.sym("x", 2)
        v0, spin, theta, theta_dot = x[0], x[1], P["held_cone_angle"], 0
    else:
        x = ca.SX.sym("x", 4)
        v0, spin, theta, theta_dot = x[0], x[1], x[2], x[3]
    vi = ca.SX.sym("vi", n_annuli)
    # the inflow each blade element sees (a column: CasADi indexes a 1x1 by a list into a row)
    vi_at = ca.reshape(vi[[int(k) for k in b.panel]], len(b.panel), 1)
    L = b.loads(v0, spin, theta, theta_dot, vi_at)
    _, spin_acc, th_acc = b.accelerations(spin, theta, theta_dot, L)
    v0_acc = b.g - n_blades * L["thrust"] / b.m                  # every blade carries the same thrust
    if held:      # the whole seed about the axis: I_spin phi'' = N cos(theta) (M_y3 sin psi + M_z3 cos psi)
        spin_acc = n_blades * ca.cos(theta) * b.hinge_and_spin_moments(L)[1] / P["spin_inertia"]
    # annuli: the blade's panels, at their distance from the spin axis (a panel behind the mass
    # centre sweeps its own annulus, overlapping the inboard ones: the disk of radius d, 1-2 % of it,
    # is counted twice); "coned": the radius the coned blade sweeps, |arm| cos(theta)
    e = b.r0 + (b.R - b.r0) * ca.DM(b.edges) - b.d
    a1, a2 = e[:-1], e[1:]
    straddles = a1 * a2 < 0
    r1 = ca.if_else(straddles, 0, ca.fmin(ca.fabs(a1), ca.fabs(a2)))
    r2 = ca.fmax(ca.fabs(a1), ca.fabs(a2))
    arm_m = 0.5 * (a1 + a2)                                    # signed arm of the annulus midpoint
    ct = ca.cos(theta)
    cone = ct if annulus_radius == "coned" else 1.0
    rm = 0.5 * (r1 + r2)
    dA = np.pi * (r2 ** 2 - r1 ** 2) * cone ** 2
    dmA_span = annulus_apparent_mass(b.rho, r1, r2)
    dmA = dmA_span * cone ** 3
    onehot = np.zeros((n_annuli, len(b.panel)))
    onehot[b.panel.astype(int), np.arange(len(b.panel))] = 1.0
    dT_bet = n_blades * ca.mtimes(ca.DM(onehot), b.W * L["dT"])
    U_P = (v0 - vi) * ct - arm_m * theta_dot                   # up-flow at the annulus midpoint
    U_T = arm_m * spin * ct
    sin_phi = U_P / ca.sqrt(U_P ** 2 + U_T ** 2 + 1e-12)
    F_P = prandtl_tip_loss_sin(rm, b.R_tip, sin_phi, n_blades, SIN_SMOOTHING)   # (R - r) / R: the cone cancels
    if wake == "turbulent":
        FdT_mt = turbulent_wake_thrust_annulus(b.rho, dA, vi, v0, F_P, P["inflow_smoothing"])
    else:
        FdT_mt = F_P * momentum_thrust_annulus(b.rho, dA, vi, v0, -1.0, P["inflow_smoothing"])
    balance = dT_bet - FdT_mt
    # outputs
    y = b.outputs(v0, spin, theta, theta_dot, L)
    y["thrust_n"] = n_blades * L["thrust"]                    # the seed's, all blades
    vd = ca.sqrt(v0 ** 2 + 1e-12)
    wt = dT_bet / ca.sqrt(ca.sumsqr(dT_bet) + 1e-30)
    ratio = ca.fabs(vi) / vd
    y["wake_ratio"] = ca.sum1(ca.fabs(wt) * ratio) / ca.fmax(ca.sum1(ca.fabs(wt)), 1e-30)   # thrust-weighted |v_i / v_d|
    y["windmill_brake"] = ca.if_else(y["wake_ratio"] < 1, 1.0, 0.0)                        # [samara-dyn]: |v_i/v_d| < 1
    y["inflow_mean_m_s"] = ca.sum1(dA * vi) / ca.sum1(dA)
    y["tip_loss_75"] = F_P[min(int(0.75 * n_annuli), n_annuli - 1)]     # the annulus holding 0.75 R
    for k in range(n_annuli):
        y[f"wake_ratio_{k + 1}"] = ratio[k]
    vh = ca.sqrt(b.m * b.g / (2 * b.rho * np.pi * b.R_tip ** 2))     # hover induced velocity: the inflow's scale
    vs = ca.sqrt(2 * b.m * b.g / (b.rho * b.area))
    ws = vs / b.R
    vi_names = [f"inflow_{k + 1}" for k in range(n_annuli)]
    units = dict(controls.UNITS, **{n: "m/s" for n in vi_names})
    common = dict(p_names=names, p0=np.zeros(len(names)), units=units, y=ca.vertcat(*y.values()), y_names=list(y),
                  # arm_m < 0: an annulus behind the mass centre (its r_m runs back towards the axis)
                  profiles=ca.horzcat(rm, dT_bet, FdT_mt, F_P, vi, ratio, arm_m),
                  profile_columns=["r_m", "dT_bet_n", "dT_momentum_n", "tip_loss", "inflow_m_s", "wake_ratio",
                                   "arm_m"],
                  info={"planform": planform, "inertia": inertia, "inflow": inflow, "annuli": n_annuli,
                        "annulus_radius": annulus_radius, "mass_centre": mass_centre, "coning": coning,
                        "blades": n_blades, "wake": wake})
    name = (f"samara_drop[{planform},{inertia},{inflow},{n_annuli},{annulus_radius},{mass_centre},{coning},"
            f"{n_blades},{wake}]")
    if held:
        states, lb4, ub4 = HELD_STATES, [-np.inf, -np.inf], [np.inf, np.inf]
        xs4, fs4, rhs4 = ca.vertcat(vs, ws), ca.vertcat(b.g, ws * ws), [v0_acc, spin_acc]
    else:
        states = STATES
        lb4, ub4 = [-np.inf, -np.inf, -np.pi / 2, -np.inf], [np.inf, np.inf, np.pi / 2, np.inf]
        xs4 = ca.vertcat(vs, ws, 0.3, ws)
        fs4 = ca.vertcat(b.g, ws * ws, ws, ws * ws)
        rhs4 = [v0_acc, spin_acc, theta_dot, th_acc]
    if inflow == "dynamic":
        f = ca.vertcat(*rhs4, balance / dmA)
        return DynamicSystem(name, ca.vertcat(x, vi), p, f, xd_names=states + vi_names, xd_scale=ca.vertcat(xs4, vh * ca.DM.ones(n_annuli)),
                             f_scale=ca.vertcat(fs4, b.m * b.g / ca.sum1(dmA_span) * ca.DM.ones(n_annuli)),
                             x_lb=lb4 + [-np.inf] * n_annuli, x_ub=ub4 + [np.inf] * n_annuli, **common)
    f = ca.vertcat(*rhs4)
    return DynamicSystem(name, x, p, f, z=vi, g=balance, xd_names=states,
                         z_names=vi_names, g_names=[f"momentum_balance_{k + 1}" for k in range(n_annuli)],
                         xd_scale=xs4, z_scale=vh * ca.DM.ones(n_annuli), f_scale=fs4,
                         g_scale=b.m * b.g / n_annuli * ca.DM.ones(n_annuli),
                         x_lb=lb4 + [-np.inf] * n_annuli, x_ub=ub4 + [np.inf] * n_annuli, **common)


def estimate(case, names):
    """A start for the equilibrium: the controls model's estimate, and the momentum-theory
    inflow of a disk carrying the weight in the windmill-brake state (v_i = v_h / 2)."""
    P = {n: case[n] for n in names}
    area = P.get("area")
    if area is None:                                   # the App. B law's own area
        c = np.asarray(ca.evalf(samara_flex_chord(np.linspace(0, 1, 81), P["span"], P["root_chord"]))).ravel()
        area = P["span"] * float(np.mean(c))
    v = np.sqrt(2 * P["mass"] * P["gravity"] / (P["air_density"] * area))
    vh = np.sqrt(P["mass"] * P["gravity"] / (2 * P["air_density"] * np.pi * P["span"] ** 2))
    return {"sink_rate": v, "spin_rate": v / (0.2 * P["span"]), "cone_angle": 0.3, "cone_rate": 0.0, "inflow": 0.5 * vh}


def check(case):
    """Values each inside its bounds but impossible together (build and simulate call it; so do show,
    continue, sweep). The pitch inertia is about the mass centre, mass_centre_offset R from the root."""
    o = case.options
    offset = case["mass_centre_offset"] if o["mass_centre"] == "offset" and o["inertia"] != "samara_flex_mass" else 0.0
    controls.check_inertia(case, PARAMETERS, offset)


def dynamics(case) -> DynamicSystem:
    check(case)
    o = case.options
    n = int(case.get("annuli", DEFAULT_ANNULI))
    nb = int(case.get("blades", N_BLADES))
    held = o["coning"] == "held"
    t = template(o["planform"], o["inertia"], o["inflow"], n, o["annulus_radius"], o["mass_centre"], o["coning"], nb,
                 o["wake"])
    values = {k: case.get(k) for k in t.p_names}
    if values["inflow_smoothing"] is None:
        values["inflow_smoothing"] = 1e-3
    p0 = np.array([values[k] for k in t.p_names], float)
    guess = estimate(case, [k for k in t.p_names if k != "inflow_smoothing"])
    guess.update({k: v.value for k, v in case.initial_guess.items()})
    states = HELD_STATES if held else STATES
    g4 = [guess[k] for k in states]
    eq_guess = np.array(g4 + [guess["inflow"]] * n, float)
    release = [case.get("release.sink_rate", 0.0), case.get("release.spin_rate", 0.0)]
    release = np.array(release if held else release + [case["release.cone_angle"], 0.0], float)
    if o["inflow"] == "dynamic":
        initial, z0 = np.concatenate([release, np.zeros(n)]), None
    else:
        initial, z0 = release, np.zeros(n)
    return t.replace(p0=p0, initial=initial, z_initial=z0, guess=eq_guess, case=case, hints=HINTS)


def build(case) -> EquilibriumSystem:
    return dynamics(case).equilibrium()


# ----------------------------------------------------------------------------- flight stages
SETTLE_BAND = 0.02          # autorotation: sink and spin rate within 2 % of the settled values ...
CONE_BAND_DEG = 0.5         # ... and the coning angle within 0.5 deg, for the rest of the run
FREE_FALL_SUPPORT = 0.5     # free fall ends when the blade first carries half the weight


def flight_stages(table, settled: dict | None = None):
    """The three flight stages of [samara-dyn] ("Stages of flight", "Summary") on a trajectory.

    Criterion (documented, not the slides'; they give none): *free fall*
    from release until the blade's thrust first reaches half the weight (the
    descent acceleration falls below g/2); *flip* (transition) from then
    until *autorotation*, which begins at the first instant after which the
    sink rate and the spin rate stay within 2 % of their settled values and
    the coning angle within 0.5 deg, to the end of the run. The settled
    values are ``settled`` (the equilibrium, where solved) or the last row.
    Returns (stage per row, summary dict with the stage start times and
    ``transition_time_s`` = the start of autorotation, NaN if never reached).
    """
    t = table["t_s"].to_numpy()
    ref = settled or {k: float(table[k].iloc[-1]) for k in ("sink_rate_m_s", "spin_rate_rad_s", "cone_angle_deg")}
    support = (table["thrust_n"] / table["weight_n"]).to_numpy()
    hit = np.flatnonzero(support >= FREE_FALL_SUPPORT)
    t_ff = float(t[hit[0]]) if hit.size else float("nan")
    ok = ((np.abs(table["sink_rate_m_s"] - ref["sink_rate_m_s"]) <= SETTLE_BAND * abs(ref["sink_rate_m_s"]))
          & (np.abs(table["spin_rate_rad_s"] - ref["spin_rate_rad_s"]) <= SETTLE_BAND * abs(ref["spin_rate_rad_s"]))
          & (np.abs(table["cone_angle_deg"] - ref["cone_angle_deg"]) <= CONE_BAND_DEG)).to_numpy()
    bad = np.flatnonzero(~ok)
    if ok.size and ok[-1]:
        k = bad[-1] + 1 if bad.size else 0
        t_auto = float(t[k])
    else:
        t_auto = float("nan")
    stage = np.full(t.size, "free_fall", dtype=object)
    if np.isfinite(t_ff):
        stage[t >= t_ff] = "flip"
    if np.isfinite(t_auto):
        stage[t >= t_auto] = "autorotation"
    summary = {"free_fall_end_s": t_ff, "autorotation_start_s": t_auto, "transition_time_s": t_auto,
               "settled": dict(ref), "criterion": (
                   f"free fall until thrust >= {FREE_FALL_SUPPORT:g} weight; autorotation once sink and spin rate stay "
                   f"within {100 * SETTLE_BAND:g} % and the cone angle within {CONE_BAND_DEG:g} deg of the settled state")}
    return stage, summary


def summarize(table, system, equilibrium=None):
    """Trajectory post-processing for ``samara simulate``: the stage column, the wake state and the summary."""
    settled = None
    if equilibrium is not None:
        settled = {k: equilibrium[k] for k in ("sink_rate_m_s", "spin_rate_rad_s", "cone_angle_deg")}
    stage, summary = flight_stages(table, settled)
    out = table.copy()
    out["stage"] = stage
    out["wake_state"] = np.where(out["wake_ratio"] < 1, "windmill_brake", "vortex_ring")
    return out, summary


HINTS = controls.HINTS      # the same spin balance, scan and chain as the controls model

MODEL = ModelSpec(
    name="samara_drop",
    title="Rigid samara blade with unsteady BEM inflow: the drop from rest to autorotation",
    parameters=PARAMETERS, options=OPTIONS, unknowns=UNKNOWNS, outputs=OUTPUTS, build=build,
    citation="[samara-dyn] 'Monocopter model using unsteady BEM theory' and 'Stability analysis'",
    profile_x="r_m", trajectory=summarize, check=check,
)
