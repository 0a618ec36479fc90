"""Following the branch of a known equilibrium to new parameters, never jumping to another root.

From a converged ``(x_s, p_s)`` to ``p``, along the straight segment ``p(t) = p_s + t (p - p_s)``:
natural-parameter continuation with the exact tangent ``dx/dt = -J^-1 J_p (p - p_s)`` as predictor and
an undamped Newton corrector that must contract (Deuflhard's monotonicity test: every update at most
``contraction`` times the one before, the first at most ``predictor_error`` times the predicted move).
A sub-step that fails either test is halved. A sub-step whose converged point has the other sign of
det(dr/dx) is refused too: the segment crossed a fold or a branch point, and what lies beyond it is
another sheet of equilibria. So a point that is returned converged is connected to the start through
equilibria with a regular Jacobian, and a point beyond a fold is reported unreached, with where the
branch stopped.

This is what sweeps, the optimiser's branch check, uncertainty samples and fits use to keep the
branch of the case's own equilibrium (the identity rule of docs/architecture.md).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..numerics import interrupt as _interrupt
from .newton import SystemNewton, attach_stability, finish
from .result import Solution


@dataclass(frozen=True)
class FollowOptions:
    """Step control of :func:`follow` (fractions are of the whole segment)."""

    first: float = 1.0              # the first sub-step tries the whole segment
    min_step: float = 1.0 / 1024    # smaller than this (a fraction of the segment) and than min_change ...
    min_change: float = 1e-6        # ... (the parameters' relative change), the branch does not reach
    max_steps: int = 400            # accepted sub-steps
    corrector_iterations: int = 8
    contraction: float = 0.5        # |update_k+1| <= contraction |update_k|
    predictor_error: float = 0.5    # |first update| <= predictor_error |predicted move| (+ a floor)
    grow: float = 2.0               # after an easy sub-step (<= 3 corrector iterations)


DEFAULT = FollowOptions()
SAME_ROOT = 1e-6        # scaled distance (max |dx / x_scale|) within which two equilibria at one p are one root


@dataclass
class FollowResult:
    solution: Solution | None       # converged at the target (re-checked), or None
    reached: bool
    t: float                        # the fraction of the segment reached on the branch
    reason: str                     # why it stopped short ("" when reached)
    steps: int                      # accepted sub-steps
    jacobians: int
    det_sign: float                 # sign of det(dr/dx) along the branch
    x_last: np.ndarray | None = None  # the last point reached on the branch (at t)
    lu: object = None               # reached: the factors of dr/dx at the solution (for a next step)


def _inf(v):
    return float(np.max(np.abs(v))) if v.size else 0.0


def _linearize(system, x, p, rs):
    f, lu, _ = SystemNewton(system, p, rs).linearize(x)
    return np.asarray(f, float), lu


def _tangent(system, x, p, lu, dp):
    """dx/dt along p(t) with dp/dt = dp, from the factors ``lu`` of dr/dx at (x, p)."""
    rhs = system.graph.fast("residual_p_direction")(x, p, dp)[0]
    return -np.asarray(lu.lu.solve(rhs), float).reshape(-1)


def _correct(system, x0, p, rs, xsc, tol, opts, move, lb, ub):
    """Undamped Newton from the predictor; (x, lu, iterations) or (None, why, iterations)."""
    prob = SystemNewton(system, p, rs)
    x, prev = x0, None
    for k in range(opts.corrector_iterations + 1):
        _interrupt.check()
        f, lu, _ = prob.linearize(x)
        if lu is None or not np.all(np.isfinite(f)):
            return None, "the residual or its Jacobian is not finite", k + 1
        if _inf(f) <= tol:
            return x, lu, k + 1
        if k == opts.corrector_iterations:
            break
        try:
            d = -np.asarray(lu.solve(f), float).reshape(-1)
        except np.linalg.LinAlgError:
            return None, "the Jacobian is singular", k + 1
        nd = _inf(d / xsc)
        if not np.isfinite(nd):
            return None, "the Newton update is not finite", k + 1
        if prev is None:
            if nd > opts.predictor_error * move + 1e-9:
                return None, "the predictor is far from the branch", k + 1
        elif nd > opts.contraction * prev:
            return None, "the Newton updates do not contract", k + 1
        prev = nd
        x = x + d
        if (lb is not None and np.any(x < lb)) or (ub is not None and np.any(x > ub)):
            return None, "the corrector left the unknowns' bounds", k + 1
    return None, f"no convergence in {opts.corrector_iterations} corrector iterations", opts.corrector_iterations + 1


def _worst_at(system, x, p, n=3) -> str:
    """The worst residuals at the point predicted from the branch's last point (how far off it is)."""
    r = system.eval_residual(x, p)
    sc = r / np.maximum(system.scales(p)[1], 1e-300)
    from .result import worst_text

    text = worst_text(system.r_names, r, sc, n)
    if text.startswith("the residual is not finite"):
        return f"predicted from there, {text}"
    return "predicted from there, the point's residual is not converged: worst: " + text


