"""Pseudo-arclength continuation of r(x, p) = 0 with fold and branch-point detection.

Method (Keller 1977; Allgower & Georg 1990, ch. 2-3 and 8; Seydel 2010, ch. 4-5):

* predictor along the unit tangent t of the curve y = (x, p), computed from
  the bordered Jacobian ``A = [[J, Jp], [t_prev^T]]`` by ``A z = e_{n+1}``,
  ``t = z / |z|`` (so ``t . t_prev > 0``: the orientation stays consistent);
  after the first step the predictor adds the curvature term
  ``ds^2/2 * dt/ds`` estimated from the last two tangents;
* Newton corrector on ``[r(y); t . (y - y_pred)] = 0`` with the exact bordered
  Jacobian; a point is accepted only when ``|r|_inf <= tol`` (re-checked);
* step length adapted to the corrector's iterations and to the angle between
  successive tangents; failed or suspicious steps are halved, and tracing
  stops with a recorded reason if ``ds < ds_min``;
* folds: sign change of the p-component of t; simple branch points: sign
  change of ``det [[J, Jp], [t^T]]`` (its sign, from the LU, is invariant
  under the consistent orientation everywhere except at branch points,
  Allgower & Georg 1990, Sec. 8.1);
* location by Newton on extended systems with exact second derivatives:
  folds on the Moore-Spence system ``r = 0, J v = 0, <v0, v> = 1`` (Moore &
  Spence 1980); branch points on ``r + mu psi = 0, J^T psi = 0,
  Jp^T psi = 0, <psi0, psi> = 1`` (Govaerts 2000, Sec. 4.2).
"""
from __future__ import annotations

import math
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ._core import LU, ContinuationError, newton_system, problems
from .branch import Branch, SpecialPoint, make_table, state_columns

EIG_DENSE_MAX = 400  # above this, stability uses ARPACK's eigenvalues of largest real part


# --------------------------------------------------------------------------- helpers

def _worst(r, k=5):
    order = np.argsort(-np.nan_to_num(np.abs(r), nan=np.inf))[:k]
    return [(int(i), float(r[i])) for i in order]


def newton_fixed_p(prob, u0, p, *, tol, max_iter=50):
    """Damped Newton on r(u, p) = 0 at fixed p (scaled coordinates).

    Returns ``(u, converged, iterations, r)``.
    """
    u = np.asarray(u0, float).copy()
    r, nz = prob.residual_jac(u, p)
    it = 0
    while True:
        if not np.all(np.isfinite(r)):
            return u, False, it, r
        res = float(np.max(np.abs(r))) if r.size else 0.0
        lu = LU(prob.jac_x(nz))
        prob.counters["factorizations"] += 1
        if lu.singular:  # a converged point may still sit on a singular Jacobian (a fold, a branch point)
            return u, res <= tol, it, r
        du = -lu.solve(r)
        if not np.all(np.isfinite(du)):
            return u, False, it, r
        if res <= tol and np.max(np.abs(du), initial=0.0) <= tol * (1.0 + np.max(np.abs(u), initial=0.0)):
            return u, True, it, r
        if it >= max_iter:
            return u, False, it, r
        t, m0 = 1.0, float(r @ r)
        while True:  # backtrack on |r|^2 (Armijo) so a poor start does not run away
            ut = u + t * du
            rt, nzt = prob.residual_jac(ut, p)
            if np.all(np.isfinite(rt)) and float(rt @ rt) <= (1 - 1e-4 * t) * m0:
                break
            t *= 0.5
            if t < 1e-6:
                return u, False, it, r
        u, r, nz = ut, rt, nzt
        it += 1


