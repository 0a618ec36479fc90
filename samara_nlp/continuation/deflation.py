"""Deflation: several solutions of r(x, p) = 0 at fixed p from one initial guess.

Newton is applied to the deflated residual G(x) = M(x) r(x) with

    M(x) = prod_i (1 / |x - x_i|^power + shift)

over the known roots x_i (Farrell, Birkisson & Funke, SIAM J. Sci. Comput.
37(4), 2015). Its exact Jacobian is the rank-one update M J + r grad(M)^T, so
by Sherman-Morrison the deflated Newton update is the undeflated one rescaled,

    dx = d / (1 - <grad log M, d>),   d = -J^{-1} r,

(Farrell et al. 2015, Sec. 3), with J from the CasADi graph and grad log M in
closed form. A root is accepted only when the UNDEFLATED residual is below
``tol`` and the undeflated Newton update is small, and only if it is not a
duplicate of a known root; only accepted roots are ever deflated.

:func:`deflated_continuation` follows Farrell, Beentjes & Birkisson (2016,
"The computation of disconnected bifurcation diagrams", arXiv:1603.00809):
at each parameter value every known branch is continued by Newton from its
last solution while deflating the solutions already claimed at that value,
then deflation from the previous solutions looks for new branches.
"""
from __future__ import annotations

from ..numerics import TOLERANCE

import time

import numpy as np

from ..numerics.arclength import problems
from ..numerics.newton import NewtonOptions, newton
from .branch import Branch, make_table, state_columns
from .trace import _Extras


class Solutions(list):
    """The distinct converged solutions (user coordinates), with ``attempts`` diagnostics."""

    def __init__(self, items=(), p=None, attempts=None):
        super().__init__(items)
        self.p = p
        self.attempts = list(attempts or [])


def _grad_log_M(u, roots, power, shift):
    g = np.zeros_like(u)
    for r in roots:
        d = u - r
        nd = float(np.linalg.norm(d))
        if nd == 0.0:
            return None
        m = nd ** (-power)
        g += (-power * nd ** (-power - 2) * d) / (m + shift)
    return g


class _Undeflated:
    """r(u, p) at fixed p; the deflation acts on the Newton update (Sherman-Morrison)."""

    def __init__(self, prob, p):
        self.prob, self.p = prob, p

    def linearize(self, u):
        r, nz = self.prob.residual_jac(u, self.p)
        if not np.all(np.isfinite(r)):
            return r, None, None
        return r, self.prob.jac_x_lu(nz), None

    def residual(self, u):
        return self.prob.residual(u, self.p)


def deflated_newton(prob, u0, p, roots, *, power=2, shift=1.0, tol=TOLERANCE, max_iter=50, max_step=None):
    """Newton on M(u) r(u, p) from u0 (scaled). Returns (u, converged, iterations, |r|_inf).

    ``converged`` refers to the undeflated residual and update.
    """
    def deflate_step(u, d):
        g = _grad_log_M(u, roots, power, shift) if roots else np.zeros_like(u)
        if g is None:  # sitting exactly on a deflated root
            return None
        den = 1.0 - float(g @ d)
        return None if abs(den) < 1e-14 else d / den

    res = newton(_Undeflated(prob, p), u0,
                 NewtonOptions(tol=tol, max_iter=max_iter, step_tol=tol, line_search=False, max_step=max_step,
                               label="deflated newton"), step=deflate_step)
    norm = res.norm if np.isfinite(res.norm) else np.inf
    return res.x, res.converged, res.iterations, norm


def _is_duplicate(u, roots, dedup):
    for r in roots:
        if np.max(np.abs(u - r)) <= dedup * (1.0 + np.max(np.abs(r))):
            return True
    return False


