"""The one damped Newton kernel every loop of the engine uses.

A Newton iteration needs a problem that can *linearize* itself at x (its
residual ``f`` and a factorisation of its Jacobian) and evaluate its
residual alone (for the line search). What differs between the engine's
uses (the full-system solve, the held problems of a scan, the corrector of
pseudo-arclength continuation, the Moore-Spence and branch-point systems,
deflation) is only the options:

* convergence: ``|f|`` (in the problem's ``measure``, default the infinity
  norm) at most ``tol`` and, if ``step_tol`` is set, the next Newton update at
  most ``step_tol (1 + |x|_inf)``, so that a small residual of an
  ill-conditioned system is not mistaken for an accurate point, unless no
  step along that update reduces the residual (its rounding floor: the
  update is then rounding, amplified by the condition);
* globalisation: an Armijo backtracking search on the merit ``|f|^2 / 2``
  (the Newton direction is a descent direction for it), optionally with a
  watchdog (Chamberlain, Powell, Lemarechal & Pedersen, Math. Prog. Study 16,
  1982) that lets up to ``watchdog`` full steps raise the merit before it
  must have fallen below the reference; or undamped steps whose updates must
  contract (``contraction``);
* safeguards: bounds kept by a fraction-to-the-boundary rule, ``max_step``
  on the scaled update, a ``stall`` test, the best point kept on failure;
* ``step``: a transformation of the Newton update (deflation rescales it);
* ``reuse``: chord steps (the simplified Newton method, Ortega & Rheinboldt
  1970, 7.1) on the last factors while they contract the merit by
  ``reuse_merit``, for a caller that wants only the root: where Newton
  converges linearly anyway (the decelerator's cords switching slack and
  taut), a step on old factors gains nearly as much as one on new ones, for
  a residual and a solve instead of a Jacobian and a factorisation.

Finite differences appear nowhere: the Jacobian comes from the problem,
which takes it from the CasADi graph.
"""
from __future__ import annotations

from . import TOLERANCE

import logging
from dataclasses import dataclass, field

import numpy as np

from .interrupt import check as check_stop

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class NewtonOptions:
    tol: float = TOLERANCE
    max_iter: int = 50
    step_tol: float | None = None
    line_search: bool = True
    armijo: float = 1e-4
    min_step: float = 1e-10
    max_step: float | None = None
    watchdog: int = 0
    stall: int = 0
    contraction: bool = False
    keep_best: bool = False
    singular_ok: bool = False
    label: str = "newton"
    # False: a point whose residual already meets ``tol`` (with no ``step_tol``) is accepted without
    # linearising it, for a caller that wants the root, not its factors (a solve's start steps: at the
    # decelerator's 80 x 40 one sparse LU and one Jacobian evaluation saved per Newton solve)
    factor_at_root: bool = True
    # chord steps on the last factors before the next linearisation (with ``factor_at_root=False``): at most
    # this many per factorisation, each kept only if it cuts the merit by ``reuse_merit`` (0: none)
    reuse: int = 0
    reuse_merit: float = 0.25


@dataclass
class NewtonResult:
    x: np.ndarray
    converged: bool
    iterations: int
    norm: float
    message: str
    history: list = field(default_factory=list)
    step: np.ndarray | None = None      # at convergence: the next update (not applied); else the last one taken
    lu: object = None                   # the factorisation at x (when x was linearised last)
    extra: object = None                # what the problem's linearize returned beside f and lu, at x
    n_residual: int = 0
    n_jacobian: int = 0


def _inf(v):
    return float(np.max(np.abs(v))) if v.size else 0.0