def start_point(prob, x0, p0, tol, max_iter=50):
    """Converge the first point at fixed p0 or raise naming the worst residuals."""
    u0 = np.asarray(x0, float).reshape(-1) / prob.xs
    if u0.size != prob.n:
        raise ValueError(f"x0 has {u0.size} entries, F expects {prob.n}")
    u, ok, it, r = newton_fixed_p(prob, u0, float(p0), tol=tol, max_iter=max_iter)
    if not ok:
        res = float(np.max(np.abs(r))) if np.all(np.isfinite(r)) else float("nan")
        worst = ", ".join(f"r[{i}] = {v:.3g}" for i, v in _worst(r))
        raise ContinuationError(
            f"the start point did not converge: Newton at fixed p = {float(p0):.9g} from x0 stopped after {it} "
            f"iterations with scaled |r|_inf = {res:.3g} > tol = {tol:g}; worst residual indices: {worst}")
    return u, it


def stability_of(prob, how, x, p, nz):
    """(stable, n_unstable) for x' = F(x, p): eigenvalues of dF/dx in the user's coordinates."""
    if how is None:
        return None
    if callable(how):
        return bool(how(x, p)), None
    if how != "eigenvalues":
        raise ValueError("stability must be None, 'eigenvalues' or a callable (x, p) -> bool")
    n = prob.n
    if n <= EIG_DENSE_MAX:
        J = prob.jac_x_unscaled(nz, sparse=False)
        ev = np.linalg.eigvals(J)
    else:  # only the rightmost few (ARPACK): enough for the sign of the largest real part
        J = prob.jac_x_unscaled(nz, sparse=True)
        try:
            ev = spla.eigs(J.tocsc(), k=min(8, n - 2), which="LR", return_eigenvectors=False, maxiter=5000)
        except spla.ArpackNoConvergence as e:
            ev = e.eigenvalues
            if ev.size == 0:
                return False, -1  # unknown: reported as not stable, n_unstable = -1
    nu = int(np.count_nonzero(ev.real > 0))
    return bool(np.all(ev.real < 0)), nu


def _unit(v):
    nv = float(np.linalg.norm(v))
    return v / nv if nv > 0 else v


def _sigma_min(lu, n1, seed=0, iters=4):
    """Smallest singular value of the factored matrix and its left singular vector (inverse iteration)."""
    rng = np.random.default_rng(seed)
    l = _unit(rng.standard_normal(n1))
    s = np.inf
    for _ in range(iters):
        xr = lu.solve(l)
        w = lu.solve(xr, trans=True)
        nw = float(np.linalg.norm(w))
        if not np.isfinite(nw) or nw == 0:
            break
        s = 1.0 / math.sqrt(nw)
        l = w / nw
    return s, l


# --------------------------------------------------------------------------- location

def locate_fold(prob, yA, tA, yB, tB, *, tol, max_iter=25):
    """Newton on the Moore-Spence system from the bracket [A, B] of a t_p sign change.

    Returns (y, v, iterations, dp_estimate, residual) or None if it failed.
    """
    n = prob.n
    th = tA[n] / (tA[n] - tB[n])
    th = min(max(th, 0.0), 1.0)
    yg = yA + th * (yB - yA)
    v0 = _unit((1 - th) * tA[:n] + th * tB[:n])
    z, ok, it, dz, res = newton_system(prob.moore_spence, np.concatenate([yg, v0]), (v0,),
                                       tol=tol, max_iter=max_iter, polish=True)
    if not ok:
        return None
    y, v = z[:n + 1], z[n + 1:]
    r = prob.residual(y[:n], y[n])
    width = float(np.linalg.norm(yB - yA))
    lo, hi = min(yA[n], yB[n]) - width, max(yA[n], yB[n]) + width
    if not (np.max(np.abs(r)) <= tol and lo <= y[n] <= hi and np.linalg.norm(y - yg) <= 2 * width + 1e-12):
        return None
    dp = abs(float(dz[n])) if dz is not None else width
    return y, v, it, max(dp, np.finfo(float).eps * max(1.0, abs(y[n]))), float(np.max(np.abs(r)))


