"""The initial estimate and the path to the first solution ([decelerator-FE]
"Method of Solution").

Estimate, as the seed does it: from estimated angular velocity, sink rate,
flap and twist, place the tip mass, then the fabric nodes, stretched so
that the spanwise cords carry the tip mass's centrifugal load. Where the
case gives no estimate, it is made from the configuration:

* sink rate from W = rho/2 V^2 (S_wing C_N + A_base C_A0) with an assumed
  wing normal-force coefficient of 1.5 (a plate at 45-60 deg);
* spin rate from an assumed mean inflow angle of 50 deg at three-quarter span;
* flap angle relative to the centerbody such that the cord line passes
  through the centerbody c.g. (the roll and pitch inertias being nearly
  equal, the gyroscopic moment is small): tan(beta) = z_w / y_w;
* wing elevation from wing thrust over centrifugal load, and the cone angle
  as flap minus elevation; phi1 = 180 deg, twist 0.

Path: the inner problem (angular velocity and sink rate held, the
centerbody's vertical force and moments released, as the seed's inner
iteration) is solved by a homotopy: soft two-way cords (stiffness x 1e-3)
with the aerodynamic load raised from 0 to 1, then the cords made tension
only, then the stiffness raised to its value. The full system is then
solved by Newton from there.

A mesh finer than the seed's 10 x 5 is started from the solution on the
mesh halved in each direction (recursively, down to 10 x 5): node
positions interpolated (``refined``), then the inner problem solved with
the tension-only switch smoothed over a strain of 2e-4 and narrowed to
3e-5, the full system solved there, then the switch narrowed to the case's
width on the full system (or, where the full system's Newton crawls, as at
160 x 80, on the inner problem, the rates then settled by the inner/outer
iteration at the case's width). The steps after the first run on the cord
net lifted (:mod:`.lifted`: each cord's taut elongation an unknown with its
complementarity tau (tau - e) = w^2/4, eliminated again from every Newton
step): its Newton iterates do not crawl along the smoothed switch's kinks as
the model's do (80 x 40 level: 89 sparse LUs on the model alone, 45 lifted, docs/benchmarks.md, twelfth
pass; with two chord steps per factorisation, 35 lifted, thirteenth pass); the root is the model's.
"""
from __future__ import annotations

import numpy as np

from samara_nlp.core import InnerProblem, Refinement, Scan, SolveHints, SpinBalance, Stage, StartStep


ASSUMED_WING_CN = 1.5
ASSUMED_INFLOW_ANGLE = np.radians(50.0)
BASE_MESH = (10, 5)              # the seed's mesh: finer meshes are reached from it by halving steps
# strain over which the switch is smoothed at the start of a mesh refinement: 2e-4, the middle of a plateau
# (1.5e-4, 2e-4, 3e-4: 105, 105, 109 sparse LUs for the whole 80 x 40 process, against 114 at 1e-4; at 5e-5
# it lands on another root, 14.66 Hz; docs/benchmarks.md, fourteenth pass)
REFINED_START_WIDTH = 2e-4
FULL_START_WIDTH = 3e-5         # ... and for the refined start's first solve of the full system
NARROWING_ITERATIONS = 10       # Newton iterations a trial step of narrowing the switch may take
NARROWING_STEPS = 6             # geometric steps from FULL_START_WIDTH to the case's width
START_TOL = 1e-4                # scaled residual to which the points before the case's width are solved
# chord steps per factorisation in the refined start's Newton solves: 80 x 40 level 45 -> 35 sparse LUs, the
# whole 80 x 40 process 166 -> 138, on the same roots (1 or 3 saved less; docs/benchmarks.md, thirteenth
# pass); not in the model-only fallback, whose inner/outer iteration they slow (80 x 40: 28 -> 45 LUs)
CHORDS = 2


