"""Hopf points of ``M x' = F(x, p)`` on a traced branch.

Detection: a sign change of the bialternate-product test function
(:func:`samara_nlp.numerics.spectrum.hopf_test`) between two accepted
points, with a complex pair nearest the imaginary axis there (a real pair
``lambda, -lambda`` is a neutral saddle, not a bifurcation, and is skipped);
a real eigenvalue crossing zero is a fold or branch point and is bracketed
by the tangent and determinant tests of :mod:`.trace` instead.

Location: Newton on the regular extended system of Jepson (1981) and
Griewank & Reddien (1983) (Govaerts 2000, Sec. 4.4.1; with a mass matrix as
in Kuznetsov 2004, Sec. 10.2.2), in the scaled coordinates of the path,

    F(x, p) = 0
    J v1 + omega M v2 = 0          (J q = i omega M q, q = v1 + i v2)
    J v2 - omega M v1 = 0
    <c, v1> - 1 = 0,  <c, v2> = 0  (fix the eigenvector's scale and phase)

with unknowns (x, p, v1, v2, omega), 3n + 2 equations; its Jacobian is
assembled by blocks from exact second derivatives (``D(J v)/D(x, p)``), so
Newton converges quadratically to a simple Hopf point (one pair ``+-i
omega``, transversal crossing, no other eigenvalue on the imaginary axis).
The system is compiled once per problem and mass matrix (cached on it).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..numerics.arclength import SystemFun, solve_system, unit
from ..numerics.spectrum import critical_pair, eigenpairs, eigenvalues, hopf_test, stability


def scaled_mass(prob, mass):
    """The diagonal mass matrix in the path's scaled coordinates: ``m_i x_scale_i / r_scale_i``."""
    n = prob.n
    m = np.ones(n) if mass is None else np.asarray(mass, float).reshape(-1)
    return m * prob.xs / prob.rs


def _hopf_system(prob):
    """G(z; c, m) = [r; J v1 + w m.v2; J v2 - w m.v1; c.v1 - 1; c.v2], z = (u, p, v1, v2, w)."""
    cls, n = prob.cls, prob.n
    J, Jp = prob.blocks
    v1, v2 = cls.sym("v1", n), cls.sym("v2", n)
    w = cls.sym("w")
    c, m = cls.sym("c", n), cls.sym("m", n)
    Jv1, Jv2 = ca.mtimes(J, v1), ca.mtimes(J, v2)
    G = ca.vertcat(prob.r, Jv1 + w * m * v2, Jv2 - w * m * v1, ca.dot(c, v1) - 1, ca.dot(c, v2))
    Dm = ca.diag(m)
    Z = cls(n, n)
    DG = ca.vertcat(
        ca.horzcat(J, Jp, Z, Z, cls(n, 1)),
        ca.horzcat(ca.jacobian(Jv1, prob.y), J, w * Dm, m * v2),
        ca.horzcat(ca.jacobian(Jv2, prob.y), -w * Dm, J, -m * v1),
        ca.horzcat(cls(1, n + 1), c.T, cls(1, n), cls(1, 1)),
        ca.horzcat(cls(1, n + 1), cls(1, n), c.T, cls(1, 1)))
    z = ca.vertcat(prob.u, prob.p, v1, v2, w)
    return SystemFun(ca.Function("hopf", [z, c, m], [ca.densify(G), DG.nz[:]]), DG.sparsity())


def hopf_system(prob) -> SystemFun:
    d = prob.__dict__.setdefault("_extended", {})
    if "hopf" not in d:
        d["hopf"] = _hopf_system(prob)
    return d["hopf"]


def spectrum_at(prob, y, mass=None):
    """Finite eigenvalues of ``J v = lambda M v`` at the scaled point y (user coordinates)."""
    n = prob.n
    _, nz = prob.residual_jac(y[:n], y[n])
    return eigenvalues(prob.jac_x_unscaled(nz), mass)


def start_guess(prob, y, mass):
    """(v1, v2, omega, c) from the critical complex eigenpair of the scaled problem at y, or None."""
    n = prob.n
    _, nz = prob.residual_jac(y[:n], y[n])
    ms = scaled_mass(prob, mass)
    w, V = eigenpairs(prob.jac_x(nz, sparse=False), None if np.all(ms == 1.0) else ms)
    lam = critical_pair(w)
    if lam is None:
        return None
    k = int(np.argmin(np.abs(w - lam)))
    q = V[:, k]
    # rotate the phase so that the real part is as large as possible, then c = Re q / |Re q|
    j = int(np.argmax(np.abs(q)))
    q = q * np.exp(-1j * np.angle(q[j]))
    c = unit(q.real.copy())
    q = q / (c @ q)
    return q.real.copy(), q.imag.copy(), float(lam.imag), c


def locate_hopf(prob, yA, yB, hA, hB, mass=None, *, tol, max_iter=25):
    """Newton on the Hopf system from the bracket [A, B] of a test-function sign change.

    Returns ``(y, omega, v1, v2, iterations, dp_estimate, residual)`` or None
    (no complex pair at the guess, Newton failed, or it left the bracket).
    """
    n = prob.n
    th = hA / (hA - hB) if np.isfinite(hA) and np.isfinite(hB) and hA != hB else 0.5
    th = min(max(th, 0.0), 1.0)
    yg = yA + th * (yB - yA)
    guess = start_guess(prob, yg, mass)
    if guess is None:
        return None
    v1, v2, om, c = guess
    ms = scaled_mass(prob, mass)
    z0 = np.concatenate([yg, v1, v2, [om]])
    z, ok, it, dz, res = solve_system(hopf_system(prob), z0, (c, ms), tol=tol, max_iter=max_iter, polish=True)
    if not ok:
        return None
    y, v1, v2, om = z[:n + 1], z[n + 1:2 * n + 1], z[2 * n + 1:3 * n + 1], float(z[3 * n + 1])
    r = prob.residual(y[:n], y[n])
    width = float(np.linalg.norm(yB - yA))
    lo, hi = min(yA[n], yB[n]) - width, max(yA[n], yB[n]) + width
    if not (np.max(np.abs(r)) <= tol and abs(om) > 1e3 * tol and lo <= y[n] <= hi
            and np.linalg.norm(y - yg) <= 2 * width + 1e-12):
        return None
    dp = abs(float(dz[n])) if dz is not None else width
    return y, abs(om), v1, v2, it, max(dp, np.finfo(float).eps * max(1.0, abs(y[n]))), float(np.max(np.abs(r)))


def is_hopf_bracket(prob, yA, yB, hA, hB, mass):
    """True when the test function changed sign between A and B and the pair that made it is complex."""
    if not (np.isfinite(hA) and np.isfinite(hB)) or hA * hB > 0:
        return False
    th = hA / (hA - hB) if hA != hB else 0.5
    ev = spectrum_at(prob, yA + min(max(th, 0.0), 1.0) * (yB - yA), mass)
    if ev.size < 2:
        return False
    i, j = np.triu_indices(ev.size, 1)
    k = int(np.argmin(np.abs(ev[i] + ev[j])))
    a, b = ev[i[k]], ev[j[k]]
    return bool(abs(a.imag) > 1e-9 * max(1.0, abs(a)) and abs(a - np.conj(b)) <= 1e-6 * max(1.0, abs(a)))


__all__ = ["locate_hopf", "hopf_system", "is_hopf_bracket", "spectrum_at", "scaled_mass", "hopf_test",
           "stability"]
