"""The cord net with its cords' taut elongations as unknowns: the refined start's Newton steps.

A cord's tension is k (tau + res (e - tau)) with tau = (e + sqrt(e^2 + w^2)) / 2, the switch
max(e, 0) smoothed over an elongation w (``fabric.slack_strain_width`` x L0,
:func:`samara_nlp.mechanics.cords.cord_force`). That tau is the one root with tau > 0 of

    tau (tau - e) = w^2 / 4,

the complementarity tau >= 0, tau - e >= 0, tau (tau - e) = 0 smoothed as an interior point
method smooths it. Here every cord's tau is an unknown of its own, with that equation beside the
force balances, kept positive by the Newton's fraction-to-the-boundary rule. Newton on this lifted
system linearises the complementarity (primal-dual iterates) where Newton on the model linearises
the smoothed ramp (primal-barrier iterates), which crawls while cords switch; the residual at
tau = ramp(e) is the model's to rounding, so the roots are the same. Each Newton step eliminates
the taus (their block is diagonal: :class:`samara_nlp.numerics.linalg.CondensedFactory`), so a
factorisation costs what the model's does. Measured (docs/benchmarks.md, twelfth pass): the 80 x 40
level's middle switch, inner/outer and narrowing 12 + 28 + 35 -> 7 + 9 + 15 sparse LUs, the same root.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from samara_nlp.core import EquilibriumSystem
from samara_nlp.core.assembly import ElementGroup, assemble, one_per_column

from samara_nlp.mechanics.cords import smooth_ramp

from .components import PointKernel, body_axes, cord_constants, cord_elements

TAU_SCALE = 1e-4        # a typical taut strain: tau and its equation are scaled by L0 x this


def _delta_physics(st):
    """The lifted cord's force less the model's (the lifted residual is the model's plus these)."""
    def physics(pts, fr, d, P, tau):
        L0, k = cord_constants(st, d, P)
        dv = pts[1] - pts[0]
        L = ca.sqrt(ca.dot(dv, dv))
        to, res = P["homotopy.tension_only"], P["fabric.compressive_stiffness_ratio"]
        model = smooth_ramp(L - L0, P["fabric.slack_strain_width"] * L0)
        f = k * to * (1 - res) * (tau - model) * dv / L
        return [f, -f]
    return physics


def _complementarity_physics(st):
    def physics(pts, fr, d, P, tau):
        L0, _ = cord_constants(st, d, P)
        e = ca.norm_2(pts[1] - pts[0]) - L0
        w = P["fabric.slack_strain_width"] * L0
        return [(tau * (tau - e) - w * w / 4) / (L0 * TAU_SCALE)]
    return physics


def _lifted_groups(st):
    """(the cords' force groups, their complementarity groups, L0 coefficients (a, b) of each cord)."""
    els = cord_elements(st)
    by_kind = {}
    for i, (points, data) in enumerate(els):
        by_kind.setdefault(tuple(st.point(r, k)[0] for r, k in points), []).append((i, points, data))
    forces, comps = [], []
    for kinds, items in by_kind.items():
        label = "_".join(kinds)
        fk = PointKernel(st, f"cord_lifted_{label}", kinds, 5, _delta_physics(st), (True, True), local=1)
        ck = PointKernel(st, f"cord_complementarity_{label}", kinds, 5, _complementarity_physics(st), None,
                         local=1)
        tau = np.array([st.nx + i for i, _, _ in items], int)[:, None]
        for pk, group in ((fk, forces), (ck, comps)):
            dofs, rows, data = pk.elements(st, [pts for _, pts, _ in items], [d for _, _, d in items])
            group.append(ElementGroup(pk.kernel, np.hstack([dofs, tau]), rows if pk is fk else tau, data,
                                      body_axes(st) if pk.body else None))
    ab = np.array([data[:2] for _, data in els], float)
    return forces, comps, ab


def lifted_template(system):
    """The lifted system of a cord-net structure: the model's (r, J) called, plus the cords' lifted
    forces less the model's and their complementarity rows (built once per structure)."""
    g = system.graph
    if "_lifted" in g.__dict__:
        return g.__dict__["_lifted"]
    from .model import residual_names, unknown_names
    st = system.info["structure"]
    m = len(cord_elements(st))
    nx, n = st.nx, st.nx + m
    X = ca.MX.sym("q", n)
    p = ca.MX.sym("p", len(st.p_names))
    deltas, comps, ab = _lifted_groups(st)
    r, J, r_J = assemble(X, p, deltas + comps, n)
    P = dict(zip(st.p_names, range(len(st.p_names))))
    L0 = ca.mtimes(ca.DM(ab), ca.vertcat(p[P["wing.span"]], p[P["wing.chord"]]))
    xsc, rsc = g.scales(p)
    names = unknown_names(st), residual_names(st)
    lifted = EquilibriumSystem(
        f"{st.name()}[lifted cords]", X, p, r, jacobian=J, jacobian_residual=r_J, base=system,
        x_names=names[0] + [f"cord[{i}].tau" for i in range(m)], p_names=list(st.p_names),
        r_names=names[1] + [f"cord[{i}].complementarity" for i in range(m)],
        x_scale=ca.vertcat(xsc, L0 * TAU_SCALE), r_scale=ca.vertcat(rsc, L0 * TAU_SCALE),
        x0=np.zeros(n), p0=np.zeros(len(st.p_names)), info={"local_unknowns": m})
    # the cords' elongations e = L - L0 (in the taus' order) and rest lengths, for the start tau = ramp(e)
    x = ca.MX.sym("q", nx)
    vals, where = [], []
    for grp, kinds in zip(comps, _comp_kinds(st)):
        ek = PointKernel(st, f"cord_elongation_{'_'.join(kinds)}", kinds, 5, _elongation, None).kernel
        vals.append(ca.vec(ElementGroup(ek, grp.dofs[:, :-1], grp.rows, grp.data).evaluate(x, p)))
        where.append(grp.rows.ravel() - nx)
    w = np.concatenate(where)
    S = one_per_column(m, w)
    elong = ca.Function("cord_elongations", [x, p], [ca.mtimes(S, ca.vertcat(*vals)), L0])
    g.__dict__["_lifted"] = lifted, elong
    return lifted, elong


def _comp_kinds(st):
    """The point kinds of each lifted group, in :func:`_lifted_groups`' order."""
    seen = []
    for points, _ in cord_elements(st):
        k = tuple(st.point(r, c)[0] for r, c in points)
        if k not in seen:
            seen.append(k)
    return seen


def _elongation(pts, fr, d, P):
    L0 = d[0] * P["wing.span"] + d[1] * P["wing.chord"]
    return [ca.norm_2(pts[1] - pts[0]) - L0]


def lift(system):
    """(the lifted system at ``system``'s parameters and hints, up, down) for a cord net; the system
    itself otherwise (the membranes' triangles keep the model's Newton)."""
    st = system.info.get("structure")
    if st is None or st.membrane != "cord_net":
        return system, lambda x, p: x, lambda x: x
    lifted, elong = lifted_template(system)
    nx = system.nx
    iw = system.p_index("fabric.slack_strain_width")

    def up(x, p):
        e, L0 = (np.asarray(v, float).ravel() for v in elong(x[:nx], p))
        w = p[iw] * L0
        return np.concatenate([x, 0.5 * (e + np.sqrt(e * e + w * w))])

    def down(X):
        return np.asarray(X, float)[:nx].copy()

    x_lb = np.concatenate([system.x_lb, np.zeros(lifted.nx - nx)])
    x_ub = np.concatenate([system.x_ub, np.full(lifted.nx - nx, np.inf)])
    out = lifted.replace(p0=system.p0, x0=up(system.x0, system.p0), case=system.case, hints=system.hints,
                         x_lb=x_lb, x_ub=x_ub)
    out.info = dict(system.info, local_unknowns=lifted.nx - nx)
    return out, up, down
