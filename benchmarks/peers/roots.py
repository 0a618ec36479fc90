"""Root-finding peers on an equilibrium system's scaled residual r(x, p) / r_scale, from one start.

casadi.rootfinder with its Newton plugin (no line search: CasADi's own C++
loop) and KINSOL, and scipy.optimize.root (MINPACK hybrj) with the exact
dense Jacobian. Each is built once (the build time returned apart) and
then timed on the solve alone.
"""
from __future__ import annotations

import time

import casadi as ca
import numpy as np

PEERS = ("rootfinder-newton", "rootfinder-kinsol", "scipy-root-hybr")


def build(system, p, peer, tol=1e-10):
    """A solver ``x0 -> (x, iterations, residual evaluations)`` and its build time in s."""
    g = system.graph
    _, rs = system.scales(p)
    X = ca.SX.sym("x", system.nx) if isinstance(g.x_sym, ca.SX) else ca.MX.sym("x", system.nx)
    t0 = time.perf_counter()
    F = g.residual(X, ca.DM(p)) / ca.DM(rs)
    if peer == "scipy-root-hybr":
        from scipy.optimize import root

        from samara_nlp.numerics.bridge import FastFunction
        fr = FastFunction(ca.Function("r", [X], [ca.densify(F)]))
        fj = FastFunction(ca.Function("J", [X], [ca.densify(ca.jacobian(F, X))]))
        n = system.nx

        def run(x0):
            res = root(lambda v: fr(v)[0], x0, jac=lambda v: fj(v)[0].reshape(n, n, order="F"), method="hybr",
                       options={"xtol": 1e-14, "maxfev": 200 * n})
            return res.x, int(getattr(res, "njev", 0)), int(res.nfev)
        return run, time.perf_counter() - t0
    plugin = peer.split("-")[1]
    d = ca.SX.sym("d") if isinstance(X, ca.SX) else ca.MX.sym("d")
    opts = ({"line_search": False, "abstol": tol, "max_iter": 50} if plugin == "newton"
            else {"abstol": tol, "strategy": "none", "max_iter": 50})
    rf = ca.rootfinder("rf", plugin, ca.Function("g", [X, d], [F]), opts)

    def run(x0):
        try:
            x = np.asarray(rf(x0, 0), float).reshape(-1)
        except RuntimeError:            # CasADi raises when its solver fails
            x = np.full(system.nx, np.nan)
        st = rf.stats()
        it = int(st.get("iter_count", 0) or 0)
        return x, it, int(st.get("n_call_g", it) or it)
    return run, time.perf_counter() - t0