def fold_left_null(prob, y, v):
    """Left null vector w of J at a fold: [[J, Jp], [(v, 0)^T]]^T [w; s] = e_{n+1} gives J^T w = 0."""
    n = prob.n
    _, nz = prob.residual_jac(y[:n], y[n])
    lu = prob.bordered(nz, np.concatenate([v, [0.0]]))
    if lu.singular:
        return None
    e = np.zeros(n + 1)
    e[n] = 1.0
    return _unit(lu.solve(e, trans=True)[:n])


def bp_nullspace(prob, y, psi, t_hint, seed=1):
    """Orthonormal basis (phi1 ~ t_hint, phi2) of the null space of [J, Jp] at a branch point.

    Solves ``[[J, Jp, psi], [w1^T, 0], [w2^T, 0]] [q; s] = e`` for two right-hand
    sides; since psi is orthogonal to range([J, Jp]), s = 0 and q spans the
    null space (Govaerts 2000, Sec. 3.3: bordered singular systems).
    """
    n = prob.n
    _, nz = prob.residual_jac(y[:n], y[n])
    H = prob.jac_full(nz)
    w1 = _unit(np.asarray(t_hint, float))
    rng = np.random.default_rng(seed)
    w2 = rng.standard_normal(n + 1)
    w2 = _unit(w2 - (w2 @ w1) * w1)
    if sp.issparse(H):
        M = sp.bmat([[H, sp.csc_matrix(psi.reshape(-1, 1))],
                     [sp.csc_matrix(w1.reshape(1, -1)), None],
                     [sp.csc_matrix(w2.reshape(1, -1)), None]], format="csc")
    else:
        M = np.zeros((n + 2, n + 2))
        M[:n, :n + 1] = H
        M[:n, n + 1] = psi
        M[n, :n + 1] = w1
        M[n + 1, :n + 1] = w2
    lu = LU(M)
    prob.counters["factorizations"] += 1
    if lu.singular:
        raise ContinuationError("the null space of [J, Jp] at the branch point is not two-dimensional")
    e1 = np.zeros(n + 2)
    e1[n] = 1.0
    e2 = np.zeros(n + 2)
    e2[n + 1] = 1.0
    q1 = lu.solve(e1)[:n + 1]
    q2 = lu.solve(e2)[:n + 1]
    phi1 = _unit(q1)
    phi2 = _unit(q2 - (q2 @ phi1) * phi1)
    return phi1, phi2


def locate_branch_point(prob, yA, tA, luA, tauA, yB, tB, luB, tauB, *, tol, max_iter=25):
    """Newton on the branch-point system from the bracket of a det sign change.

    Returns (y, psi, mu, iterations, dp_estimate, residual) or None.
    """
    n = prob.n
    sA, lA = _sigma_min(luA, n + 1)
    sB, lB = _sigma_min(luB, n + 1)
    gA, gB = tauA * sA, tauB * sB
    th = gA / (gA - gB) if np.isfinite(gA) and np.isfinite(gB) and gA != gB else 0.5
    th = min(max(th, 0.0), 1.0)
    yg = yA + th * (yB - yA)
    pA, pB = _unit(lA[:n]), _unit(lB[:n])
    if pA @ pB < 0:
        pB = -pB
    psi0 = _unit((1 - th) * pA + th * pB)
    z0 = np.concatenate([yg, psi0, [0.0]])
    z, ok, it, dz, res = newton_system(prob.branch_point_system, z0, (psi0,), tol=tol, max_iter=max_iter, polish=True)
    if not ok:
        return None
    y, psi, mu = z[:n + 1], z[n + 1:2 * n + 1], float(z[2 * n + 1])
    r = prob.residual(y[:n], y[n])
    width = float(np.linalg.norm(yB - yA))
    lo, hi = min(yA[n], yB[n]) - width, max(yA[n], yB[n]) + width
    if not (np.max(np.abs(r)) <= tol and abs(mu) <= max(10 * tol, 1e-12) and lo <= y[n] <= hi
            and np.linalg.norm(y - yg) <= 2 * width + 1e-12):
        return None
    dp = abs(float(dz[n])) if dz is not None else width
    return y, _unit(psi), mu, it, max(dp, np.finfo(float).eps * max(1.0, abs(y[n]))), float(np.max(np.abs(r)))


