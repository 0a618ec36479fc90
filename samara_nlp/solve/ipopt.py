"""IPOPT feasibility formulation for bounded or hard starts.

Variables are the scaled unknowns ``z = x / x_scale`` within their bounds;
the scaled residuals are equality constraints and the objective is a small
proximal term that picks, among nearby roots, the one closest to the start
(it vanishes at a root, so it does not bias the answer's residual). IPOPT
gets the exact Hessian of the Lagrangian from the graph. The NLP solver is
built once per system structure; parameters enter as NLP parameters.
"""
from __future__ import annotations

from ..numerics import TOLERANCE

import casadi as ca
import numpy as np

from .newton import finish, newton

_OPTS = {"ipopt.print_level": 0, "print_time": False, "show_eval_warnings": False, "ipopt.sb": "yes", "calc_lam_p": False, "calc_lam_x": False,
         "ipopt.tol": 1e-12, "ipopt.constr_viol_tol": 1e-11, "ipopt.max_iter": 500}


def _nlp(system, max_iter):
    g = system.graph
    cache = g.__dict__.setdefault("_ipopt", {})
    if max_iter not in cache:
        sym = ca.SX if isinstance(g.x_sym, ca.SX) else ca.MX
        z = sym.sym("z", g.nx)
        p = sym.sym("p", g.np_)
        z0 = sym.sym("z0", g.nx)
        w = sym.sym("w")
        xs, rs = g.scales(p)
        xs, rs = ca.fabs(xs), ca.fabs(rs)
        x = z * xs
        r = g.residual(x, p) / rs
        f = 0.5 * w * ca.sumsqr(z - z0)
        nlp = {"x": z, "p": ca.vertcat(p, z0, w), "f": f, "g": r}
        cache[max_iter] = ca.nlpsol("feasibility", "ipopt", nlp, dict(_OPTS, **{"ipopt.max_iter": int(max_iter)}))
    return cache[max_iter]


def ipopt(system, x0=None, p=None, *, tol=TOLERANCE, max_iter=500, proximal=1e-8, polish=True):
    p = system.p0 if p is None else np.asarray(p, float)
    x0 = (system.x0 if x0 is None else np.asarray(x0, float)).astype(float)
    xs, _ = system.scales(p)
    solver = _nlp(system, max_iter)
    z0 = x0 / xs
    lbz = np.where(np.isfinite(system.x_lb), system.x_lb / xs, -np.inf)
    ubz = np.where(np.isfinite(system.x_ub), system.x_ub / xs, np.inf)
    res = solver(x0=np.clip(z0, lbz, ubz), p=np.concatenate([p, z0, [proximal]]), lbx=lbz, ubx=ubz, lbg=0, ubg=0)
    stats = solver.stats()
    it = int(stats.get("iter_count", 0))
    x = np.asarray(res["x"], float).reshape(-1) * xs
    message = "converged" if stats.get("success") else f"IPOPT: {stats.get('return_status', 'failed')}"
    sol = finish(system, x, p, "ipopt", it, message, tol)
    if polish and not sol.converged and np.all(np.isfinite(x)) and it < max_iter:
        # IPOPT stops at its own tolerance; a few exact Newton steps finish the job (within the cap)
        pol = newton(system, x, p, tol=tol, max_iter=min(10, max_iter - it))
        if pol.converged:
            pol.method, pol.iterations = "ipopt+newton", it + pol.iterations
            return pol
    return sol