OUTER_RESIDUALS = ["centerbody.force_Z", "centerbody.moment_x1", "centerbody.moment_y1", "centerbody.moment_z1"]
OUTER = {"omega_components": ["omega_x1", "omega_y1", "omega_z1"],
         "spin_cone_roll": ["spin_rate", "cone_angle", "roll_angle"]}


def _structure(case):
    return int(case["mesh.strips"]), int(case["mesh.chord_nodes"]), case.options["cp_law"]


def to_outer(x, outer):
    """Convert the last three unknowns from body rates to the chosen form."""
    x = np.array(x, float)
    if outer == "spin_cone_roll":
        w = x[-3:]
        x[-3:] = [np.linalg.norm(w), np.arctan2(np.hypot(w[0], w[1]), w[2]), np.arctan2(w[0], w[1])]
    return x


def to_omega(x, outer):
    x = np.array(x, float)
    if outer == "spin_cone_roll":
        Om, th, ph = x[-3:]
        x[-3:] = Om * np.array([np.sin(th) * np.sin(ph), np.sin(th) * np.cos(ph), np.cos(th)])
    return x


def hints(outer, start=None):
    """The decelerator's solve hints (see the module docstring); ``start`` replaces the cold start."""
    inner = InnerProblem(tuple(OUTER[outer]) + ("sink_rate",), tuple(OUTER_RESIDUALS))
    return SolveHints(
        inner=inner,
        # spin rate held, the centerbody's moment about its axis released: the spin-rate curve
        spin=SpinBalance("spin_rate", "centerbody.moment_z1") if outer == "spin_cone_roll" else None,
        # spin stability: the spin-axis rate against the centerbody's spin moment (M + h x omega = I domega/dt)
        stability=SpinBalance("spin_rate" if outer == "spin_cone_roll" else "omega_z1", "centerbody.moment_z1"),
        scan=spin_scan(outer),
        start=COLD_START if start is None else start,
        refinement=None if start is not None else REFINEMENT,
        # IPOPT does not cope with the near-singular outer problem
        chain=("newton", "inner_outer", "homotopy", "scan"))


