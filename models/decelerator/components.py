"""The decelerator's components, one element kernel each ([decelerator-FE] "Formulations").

Each component returns element groups (:class:`samara_nlp.core.assembly.ElementGroup`):
a small CasADi Function of one element's unknowns, data and the parameters,
the unknowns it reads and the residual rows it adds to. The residual is
their sum and its exact Jacobian the sum of their Jacobians
(:func:`samara_nlp.core.assembly.assemble`).

    fabric      the cord net's spanwise and chordwise cords, or the membrane's
                constant-strain triangles
    hems        the membrane's edge cords (the cord net carries its hems in the
                edge cords' stiffness)
    nodes       the fabric nodes' weight and inertia
    strips      the strips' aerodynamic loads (one kernel per strip)
    tip rod     the tip mass's weight, inertia, gyroscopic moment and cross-flow drag
    centerbody  its weight, inertia, gyroscopic moment and aerodynamic load

Fabric elements act on grid points (:mod:`.structure`): a node's force goes to
its own residual; a root attachment's to the centerbody's force and moment, a
tip attachment's to the tip's. Forces are resolved in inertial axes,
moments in each body's axes (eq. 13).
"""
from __future__ import annotations

from collections import defaultdict
from functools import cached_property, lru_cache

import casadi as ca
import numpy as np

from samara_nlp.aero import interpolant, reversed_section, windmill_brake_inflow
from samara_nlp.core.assembly import ElementGroup
from samara_nlp.core.assembly import Frame as AxesFrame
from samara_nlp.mechanics import (cord_force, rod_inertia, rot_x, rot_y, rot_z, steady_euler_residual,
                                  triangle_forces_function)

from .. import DATA
from .structure import NODE, POINT_DOFS, ROOT, TIP, Frame, Structure

SECTION_TABLES = {"tn3361": DATA / "naca0012_tn3361.csv", "sheldahl_klimas": DATA / "naca0012_sheldahl_klimas.csv"}
CP_TABLE = DATA / "cp_naca0012_tn3361.csv"
CENTERBODY_TABLE = DATA / "centerbody_flat_cylinder.csv"
N_STRIP_COLUMNS = 14


# -- laws ------------------------------------------------------------------------
def cp_khan_nahon(alpha):
    """Flat-plate c.p. from the leading edge, x_cp/c = 0.5 - 0.175 (1 - 2|alpha|/pi):
    W. Khan & M. Nahon, "Real-time modeling of agile fixed-wing UAV aerodynamics",
    ICUAS 2015 (0.325 c at 0 deg, mid-chord at 90 deg, 0.675 c at 180 deg)."""
    a = ca.sqrt(alpha * alpha + 1e-8)
    return 0.5 - 0.175 * (1 - 2 * a / ca.pi)


def _cp_tn3361():
    """The c.p. of NACA 0012 turned round (TN 3361 rows), held beyond 15..165 deg."""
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


def normal_load_spread(weights, xi):
    """(alpha_k, beta_k) with :func:`normal_load_shares` = alpha_k + beta_k (xcp - xbar), and xbar: a node's
    normal load is then alpha_k Fn + beta_k (xcp - xbar) Fn, two resultants for the whole chord line."""
    w = np.asarray(weights, float)
    xi = np.asarray(xi, float)
    xbar = float(w @ xi)
    m2 = float(w @ (xi - xbar) ** 2)
    return w, w * (xi - xbar) / m2, xbar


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


