"""Special points on a traced branch, located on extended systems with exact second derivatives.

* folds on the Moore-Spence system ``r = 0, J v = 0, <v0, v> = 1`` (Moore &
  Spence 1980), bracketed by a sign change of the tangent's p-component;
* simple branch points on ``r + mu psi = 0, J^T psi = 0, Jp^T psi = 0,
  <psi0, psi> = 1`` (Govaerts 2000, Sec. 4.2; the form of MATCONT's BP
  locator, Dhooge, Govaerts & Kuznetsov 2003), bracketed by a sign change of
  ``det [[J, Jp], [t^T]]``;
* stability of M x' = F(x, p) from the eigenvalues of dF/dx v = lambda M v
  (Hopf points: :mod:`.hopf`).

The extended systems are compiled once per problem (cached on it).
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..numerics.arclength import PathError, SystemFun, solve_system, unit
from ..numerics.linalg import lu as factor
from ..numerics.spectrum import EIG_DENSE_MAX, eigenvalues, stability as spectral_stability


def _cached(prob, key, make):
    d = prob.__dict__.setdefault("_extended", {})
    if key not in d:
        d[key] = make()
    return d[key]


def _moore_spence(self):
    """G(z; v0) = [r; J v; <v0, v> - 1] with z = (u, p, v), and its exact Jacobian (Moore & Spence 1980).

    The Jacobian ``[[J, Jp, 0], [(Jv)_u, (Jv)_p, J], [0, 0, v0^T]]`` is
    assembled by blocks (a dense row defeats sparse colouring).
    """
    cls, n = self.cls, self.n
    J, Jp = self.blocks
    v = cls.sym("v", n)
    v0 = cls.sym("v0", n)
    Jv = ca.mtimes(J, v)
    G = ca.vertcat(self.r, Jv, ca.dot(v0, v) - 1)
    DJv = ca.jacobian(Jv, self.y)
    DG = ca.vertcat(ca.horzcat(J, Jp, cls(n, n)),
                    ca.horzcat(DJv, J),
                    ca.horzcat(cls(1, n + 1), v0.T))
    z = ca.vertcat(self.u, self.p, v)
    return SystemFun(ca.Function("moore_spence", [z, v0], [ca.densify(G), DG.nz[:]]), DG.sparsity())

def _branch_point_system(self):
    """G(z; psi0) = [r + mu psi; J^T psi; Jp^T psi; <psi0, psi> - 1], z = (u, p, psi, mu).

    The regular extended system for a simple branch point of r(x, p) = 0
    (Govaerts 2000, Sec. 4.2; the form used by MATCONT's BP locator,
    Dhooge, Govaerts & Kuznetsov 2003): at a simple branch point mu = 0
    and psi spans the left null space of [J, Jp]. Its Jacobian is
    assembled by blocks from exact second derivatives.
    """
    cls, n = self.cls, self.n
    J, Jp = self.blocks
    psi = cls.sym("psi", n)
    psi0 = cls.sym("psi0", n)
    mu = cls.sym("mu")
    JTpsi = ca.mtimes(J.T, psi)
    JpTpsi = ca.dot(Jp, psi)
    G = ca.vertcat(self.r + mu * psi, JTpsi, JpTpsi, ca.dot(psi0, psi) - 1)
    DG = ca.vertcat(ca.horzcat(J, Jp, mu * cls.eye(n), psi),
                    ca.horzcat(ca.jacobian(JTpsi, self.y), J.T, cls(n, 1)),
                    ca.horzcat(ca.jacobian(JpTpsi, self.y), Jp.T, cls(1, 1)),
                    ca.horzcat(cls(1, n + 1), psi0.T, cls(1, 1)))
    z = ca.vertcat(self.u, self.p, psi, mu)
    return SystemFun(ca.Function("branch_point", [z, psi0], [ca.densify(G), DG.nz[:]]), DG.sparsity())

def _second_derivative(self):
    """D2H(y)[a, b] for H(y) = r(u, p), y = (u, p): exact, by forward over forward mode."""
    cls = self.cls
    a = cls.sym("a", self.n + 1)
    b = cls.sym("b", self.n + 1)
    d2 = ca.jtimes(ca.jtimes(self.r, self.y, a), self.y, b)
    return ca.Function("d2H", [self.u, self.p, a, b], [d2])


def moore_spence(prob) -> SystemFun:
    return _cached(prob, "moore_spence", lambda: _moore_spence(prob))


def branch_point_system(prob) -> SystemFun:
    return _cached(prob, "branch_point", lambda: _branch_point_system(prob))


def second_derivative(prob) -> ca.Function:
    return _cached(prob, "d2", lambda: _second_derivative(prob))


def stability_of(prob, how, x, p, nz, mass=None):
    """(stable, n_unstable) for M x' = F(x, p): the finite eigenvalues of dF/dx v = lambda M v
    in the user's coordinates (:func:`samara_nlp.numerics.spectrum.eigenvalues`)."""
    if how is None:
        return None
    if callable(how):
        return bool(how(x, p)), None
    if how != "eigenvalues":
        raise ValueError("stability must be None, 'eigenvalues' or a callable (x, p) -> bool")
    ev = eigenvalues(prob.jac_x_unscaled(nz, sparse=prob.n > EIG_DENSE_MAX), mass)
    if ev.size == 0 and prob.n > EIG_DENSE_MAX:
        return False, -1  # ARPACK found nothing: reported as not stable, n_unstable = -1
    return spectral_stability(ev)


