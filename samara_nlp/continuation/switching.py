"""Branch switching at a simple branch point by the algebraic bifurcation equation.

At a simple branch point y* = (x*, p*) of H(y) = r(x, p) = 0 the null space of
H'(y*) = [J, Jp] is spanned by phi1, phi2 and the left null space by psi. The
tangents of the two branches through y* are t = alpha phi1 + beta phi2 with

    a11 alpha^2 + 2 a12 alpha beta + a22 beta^2 = 0,  a_ij = psi^T H''(y*)[phi_i, phi_j]

(Keller 1977; Allgower & Georg 1990, Sec. 8.3; Seydel 2010, Sec. 5.6.2). The
second derivatives are exact (forward-over-forward mode on the CasADi graph).
A simple branch point has a12^2 - a11 a22 > 0: two distinct real roots.
"""
from __future__ import annotations

from ..numerics import TOLERANCE

import numpy as np

from ..numerics.arclength import PathError as ContinuationError, correct as _correct, problems, solve_system, unit as _unit
from .branch import Branch, SpecialPoint, state_columns
from .locate import bp_nullspace, branch_point_system, second_derivative
from .trace import _Extras, trace


def branch_directions(F, bp, *, x_scale=None, r_scale=None, tol=TOLERANCE):
    """The branch point re-converged and both branch tangents from the ABE.

    Returns a dict with ``y`` (scaled point), ``psi``, ``phi`` (2 rows),
    ``coefficients`` (a11, a12, a22), ``t_old``/``t_new`` (unit tangents in
    scaled coordinates; ``t_old`` is the root closer to ``bp.tangent``).
    """
    prob = problems.get(F, x_scale, r_scale)
    n = prob.n
    y0 = prob.to_y(bp.x, bp.p)
    if bp.left_null_vector is not None:
        psi0 = _unit(np.asarray(bp.left_null_vector, float) * prob.rs)
    else:
        psi0 = _unit(np.random.default_rng(3).standard_normal(n))
    z, ok, it, dz, res = solve_system(branch_point_system(prob), np.concatenate([y0, psi0, [0.0]]), (psi0,),
                                       tol=tol, max_iter=25, polish=True)
    if not ok:
        raise ContinuationError(f"the branch point at p = {bp.p:.9g} could not be re-converged "
                                f"(extended-system residual {res:.3g})")
    y, psi = z[:n + 1], _unit(z[n + 1:2 * n + 1])
    if bp.tangent is not None:
        t_hint = _unit(prob.tangent_from_user(bp.tangent))
    else:
        t_hint = _unit(np.random.default_rng(4).standard_normal(n + 1))
    phi1, phi2 = bp_nullspace(prob, y, psi, t_hint)
    d2 = second_derivative(prob)
    u, p = y[:n], y[n]

    def a(v, w):
        return float(psi @ np.asarray(d2(u, p, v, w)).reshape(-1))

    a11, a12, a22 = a(phi1, phi1), a(phi1, phi2), a(phi2, phi2)
    Q = np.array([[a11, a12], [a12, a22]])
    lam, R = np.linalg.eigh(Q)  # lam[0] <= lam[1]
    scale = max(abs(lam[0]), abs(lam[1]), 1e-300)
    if not (lam[0] < -1e-8 * scale and lam[1] > 1e-8 * scale):
        raise ContinuationError(
            f"not a simple branch point: the algebraic bifurcation equation has no two distinct real roots "
            f"(a11={a11:.3g}, a12={a12:.3g}, a22={a22:.3g})")
    # directions in eigen-coordinates (e0, e1): lam0 e0^2 + lam1 e1^2 = 0 -> e0 : e1 = sqrt(lam1) : +-sqrt(-lam0)
    dirs = [R @ np.array([np.sqrt(lam[1]), s * np.sqrt(-lam[0])]) for s in (1.0, -1.0)]
    tangents = [_unit(d[0] * phi1 + d[1] * phi2) for d in dirs]
    align = [abs(float(t @ t_hint)) for t in tangents]
    i_old = int(np.argmax(align))
    return dict(prob=prob, y=y, psi=psi, phi=np.array([phi1, phi2]), coefficients=(a11, a12, a22),
                t_old=tangents[i_old], t_new=tangents[1 - i_old], iterations=it,
                p_error_estimate=abs(float(dz[n])) if dz is not None else float("nan"))