# -- shared quantities of the parameters ---------------------------------------------
class Params(dict):
    """The parameter symbols by name, with the derived quantities every component uses."""

    def __init__(self, st: Structure, p):
        super().__init__({n: p[i] for i, n in enumerate(st.p_names)})
        P = self
        self.st = st
        self.Ef = P["fabric.modulus"] * P["homotopy.stiffness"]
        self.hem = 0 if st.weights == "seed" else P["fabric.hem_width"]

    # the masses only where a kernel asks (most do not: 0.1 s per mesh at 40 chord nodes)
    @cached_property
    def mf(self):
        """Nodal masses by chord node: the hems as explicit edge strips (not with the seed's rule)."""
        P, st = self, self.st
        s, c = P["wing.span"], P["wing.chord"]
        wk, edge = st.chord_weights, st.edge
        return [P["fabric.areal_mass"] * (s / st.Nc) * (c * wk[k] + self.hem * edge[k]) for k in range(st.Ns)]

    @cached_property
    def m_fab(self):
        return sum(self.mf) * self.st.Nc

    @cached_property
    def W_total(self):
        return (self["centerbody.weight"] + self["tip_mass.weight"] + self.m_fab) * self["gravity"]

    def induced_inflow(self, Vs):
        """Windmill-brake momentum inflow with T = thrust_fraction x W on the disc of radius y_w + s."""
        P = self
        return windmill_brake_inflow(Vs, P["inflow.thrust_fraction"] * self.W_total, P["air_density"],
                                     P["wing.attachment_radius"] + P["wing.span"])

    def root(self, xi):
        """A root attachment on the root chord at chord fraction ``xi`` (centerbody axes)."""
        c = self["wing.chord"]
        return ca.vertcat(-c / 2 + xi * c, self["wing.attachment_radius"], self["wing.attachment_height"])

    def tip_local(self, xi):
        """A tip attachment in tip axes: on the rod's inboard surface at chord fraction ``xi``."""
        c = self["wing.chord"]
        return ca.vertcat((xi - self["tip_mass.cg_chord_fraction"]) * c, -self["tip_mass.rod_radius"], 0)


def tip_rotation(t):
    """Tip axes -> centerbody axes from the tip's (flap, twist, yaw); +twist = leading edge up."""
    return ca.mtimes(ca.mtimes(rot_x(t[3]), rot_y(t[4])), rot_z(t[5]))


# -- fabric elements on grid points -------------------------------------------------
def _points(st, kinds, u, d, n_data, P):
    """Positions (body axes) of an element's grid points from its unknowns ``u`` (the points' unknowns, then
    the rigid ones) and data ``d`` (the element's, then each attachment's chord fraction), with what resolves
    a force on each: None for a node, the position for a root attachment, (R2, local position) at the tip."""
    pts, extra, i, a = [], [], 0, n_data
    for kind in kinds:
        if kind == NODE:
            pts.append(u[i:i + 3])
            extra.append(None)
        elif kind == ROOT:
            pts.append(P.root(d[a]))
            extra.append(pts[-1])
        else:
            t = u[i:i + 6]
            R2, loc = tip_rotation(t), P.tip_local(d[a])
            pts.append(t[0:3] + ca.mtimes(R2, loc))
            extra.append((R2, loc))
        a += kind != NODE
        i += POINT_DOFS[kind]
    return pts, extra


def _symbols(st, kinds, n_data):
    u_pts, u_rigid = ca.SX.sym("u", sum(POINT_DOFS[k] for k in kinds)), ca.SX.sym("g", 6)
    d = ca.SX.sym("d", n_data + sum(k != NODE for k in kinds))
    p = ca.SX.sym("p", len(st.p_names))
    return u_pts, u_rigid, d, p


@lru_cache(maxsize=None)
def body_axes(st: Structure) -> AxesFrame:
    """Centerbody axes -> inertial axes (eqs. 10-12): node forces that do not depend on the rigid-body
    unknowns (the fabric's) are summed in body axes and resolved once per node."""
    g, p = ca.SX.sym("g", 6), ca.SX.sym("p", len(st.p_names))
    return AxesFrame(ca.Function("body_to_inertial", [g, p], [Frame(g, st.outer).R1]), np.array(st.rigid_dofs))