# --------------------------------------------------------------------------- tracer

class _Entry:
    __slots__ = ("y", "t", "row", "lu", "tau", "nz", "pending")

    def __init__(self, y, t, row, lu=None, tau=0.0, nz=None):
        self.y, self.t, self.row, self.lu, self.tau, self.nz = y, t, row, lu, tau, nz
        self.pending = ""  # label of an unlocated special point reported at this entry


def trace(F, x0, p0, p_min, p_max, *, ds=0.01, ds_min=1e-8, ds_max=0.1, max_steps=1000, direction=+1,
          tol=1e-10, record=None, stability=None, x_scale=None, r_scale=None, detect=True, locate=True,
          x_names=None, tangent=None, max_corrector=7, max_angle=0.35, predictor="quadratic",
          closed_loop=True, start_max_iter=50) -> Branch:
    """Trace the branch of ``F(x, p) = 0`` through ``(x0, p0)`` by pseudo-arclength continuation.

    ``F`` is a CasADi Function ``(x[n], p) -> r[n]``. The first point is
    converged by Newton at fixed ``p0`` (``ContinuationError`` names the worst
    residual indices if it fails). ``direction`` (+1/-1) picks increasing or
    decreasing p at the start, unless ``tangent`` (x-part, p) is given.
    Tracing stops at ``max_steps`` accepted steps, on landing exactly on
    ``p_min``/``p_max``, when a closed loop returns to the start, or when the
    step falls below ``ds_min``, or on an interrupt (Ctrl-C), keeping the
    points traced so far (``Branch.stop_reason`` says which).

    ``tol`` bounds ``|r / r_scale|_inf`` at every reported point. Arclength is
    measured in ``(x / x_scale, p)``. ``record(x, p) -> dict`` adds scalar
    columns; ``stability`` is None, ``"eigenvalues"`` (x' = F; stable iff all
    eigenvalues of dF/dx have negative real part; ``n_unstable`` counts the
    others) or a callable ``(x, p) -> bool``. ``predictor`` is ``"quadratic"``
    (tangent plus curvature estimated from the last two tangents) or
    ``"tangent"`` (Keller's Euler predictor). ``detect``/``locate`` switch
    special-point detection and their Newton location off.
    """
    t_start = time.perf_counter()
    if not p_min <= p0 <= p_max:
        raise ValueError(f"p0 = {p0} lies outside [p_min, p_max] = [{p_min}, {p_max}]")
    if direction not in (1, -1):
        raise ValueError("direction must be +1 or -1")
    if predictor not in ("quadratic", "tangent"):
        raise ValueError("predictor must be 'quadratic' or 'tangent'")
    if not 0 < ds_min <= ds <= ds_max:
        raise ValueError("need 0 < ds_min <= ds <= ds_max")
    prob = problems.get(F, x_scale, r_scale)
    c0 = dict(prob.counters)
    n = prob.n
    names = state_columns(n, x_names)
    e_last = np.zeros(n + 1)
    e_last[n] = 1.0

    # ---- first point and tangent
    u, it0 = start_point(prob, x0, p0, tol, start_max_iter)
    y = np.concatenate([u, [float(p0)]])
    _, nz = prob.residual_jac(u, y[n])
    if tangent is not None:
        b = _unit(prob.tangent_from_user(tangent))
    else:
        b = direction * e_last
    lu = prob.bordered(nz, b)
    if lu.singular:  # e.g. a start exactly on a fold: border with a generic vector
        b = _unit(np.random.default_rng(0).standard_normal(n + 1))
        lu = prob.bordered(nz, b)
        if lu.singular:
            raise ContinuationError("the start point is singular: [J, Jp] has rank < n there")
    t = _unit(lu.solve(e_last))
    if tangent is None and t[n] * direction < 0:
        t = -t
    tau = lu.sign * np.sign(b @ t)

    rows_extra = _Extras(prob, record, stability)
    entries = [_Entry(y, t, dict(p=float(y[n]), step=0, ds=0.0, corrector_iterations=it0, label="start",
                                 **rows_extra(y, nz)), lu, tau, nz)]
    specials = []
    stop = "max_steps"
    steps = rejected = 0
    t_prev = None
    h_prev = None
    y_start, t_start_vec = y.copy(), t.copy()
    arclength = 0.0

    try:
        while steps < max_steps:
            cur = entries[-1]
            y, t = cur.y, cur.t
            # ---- predictor
            pred = y + ds * t
            if predictor == "quadratic" and t_prev is not None and h_prev:
                curv = 0.5 * ds * ds * (t - t_prev) / h_prev
                if np.linalg.norm(curv) <= 0.25 * ds:
                    pred = pred + curv
            # ---- corrector
            out = _correct(prob, pred, t, pred, tol, max_corrector)
            reason = None
            if out is None:
                reason = "corrector did not converge"
            else:
                yc, nzc, luc, itc = out
                border = t
                t_new = _unit(luc.solve(e_last))
                cosang = float(t_new @ t)
                if cosang < math.cos(max_angle):
                    reason = f"tangent turned by {math.degrees(math.acos(max(-1.0, min(1.0, cosang)))):.1f} deg"
                elif np.linalg.norm(yc - pred) > ds:
                    reason = "corrector moved farther than the step"
            if reason is not None:
                rejected += 1
                ds *= 0.5
                if ds < ds_min:
                    stop = f"ds < ds_min at p = {y[n]:.9g} ({reason})"
                    break
                continue

            # ---- bounds: land exactly on the one crossed
            label = ""
            bound = None
            if yc[n] > p_max or yc[n] < p_min:
                bound = p_max if yc[n] > p_max else p_min
                th = (bound - y[n]) / (yc[n] - y[n])
                yg = y + th * (yc - y)
                yg[n] = bound
                nb = e_last.copy()
                landed = _correct(prob, yg, nb, yg, tol, max_corrector + 3)
                if landed is None:
                    rejected += 1
                    ds *= 0.5
                    if ds < ds_min:
                        stop = f"ds < ds_min at p = {y[n]:.9g} (could not land on the bound {bound:g})"
                        break
                    continue
                yc, nzc, _, itb = landed
                itc += itb
                yc[n] = bound
                border = t
                luc = prob.bordered(nzc, border)
                if luc.singular:
                    border = _unit(t + 1e-3 * np.random.default_rng(2).standard_normal(n + 1))
                    luc = prob.bordered(nzc, border)
                zb = luc.solve(e_last)
                t_new = _unit(zb) * np.sign(zb @ t)
                label = "bound"
                if np.linalg.norm(yc - y) <= 1e-14 * max(1.0, np.linalg.norm(y)):
                    cur.row["label"] = cur.row["label"] or "bound"
                    stop = f"reached p_{'max' if bound == p_max else 'min'}"
                    break
            # sign of det [[J, Jp], [t_new^T]] from the factorisation bordered with t (Allgower & Georg 1990, 8.1)
            tau_new = luc.sign * np.sign(float(border @ t_new))
            steps += 1
            h = float(np.linalg.norm(yc - y))
            ds_used = ds

            # ---- detection and location between cur and the new point
            new_entry = _Entry(yc, t_new, None, luc, tau_new, nzc)
            if detect:
                for sp_, entry in _detect(prob, cur, new_entry, tol, locate, steps, rows_extra):
                    specials.append(sp_)
                    if entry is not None:
                        entries.append(entry)
            new_entry.row = dict(p=float(yc[n]), step=steps, ds=ds_used, corrector_iterations=itc,
                                 label=label or new_entry.pending, **rows_extra(yc, nzc))
            entries.append(new_entry)
            cur.lu = cur.nz = None  # only the newest factorisation is needed (for the next bracket)
            arclength += h
            t_prev, h_prev = t, h

            if bound is not None:
                stop = f"reached p_{'max' if bound == p_max else 'min'}"
                break
            # ---- closed loop: the last segment passes the start point again
            if closed_loop and steps >= 3 and arclength > 2 * ds_used:
                d = yc - y
                s = float((y_start - y) @ d) / max(float(d @ d), 1e-300)
                if 0.0 <= s <= 1.0 and np.linalg.norm(y + s * d - y_start) <= 0.05 * h + 10 * tol \
                        and t_new @ t_start_vec > 0.5:
                    stop = "closed loop"
                    break
            # ---- next step length from the corrector's effort and the turning angle
            ang = math.acos(max(-1.0, min(1.0, float(t_new @ t))))
            f_it = 2.0 ** ((3 - itc) / 2.0)
            f_ang = (max_angle / 3.0) / ang if ang > 0 else 2.0
            ds = min(max(ds * min(f_it, f_ang, 2.0), ds * 0.5, ds_min), ds_max)
    except KeyboardInterrupt:      # keep what is traced so far: the caller writes it out
        stop = "interrupted"

    # ---- results
    xs = np.array([prob.x_of(e.y) for e in entries])
    rows = [e.row for e in entries]
    where = {id(e): i for i, e in enumerate(entries)}
    for s_ in specials:
        s_.index = where.get(id(s_.extra.pop("_entry", None)), -1)
    table = make_table(rows, xs, names)
    tangents = np.array([prob.tangent_to_user(e.t) for e in entries])
    c1 = prob.counters
    stats = {k: c1[k] - c0[k] for k in c1}
    stats.update(steps=steps, rejected_steps=rejected, elapsed_s=time.perf_counter() - t_start,
                 linear_solver="superlu" if prob.sparse else "lapack", arclength=arclength, final_ds=ds)
    meta = dict(F=F, x_scale=x_scale, r_scale=r_scale, tol=tol)
    return Branch(table, xs, tangents, specials, stop, stats, meta=meta)