def _arclength_rest(system, x, t0, ps, dp, tol):
    """Pseudo-arclength along the rest of the segment, from (x, t0) to t = 1, refusing a turn back in t
    (a fold; the caller then checks det(dr/dx)'s sign at the end); (x at t = 1 or None, why, Jacobians)."""
    import casadi as ca

    from ..numerics.arclength import Entry, PathError, PathOptions, first_tangent, problems
    from ..numerics.arclength import follow as follow_path

    X, T = ca.MX.sym("x", system.nx), ca.MX.sym("t")
    H = ca.Function("segment", [X, T], [system.residual(X, ca.DM(ps) + T * ca.DM(dp))])
    xs, rs = system.scales(ps)
    prob = problems.get(H, np.maximum(xs, 1e-300), np.maximum(rs, 1e-300))
    u = np.asarray(x, float) / prob.xs
    try:
        tg, lu, tau, nz = first_tangent(prob, u, float(t0), None, +1)
    except (PathError, np.linalg.LinAlgError) as exc:
        return None, f"no tangent at the last point: {exc}", 1
    first = Entry(np.concatenate([u, [float(t0)]]), tg, dict(p=float(t0), label="start"), lu, tau, nz)
    entries, stop, _ = follow_path(prob, first, float(t0) - 1e-9, 1.0,
                                   PathOptions(ds=0.01, ds_min=1e-9, ds_max=0.2, max_steps=2000, tol=tol,
                                               closed_loop=False))
    ts = np.array([e.y[-1] for e in entries])
    if np.any(np.diff(ts) < -1e-12):
        return None, f"the path turns back at {float(ts.max()):.4g} of the segment (a fold)", len(entries)
    if ts[-1] < 1.0 - 1e-12:
        return None, f"{stop} at {float(ts[-1]):.4g} of the segment", len(entries)
    x_end = prob.x_of(entries[-1].y)
    return x_end, "", len(entries)


