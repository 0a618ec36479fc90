"""Derivative checks: the graph's exact Jacobians against central differences.

Finite differences appear here only, to test the engine; the engine itself
never uses them.
"""
from __future__ import annotations

import numpy as np


def fd_jacobian(fun, x, *, scale=None, rel_step=1e-6):
    """Central-difference Jacobian of ``fun`` (array -> array) at ``x``."""
    x = np.asarray(x, float)
    scale = np.ones_like(x) if scale is None else np.asarray(scale, float)
    f0 = np.asarray(fun(x), float).reshape(-1)
    J = np.empty((f0.size, x.size))
    for j in range(x.size):
        h = rel_step * max(abs(x[j]), abs(scale[j]), 1e-12)
        e = np.zeros_like(x)
        e[j] = h
        J[:, j] = (np.asarray(fun(x + e), float).reshape(-1) - np.asarray(fun(x - e), float).reshape(-1)) / (2 * h)
    return J


def check_jacobian(system, x=None, p=None, *, wrt="x", rel_step=(1e-4, 1e-5, 1e-6, 1e-7)):
    """Largest error of the exact dr/dx (or dr/dp) against central differences,
    relative to the largest entry in each row of the scaled Jacobian.

    Central differences trade truncation against round-off, and the best
    step differs between entries; with several steps, each entry is compared
    with its closest difference quotient (a wrong derivative is wrong at
    every step). Returns ``(error, exact, approx)``.
    """
    if not isinstance(rel_step, (int, float)):
        best = None
        for h in rel_step:
            err, exact, approx = check_jacobian(system, x, p, wrt=wrt, rel_step=h)
            if best is None:
                best = [exact, approx, np.abs(exact - approx)]
            else:
                closer = np.abs(exact - approx) < best[2]
                best[1] = np.where(closer, approx, best[1])
                best[2] = np.minimum(best[2], np.abs(exact - approx))
        return _relative_error(system, best[0], best[1], p, wrt), best[0], best[1]
    x = system.x0 if x is None else np.asarray(x, float)
    p = system.p0 if p is None else np.asarray(p, float)
    xs, _ = system.scales(p)
    if wrt == "x":
        exact = np.asarray(system.jacobian(x, p).full(), float)
        approx = fd_jacobian(lambda v: system.eval_residual(v, p), x, scale=xs, rel_step=rel_step)
    else:
        exact = np.asarray(system.jacobian_p(x, p).full(), float)
        # steps relative to each parameter (a 1e-6 kg m^2 inertia needs one), absolute for a zero one
        approx = fd_jacobian(lambda v: system.eval_residual(x, v), p, scale=np.where(p != 0, 0.0, 1.0),
                             rel_step=rel_step)
    return _relative_error(system, exact, approx, p, wrt), exact, approx


def _relative_error(system, exact, approx, p, wrt):
    p = system.p0 if p is None else np.asarray(p, float)
    xs, rs = system.scales(p)
    col = xs if wrt == "x" else np.maximum(np.abs(p), 1e-12)
    se, sa = exact * col / rs[:, None], approx * col / rs[:, None]
    # a row whose derivatives are all round-off (1e-10 of the largest scaled entry) is not compared relatively
    floor = 1e-10 * float(np.max(np.abs(se))) if se.size else 0.0
    row = np.maximum(np.max(np.abs(se), axis=1, keepdims=True), max(floor, 1e-300))
    return float(np.max(np.abs(se - sa) / row)) if se.size else 0.0