def newton(problem, x0, opts: NewtonOptions = NewtonOptions(), *, lb=None, ub=None, x_scale=None, step=None,
           measure=None) -> NewtonResult:
    """Newton's method on ``problem`` from ``x0``.

    ``problem.linearize(x) -> (f, lu, extra)`` with ``lu.solve(b)`` and
    ``lu.solve`` raising LinAlgError when singular; ``problem.residual(x) -> f`` for the line search.
    ``measure(f)`` is the convergence norm (default ``|f|_inf``);
    ``step(x, d)`` may transform the update (``None``: give up).
    """
    measure = measure or _inf
    x = np.asarray(x0, float).copy()
    if lb is not None or ub is not None:
        lb = np.full(x.size, -np.inf) if lb is None else np.asarray(lb, float)
        ub = np.full(x.size, np.inf) if ub is None else np.asarray(ub, float)
        x = np.clip(x, lb, ub)
    xs = None if x_scale is None else np.asarray(x_scale, float)
    n_res = n_jac = 0
    history = []
    best = (np.inf, x.copy())
    watch = None
    it = 0
    last_update = np.inf
    f = lu = extra = None
    d = None
    converged = False
    message = ""
    cheap_root = not opts.factor_at_root and opts.step_tol is None
    f_next = None       # the residual at x when the line search has evaluated it already

    def merit_at(xt):
        nonlocal n_res
        n_res += 1
        ft = np.asarray(problem.residual(xt), float).reshape(-1)
        return (0.5 * float(ft @ ft) if np.all(np.isfinite(ft)) else np.inf), ft

    reuse = opts.reuse if (cheap_root and step is None and not opts.watchdog) else 0
    chords = 0
    contracted = False      # the last step cut the merit by ``reuse_merit``: a chord step may be worth trying

    def bounded(xc, dc):
        """The step along ``dc`` the bounds (fraction to the boundary) and ``max_step`` allow, at most 1."""
        tc = 1.0
        if lb is not None:
            with np.errstate(divide="ignore", invalid="ignore"):
                up = np.where(dc > 0, (ub - xc) / dc, np.inf)
                dn = np.where(dc < 0, (lb - xc) / dc, np.inf)
            tb = float(np.min(np.concatenate([up, dn, [np.inf]])))
            if np.isfinite(tb):
                tc = min(tc, 0.995 * tb)
        if opts.max_step is not None:
            big = _inf(dc / xs) if xs is not None else _inf(dc)
            if big > opts.max_step:
                tc = min(tc, opts.max_step / big)
        return tc

    def clip(v):
        return v if lb is None else np.clip(v, lb, ub)

    while True:
        check_stop()    # a deferred Ctrl-C or a spent time budget stops here, between iterations
        if cheap_root:
            if f_next is None:
                _, f_next = merit_at(x)
            if np.all(np.isfinite(f_next)) and measure(f_next) <= opts.tol:
                f, d, lu, extra = f_next, None, None, None
                history.append(measure(f))
                converged, message = True, "converged"
                break
            if reuse and lu is not None and chords < reuse and it < opts.max_iter and contracted \
                    and np.all(np.isfinite(f_next)):
                # a chord step on the last factors: where Newton converges only linearly (the decelerator's
                # cords switching), it gains nearly as much as a new factorisation, at the price of a solve
                try:
                    dc = -np.asarray(lu.solve(f_next), float).reshape(-1)
                except np.linalg.LinAlgError:
                    dc = None
                if dc is not None and np.all(np.isfinite(dc)):
                    mx = 0.5 * float(f_next @ f_next)
                    xt = clip(x + bounded(x, dc) * dc)
                    mt, ft = merit_at(xt)
                    contracted = mt <= opts.reuse_merit * mx
                    if contracted:
                        history.append(measure(f_next))
                        if mx < best[0]:
                            best = (mx, x.copy())
                        log.debug("%s %3d  |f| = %.3e  (chord)", opts.label, it, measure(f_next))
                        x, f_next = xt, ft
                        chords += 1
                        it += 1
                        continue
        lu = extra = None    # the last factors are freed before the next are made (at 80 x 40: tens of MB)
        chords = 0
        f_next = None
        f, lu, extra = problem.linearize(x)
        f = np.asarray(f, float).reshape(-1)
        n_res += 1
        n_jac += 1
        if not np.all(np.isfinite(f)):
            message = "the residual is not finite at the start" if it == 0 else "the residual became non-finite"
            d = None
            break
        norm = measure(f)
        history.append(norm)
        m0 = 0.5 * float(f @ f)
        if m0 < best[0]:
            best = (m0, x.copy())
        log.debug("%s %3d  |f| = %.3e", opts.label, it, norm)
        singular = lu is None
        d = None
        if not singular:
            try:    # a singular factorisation refuses to solve (asking first would cost a dense LU twice)
                d = -np.asarray(lu.solve(f), float).reshape(-1)
            except np.linalg.LinAlgError:
                singular = True
            else:
                if not np.all(np.isfinite(d)):
                    singular, d = True, None
        if norm <= opts.tol:
            if d is not None and (opts.step_tol is None
                                  or _inf(d) <= opts.step_tol * (1.0 + _inf(x))):
                converged, message = True, "converged"
                break
            if d is None and (opts.singular_ok or opts.step_tol is None):
                converged, message = True, "converged"
                break
        if singular and opts.singular_ok:
            message = "the Jacobian is singular at the current point"
            break
        if it >= opts.max_iter:
            message = f"no convergence in {opts.max_iter} iterations"
            break
        if opts.stall and it >= opts.stall and norm > 0.99 * history[-1 - opts.stall]:
            message = f"stalled: the residual fell by less than 1 % in {opts.stall} iterations"
            break
        if singular:
            message = "the Jacobian is singular at the current point"
            break
        nd = _inf(d)
        if opts.contraction and it >= 1 and nd > last_update and nd > 1e3 * opts.tol:
            message = "the Newton updates grow"
            break
        last_update = nd
        if step is not None:
            d = step(x, d)
            if d is None:
                message = "the transformed Newton update is not defined"
                break
        t = bounded(x, d)
        if not opts.line_search:
            x = clip(x + t * d)
            it += 1
            continue
        if watch is not None and m0 <= (1.0 - 2.0 * opts.armijo * watch[3]) * watch[1]:
            watch = None                    # the relaxed steps paid off
        if watch is None and opts.watchdog and t == 1.0:
            xt = clip(x + d)
            mt, ft = merit_at(xt)
            if mt <= (1.0 - 2.0 * opts.armijo) * m0:
                x, f_next = xt, ft
                it += 1
                continue
            if np.isfinite(mt):
                watch = (x.copy(), m0, d.copy(), t, 0)     # reference point, merit, direction, step, relaxed steps
                x, f_next = xt, ft
                it += 1
                continue
            t *= 0.5                        # the full step is already known to fail
        elif watch is not None:
            if watch[4] + 1 < opts.watchdog:
                xt = clip(x + t * d)
                mt, ft = merit_at(xt)
                if np.isfinite(mt):
                    watch = watch[:4] + (watch[4] + 1,)
                    x, f_next = xt, ft
                    it += 1
                    continue
            # back to the reference point and an ordinary backtracking search along its direction
            x, m0, d, t = watch[0], watch[1], watch[2], watch[3] * 0.5
            watch = None
        accepted = False
        while t >= opts.min_step:
            xt = clip(x + t * d)
            mt, ft = merit_at(xt)
            if mt <= (1.0 - 2.0 * opts.armijo * t) * m0:
                accepted = True
                break
            t *= 0.5
        if not accepted:
            if norm <= opts.tol:
                # the residual is within tol and no step reduces it: its rounding floor, where the update is
                # rounding amplified by the condition (woven 12 x 6 decelerator: |r| 4e-11, update 2.7e-9
                # against step_tol 2.1e-9); x is as accurate as this residual lets it be
                converged, message = True, "converged (the residual at its rounding floor)"
                break
            message = ("the line search found no step that reduces the residual "
                       "(a local minimum of |r|, or a poor start)")
            break
        contracted = t == 1.0 and mt <= opts.reuse_merit * m0
        x, f_next = xt, ft
        it += 1
    norm = measure(f) if f is not None and np.all(np.isfinite(f)) else float("nan")
    if not converged and opts.keep_best and f is not None:
        last = 0.5 * float(f @ f) if np.all(np.isfinite(f)) else np.inf
        if best[0] < last:
            x, lu, extra = best[1], None, None
    return NewtonResult(x, converged, it, norm, message, history, d, lu, extra, n_res, n_jac)


__all__ = ["NewtonOptions", "NewtonResult", "newton"]
