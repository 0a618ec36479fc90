"""The global Newton homotopy, followed by pseudo-arclength path following.

H(x, t) = r(x, p) - (1 - t) r(x0, p) is solved by the start x0 at t = 0
and by the equilibrium at t = 1. Following the curve H = 0 by
pseudo-arclength (the engine's path follower, exact Jacobians) passes
turning points in t that stop a natural-parameter homotopy or a damped
Newton iteration near a nearly singular Jacobian. The curve may also turn
back or run away: then the method fails honestly, and the next method is
tried.
"""
from __future__ import annotations

from ..numerics import TOLERANCE

import casadi as ca
import numpy as np

from ..numerics.arclength import Entry, PathError, PathOptions, first_tangent, follow, problems, start_point
from .newton import finish, newton


def global_homotopy(system, x0=None, p=None, *, tol=TOLERANCE, max_steps=400, t_min=-1.0, max_iter=None):
    """The path of r(x) - (1 - t) r(x0) from t = 0 to 1, then Newton; ``max_iter`` caps each corrector and the
    final Newton (a case's max_iterations)."""
    cap = (lambda k: k) if max_iter is None else (lambda k: max(0, min(k, int(max_iter))))
    p = system.p0 if p is None else np.asarray(p, float)
    x0 = (system.x0 if x0 is None else np.asarray(x0, float)).astype(float)
    r0 = system.eval_residual(x0, p)
    if not np.all(np.isfinite(r0)):
        return finish(system, x0, p, "global homotopy", 0, "the residual is not finite at the start", tol)
    X = ca.MX.sym("x", system.nx)
    T = ca.MX.sym("t")
    H = ca.Function("H", [X, T], [system.residual(X, ca.DM(p)) - (1 - T) * ca.DM(r0)])
    xs, rs = system.scales(p)
    prob = problems.get(H, xs, rs)
    try:
        u, it0 = start_point(prob, x0, 0.0, tol)
        t, lu, tau, nz = first_tangent(prob, u, 0.0, None, +1)
    except PathError as exc:
        return finish(system, x0, p, "global homotopy", 0, f"the homotopy could not start: {exc}", tol)
    first = Entry(np.concatenate([u, [0.0]]), t, dict(p=0.0, label="start"), lu, tau, nz)
    entries, stop, _ = follow(prob, first, t_min, 1.0, PathOptions(ds=0.01, ds_min=1e-10, ds_max=0.2,
                                                                    max_steps=max_steps, tol=tol, metric="euclidean",
                                                                    max_corrector=max(1, cap(7))))
    y_end = entries[-1].y
    x_end = prob.x_of(y_end)
    if y_end[-1] < 1.0 - 1e-12:
        return finish(system, x_end, p, "global homotopy", len(entries),
                      f"the homotopy path did not reach t = 1 ({stop}; t = {y_end[-1]:.3g})", tol)
    sol = newton(system, x_end, p, tol=tol, max_iter=cap(10))
    sol.method = f"global homotopy ({len(entries)} points) + newton"
    sol.iterations += len(entries)
    return sol
