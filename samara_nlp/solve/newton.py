"""Damped Newton on the exact sparse Jacobian, with a backtracking line search.

The merit function is half the squared norm of the scaled residual
``r_i / r_scale_i``; the Newton direction is a descent direction for it, so
an Armijo backtracking search either makes progress or stops with an honest
failure. Bounds on ``x`` are kept by a fraction-to-the-boundary rule.

A watchdog (Chamberlain, Powell, Lemarechal & Pedersen, Math. Prog. Study
16, 1982) lets a full step that raises the merit through, and up to
``watchdog`` more: on badly conditioned problems (the decelerator's
stiff cords) the full Newton step often climbs out of a narrow valley
before it converges, where a monotone search would crawl. If the merit has
not fallen below the reference by then, the iteration returns to the
reference point and backtracks along its direction as usual. ``solve``
uses it for the full-system Newton; the inner solves of the other methods
keep the monotone search, so their paths do not change.
"""
from __future__ import annotations

import numpy as np

from .result import Solution

DENSE_LIMIT = 200  # above this many unknowns the linear solve is a sparse LU (SuperLU, minimum-degree ordering)

# Partial pivoting only where a diagonal pivot is below this fraction of its
# column's largest entry. SuperLU's default (1.0, always the largest) undoes the
# minimum-degree ordering: at the decelerator's 80 x 40 inner problem a
# factorisation takes 7.5 s at 0.1, 188 ms at 0.01 and 93 ms at 0.001, for the
# same residual of the solve. One step of iterative refinement guards the rest.
DIAG_PIVOT_THRESHOLD = 1e-3


class _Factor:
    """SuperLU factors with one step of iterative refinement in ``solve``."""

    def __init__(self, A):
        import scipy.sparse.linalg as spla

        self.A = A.tocsc()
        self.lu = spla.splu(self.A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=DIAG_PIVOT_THRESHOLD)

    def solve(self, b):
        x = self.lu.solve(b)
        res = b - self.A @ x
        if np.linalg.norm(res) > 1e-12 * np.linalg.norm(b):
            x = x + self.lu.solve(res)
        return x


splu = _Factor      # sparse LU of a SciPy matrix (minimum-degree ordering on A^T + A keeps the mesh's fill lowest)


def sparse_lu(J):
    """SuperLU of a CasADi sparse matrix (see :class:`_Factor`)."""
    from .inner_outer import to_scipy
    return splu(to_scipy(J))


