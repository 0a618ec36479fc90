"""Eigenvalues of an equilibrium of ``M x' = F(x, p)``: stability and the Hopf test function.

The linearisation at an equilibrium is ``M dx' = J dx`` with ``J = dF/dx``
exact from the graph; its finite eigenvalues are those of the generalised
problem ``J v = lambda M v``. For the diagonal mass matrices of the engine's
dynamic systems (1 for a differential state, 0 for an algebraic unknown) they
are the eigenvalues of the reduced Jacobian

    A = M_d^-1 (J_dd - J_da J_aa^-1 J_ad)

(d: differential, a: algebraic rows and columns), computed densely up to
:data:`EIG_DENSE_MAX` unknowns and, above, as the few of largest real part
by ARPACK on ``A`` applied as an operator (one sparse LU of ``J_aa``).

The Hopf test function is the sign of the bialternate-product determinant,
``prod_{i<j} (lambda_i + lambda_j)`` (Govaerts 2000, Sec. 4.4; Kuznetsov 2004,
Sec. 10.2), scaled to its factor nearest zero: it changes sign where a
complex pair crosses the imaginary axis (or at a neutral saddle, a real pair
``lambda, -lambda``), but not where a real eigenvalue crosses zero (a fold or
branch point) or where two real eigenvalues merge into a complex pair.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

EIG_DENSE_MAX = 400   # above this, only the rightmost few eigenvalues (ARPACK)
ARPACK_K = 8
IMAG_TOL = 1e-9       # |Im lambda| below this (relative to |lambda|) counts as real


def as_mass(mass, n):
    """A mass matrix as the vector of its diagonal (None: the identity); only diagonal ones are accepted."""
    if mass is None:
        return None
    m = np.asarray(mass.toarray() if sp.issparse(mass) else mass, float)
    if m.ndim == 2:
        if m.shape != (n, n):
            raise ValueError(f"the mass matrix is {m.shape[0]} x {m.shape[1]}, expected {n} x {n}")
        if np.any(m - np.diag(np.diag(m))):
            raise ValueError("only diagonal mass matrices are supported")
        m = np.diag(m).copy()
    m = m.reshape(-1)
    if m.size != n:
        raise ValueError(f"the mass diagonal has {m.size} entries, expected {n}")
    if np.any(m < 0):
        raise ValueError("the mass diagonal must be non-negative")
    return None if np.all(m == 1.0) else m


def eigenvalues(J, mass=None):
    """The finite eigenvalues of ``J v = lambda M v`` (M diagonal, given by its diagonal; None: identity).

    Dense ``J`` (or small sparse) gives all of them; a large sparse ``J``
    the :data:`ARPACK_K` of largest real part. Raises ``ValueError`` when the
    algebraic block ``J_aa`` is singular (the DAE is not of index one there).
    """
    n = J.shape[0]
    m = as_mass(mass, n)
    if sp.issparse(J) and n <= EIG_DENSE_MAX:
        J = J.toarray()
    if m is None:
        if sp.issparse(J):
            return _arpack(sp.csc_matrix(J), n)
        return np.linalg.eigvals(np.asarray(J, float))
    d = np.flatnonzero(m > 0)
    a = np.flatnonzero(m == 0)
    if d.size == 0:
        return np.zeros(0, complex)
    if not sp.issparse(J):
        J = np.asarray(J, float)
        A = J[np.ix_(d, d)]
        if a.size:
            try:
                A = A - J[np.ix_(d, a)] @ np.linalg.solve(J[np.ix_(a, a)], J[np.ix_(a, d)])
            except np.linalg.LinAlgError:
                raise ValueError("the algebraic block dg/dz is singular: no finite spectrum (not index one)") from None
        return np.linalg.eigvals(A / m[d][:, None])
    import scipy.sparse.linalg as spla     # with scipy.linalg 0.1-0.2 s: imported where a sparse spectrum needs it

    J = sp.csc_matrix(J)
    Jdd, Jda, Jad, Jaa = J[d][:, d], J[d][:, a], J[a][:, d], J[a][:, a].tocsc()
    lu = spla.splu(Jaa) if a.size else None
    md = m[d]

    def mv(v):
        w = Jdd @ v
        if lu is not None:
            w = w - Jda @ lu.solve(np.asarray(Jad @ v))
        return w / md

    op = spla.LinearOperator((d.size, d.size), matvec=mv, dtype=float)
    return _arpack(op, d.size)


def _arpack(A, n):
    import scipy.sparse.linalg as spla

    if n <= ARPACK_K + 2:
        return np.linalg.eigvals(A.toarray() if sp.issparse(A) else A @ np.eye(n))
    try:
        return spla.eigs(A, k=ARPACK_K, which="LR", return_eigenvectors=False, maxiter=5000)
    except spla.ArpackNoConvergence as e:
        return e.eigenvalues


def stability(ev):
    """(stable, n_unstable): stable iff every eigenvalue has a negative real part."""
    ev = np.asarray(ev)
    return bool(np.all(ev.real < 0)), int(np.count_nonzero(ev.real > 0))


def hopf_test(ev):
    """``sign(prod_{i<j} (l_i + l_j)) * min_{i<j} |l_i + l_j|``: a continuous indicator that changes
    sign at a Hopf point (and at a neutral saddle), NaN with fewer than two eigenvalues."""
    ev = np.asarray(ev, complex).reshape(-1)
    if ev.size < 2:
        return float("nan")
    i, j = np.triu_indices(ev.size, 1)
    s = ev[i] + ev[j]
    mag = np.abs(s)
    if np.any(mag == 0):
        return 0.0
    # the product is real (conjugate factors pair up); its sign from the real factors and the
    # arguments of the complex ones, summed (no overflow)
    ang = float(np.sum(np.angle(s)))
    sign = 1.0 if np.cos(ang) >= 0 else -1.0
    return sign * float(mag.min())


def critical_pair(ev):
    """The eigenvalue with Im > 0 nearest the imaginary axis (the one a Hopf point makes ``i omega``), or None."""
    ev = np.asarray(ev, complex).reshape(-1)
    cpx = ev[ev.imag > IMAG_TOL * np.maximum(1.0, np.abs(ev))]
    if cpx.size == 0:
        return None
    return complex(cpx[np.argmin(np.abs(cpx.real))])


def eigenpairs(J, mass=None):
    """All finite eigenvalues and right eigenvectors of ``J v = lambda M v`` (dense; for locating)."""
    import scipy.linalg as sla

    J = np.asarray(J.toarray() if sp.issparse(J) else J, float)
    n = J.shape[0]
    m = as_mass(mass, n)
    if m is None:
        return np.linalg.eig(J)
    w, V = sla.eig(J, np.diag(m))
    ok = np.isfinite(w) & (np.abs(w) < 1e12 * max(1.0, np.abs(J).max()))
    return w[ok], V[:, ok]


__all__ = ["eigenvalues", "eigenpairs", "stability", "hopf_test", "critical_pair", "as_mass", "EIG_DENSE_MAX"]