class PointKernel:
    """A kernel on grid points of the given kinds: ``physics(points, frame, data, P)`` returns the forces
    (body axes) on the points (None for a point that receives none); the kernel resolves them into the
    residual rows of each point's kind (:mod:`.structure`). With ``receives=None`` it returns the
    physics' first value as it is (outputs). Forces between fabric nodes that do not depend on the rigid-body
    unknowns are returned in body axes (``body_axes``; the group is then resolved per node). With ``spread`` (a constant matrix) the physics returns
    resultants q_i instead, and the receiving nodes' rows are ``spread @ (R1 q_i)`` (core/assembly.py)."""

    def __init__(self, st, name, kinds, n_data, physics, receives, spread=None, body_axes=True, local=0):
        self.kinds = tuple(kinds)
        self.spread = spread
        self.receives = tuple(receives) if receives is not None else (False,) * len(kinds)
        u_pts, u_rigid, d, p = _symbols(st, kinds, n_data)
        loc = ca.SX.sym("l", local)        # the element's own unknowns (a lifted cord's tension), last in u
        u = ca.vertcat(u_pts, u_rigid)
        P = Params(st, p)
        fr = Frame(u_rigid, st.outer)
        pts, extra = _points(st, kinds, u, d, n_data, P)
        forces = physics(pts, fr, d[:n_data], P, loc) if local else physics(pts, fr, d[:n_data], P)
        self.local = local
        u = ca.vertcat(u, loc)
        self.body = False
        if receives is None:
            self.kernel = ca.Function(name, [u, d, p], [forces[0]])
            return
        if body_axes and all(k == NODE for k in kinds) and all(self.receives) and \
                not ca.depends_on(ca.vertcat(*forces), u_rigid):
            # forces between fabric nodes, in body axes: resolved per node after the sum (core/assembly.py)
            self.body = True
            self.kernel = ca.Function(name, [ca.vertcat(u_pts, loc), d, p], [ca.vertcat(*forces)])
            return
        if spread is not None:
            # resultants (body axes) resolved into inertial axes; the receiving nodes get spread @ them
            self.kernel = ca.Function(name, [u, d, p], [ca.vertcat(*[ca.mtimes(fr.R1, q) for q in forces])])
            return
        out = []
        for m, kind in enumerate(kinds):
            if not self.receives[m]:
                continue
            F = forces[m]
            out.append(ca.mtimes(fr.R1, F))
            if kind == ROOT:
                out.append(ca.cross(extra[m], F))
            elif kind == TIP:
                R2, at = extra[m]
                out.append(ca.cross(at, ca.mtimes(R2.T, F)))
        self.kernel = ca.Function(name, [u, d, p], [ca.vertcat(*out)])

    def elements(self, st, points, data):
        """(dofs, rows, data) arrays of many elements at once, each row as :meth:`element` gives it:
        ``points`` (n_e, n_points, 2) grid points, ``data`` (n_e, n_data)."""
        pts = np.asarray(points, np.int64).reshape(-1, len(self.kinds), 2)
        n = pts.shape[0]
        rows_of_grid, k = pts[..., 0], pts[..., 1]
        dofs, rows, att = [], [], []
        for m, kind in enumerate(self.kinds):
            want = ROOT if np.all(rows_of_grid[:, m] == 0) else TIP if np.all(rows_of_grid[:, m] == st.Nc + 1) \
                else NODE if np.all((rows_of_grid[:, m] > 0) & (rows_of_grid[:, m] <= st.Nc)) else None
            assert want == kind
            if kind == NODE:
                block = 6 + 3 * ((rows_of_grid[:, m] - 1) * st.Ns + k[:, m])[:, None] + np.arange(3)
            elif kind == TIP:
                block = np.broadcast_to(np.arange(6), (n, 6))
            else:
                block = np.zeros((n, 0), np.int64)
            dofs.append(block)
            if self.receives[m]:
                rows.append(block if kind != ROOT else np.broadcast_to(np.arange(3 * st.nf + 6, 3 * st.nf + 12),
                                                                        (n, 6)))
            if kind != NODE:
                att.append(st.xi[k[:, m]][:, None])
        if not self.body:
            dofs.append(np.broadcast_to(np.asarray(st.rigid_dofs, np.int64), (n, 6)))
        data = np.asarray(data, float).reshape(n, -1)
        return (np.hstack(dofs).astype(int), np.hstack(rows).astype(int) if rows else np.zeros((n, 0), int),
                np.hstack([data] + att))

    def element(self, st, points, data):
        """(dofs, rows, data) of one element on the grid ``points`` ((row, k) pairs); the element's own
        unknowns' dofs (``local``) are the caller's to append."""
        pts = [st.point(r, k) for r, k in points]
        assert tuple(p[0] for p in pts) == self.kinds
        dofs = [i for pt in pts for i in st.dofs_of(pt)] + ([] if self.body else st.rigid_dofs)
        rows = [i for pt, rec in zip(pts, self.receives) if rec for i in st.rows_of(pt)]
        att = [float(st.xi[k]) for (r, k), pt in zip(points, pts) if pt[0] != NODE]
        return dofs, rows, list(data) + att


