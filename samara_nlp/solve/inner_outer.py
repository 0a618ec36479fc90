"""The seed's inner/outer iteration, with exact derivatives.

[decelerator-FE] "Method of Solution": the inner problem holds a few
unknowns (the centerbody angular velocity and sink rate) and solves all the
others; the outer step updates the held unknowns from all N_T equations.
Written with the exact Jacobian, the outer step is Newton on the reduced
equations R(u) = r_released(y(u), u) whose Jacobian is the Schur complement

    S = D - C A^-1 B,    J = [[A, B], [C, D]]  (rows: kept | released,
                                               columns: inner y | held u)

With the problem nearly singular in the held unknowns (the decelerator's
roll and pitch inertias are almost equal), the outer step is a
Levenberg-Marquardt step on R(u) (Marquardt's scaling, adapted damping),
the inner unknowns are predicted to first order (dy = -A^-1 B du) and
re-solved by Newton. It ends with Newton on the full system, so the answer
is a root of the one residual.
"""
from __future__ import annotations

from ..numerics import TOLERANCE

import logging

import numpy as np

from ..numerics.linalg import DENSE_LIMIT, SparseLU, factory_for
from ..numerics.linalg import lu as factor
from .newton import finish, newton

log = logging.getLogger(__name__)


def inner_outer(system, x0=None, p=None, *, hold, release, tol=TOLERANCE, max_outer=40, inner_max_iter=40,
                chords=0, verbose=False):
    """``chords``: chord steps in the inner Newton solves (:func:`~samara_nlp.solve.newton.newton`)."""
    p = system.p0 if p is None else np.asarray(p, float)
    x = (system.x0 if x0 is None else np.asarray(x0, float)).astype(float).copy()
    inner = system.hold(hold, release)
    hi = [system.x_index(n) for n in hold]
    ri = [system.r_index(n) for n in release]
    keep = [i for i in range(system.nx) if i not in hi]
    rk = [i for i in range(system.nx) if i not in ri]
    xs, rs = system.scales(p)
    n_res = n_jac = 0

    def solve_inner(xt):
        nonlocal n_res, n_jac
        sol = newton(inner, xt[keep], np.concatenate([p, xt[hi]]), tol=tol, max_iter=inner_max_iter,
                     chords=chords)
        n_res += sol.residual_evaluations
        n_jac += sol.jacobian_evaluations
        if not sol.converged:
            return None
        out = xt.copy()
        out[keep] = sol.x_vec
        return out

    x1 = solve_inner(x)
    if x1 is None:
        return finish(system, x, p, "inner/outer", 0, "the inner problem did not converge at the start", tol,
                      n_res, n_jac)
    x = x1
    lam = 1e-3
    it = 0
    message = ""
    history = []
    while True:
        r, nz = system.graph.fast_newton(x, p)
        n_res += 1
        n_jac += 1
        R = r[ri] / rs[ri]
        full = np.max(np.abs(r / rs))
        history.append(full)
        log.debug("outer %3d  |R| = %.3e  lambda = %.1e  %s", it, np.max(np.abs(R)), lam,
                  " ".join(f"{system.x_names[i]}={x[i]:.5g}" for i in hi))
        if full <= tol:
            message = "converged"
            break
        if it >= max_outer:
            message = f"no convergence in {max_outer} outer iterations"
            break
        pattern = system.graph.fast_newton.patterns[1]
        if system.nx > DENSE_LIMIT:
            Js = pattern.csc(nz)
            A = Js[rk][:, keep].tocsc()
            B = Js[rk][:, hi].toarray()
            C = Js[ri][:, keep]
            D = Js[ri][:, hi].toarray()
            m = system.info.get("local_unknowns", 0)
            if m:       # a lifted system: its local unknowns eliminated (the held system's factory: one pattern)
                A.sort_indices()
                lu = factory_for(A.shape, A.indices, A.indptr, m).factor(A.data)
            else:
                lu = SparseLU(A)
        else:       # the engine's dense policy (no scipy.sparse for a small problem)
            Js = pattern.dense(nz)
            A, B, C, D = Js[np.ix_(rk, keep)], Js[np.ix_(rk, hi)], Js[np.ix_(ri, keep)], Js[np.ix_(ri, hi)]
            lu = factor(A, once=True)
        try:    # a singular factorisation refuses to solve (asking first would factorise a dense A twice)
            AiB = lu.solve(B)
        except np.linalg.LinAlgError:
            message = "the inner Jacobian is singular"
            break
        S = D - C @ AiB
        Ss = S * xs[hi][None, :] / rs[ri][:, None]
        g = Ss.T @ R
        H = Ss.T @ Ss
        dH = np.diag(np.maximum(np.diag(H), 1e-12 * max(np.max(np.diag(H)), 1e-300)))
        m0 = float(R @ R)
        accepted = False
        while lam < 1e8:
            du = -factor(H + lam * dH, once=True).solve(g) * xs[hi]
            xt = x.copy()
            xt[hi] += du
            xt[keep] -= AiB @ du
            xt = solve_inner(xt)
            if xt is not None:
                rt = system.eval_residual(xt, p)
                n_res += 1
                Rt = rt[ri] / rs[ri]
                if np.all(np.isfinite(Rt)) and float(Rt @ Rt) < m0:
                    x, accepted = xt, True
                    lam = max(lam / 3, 1e-12)
                    break
            lam *= 4
        if not accepted:
            message = "the outer step found no reduction of the released equations"
            break
        it += 1
    return finish(system, x, p, "inner/outer", it, message, tol, n_res, n_jac, history)