class _Extras:
    """Recorded indicators and stability columns for one point."""

    def __init__(self, prob, record, stability):
        self.prob, self.record, self.stability = prob, record, stability

    def __call__(self, y, nz):
        prob = self.prob
        out = {}
        x, p = prob.x_of(y), float(y[prob.n])
        if self.record is not None:
            d = self.record(x, p)
            if not isinstance(d, dict):
                raise TypeError("record(x, p) must return a dict of scalars")
            out.update({k: float(v) for k, v in d.items()})
        st = stability_of(prob, self.stability, x, p, nz)
        if st is not None:
            out["stable"] = st[0]
            if st[1] is not None:
                out["n_unstable"] = st[1]
        return out


def _correct(prob, y0, normal, anchor, tol, max_iter, xtol=None):
    """Newton on [r(y); normal . (y - anchor)] = 0 from y0.

    Converged when ``|r|_inf <= tol`` and the next Newton update (one solve
    with the factorisation already made) is below ``xtol (1 + |y|_inf)``, so a
    small residual of an ill-conditioned system is not mistaken for an
    accurate point. Returns (y, nz, lu, iterations) with lu the bordered
    factorisation at y (border ``normal``), or None; the updates must contract.
    """
    n = prob.n
    xtol = tol if xtol is None else xtol
    y = y0.copy()
    last = np.inf
    for it in range(max_iter + 1):
        r, nz = prob.residual_jac(y[:n], y[n])
        if not np.all(np.isfinite(r)):
            return None
        g = float(normal @ (y - anchor))
        lu = prob.bordered(nz, normal)
        if lu.singular:
            return None
        dy = -lu.solve(np.concatenate([r, [g]]))
        ndy = float(np.max(np.abs(dy)))
        res = float(np.max(np.abs(r))) if r.size else 0.0
        if res <= tol and ndy <= xtol * (1.0 + float(np.max(np.abs(y)))):
            return y, nz, lu, it
        if it == max_iter or not np.isfinite(ndy) or (it >= 1 and ndy > last and ndy > 1e3 * tol):
            return None
        last = ndy
        y = y + dy
    return None