def _groups(st, name, elements, n_data, physics, receives, spread=None):
    """Element groups from ``elements`` [(grid points, data)], one kernel per sequence of point kinds
    (``spread``: see :class:`PointKernel`)."""
    by_kind = defaultdict(list)
    for points, data in elements:
        by_kind[tuple(st.point(r, k)[0] for r, k in points)].append((points, data))
    out = []
    for kinds, els in by_kind.items():
        pk = _point_kernel(st, name, kinds, n_data, physics, None if receives is None else tuple(receives),
                           spread)
        dofs, rows, data = pk.elements(st, [pts for pts, _ in els], [d for _, d in els])
        out.append(ElementGroup(pk.kernel, dofs, rows, data, body_axes(st) if pk.body else None, spread))
    return out


_KERNELS = {}


def _kinds_label(kinds):
    """``node_node_tip_tip`` -> ``node2_tip2``: a kernel's name from its points' kinds, run-length coded."""
    out, run = [], 1
    for i, k in enumerate(kinds):
        if i + 1 < len(kinds) and kinds[i + 1] == k:
            run += 1
            continue
        out.append(f"{k}{run}" if run > 1 else k)
        run = 1
    return "_".join(out)


def _point_kernel(st, name, kinds, n_data, physics, receives, spread=None):
    key = (st, name, kinds, receives is None)
    if key not in _KERNELS:
        _KERNELS[key] = PointKernel(st, f"{name}_{_kinds_label(kinds)}", kinds, n_data, physics, receives, spread)
    return _KERNELS[key]


def cord_constants(st, d, P):
    """A cord's rest length a s + b c and stiffness E_f (c w_c + hem w_e + (s/Nc) w_s) / L0 from its data."""
    s, c = P["wing.span"], P["wing.chord"]
    L0 = d[0] * s + d[1] * c
    return L0, P.Ef * (c * d[2] + P.hem * d[3] + (s / st.Nc) * d[4]) / L0


def _cord_physics(st):
    def physics(pts, fr, d, P):
        L0, k = cord_constants(st, d, P)
        f, _, _ = cord_force(pts[0], pts[1], L0, k, P["fabric.slack_strain_width"], P["homotopy.tension_only"],
                             P["fabric.compressive_stiffness_ratio"])
        return [f, -f]
    return physics


def _span_cords(st, stiffness):
    """Spanwise cords of chord node k from grid row r to r + 1, with (w_c, w_e, w_s) = stiffness(k)."""
    return [(((r, k), (r + 1, k)), (st.span_fraction(r + 1) - st.span_fraction(r), 0.0) + stiffness(k))
            for k in range(st.Ns) for r in range(st.Nc + 1)]


@lru_cache(maxsize=None)
def cord_elements(st):
    """The cord net's cords ((grid points, data), ...): spanwise cords carry the chord's stiffness E_f c by
    the weights (and the hems at the edges), chordwise cords E_f per strip (once per structure: the model
    and its lifted system both use them)."""
    wk, edge = st.chord_weights, st.edge
    span = _span_cords(st, lambda k: (float(wk[k]), float(edge[k]), 0.0))
    chord = [(((j, k), (j, k + 1)), (0.0, 1.0 / (st.Ns - 1), 0.0, 0.0, 1.0))
             for j in range(1, st.Nc + 1) for k in range(st.Ns - 1)]
    return tuple(span + chord)