def _sigma_min(lu, n1, seed=0, iters=4):
    """Smallest singular value of the factored matrix and its left singular vector (inverse iteration)."""
    rng = np.random.default_rng(seed)
    l = unit(rng.standard_normal(n1))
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
    v0 = unit((1 - th) * tA[:n] + th * tB[:n])
    z, ok, it, dz, res = solve_system(moore_spence(prob), np.concatenate([yg, v0]), (v0,),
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
    return unit(lu.solve(e, trans=True)[:n])


def bp_nullspace(prob, y, psi, t_hint, seed=1):
    """Orthonormal basis (phi1 ~ t_hint, phi2) of the null space of [J, Jp] at a branch point.

    Solves ``[[J, Jp, psi], [w1^T, 0], [w2^T, 0]] [q; s] = e`` for two right-hand
    sides; since psi is orthogonal to range([J, Jp]), s = 0 and q spans the
    null space (Govaerts 2000, Sec. 3.3: bordered singular systems).
    """
    n = prob.n
    _, nz = prob.residual_jac(y[:n], y[n])
    H = prob.jac_full(nz)
    w1 = unit(np.asarray(t_hint, float))
    rng = np.random.default_rng(seed)
    w2 = rng.standard_normal(n + 1)
    w2 = unit(w2 - (w2 @ w1) * w1)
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
    lu = factor(M)
    prob.counters["factorizations"] += 1
    if lu.singular:
        raise PathError("the null space of [J, Jp] at the branch point is not two-dimensional")
    e1 = np.zeros(n + 2)
    e1[n] = 1.0
    e2 = np.zeros(n + 2)
    e2[n + 1] = 1.0
    q1 = lu.solve(e1)[:n + 1]
    q2 = lu.solve(e2)[:n + 1]
    phi1 = unit(q1)
    phi2 = unit(q2 - (q2 @ phi1) * phi1)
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
    pA, pB = unit(lA[:n]), unit(lB[:n])
    if pA @ pB < 0:
        pB = -pB
    psi0 = unit((1 - th) * pA + th * pB)
    z0 = np.concatenate([yg, psi0, [0.0]])
    z, ok, it, dz, res = solve_system(branch_point_system(prob), z0, (psi0,), tol=tol, max_iter=max_iter, polish=True)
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
    return y, unit(psi), mu, it, max(dp, np.finfo(float).eps * max(1.0, abs(y[n]))), float(np.max(np.abs(r)))