def newton(system, x0=None, p=None, *, tol=1e-10, max_iter=50, min_step=1e-10,
           armijo=1e-4, max_step=None, stall=8, watchdog=0, verbose=False) -> Solution:
    """Solve ``system`` from ``x0`` at parameters ``p`` (defaults: the system's).

    Stops early, as a failure, when the residual has fallen by less than 1 %
    over ``stall`` iterations (tiny accepted steps along a near-singular
    direction make no progress).
    """
    p = system.p0 if p is None else np.asarray(p, float)
    x = (system.x0 if x0 is None else np.asarray(x0, float)).astype(float).copy()
    lb, ub = system.x_lb, system.x_ub
    x = np.clip(x, lb, ub)
    xs, rs = system.scales(p)
    g = system.graph
    sparse = system.nx > DENSE_LIMIT
    n_res = n_jac = 0

    def merit_at(xt):
        nonlocal n_res
        n_res += 1
        r = np.asarray(g.residual(xt, p), float).reshape(-1)
        s = r / rs
        return 0.5 * float(s @ s) if np.all(np.isfinite(s)) else np.inf, r

    history = []
    message = ""
    it = 0
    best = (np.inf, x.copy())
    watch = None
    while True:
        r, J = g.newton_data(x, p)
        r = np.asarray(r, float).reshape(-1)
        dx = None
        if sparse:
            try:
                dx = -sparse_lu(J).solve(r)
            except RuntimeError:           # exactly singular
                dx = np.full_like(r, np.nan)
        else:
            J = np.asarray(J.full(), float)
        n_res += 1
        n_jac += 1
        s = r / rs
        if not np.all(np.isfinite(s)):
            message = "the residual is not finite at the start" if it == 0 else "the residual became non-finite"
            break
        norm = float(np.max(np.abs(s))) if s.size else 0.0
        history.append(norm)
        m0 = 0.5 * float(s @ s)
        if m0 < best[0]:
            best = (m0, x.copy())
        if verbose:
            print(f"  newton {it:3d}  |r|_inf(scaled) = {norm:.3e}")
        if norm <= tol:
            message = "converged"
            break
        if it >= max_iter:
            message = f"no convergence in {max_iter} iterations"
            break
        if stall and it >= stall and norm > 0.99 * history[-1 - stall]:
            message = f"stalled: the residual fell by less than 1 % in {stall} iterations"
            break
        if dx is None:
            try:
                dx = -np.linalg.solve(J, r)
            except np.linalg.LinAlgError:
                dx = -np.linalg.lstsq(J, r, rcond=None)[0]
        if not np.all(np.isfinite(dx)):
            message = "the Jacobian is singular at the current point"
            break
        # longest step that keeps the bounds (fraction to the boundary)
        t = 1.0
        with np.errstate(divide="ignore", invalid="ignore"):
            up = np.where(dx > 0, (ub - x) / dx, np.inf)
            dn = np.where(dx < 0, (lb - x) / dx, np.inf)
        t_bound = float(np.min(np.concatenate([up, dn, [np.inf]])))
        if np.isfinite(t_bound):
            t = min(t, 0.995 * t_bound)
        if max_step is not None:
            big = float(np.max(np.abs(dx / xs)))
            if big > max_step:
                t = min(t, max_step / big)
        if watch is not None and m0 <= (1.0 - 2.0 * armijo * watch[3]) * watch[1]:
            watch = None                    # the relaxed steps paid off
        if watch is None and watchdog and t == 1.0:
            xt = np.clip(x + dx, lb, ub)
            mt, _ = merit_at(xt)
            if mt <= (1.0 - 2.0 * armijo) * m0:
                x = xt
                it += 1
                continue
            if np.isfinite(mt):
                watch = (x.copy(), m0, dx.copy(), t, 0)     # reference point, merit, direction, step, relaxed steps
                x = xt
                it += 1
                continue
            t *= 0.5                        # the full step is already known to fail
        elif watch is not None:
            if watch[4] + 1 < watchdog:
                xt = np.clip(x + t * dx, lb, ub)
                mt, _ = merit_at(xt)
                if np.isfinite(mt):
                    watch = watch[:4] + (watch[4] + 1,)
                    x = xt
                    it += 1
                    continue
            # back to the reference point and an ordinary backtracking search along its direction
            x, m0, dx, t = watch[0], watch[1], watch[2], watch[3] * 0.5
            watch = None
        accepted = False
        while t >= min_step:
            xt = np.clip(x + t * dx, lb, ub)
            mt, _ = merit_at(xt)
            if mt <= (1.0 - 2.0 * armijo * t) * m0:
                accepted = True
                break
            t *= 0.5
        if not accepted:
            message = "the line search found no step that reduces the residual (a local minimum of |r|, or a poor start)"
            break
        x = xt
        it += 1
    if message != "converged":  # report the best point seen, not the last
        last = 0.5 * float(s @ s) if np.all(np.isfinite(s)) else np.inf
        if best[0] < last:
            x = best[1]
    return finish(system, x, p, "newton", it, message, tol, n_res, n_jac, history)


def finish(system, x, p, method, iterations, message, tol, n_res=0, n_jac=0, history=()) -> Solution:
    """Re-check the residual at ``x`` and build the :class:`Solution`."""
    _, rs = system.scales(p)
    r = np.asarray(system.residual(x, p), float).reshape(-1)
    s = r / rs
    finite = bool(np.all(np.isfinite(s)))
    norm = float(np.max(np.abs(s))) if (s.size and finite) else (0.0 if finite else float("nan"))
    converged = finite and norm <= tol
    order = np.argsort(-np.nan_to_num(np.abs(s), nan=np.inf))
    worst = [(system.r_names[i], float(r[i]), float(s[i])) for i in order[:5]]
    if converged:
        msg = f"converged in {iterations} iterations, scaled residual {norm:.2e}"
    else:
        what = message or "not converged"
        if message == "converged":  # the solver's own test passed but the re-check did not
            what = "the solver reported success but the re-checked residual is above tolerance"
        msg = (f"not converged ({what}) after {iterations} iterations: scaled residual {norm:.3g} > {tol:g}; "
               "worst: " + ", ".join(f"{n} = {raw:.3g} (scaled {sc:.2g})" for n, raw, sc in worst[:3]))
    try:
        y = system.eval_outputs(x, p) if finite else {k: float("nan") for k in system.y_names}
    except Exception:  # outputs may be undefined where the residual is
        y = {k: float("nan") for k in system.y_names}
    return Solution(
        converged=converged, x=dict(zip(system.x_names, map(float, x))), outputs=y, iterations=iterations,
        residual_norm=norm, method=method, message=msg, x_vec=np.asarray(x, float).copy(),
        p_vec=np.asarray(p, float).copy(), residuals=dict(zip(system.r_names, map(float, r))), worst=worst,
        residual_evaluations=n_res, jacobian_evaluations=n_jac, tolerance=tol, history=list(history))