def fabric(st):
    """The cord net (``fabric.membrane: cord_net``) or the membrane's triangles."""
    if st.membrane == "cord_net":
        # spanwise cords carry the chord's stiffness E_f c by the weights (and the hems at the edges);
        # chordwise cords E_f per strip
        return _groups(st, "cord", cord_elements(st), 5, _cord_physics(st), (True, True))
    # constant-strain triangles, both diagonals of every cell (four triangles of half thickness: no
    # diagonal bias)
    tri = triangle_forces_function(st.membrane)

    def physics(pts, fr, d, P):
        q = ca.vertcat(0.5 * P.Ef, P["fabric.poisson_ratio"], P["fabric.slack_strain_width"],
                       P["fabric.compressive_stiffness_ratio"], P["homotopy.tension_only"],
                       P["fabric.shear_modulus_ratio"] if st.membrane == "woven" else 0)
        s, c = P["wing.span"], P["wing.chord"]
        X = ca.vertcat(*[ca.vertcat(d[2 * i] * s, d[2 * i + 1] * c) for i in range(3)])
        f = tri(ca.vertcat(*pts), X, q)
        return [f[0:3], f[3:6], f[6:9]]

    els = []
    for r in range(st.Nc + 1):
        for k in range(st.Ns - 1):
            cell = [(r, k), (r + 1, k), (r + 1, k + 1), (r, k + 1)]          # counter-clockwise in (span, chord)
            for t in ((0, 1, 2), (0, 2, 3), (0, 1, 3), (1, 2, 3)):
                corners = [cell[i] for i in t]
                els.append((corners, [v for a, b in corners for v in (st.span_fraction(a), float(st.xi[b]))]))
    return _groups(st, "triangle", els, 6, physics, (True, True, True))


def hems(st):
    """The membrane's hems as edge cords of stiffness E_f hem (the cord net has them in its edge cords)."""
    if st.membrane == "cord_net":
        return []
    els = [e for e in _span_cords(st, lambda k: (0.0, 1.0, 0.0)) if e[0][0][1] in (0, st.Ns - 1)]
    return _groups(st, "hem", els, 5, _cord_physics(st), (True, True))


@lru_cache(maxsize=None)
def node_load_axes(st: Structure) -> AxesFrame:
    """[A | b] (3 x 4, inertial axes) with a fabric node's weight and inertia m (-g k_up - a(pt)) =
    R1 [A | b] [m pt; m]: the centripetal acceleration is affine in the node's position (body axes), so
    the rigid-body unknowns enter once, not at every node."""
    g, p, pt = ca.SX.sym("g", 6), ca.SX.sym("p", len(st.p_names)), ca.SX.sym("pt", 3)
    P, fr = Params(st, p), Frame(g, st.outer)
    f = -P["gravity"] * fr.k_up - fr.accel(pt)
    A = ca.jacobian(f, pt)
    assert not ca.depends_on(A, pt), "a node's inertial load must be affine in its position"
    b = ca.substitute(f, pt, ca.SX.zeros(3))
    return AxesFrame(ca.Function("node_load_axes", [g, p], [ca.mtimes(fr.R1, ca.horzcat(A, b))]),
                     np.array(st.rigid_dofs))


def nodes(st):
    """Each fabric node's weight and inertia (its mass by the chord weights and the hems): [m pt; m] per
    node, resolved by :func:`node_load_axes`."""
    u, d, p = ca.SX.sym("u", 3), ca.SX.sym("d", 2), ca.SX.sym("p", len(st.p_names))
    P = Params(st, p)
    m = P["fabric.areal_mass"] * (P["wing.span"] / st.Nc) * (P["wing.chord"] * d[0] + P.hem * d[1])
    kernel = ca.Function("node", [u, d, p], [ca.vertcat(m * u, m)])
    wk, edge = st.chord_weights, st.edge
    dofs = np.array([st.node_dofs(j, k) for j in range(st.Nc) for k in range(st.Ns)], int).reshape(-1, 3)
    data = np.array([(wk[k], edge[k]) for j in range(st.Nc) for k in range(st.Ns)], float).reshape(-1, 2)
    return [ElementGroup(kernel, dofs, dofs.copy(), data, node_load_axes(st))]