def follow(system, x_start, p_start, p, *, tol: float, opts: FollowOptions = DEFAULT,
           start_lu=None) -> FollowResult:
    """Follow the equilibrium ``(x_start, p_start)`` (converged) of ``system`` to the parameters ``p``.
    ``start_lu``: the factors of dr/dx at the start, where a caller kept them from reaching it
    (:attr:`FollowResult.lu`); the same numbers as factorising again."""
    xs_, ps_ = np.asarray(x_start, float), np.asarray(p_start, float)
    p = np.asarray(p, float)
    dp = p - ps_
    xsc, rs0 = system.scales(ps_)
    xsc = np.maximum(xsc, 1e-300)
    rs1 = system.scales(p)[1]     # the target's: its convergence test is the one finish() re-checks
    lb = None if system.x_lb is None else np.asarray(system.x_lb, float)
    ub = None if system.x_ub is None else np.asarray(system.x_ub, float)
    if start_lu is not None:
        lu, f, njac = start_lu, np.zeros(1), 0
    else:
        f, lu = _linearize(system, xs_, ps_, rs0)
        njac = 1
    if lu is None or lu.singular or _inf(f) > 10 * tol:
        why = "the start is not a regular equilibrium (its Jacobian is singular)" if (lu is None or lu.singular) \
            else f"the start is not an equilibrium (scaled residual {_inf(f):.3g})"
        return FollowResult(None, False, 0.0, why, 0, njac, 0.0, xs_)
    sign0 = float(lu.lu.sign)
    rel = _inf(dp / np.maximum(np.maximum(np.abs(ps_), np.abs(p)), 1e-300))    # the segment's relative length
    t, x, h, steps = 0.0, xs_.copy(), float(opts.first), 0
    v = _tangent(system, x, ps_, lu, dp) if np.any(dp) else np.zeros_like(x)
    last_lu, iters_total = lu, 0
    why = ""
    while t < 1.0:
        if steps >= opts.max_steps:
            # the natural-parameter steps stay tiny (a stiff or kinked branch): pseudo-arclength takes over
            xa, why_a, na = _arclength_rest(system, x, t, ps_, dp, tol)
            njac += na
            if xa is None:
                return FollowResult(None, False, t, f"{opts.max_steps} sub-steps did not reach the point and "
                                    f"pseudo-arclength from there did not either ({why_a})", steps, njac, sign0, x)
            x, t = xa, 1.0
            last_lu = _linearize(system, x, p, rs1)[1]
            if last_lu is None:
                return FollowResult(None, False, t, "the residual or its Jacobian is not finite where "
                                    "pseudo-arclength ended", steps, njac, sign0, x)
            break
        h = min(h, 1.0 - t)
        tn = 1.0 if h >= 1.0 - t else t + h
        pt = ps_ + tn * dp
        xp = x + (tn - t) * v
        move = _inf((tn - t) * v / xsc)
        # intermediate sub-steps are scaled as at the start (scales vary slowly along a segment)
        xn, res, k = _correct(system, xp, pt, rs1 if tn >= 1.0 else rs0, xsc, tol, opts, move, lb, ub)
        njac += k
        iters_total += k
        if xn is not None and float(res.lu.sign) != sign0:
            xn, res = None, ("det(dr/dx) changed sign: the segment crosses a fold or a branch point"
                             if float(res.lu.sign) != 0.0 else "the Jacobian is singular")
        if xn is None:
            why = res
            h *= 0.5
            if h < opts.min_step and h * rel < opts.min_change:
                speed = _inf(v / xsc)
                return FollowResult(None, False, t, f"the branch does not reach the point: it stops at {t:.4g} of "
                                    f"the segment ({why}; |dx/dt| = {speed:.3g} in scaled units there); "
                                    + _worst_at(system, x + (1.0 - t) * v, p), steps, njac, sign0, x)
            continue
        x, t, last_lu, steps = xn, tn, res, steps + 1
        if t < 1.0:
            v = _tangent(system, x, pt, res, dp)
            if k <= 3:
                h *= opts.grow
    if last_lu is not None and float(last_lu.lu.sign) != sign0:
        return FollowResult(None, False, t, "det(dr/dx) changed sign: the segment crosses a fold or a branch point",
                            steps, njac, sign0, x)
    sol = finish(system, x, p, "branch", iters_total, "converged", tol, njac, njac, stability=False)
    if sol.converged:
        attach_stability(sol, system, lu=last_lu.lu)
    return FollowResult(sol, sol.converged, 1.0, "" if sol.converged else sol.message, steps, njac, sign0, x,
                        last_lu if sol.converged else None)


def branch_identity(system, sol, base_sol, *, tol: float, changed=()) -> dict:
    """Whether ``sol`` (converged, at ``sol.p_vec``) is on the branch of ``base_sol`` (the case's own
    equilibrium, the same structure at the file's values): followed from it to ``sol``'s parameters
    (:func:`follow`, never jumping roots). ``label``: "A" (the case's branch), "other" (another root, or
    the branch does not reach these values) or "unknown"; ``text`` says it in one line; ``changed`` names
    the parameters that differ from the file."""
    what = ", ".join(changed) or "the parameters"
    if base_sol is None or not base_sol.converged:
        why = "" if base_sol is None else f": {base_sol.message}"
        return {"label": "unknown", "message": f"not known: the case at the file's {what} has no equilibrium "
                                            f"found to follow from{why}"}
    fr = follow(system, base_sol.x_vec, base_sol.p_vec, sol.p_vec, tol=tol)
    xsc = np.maximum(system.scales(sol.p_vec)[0], 1e-300)
    if fr.reached:
        d = _inf((fr.solution.x_vec - sol.x_vec) / xsc)
        if d <= SAME_ROOT:
            return {"label": "A", "message": f"the case's branch (followed from its equilibrium at the file's {what})"}
        return {"label": "other", "message": f"ANOTHER root: the case's branch, followed from the file's {what}, "
                                          f"is elsewhere at these values (scaled distance {d:.3g})",
                "case_branch": {"x": dict(zip(system.x_names, map(float, fr.solution.x_vec)))}}
    return {"label": "other", "message": f"not on the case's branch (followed from the file's {what}: {fr.reason})",
            "reached_fraction": float(fr.t)}


__all__ = ["follow", "branch_identity", "FollowOptions", "FollowResult", "DEFAULT", "SAME_ROOT"]
