"""Damped Newton on the exact sparse Jacobian of an equilibrium system.

The iteration is the engine's one kernel (:mod:`samara_nlp.numerics.newton`);
here it is given the system's residual and Jacobian from the graph, the
merit ``|r / r_scale|^2 / 2`` (so the scaled residual decides convergence),
the bounds on ``x`` and, for the full-system solve, the watchdog. The
Jacobian itself is factorised unscaled (:mod:`samara_nlp.numerics.linalg`),
and the result is always re-checked by :func:`finish`.
"""
from __future__ import annotations

from ..numerics import TOLERANCE

import numpy as np

from ..numerics.linalg import DENSE_LIMIT, DenseSolve, factory_for
from ..numerics.newton import NewtonOptions
from ..numerics.newton import newton as newton_kernel
from .result import Solution, worst_text


class _Unscaled:
    """Solves J d = -r for the scaled residual f = r / r_scale: J is factorised as it is."""

    __slots__ = ("lu", "rs")

    def __init__(self, lu, rs):
        self.lu, self.rs = lu, rs

    @property
    def singular(self):
        return self.lu.singular

    def solve(self, f, trans=False):
        return self.lu.solve(f * self.rs)


class SystemNewton:
    """An equilibrium system at fixed parameters, as the Newton kernel sees it.

    Evaluation goes through buffers (no DM objects, no Python lists); the
    sparse Jacobian's pattern and its fill-reducing order are computed once
    per graph (:class:`~samara_nlp.numerics.linalg.SparseFactory`).
    """

    def __init__(self, system, p, r_scale=None):
        self.g = system.graph
        self.p = np.asarray(p, float)
        self.rs = system.scales(self.p)[1] if r_scale is None else r_scale
        self.sparse = system.nx > DENSE_LIMIT
        self.fast = self.g.fast_newton
        self.jpat = self.fast.patterns[1]
        if self.sparse:
            cache = self.g.__dict__
            if "_lu_factory" not in cache:
                # a lifted system's local unknowns are eliminated from each step
                cache["_lu_factory"] = factory_for(self.jpat.shape, self.jpat.row, self.jpat.colind,
                                                   system.info.get("local_unknowns", 0))
            self.factory = cache["_lu_factory"]

    def jacobian_lu(self, nz, refine=True):
        if self.sparse:
            return self.factory.factor(nz, refine=refine)
        return DenseSolve(self.jpat.dense(nz))

    def linearize(self, x):
        r, nz = self.fast(x, self.p)
        f = r / self.rs
        if not np.all(np.isfinite(f)) or not np.all(np.isfinite(nz)):
            return f if np.all(np.isfinite(f)) else np.full_like(f, np.nan), None, nz
        # Newton directions: no refinement step (at 80 x 40 one SuperLU solve saved per step)
        return f, _Unscaled(self.jacobian_lu(nz, refine=False), self.rs), nz

    def residual(self, x):
        return self.g.fast_residual(x, self.p)[0] / self.rs


FAST_LIMIT = 200          # unknowns up to which a warm start first tries CasADi's own Newton loop


def _rootfinder(system, tol, max_iter):
    """CasADi's rootfinder (its C++ Newton loop, no line search) on the scaled residual, with the
    parameters symbolic: built once per graph and tolerance, never per parameter value."""
    import casadi as ca

    g = system.graph
    cache = g.__dict__.setdefault("_rootfinder", {})
    key = (float(tol), int(max_iter))
    if key not in cache:
        sym = ca.SX if isinstance(g.x_sym, ca.SX) else ca.MX
        X, P = sym.sym("x", g.nx), sym.sym("p", g.np_)
        _, rs = g.scales(P)
        F = ca.Function("scaled_residual", [X, P], [g.residual(X, P) / ca.fabs(rs)])
        cache[key] = ca.rootfinder("newton_c", "newton", F, {"line_search": False, "abstol": float(tol),
                                                               "max_iter": int(max_iter), "error_on_fail": False})
    return cache[key]