# -- strips: the aerodynamic load ([decelerator-FE] "Force and Moment Evaluations") ---------
def _strip_physics(st, P, pts, fr, j):
    """A strip's nodal loads (body axes), its table row and its resultant: chord line from the leading- to
    the trailing-edge node; normal from the spanwise neighbours' edge points; relative air (V_s - w_i +
    w_CB) up minus the mid-chord's velocity, in the section plane; l, d on the nominal width s/Nc; the
    normal load a linear pressure lumped by the weights with its resultant at the c.p., the in-plane
    load uniform."""
    Ns = st.Ns
    nodes, (p_le, p_te, n_le, n_te) = pts[:Ns], pts[Ns:]
    s, c, rho = P["wing.span"], P["wing.chord"], P["air_density"]
    yw, zw = P["wing.attachment_radius"], P["wing.attachment_height"]
    aero_on = P["homotopy.aero"]
    wi = P.induced_inflow(fr.Vs)
    R_cb = ca.sqrt(yw ** 2 + zw ** 2)
    n_cb, lim = P["inflow.interference_exponent"], P["inflow.interference_limit"]
    cl_f, cd_f = reversed_section(str(SECTION_TABLES[st.section]))
    cp_f = cp_khan_nahon if st.cp_law == "khan_nahon" else _cp_tn3361()
    le, te = nodes[0], nodes[Ns - 1]
    e_c = _unit(te - le)
    # spanwise direction from the neighbouring chord lines' edge points (keeps the Jacobian local)
    e_s = (n_le + n_te) - (p_le + p_te)
    n_vec = _unit(ca.cross(e_c, e_s))
    e_3 = ca.cross(e_c, n_vec)
    mid = 0.5 * (le + te)
    r_mid = ca.sqrt(ca.dot(mid, mid))
    w_cb = fr.Vs * (R_cb / _smooth_max(r_mid, lim * R_cb, 0.01 * R_cb)) ** n_cb
    u = (w_cb - wi) * fr.k_up - fr.velocity(mid)
    u_p = u - ca.dot(u, e_3) * e_3
    V2 = ca.dot(u_p, u_p)
    alpha = ca.atan2(ca.dot(u_p, n_vec), ca.dot(u_p, e_c))
    cl, cd = cl_f(alpha), cd_f(alpha)
    qc = 0.5 * rho * V2 * c
    lift, drag = qc * cl, qc * cd                        # per unit span
    e_D = u_p / ca.sqrt(V2)
    e_L = ca.cross(e_3, e_D)
    Fs = aero_on * (s / st.Nc) * (lift * e_L + drag * e_D)
    Fn, Fc = ca.dot(Fs, n_vec), ca.dot(Fs, e_c)
    xcp = cp_f(alpha)
    wk = st.chord_weights
    shares = normal_load_shares(wk, st.xi, xcp)
    forces = [(Fn * shares[k]) * n_vec + (wk[k] * Fc) * e_c for k in range(Ns)]
    # the same loads as two resultants: F_k = w_k (Fn n + Fc e_c) + beta_k (xcp - xbar) Fn n
    _, _, xbar = normal_load_spread(wk, st.xi)
    resultants = (Fn * n_vec + Fc * e_c, ((xcp - xbar) * Fn) * n_vec)
    # the table row (Figs. 5-7): section velocity components in the section plane
    vs_p = fr.velocity(mid)
    vs_p = vs_p - ca.dot(vs_p, e_3) * e_3
    horiz = ca.cross(fr.k_up, e_3)
    horiz = horiz / ca.sqrt(ca.dot(horiz, horiz))
    vert = ca.cross(e_3, horiz)
    tau = ca.atan2(-ca.dot(e_c, vert), ca.dot(e_c, horiz))     # chord inclination tau, LE up positive
    n_flat = _unit(ca.cross(ca.vertcat(1, 0, 0), e_s))         # normal of the untwisted section
    twist_rel = ca.atan2(-ca.dot(e_c, n_flat), e_c[0])         # relative to the root chord, LE up
    row = ca.vertcat(j, mid[1] - yw, mid[2] - zw, twist_rel * 180 / np.pi, tau * 180 / np.pi,
                     -ca.dot(vs_p, vert), -ca.dot(vs_p, horiz), alpha * 180 / np.pi, cl, cd, xcp,
                     aero_on * lift, aero_on * drag, w_cb)
    return forces, row, Fs, resultants