def _detect(prob, A, B, tol, locate, step, extras):
    """Special points between consecutive entries A and B: [(SpecialPoint, new _Entry or None)], in order."""
    n = prob.n
    found = []
    if A.t[n] * B.t[n] < 0:
        found.append(_fold_point(prob, A, B, tol, locate, step, extras))
    if A.tau * B.tau < 0:
        found.append(_bp_point(prob, A, B, tol, locate, step, extras))
    found.sort(key=lambda f: f[2])
    return [(f[0], f[1]) for f in found]


def _theta(A, B, y):
    d = B.y - A.y
    return float((y - A.y) @ d) / max(float(d @ d), 1e-300)


def _fold_point(prob, A, B, tol, locate, step, extras):
    n = prob.n
    loc = locate_fold(prob, A.y, A.t, B.y, B.t, tol=tol) if locate else None
    tv = (float(A.t[n]), float(B.t[n]))
    if loc is None:
        E = A if abs(A.t[n]) <= abs(B.t[n]) else B
        return _unlocated(prob, "fold", E, A, B, tv)
    y, v, it, dp, res = loc
    if v @ (A.t[:n] + B.t[:n]) < 0:
        v = -v
    t = np.concatenate([_unit(v), [0.0]])
    w = fold_left_null(prob, y, v)
    _, nz = prob.residual_jac(y[:n], y[n])
    sp_ = SpecialPoint("fold", float(y[n]), prob.x_of(y), True, dp, tangent=prob.tangent_to_user(t),
                       null_vector=_unit(v * prob.xs),
                       left_null_vector=None if w is None else _unit(w / prob.rs),
                       test_values=tv, residual_norm=res, iterations=it)
    row = dict(p=float(y[n]), step=step, ds=float("nan"), corrector_iterations=it, label="fold",
               **extras(y, nz))
    entry = _Entry(y, t, row)
    sp_.extra["_entry"] = entry
    return sp_, entry, _theta(A, B, y)