def _orient(t, n, direction):
    if abs(t[n]) > 1e-8 * np.linalg.norm(t):
        return t if t[n] * direction > 0 else -t
    k = int(np.argmax(np.abs(t[:n])))
    return t if t[k] * direction > 0 else -t


def switch_branch(F, bp: SpecialPoint, p_min, p_max, *, direction=+1, ds=0.01, ds_min=1e-8, x_scale=None,
                  r_scale=None, tol=TOLERANCE, record=None, stability=None, max_attempts=8, **trace_kwargs) -> Branch:
    """Trace the other branch through the simple branch point ``bp``.

    The new tangent comes from the algebraic bifurcation equation with exact
    second derivatives (see the module docstring). ``direction`` orients it:
    +1 along increasing p, or, when the new branch is vertical in p (a
    pitchfork), along the increasing largest x-component; call again with
    ``direction=-1`` for the other half. The first point is corrected on the
    hyperplane orthogonal to the new tangent, and is accepted only if its own
    tangent is closer to the new direction than to the old branch's (halving
    ``ds`` otherwise). The result starts at the branch point.
    """
    info = branch_directions(F, bp, x_scale=x_scale, r_scale=r_scale, tol=tol)
    prob = info["prob"]
    n = prob.n
    y0, t_old = info["y"], info["t_old"]
    t_new = _orient(info["t_new"], n, direction)
    e_last = np.zeros(n + 1)
    e_last[n] = 1.0
    h = ds
    first = None
    for _ in range(max_attempts):
        pred = y0 + h * t_new
        out = _correct(prob, pred, t_new, pred, tol, 10)
        if out is not None:
            y1, nz1, lu1, it1 = out
            t1 = _unit(lu1.solve(e_last))
            if abs(t1 @ t_new) > abs(t1 @ t_old) and np.linalg.norm(y1 - pred) <= h:
                first = (y1, t1, it1)
                break
        h *= 0.5
        if h < ds_min:
            break
    if first is None:
        raise ContinuationError(f"branch switching at p = {bp.p:.9g} failed: no corrector point on the new "
                                f"branch (the corrector returned to the old branch or diverged)")
    y1, t1, it1 = first
    if not p_min <= y1[n] <= p_max:
        raise ContinuationError("the first point of the new branch already lies outside [p_min, p_max]")
    rest = trace(F, prob.x_of(y1), float(y1[n]), p_min, p_max, ds=h, ds_min=ds_min, tol=tol,
                 tangent=prob.tangent_to_user(t1), x_scale=x_scale, r_scale=r_scale, record=record,
                 stability=stability, **trace_kwargs)
    # prepend the branch point itself
    _, nz0 = prob.residual_jac(y0[:n], y0[n])
    extras = _Extras(prob, record, stability)(y0, nz0)
    row0 = dict(p=float(y0[n]), step=0, ds=0.0, corrector_iterations=info["iterations"], label="branch_point",
                **extras)
    x0_user = prob.x_of(y0)
    for j, name in enumerate(state_columns(n, trace_kwargs.get("x_names"))):
        row0[name] = float(x0_user[j])
    import pandas as pd     # on first use: commands that only trace never import it

    head = pd.DataFrame([row0])
    pts = rest.points.copy()
    pts.loc[pts.index[0], "label"] = "" if pts["label"].iloc[0] == "start" else pts["label"].iloc[0]
    pts.loc[pts.index[0], "corrector_iterations"] = it1
    table = pd.concat([head, pts], ignore_index=True)[pts.columns]
    bp_new = SpecialPoint("branch_point", float(y0[n]), x0_user, True, info["p_error_estimate"], index=0,
                          tangent=prob.tangent_to_user(t_new), left_null_vector=_unit(info["psi"] / prob.rs),
                          null_vectors=np.array([prob.tangent_to_user(v) for v in info["phi"]]),
                          iterations=info["iterations"],
                          extra={"abe_coefficients": info["coefficients"],
                                 "old_tangent": prob.tangent_to_user(t_old)})
    specials = [bp_new]
    for s in rest.special_points:
        s.index = s.index + 1 if s.index >= 0 else -1
        specials.append(s)
    xs = np.vstack([x0_user[None, :], rest.x])
    tangents = np.vstack([prob.tangent_to_user(t_new)[None, :], rest.tangents])
    stats = dict(rest.stats)
    meta = dict(rest.meta, switched_from=bp)
    return Branch(table, xs, tangents, specials, rest.stop_reason, stats, meta=meta)