def strip_spread(st):
    """(3 Ns, 6): a strip's nodal loads from its two resultants (:func:`normal_load_spread`)."""
    alpha, beta, _ = normal_load_spread(st.chord_weights, st.xi)
    D = np.zeros((3 * st.Ns, 6))
    for k in range(st.Ns):
        for i in range(3):
            D[3 * k + i, i], D[3 * k + i, 3 + i] = alpha[k], beta[k]
    return D


def strip_elements(st):
    """Each strip's points: its chord line, then the edge points of the grid rows either side."""
    return [([(j + 1, k) for k in range(st.Ns)] + [(j, 0), (j, st.Ns - 1), (j + 2, 0), (j + 2, st.Ns - 1)],
             (j + 1.0,)) for j in range(st.Nc)]


def strips(st):
    """The strips' aerodynamic loads on their nodes."""
    def physics(pts, fr, d, P):
        return list(_strip_physics(st, P, pts, fr, d[0])[3])
    return _groups(st, "strip", strip_elements(st), 1, physics, (True,) * st.Ns + (False,) * 4, strip_spread(st))


def strip_table_groups(st):
    """The strips' table rows and resultants (body axes): kernels returning (row; F_s), 17 per strip."""
    def physics(pts, fr, d, P):
        _, row, Fs, _ = _strip_physics(st, P, pts, fr, d[0])
        return [ca.vertcat(row, Fs)]
    return _groups(st, "strip_row", strip_elements(st), 1, physics, None)


# -- the bodies ----------------------------------------------------------------------
def tip_rod_inertia(st, P):
    """(m2, I2 in tip axes): a rod along the tip chord (``tip_mass.inertia``)."""
    m2 = P["tip_mass.weight"]
    k2 = (1.0 / 12.0) if st.rod == "uniform_rod" else rod_variance(P["tip_mass.cg_chord_fraction"])
    return m2, rod_inertia(m2, P["wing.chord"], P["tip_mass.rod_radius"], k2)


def tip_rod_aero(P, fr, t):
    """Cross-flow drag of the tip rod on its projected area 2 a c (beyond the seed, which gives the rod
    no load), body axes."""
    u_tip = (-P.induced_inflow(fr.Vs)) * fr.k_up - fr.velocity(t[0:3])
    rod_axis = ca.mtimes(tip_rotation(t), ca.vertcat(1, 0, 0))
    u_perp = u_tip - ca.dot(u_tip, rod_axis) * rod_axis
    return 0.5 * P["air_density"] * P["tip_mass.crossflow_drag_coefficient"] * 2 * P["tip_mass.rod_radius"] * \
        P["wing.chord"] * ca.sqrt(ca.dot(u_perp, u_perp) + 1e-12) * u_perp


def tip_rod(st):
    """The tip mass: weight, inertia (force), gyroscopic moment (tip axes) and the rod's drag."""
    u = ca.SX.sym("u", 12)
    d = ca.SX.sym("d", 0)
    p = ca.SX.sym("p", len(st.p_names))
    P = Params(st, p)
    t, fr = u[0:6], Frame(u[6:12], st.outer)
    m2, I2 = tip_rod_inertia(st, P)
    F = -m2 * P["gravity"] * fr.k_up + P["homotopy.aero"] * tip_rod_aero(P, fr, t) - m2 * fr.accel(t[0:3])
    w2 = ca.mtimes(tip_rotation(t).T, fr.w)
    M = steady_euler_residual(I2, w2, ca.SX.zeros(3))
    k = ca.Function("tip_rod", [u, d, p], [ca.vertcat(ca.mtimes(fr.R1, F), M)])
    return [ElementGroup(k, np.array([st.tip_dofs + st.rigid_dofs]), np.array([list(range(6))]), np.zeros((1, 0)))]


