"""Solving an equilibrium near a converged neighbour: what sweeps, the reduced-space
optimiser, uncertainty sampling and fits share.

From a converged neighbour (p_s, x_s):

1. Newton from the first-order prediction ``x_s - J^-1 Jp (p - p_s)`` (one
   linear solve with the exact Jacobians), then from x_s itself;
2. failing that, continuation (:func:`samara_nlp.continuation.trace`) along
   the straight segment from p_s to p, and Newton at exactly p from the end
   of the branch;
3. only a point with no converged neighbour (or whose only start is the
   case's own equilibrium) gets the case's full solver from its cold start,
   as ``samara solve --set ...`` would.

The result is always that of a Newton re-solve at the exact target
parameters (re-checked residual).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..continuation import trace
from ..core.case import Case
from ..solve import DEFAULTS, solve
from ..solve.derivatives import SingularJacobianError, solution_derivative

@dataclass
class Neighbourhood:
    case: Case
    system: object
    names: list          # swept names in p (the others are structural)
    idx: list            # their indices in p
    span: np.ndarray     # per swept name: the range, for distances


def _predict(system, xs, ps, p):
    """First-order prediction x_s + dx with J dx = -Jp (p - p_s) (exact Jacobians)."""
    dp = p - ps
    if not np.any(dp):
        return xs
    try:
        dx = solution_derivative(system, xs, ps, direction=dp)
    except SingularJacobianError:  # no prediction
        return None
    return xs + dx


def _continue(system, xs, ps, p, tol):
    """Continuation from the converged (x_s, p_s) along p_s + t (p - p_s), t: 0 -> 1.

    Returns (x at t = 1 or None, why it stopped)."""
    g = system.graph
    sym = ca.SX if isinstance(g.x_sym, ca.SX) else ca.MX
    X, T = sym.sym("x", system.nx), sym.sym("t")
    F = ca.Function("segment", [X, T], [g.residual(X, ca.DM(ps) + T * ca.DM(p - ps))])
    x_scale, r_scale = system.scales(ps)
    try:
        br = trace(F, xs, 0.0, 0.0, 1.0, ds=0.05, ds_min=1e-6, ds_max=0.25, max_steps=200, tol=tol,
                   x_scale=np.maximum(x_scale, 1e-300), r_scale=np.maximum(r_scale, 1e-300), detect=False,
                   closed_loop=False)
    except Exception as exc:  # the engine names what failed
        return None, f"continuation failed: {exc}"
    if br.stop_reason == "reached p_max":
        return br.x[-1], br.stop_reason
    t_max = float(np.max(br.p))
    if br.stop_reason == "reached p_min":
        return None, (f"continuation from the nearest converged point turned back at t = {t_max:.4g} of the "
                      "segment to the point (a fold in between)")
    return None, f"continuation from the nearest converged point stopped at t = {t_max:.4g} ({br.stop_reason})"


def solve_near(ctx: "Neighbourhood", values: np.ndarray, starts: list, method, tol_override, tried=None):
    """Solve one point; returns (Solution, how, extra reason). ``tried``, a list,
    receives each attempt and its outcome ("newton: failed", ...)."""
    system = ctx.system
    tried = [] if tried is None else tried
    p = system.p0.copy()
    p[ctx.idx] = values
    notes = []
    best = None

    def keep(sol, how):
        nonlocal best
        tried.append(f"{how}: {'converged' if sol.converged else 'failed'}")
        if best is None or (sol.converged and not best[0].converged) or \
                (not best[0].converged and _norm(sol) < _norm(best[0])):
            best = (sol, how)
        return sol.converged

    near = starts[0] if starts else None
    if near is not None:
        ps, xs, _ = near
        xp = _predict(system, xs, ps, p)
        if xp is not None and keep(solve(system, x0=xp, p=p, method="newton", tol=tol_override, warm=True), "predictor+newton"):
            return best[0], best[1], ""
        if xp is None or np.any(ps != p):
            if keep(solve(system, x0=xs, p=p, method="newton", tol=tol_override, warm=True), "newton"):
                return best[0], best[1], ""
        if np.any(ps != p):
            xc, why = _continue(system, xs, ps, p, _tol(system, tol_override))
            if xc is not None:
                if keep(solve(system, x0=xc, p=p, method="newton", tol=tol_override, warm=True), "continuation+newton"):
                    return best[0], best[1], ""
                notes.append("continuation reached the point but Newton at the exact parameters did not converge")
            else:
                tried.append("continuation: stopped")
                notes.append(why)
    if near is None or near[2]:  # no converged neighbour: the case's own solver from its cold start
        over = {n: _si_text(v, ctx.case.spec.parameter(n).unit) for n, v in zip(ctx.names, values)}
        case_t = ctx.case.with_overrides(over, origin="sweep")
        sol = solve(case_t.spec.build(case_t), method=method, tol=tol_override)
        if keep(sol, f"cold: {sol.method}"):
            return best[0], best[1], ""
        notes.append("cold start failed")
    sol, how = best
    return sol, how, "; ".join(notes)


def _norm(sol):
    v = sol.residual_norm
    return v if (v is not None and math.isfinite(v)) else math.inf


def _tol(system, tol_override):
    if tol_override is not None:
        return float(tol_override)
    return float((system.case.numerics if system.case is not None else {}).get("tolerance", DEFAULTS["tolerance"]))




def _si_text(value, unit):
    return f"{float(value)!r} {unit}".strip()