def estimate(case, omega=None, sink_rate=None, flap=None, twist=None, stiffness_scale=1.0) -> np.ndarray:
    """The seed-style start vector q for a case (see the module docstring)."""
    Nc, Ns, _ = _structure(case)
    g, rho = case["gravity"], case["air_density"]
    m1, m2 = case["centerbody.weight"], case["tip_mass.weight"]
    c, s = case["wing.chord"], case["wing.span"]
    yw, zw = case["wing.attachment_radius"], case["wing.attachment_height"]
    m_fab = case["fabric.areal_mass"] * s * c
    W = (m1 + m2 + m_fab) * g
    d = case["centerbody.diameter"]
    Ab = np.pi * d ** 2 / 4
    CA0 = case["centerbody.axial_force_coefficient"]
    gi = {k: v.value for k, v in case.initial_guess.items()}
    if "omega_x1" in gi and "omega_y1" in gi and "omega_z1" in gi:
        omega = np.array([gi["omega_x1"], gi["omega_y1"], gi["omega_z1"]])
    sink_rate = gi.get("sink_rate", sink_rate)
    flap = gi.get("tip_flap", flap)
    twist = gi.get("tip_twist", twist)

    if sink_rate is None:
        sink_rate = np.sqrt(W / (0.5 * rho * (s * c * ASSUMED_WING_CN + Ab * CA0)))
    if flap is None:
        flap = np.arctan2(zw, yw)
    R_tip = yw + s
    if omega is None:
        Om = sink_rate / (np.tan(ASSUMED_INFLOW_ANGLE) * (yw + 0.75 * s))
        Fc = (m2 * R_tip + m_fab * (yw + 0.5 * s)) * Om ** 2
        D_body = 0.5 * rho * sink_rate ** 2 * Ab * CA0
        elevation = np.arctan2(max(W - D_body, 0.0), Fc)
        cone = float(np.clip(flap - elevation, np.radians(2), np.radians(60)))
        omega = Om * np.array([0.0, -np.sin(cone), np.cos(cone)])        # phi1 = 180 deg
    Om = float(np.linalg.norm(omega))
    if twist is None:
        twist = 0.0
    cone = np.arctan2(np.hypot(omega[0], omega[1]), omega[2])
    elevation = flap - cone
    Fc = (m2 * R_tip + m_fab * (yw + 0.5 * s)) * Om ** 2
    # centre of rotation: the centerbody c.g. circles opposite to the wing
    rho_cb = Fc * np.cos(elevation) / (m1 * Om ** 2)
    phi = np.arctan2(omega[0], omega[1])
    # wing direction in inertial axes is the body y1 axis rotated by phi1 (about z1) and cone: horizontal part
    y_in = np.array([-np.sin(phi), np.cos(phi) * np.cos(cone)])
    y_in /= max(np.linalg.norm(y_in), 1e-12)
    dX, dY = rho_cb * y_in
    # spanwise strain carrying the centrifugal load: T/(E_f c) (all Ns lines together)
    strain = Fc / (case["fabric.modulus"] * stiffness_scale * c)
    e_s = np.array([0.0, np.cos(flap), np.sin(flap)])
    xi = np.linspace(0.0, 1.0, Ns)
    xcg = case["tip_mass.cg_chord_fraction"]
    a_rod = case["tip_mass.rod_radius"]
    tw_axis = e_s

    def rotate(v, axis, ang):   # Rodrigues
        return v * np.cos(ang) + np.cross(axis, v) * np.sin(ang) + axis * (axis @ v) * (1 - np.cos(ang))

    # each node's chord offset (a, 0, 0) turned about the spanwise axis e_s = (0, e_y, e_z) by the strip's
    # twist, LE up: Rodrigues' formula with axis . offset = 0, (a cos t, e_z a sin t, -e_y a sin t)
    jj = np.arange(Nc)
    sj = (jj + 0.5) * s / Nc * (1 + strain)
    ang = -(twist * (jj + 0.5) / Nc)
    a = -c / 2 + xi * c
    cos_t, sin_t = np.cos(ang)[:, None], np.sin(ang)[:, None]
    base = np.array([0.0, yw, zw])[None, :] + sj[:, None] * e_s[None, :]          # (Nc, 3)
    nodes = np.empty((Nc, Ns, 3))
    nodes[:, :, 0] = base[:, 0:1] + a[None, :] * cos_t
    nodes[:, :, 1] = base[:, 1:2] + (tw_axis[2] * a)[None, :] * sin_t
    nodes[:, :, 2] = base[:, 2:3] + (-(tw_axis[1] * a))[None, :] * sin_t
    tip_att_cg = np.array([-c / 2 + xcg * c, yw, zw]) + s * (1 + strain) * e_s
    off = rotate(np.array([0.0, a_rod, 0.0]), np.array([1.0, 0.0, 0.0]), flap)
    tip = tip_att_cg + off
    return np.concatenate([tip, [flap, twist, 0.0], nodes.reshape(-1), [dX, dY, sink_rate, *omega]]).astype(float)