def centerbody_aero(P, fr):
    """(F_axial, F_normal, moment) on the centerbody, body axes: axial and normal force coefficients on the
    base area against the angle of attack from the cylinder axis (table shapes); the normal force at
    mid-length. The body is bluff: no induced inflow."""
    d_cb, L_cb = P["centerbody.diameter"], P["centerbody.length"]
    Ab = np.pi * d_cb ** 2 / 4
    u_cb = -fr.velocity(ca.SX.zeros(3))
    ez = ca.vertcat(0, 0, 1)
    u_ax = ca.dot(u_cb, ez)
    u_perp = u_cb - u_ax * ez
    up_n = ca.sqrt(ca.dot(u_perp, u_perp) + 1e-12)
    a_cb = ca.atan2(up_n, u_ax)
    fA = interpolant(str(CENTERBODY_TABLE), "alpha_deg", "axial_shape", np.pi / 180)
    fN = interpolant(str(CENTERBODY_TABLE), "alpha_deg", "normal_shape", np.pi / 180)
    q_cb = 0.5 * P["air_density"] * ca.dot(u_cb, u_cb) * Ab
    CN90 = P["centerbody.crossflow_factor"] * P["centerbody.crossflow_drag_coefficient"] * 4 / np.pi * L_cb / d_cb
    F_ax = q_cb * P["centerbody.axial_force_coefficient"] * fA(a_cb) * ez
    F_nm = q_cb * CN90 * fN(a_cb) * u_perp / up_n
    arm = (L_cb / 2 - P["centerbody.cg_height"]) * ez
    return F_ax, F_nm, ca.cross(arm, F_nm)


def centerbody_inertia(P):
    # Table 1's pitch inertia, with the error the case allows for
    Ip = P["centerbody.pitch_inertia"] * (1 + P["centerbody.pitch_inertia_error"])
    return ca.diag(ca.vertcat(Ip, Ip, P["centerbody.roll_inertia"]))


def centerbody(st):
    """The centerbody: weight, inertia, gyroscopic moment and aerodynamic load."""
    u = ca.SX.sym("u", 6)
    d = ca.SX.sym("d", 0)
    p = ca.SX.sym("p", len(st.p_names))
    P = Params(st, p)
    fr = Frame(u, st.outer)
    m1, aero_on = P["centerbody.weight"], P["homotopy.aero"]
    F_ax, F_nm, M_aero = centerbody_aero(P, fr)
    F = -m1 * P["gravity"] * fr.k_up + aero_on * (F_ax + F_nm) - m1 * fr.accel(ca.SX.zeros(3))
    M = steady_euler_residual(centerbody_inertia(P), fr.w, aero_on * M_aero)
    k = ca.Function("centerbody", [u, d, p], [ca.vertcat(ca.mtimes(fr.R1, F), M)])
    return [ElementGroup(k, np.array([st.rigid_dofs]), np.array([st.rows_of((ROOT, 0))]), np.zeros((1, 0)))]


COMPONENTS = (fabric, hems, nodes, strips, tip_rod, centerbody)


@lru_cache(maxsize=None)
def element_groups(st: Structure):
    """Every component's element groups for a structure."""
    return [g for comp in COMPONENTS for g in comp(st)]


# -- strains (outputs) ---------------------------------------------------------------
def segment_strain_groups(st, direction):
    """Geometric strain of the chordwise (``chord``) or spanwise (``span``) grid segments, per element."""
    def physics(pts, fr, d, P):
        L0 = d[0] * P["wing.span"] + d[1] * P["wing.chord"]
        return [ca.norm_2(pts[1] - pts[0]) / L0 - 1]
    if direction == "chord":
        els = [(((j, k), (j, k + 1)), (0.0, 1.0 / (st.Ns - 1))) for j in range(1, st.Nc + 1) for k in range(st.Ns - 1)]
    else:
        els = [(((r, k), (r + 1, k)), (st.span_fraction(r + 1) - st.span_fraction(r), 0.0))
               for r in range(st.Nc + 1) for k in range(st.Ns)]
    return _groups(st, f"strain_{direction}", els, 2, physics, None)