def deflate(F, x0, p, *, max_solutions=10, starts=None, known=None, power=2, shift=1.0, tol=TOLERANCE,
            max_iter=50, x_scale=None, r_scale=None, dedup=1e-6, max_step=None, progress=None) -> Solutions:
    """Distinct solutions of ``F(x, p) = 0`` at fixed ``p`` found by deflated Newton.

    From each start (``starts``, default ``[x0]``) Newton on the deflated
    residual is repeated, deflating every root found so far (and the
    ``known`` ones, which are not returned), until it fails or
    ``max_solutions`` roots are found. Returns a :class:`Solutions` list of
    states; ``.attempts`` records each Newton run (start index, converged,
    iterations, residual, outcome: "new", "duplicate" or "not converged").
    ``progress(start, starts, found)`` is called before each start. An
    interrupt (a deferred Ctrl-C) returns the roots found so far, with
    ``.interrupted`` set.
    """
    prob = problems.get(F, x_scale, r_scale)
    n = prob.n
    p = float(p)
    starts = [x0] if starts is None else list(starts)
    known_u = [np.asarray(k, float).reshape(-1) / prob.xs for k in (known or [])]
    found_u = []
    attempts = []
    interrupted = False
    for k, s in enumerate(starts):
        s_u = np.asarray(s, float).reshape(-1) / prob.xs
        if s_u.size != n:
            raise ValueError(f"start {k} has {s_u.size} entries, F expects {n}")
        if progress is not None:
            progress(k, len(starts), len(found_u))
        if _stop_requested():
            interrupted = True
            break
        try:
            while len(found_u) < max_solutions:
                u, ok, it, res = deflated_newton(prob, s_u, p, known_u + found_u, power=power, shift=shift,
                                                 tol=tol, max_iter=max_iter, max_step=max_step)
                if ok:  # re-check on the undeflated residual before anything is deflated
                    r = prob.residual(u, p)
                    ok = bool(np.all(np.isfinite(r)) and np.max(np.abs(r), initial=0.0) <= tol)
                if not ok:
                    attempts.append(dict(start=k, converged=False, iterations=it, residual=res,
                                         outcome="not converged"))
                    break
                if _is_duplicate(u, known_u + found_u, dedup):
                    attempts.append(dict(start=k, converged=True, iterations=it, residual=res,
                                         outcome="duplicate"))
                    break
                found_u.append(u)
                attempts.append(dict(start=k, converged=True, iterations=it, residual=res, outcome="new"))
        except KeyboardInterrupt:   # keep the roots found so far
            interrupted = True
            break
        if len(found_u) >= max_solutions:
            break
    out = Solutions([u * prob.xs for u in found_u], p=p, attempts=attempts)
    out.interrupted = interrupted
    return out


def _stop_requested():
    from ..numerics.interrupt import requested
    return requested()


def deflated_continuation(F, x0, p_values, *, max_branches=10, starts=None, power=2, shift=1.0, tol=TOLERANCE,
                          max_iter=50, x_scale=None, r_scale=None, record=None, stability=None,
                          x_names=None, dedup=1e-6, max_step=None) -> list[Branch]:
    """Deflated continuation over the given parameter values (Farrell, Beentjes & Birkisson 2016).

    Returns one :class:`Branch` per solution branch found, each with the
    points at the parameter values where it was followed. Branches that are
    not connected to the start are discovered by deflation from the
    solutions at the previous value. A branch ends where Newton from its last
    solution fails (e.g. past a fold); no special points are detected here.
    """
    t0 = time.perf_counter()
    prob = problems.get(F, x_scale, r_scale)
    n = prob.n
    extras = _Extras(prob, record, stability)
    p_values = [float(v) for v in p_values]
    if not p_values:
        raise ValueError("p_values is empty")
    first = deflate(F, x0, p_values[0], max_solutions=max_branches, starts=starts, power=power, shift=shift,
                    tol=tol, max_iter=max_iter, x_scale=x_scale, r_scale=r_scale, dedup=dedup, max_step=max_step)
    branches = []  # each: dict(u=[...], rows=[...], active=bool, reason=str)

    def add_point(b, u, p, k, it, label):
        _, nz = prob.residual_jac(u, p)
        y = np.concatenate([u, [p]])
        b["u"].append(u)
        b["rows"].append(dict(p=p, step=k, corrector_iterations=it, label=label, **extras(y, nz)))

    for x in first:
        b = dict(u=[], rows=[], active=True, reason="end of p_values")
        add_point(b, np.asarray(x, float) / prob.xs, p_values[0], 0, 0, "start")
        branches.append(b)
    for k in range(1, len(p_values)):
        p = p_values[k]
        claimed = []
        prev = [b["u"][-1] for b in branches if b["active"]]
        for b in branches:
            if not b["active"]:
                continue
            u, ok, it, res = deflated_newton(prob, b["u"][-1], p, claimed, power=power, shift=shift, tol=tol,
                                             max_iter=max_iter, max_step=max_step)
            if ok:
                r = prob.residual(u, p)
                ok = bool(np.max(np.abs(r), initial=0.0) <= tol) and not _is_duplicate(u, claimed, dedup)
            if ok:
                add_point(b, u, p, k, it, "")
                claimed.append(u)
            else:
                b["active"] = False
                b["reason"] = f"lost between p = {p_values[k - 1]:.9g} and {p:.9g}"
        room = max_branches - len(branches)
        if room > 0 and prev:
            new = deflate(F, None, p, max_solutions=room, starts=[u * prob.xs for u in prev],
                          known=[c * prob.xs for c in claimed], power=power, shift=shift, tol=tol,
                          max_iter=max_iter, x_scale=x_scale, r_scale=r_scale, dedup=dedup, max_step=max_step)
            for x in new:
                b = dict(u=[], rows=[], active=True, reason="end of p_values")
                add_point(b, np.asarray(x, float) / prob.xs, p, k, 0, "start")
                branches.append(b)
    names = state_columns(n, x_names)
    out = []
    for b in branches:
        xs = np.array([u * prob.xs for u in b["u"]])
        out.append(Branch(make_table(b["rows"], xs, names), xs, None, [], b["reason"],
                          stats=dict(elapsed_s=time.perf_counter() - t0), meta=dict(F=F, method="deflated")))
    return out