def fast_newton(system, x0, p=None, *, tol=TOLERANCE, max_iter=20):
    """Undamped Newton in CasADi's own loop from a start near a root (a warm start); ``None`` unless
    the re-checked result is a root within the bounds. Where it fails, the damped Newton of
    :func:`newton` (with its diagnostics) is the one to run."""
    p = system.p0 if p is None else np.asarray(p, float)
    x0 = np.asarray(x0, float)
    if system.nx > FAST_LIMIT or not np.all(np.isfinite(x0)):
        return None
    rf = _rootfinder(system, tol, max_iter)
    try:
        x = np.asarray(rf(x0, p), float).reshape(-1)
    except RuntimeError:
        return None
    if not np.all(np.isfinite(x)) or np.any(x < system.x_lb) or np.any(x > system.x_ub):
        return None
    st = rf.stats()
    it = int(st.get("iter_count", 0) or 0)
    sol = finish(system, x, p, "newton (casadi)", it, "converged", tol, it + 1, it)
    return sol if sol.converged else None


def newton(system, x0=None, p=None, *, tol=TOLERANCE, max_iter=50, min_step=1e-10,
           armijo=1e-4, max_step=None, stall=8, watchdog=0, warm=False, chords=0, verbose=False) -> Solution:
    """Solve ``system`` from ``x0`` at parameters ``p`` (defaults: the system's).

    Stops early, as a failure, when the residual has fallen by less than 1 %
    over ``stall`` iterations (tiny accepted steps along a near-singular
    direction make no progress). ``watchdog`` relaxed full steps are allowed
    before the merit must have fallen (see :mod:`samara_nlp.numerics.newton`).
    ``warm``: the start is near a root (a sweep's neighbour, a predictor):
    small systems first try :func:`fast_newton`. ``chords``: up to this many chord steps per factorisation
    of a sparse system (``reuse`` of :mod:`samara_nlp.numerics.newton`), for a start step that asks.
    """
    p = system.p0 if p is None else np.asarray(p, float)
    x = (system.x0 if x0 is None else np.asarray(x0, float)).astype(float)
    if warm:
        sol = fast_newton(system, x, p, tol=tol)
        if sol is not None:
            return sol
    xs, _ = system.scales(p)
    opts = NewtonOptions(tol=tol, max_iter=max_iter, min_step=min_step, armijo=armijo, max_step=max_step,
                         stall=stall, watchdog=watchdog, keep_best=True, factor_at_root=False,
                         reuse=chords if system.nx > DENSE_LIMIT else 0,
                         label=f"newton[{system.name}]")
    res = newton_kernel(SystemNewton(system, p), x, opts, lb=system.x_lb, ub=system.x_ub, x_scale=xs)
    return finish(system, res.x, p, "newton", res.iterations, res.message, tol, res.n_residual, res.n_jacobian,
                  res.history)


def finish(system, x, p, method, iterations, message, tol, n_res=0, n_jac=0, history=(), *,
           stability=True) -> Solution:
    """Re-check the residual at ``x`` and build the :class:`Solution` (``stability``: assess a converged
    small or dynamic system's stability here; a caller holding the Jacobian's factors does it itself)."""
    _, rs = system.scales(p)
    r = system.eval_residual(x, p)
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
        text = worst_text(system.r_names, r, s)
        msg = (f"not converged ({what}) after {iterations} iterations: " + (
            f"{text}" if not finite else f"scaled residual {norm:.3g} > {tol:g}; worst: {text}"))
    try:
        y = system.eval_outputs(x, p) if finite else {k: float("nan") for k in system.y_names}
    except Exception:  # outputs may be undefined where the residual is
        y = {k: float("nan") for k in system.y_names}
    sol = Solution(
        converged=converged, x=dict(zip(system.x_names, map(float, x))), outputs=y, iterations=iterations,
        residual_norm=norm, method=method, message=msg, x_vec=np.asarray(x, float).copy(),
        p_vec=np.asarray(p, float).copy(), residuals=dict(zip(system.r_names, map(float, r))), worst=worst,
        residual_evaluations=n_res, jacobian_evaluations=n_jac, tolerance=tol, history=list(history))
    if stability and converged and (system.nx <= DENSE_LIMIT or getattr(system, "dynamics", None) is not None):
        attach_stability(sol, system)     # small systems here; large ones once, at the end of solve()
    return sol


def attach_stability(sol, system, lu=None):
    """``sol`` (converged) with its stability by the model's criterion (:mod:`.stability`), computed once."""
    from .stability import assess

    if sol.converged and sol.stability_criterion is None:
        sol.set_stability(assess(system, sol.x_vec, sol.p_vec, lu=lu))
    return sol