def _coarser(Nc, Ns):
    """The mesh a finer one is started from: halved, but not below the seed's 10 x 5."""
    return max(-(-Nc // 2), min(Nc, BASE_MESH[0])), max(-(-Ns // 2), min(Ns, BASE_MESH[1]))


def _soft_start(system):
    """The first stage uses cords 1000 x softer: the estimate stretched accordingly (unless the start
    has been moved off the estimate's rates, as by ``start_from``)."""
    x0 = system.x0
    if system.case is None:
        return x0
    hi = [system.x_index(n) for n in system.hints.inner.hold]
    soft = to_outer(estimate(system.case, stiffness_scale=1e-3), system.info["outer"])
    return soft if np.allclose(soft[hi], x0[hi]) else x0


# The cold start: homotopy on the inner problem (angular velocity and sink rate held).
COLD_START = (
    StartStep("homotopy", problem="inner", start=_soft_start, label="inner problem from the estimate", stages=(
        Stage({"homotopy.stiffness": (1e-3, 1e-3), "homotopy.tension_only": (0.0, 0.0),
               "homotopy.aero": (0.0, 1.0)}, steps=4, label="load"),
        Stage({"homotopy.stiffness": (1e-3, 1e-3), "homotopy.tension_only": (0.0, 1.0)}, steps=2,
              label="tension only"),
        Stage({"homotopy.stiffness": (1e-3, 1.0)}, steps=3, geometric=True, label="stiffness"))),
)


def _lift(system):
    """The cord net with its cords' tensions as unknowns (:mod:`.lifted`)."""
    from .lifted import lift
    return lift(system)


def _wide(P):
    return max(REFINED_START_WIDTH, P["fabric.slack_strain_width"])


def _middle(P):
    return max(FULL_START_WIDTH, P["fabric.slack_strain_width"])


# From a solved coarser mesh (interpolated): the shape is right but the strains (~1e-4) are not, and
# interpolation cuts corners by as much, slackening cords. So the tension-only switch is first smoothed over a
# strain of 2e-4 (every cord keeps some stiffness; 1e-4 before the fourteenth pass) for the inner problem,
# over 3e-5 for the full system (the outer iteration crawls with the sharp switch on fine meshes), then
# narrowed to the case's width on the full system. Why 3e-5 and not 1e-4 for the full system: a slack cord at
# the threshold carries k L0 width / 2, at 1e-4 a tenth of the weight per chordwise cord, so the first
# narrowing steps from 1e-4 fail and are halved; from 3e-5 they do not (80 x 40 from 40 x 20: 217 instead of
# 260 Newton iterations, docs/benchmarks.md). Trial steps of the narrowing stop after 10 iterations (a step
# that converges takes 5-10; a failing one crawled on to 30): 186. The full system at the wider switches is
# only a start for the next width: solved to 1e-4, not 1e-9 (Newton converges linearly there, cords switching
# at each iteration, so the last decades cost as much as the first), in 6 steps: 176 -> 107 (1e-3 lands the
# narrowing's start where its first step fails: not safe; docs/benchmarks.md).
REFINED_START = (
    StartStep("newton", problem="inner", set={"fabric.slack_strain_width": _wide}, max_iter=30, tol=START_TOL,
              label="inner problem, wide switch", chords=CHORDS),
    # the inner problem brought to the full system's width in two steps: at 160 x 80 the jump from 1e-4 to
    # 3e-5 in one Newton solve crawled (0.83 -> 0.10 in 40 iterations); at 80 x 40 the two steps take 14
    # iterations where the jump took 17 (docs/benchmarks.md, sixth pass)
    StartStep("homotopy", problem="inner", label="inner problem, middle switch", max_iter=30, lift=_lift,
              tol=START_TOL, chords=CHORDS, stages=(
        Stage({"fabric.slack_strain_width": (None, _middle)}, steps=2, geometric=True, tol_between=START_TOL,
              label="inner problem to the middle switch"),)),
    StartStep("inner_outer", set={"fabric.slack_strain_width": _middle}, max_iter=40, tol=START_TOL,
              label="full system, wide switch", lift=_lift, chords=CHORDS),
    StartStep("homotopy", label="narrowing the switch", max_iter=NARROWING_ITERATIONS, lift=_lift,
              chords=CHORDS, stages=(
        Stage({"fabric.slack_strain_width": (None, lambda P: P["fabric.slack_strain_width"])},
              steps=NARROWING_STEPS, geometric=True, tol_between=START_TOL, max_failures=1,
              label="narrowing the switch"),),
              # where the full system's Newton crawls at the narrowed switches (160 x 80: its held rates
              # nearly singular, steps cut to a few per cent), the inner problem is narrowed with the rates
              # held, and the inner/outer iteration then settles them at the case's switch
              otherwise=(
                  StartStep("homotopy", problem="inner", label="inner problem, narrowing the switch",
                            max_iter=NARROWING_ITERATIONS, stages=(
                      Stage({"fabric.slack_strain_width": (None, lambda P: P["fabric.slack_strain_width"])},
                            steps=NARROWING_STEPS, geometric=True, tol_between=START_TOL,
                            label="narrowing the inner problem's switch"),)),
                  StartStep("inner_outer", max_iter=40, label="full system at the case's switch"))),
)


def _coarser_case(case):
    Nc, Ns = int(case["mesh.strips"]), int(case["mesh.chord_nodes"])
    c = _coarser(Nc, Ns)
    if c == (Nc, Ns):
        return None
    return case.with_overrides({"mesh.strips": c[0], "mesh.chord_nodes": c[1]}, origin="mesh sequencing")


def _coarse_start(coarse, fine):
    """The coarser mesh starts from the same rates, flap and twist as the fine one's estimate."""
    return _estimate_like(coarse.case, fine.x0, fine.info["outer"], coarse.info["outer"])


BETWEEN_MAX_NODES = 80 * 40


def _between(fine_case):
    """A mesh between the seed's and one of at most 80 x 40 is only a start: brought to the full system at
    the middle switch, not narrowed. The next mesh begins at the wide switch, so that start suits it
    better than the narrowed solution (80 x 40: the process's sparse LUs 138 -> 114, the same root;
    docs/benchmarks.md, fourteenth pass). 160 x 80 from such an 80 x 40 start failed its middle switch
    (183 LUs, measured): a finer mesh starts from solved ones."""
    Nc, Ns = int(fine_case["mesh.strips"]), int(fine_case["mesh.chord_nodes"])
    return REFINED_START[:3] if Nc * Ns <= BETWEEN_MAX_NODES else None


# A mesh finer than the seed's is started from the solution on the mesh halved (recursively to 10 x 5).
REFINEMENT = Refinement(coarser=_coarser_case, coarse_start=_coarse_start,
                        transfer=lambda coarse, x, fine: interpolate_start(coarse, x, fine), then=REFINED_START,
                        between=_between)


def spin_scan(outer):
    """The robust fallback (and the spin-rate continuation of the seed's inner problem): prescribe the
    spin rate, release the centerbody's moment about its axis, solve the rest (cone, roll, sink rate by
    the inner/outer scheme), walk the spin rate both ways from the start (0.3..3 x, steps of 0.05 x) and
    bracket the zeros of the released moment. Run on the spin-cone-roll form of the outer unknowns."""
    return Scan(
        hold="spin_rate", release="centerbody.moment_z1", bounds=(0.3, 3.0), step=0.05,
        inner=InnerProblem(("cone_angle", "roll_angle", "sink_rate"),
                           ("centerbody.force_Z", "centerbody.moment_x1", "centerbody.moment_y1")),
        full_inner=InnerProblem(("spin_rate", "cone_angle", "roll_angle", "sink_rate"), tuple(OUTER_RESIDUALS)),
        options={"outer_unknowns": "spin_cone_roll"}, complete=False,
        to_variant=lambda x: to_outer(to_omega(x, outer), "spin_cone_roll"),
        from_variant=lambda x: to_outer(to_omega(x, "spin_cone_roll"), outer))


def interpolate_start(coarse, x_coarse, fine):
    """A start for a finer mesh from a solution on a coarser one (mesh studies):
    node positions interpolated bilinearly in (span, chord) fraction between
    the root attachment, the coarse chord lines and the tip attachments; the
    tip and the rigid-body unknowns copied."""
    Nc, Ns = coarse.info["Nc"], coarse.info["Ns"]
    Nf, Mf = fine.info["Nc"], fine.info["Ns"]
    nodes = np.asarray(x_coarse, float)[6:6 + 3 * Nc * Ns].reshape(Nc, Ns, 3)    # the unknowns' order: model.py
    P = dict(zip(coarse.p_names, coarse.p0))
    c, yw, zw = P["wing.chord"], P["wing.attachment_radius"], P["wing.attachment_height"]
    xi = np.linspace(0, 1, Ns)
    root = np.array([[-c / 2 + t * c, yw, zw] for t in xi])
    tip = x_coarse[:3]
    R2 = _rot(x_coarse[3], x_coarse[4], x_coarse[5])
    xcg, a = P["tip_mass.cg_chord_fraction"], P["tip_mass.rod_radius"]
    tip_att = np.array([tip + R2 @ np.array([(t - xcg) * c, -a, 0.0]) for t in xi])
    grid = np.concatenate([root[None], nodes, tip_att[None]])          # (Nc + 2, Ns, 3)
    span = np.concatenate([[0.0], (np.arange(Nc) + 0.5) / Nc, [1.0]])
    pts = np.array([[(j + 0.5) / Nf, t] for j in range(Nf) for t in np.linspace(0, 1, Mf)])
    xf = np.concatenate([x_coarse[:6], _bilinear((span, xi), grid, pts).reshape(-1), x_coarse[-6:]])
    return xf


def _bilinear(axes, values, pts):
    """``values`` (m0, m1, ...) on the grid ``axes`` at ``pts`` (k, 2), bilinear: scipy's
    RegularGridInterpolator(method="linear") to the bit, its weights and sums in its order (the
    mesh sequence's path depends on the start's last bits), without the 0.4 s of importing
    scipy.interpolate in every mesh-sequenced solve."""
    idx, dist = [], []
    for g, x in zip(axes, pts.T):
        i = np.clip(np.searchsorted(g, x, side="right") - 1, 0, g.size - 2)
        idx.append(i)
        dist.append((x - g[i]) / (g[i + 1] - g[i]))
    tail = (slice(None),) + (None,) * (values.ndim - 2)
    value = np.array([0.0])
    for i0, w0 in ((idx[0], 1 - dist[0]), (idx[0] + 1, dist[0])):
        for i1, w1 in ((idx[1], 1 - dist[1]), (idx[1] + 1, dist[1])):
            weight = np.array([1.0]) * w0 * w1
            value = value + values[i0, i1] * weight[tail]
    return value


def refined(coarse, x_coarse, fine):
    """``fine`` started from the coarse solution: its start steps are then the refined ones
    (the wide switch first, then narrowed)."""
    return fine.replace(x0=interpolate_start(coarse, x_coarse, fine),
                        hints=hints(fine.info["outer"], start=REFINED_START))


def _rot(flap, twist, yaw):
    from samara_nlp.mechanics import rot_x, rot_y, rot_z
    import casadi as ca
    return np.asarray(ca.DM(ca.mtimes(ca.mtimes(rot_x(flap), rot_y(twist)), rot_z(yaw))), float)


def start_from(system, solution):
    """``system`` started the seed's way (its estimate procedure) from another
    solution's angular velocity, sink rate, tip flap and twist: the start for
    a finer mesh or a nearby configuration."""
    return system.replace(x0=_estimate_like(system.case, solution.x_vec, _outer_of(solution), system.info["outer"]))


def _estimate_like(case, x, outer_of_x, outer):
    """The estimate for ``case`` from the rates, sink rate, flap and twist of ``x``."""
    xo = to_omega(x, outer_of_x)
    return to_outer(estimate(case, omega=xo[-3:], sink_rate=xo[-4], flap=xo[3], twist=xo[4]), outer)


def _outer_of(solution):
    return "spin_cone_roll" if "spin_rate" in solution.x else "omega_components"