def _bp_point(prob, A, B, tol, locate, step, extras):
    n = prob.n
    tv = (float(A.tau), float(B.tau))
    loc = None
    if locate and A.lu is not None and B.lu is not None and not A.lu.singular and not B.lu.singular:
        loc = locate_branch_point(prob, A.y, A.t, A.lu, A.tau, B.y, B.t, B.lu, B.tau, tol=tol)
    if loc is None:
        return _unlocated(prob, "branch_point", A, A, B, tv)
    y, psi, mu, it, dp, res = loc
    t_hint = _unit(A.t + B.t)
    try:
        phi1, phi2 = bp_nullspace(prob, y, psi, t_hint)
        nv = np.array([prob.tangent_to_user(phi1), prob.tangent_to_user(phi2)])
    except ContinuationError:
        nv = None
    _, nz = prob.residual_jac(y[:n], y[n])
    sp_ = SpecialPoint("branch_point", float(y[n]), prob.x_of(y), True, dp,
                       tangent=prob.tangent_to_user(t_hint), left_null_vector=_unit(psi / prob.rs),
                       null_vectors=nv, test_values=tv, residual_norm=res, iterations=it, extra={"mu": mu})
    row = dict(p=float(y[n]), step=step, ds=float("nan"), corrector_iterations=it, label="branch_point",
               **extras(y, nz))
    entry = _Entry(y, t_hint, row)
    sp_.extra["_entry"] = entry
    return sp_, entry, _theta(A, B, y)


def _unlocated(prob, kind, E, A, B, tv):
    """A special point that was detected but not located: reported at the converged bracketing point E."""
    n = prob.n
    sp_ = SpecialPoint(kind, float(E.y[n]), prob.x_of(E.y), False, float(abs(B.y[n] - A.y[n])),
                       tangent=prob.tangent_to_user(E.t), test_values=tv)
    sp_.extra["_entry"] = E
    if E.row is not None:
        E.row["label"] = E.row["label"] or kind
    else:
        E.pending = E.pending or kind
    return sp_, None, 0.0 if E is A else 1.0
