"""The one bridge from CasADi to NumPy/SciPy.

A plain call of a CasADi Function from Python costs tens of microseconds of
wrapper overhead and returns ``DM`` objects whose conversion to SciPy goes
through Python lists. :class:`FastFunction` evaluates through preallocated
buffers instead (``Function.buffer``): inputs and outputs are flat NumPy
arrays of nonzeros, and a sparse output keeps its pattern, cached once in a
:class:`Pattern`, so a sparse Jacobian becomes a SciPy matrix without a copy
of its structure.
"""
from __future__ import annotations

import casadi as ca
import numpy as np


def csc(M):
    """A CasADi DM (sparse or dense) as a SciPy CSC matrix with the same nonzeros."""
    import scipy.sparse as sp

    M = ca.DM(M)
    colind, row = M.sparsity().get_ccs()
    return sp.csc_matrix((np.asarray(M.nonzeros(), float), np.asarray(row), np.asarray(colind)),
                         shape=(M.size1(), M.size2()))


def dense(M) -> np.ndarray:
    """A CasADi DM (or anything array-like) as a dense float array."""
    if isinstance(M, (ca.DM, ca.SX, ca.MX)):
        return np.asarray(ca.DM(M).full(), float)
    return np.asarray(M, float)


class Pattern:
    """A fixed CasADi sparsity, to rebuild dense or SciPy matrices from nonzeros fast."""

    def __init__(self, sparsity: ca.Sparsity):
        self.shape = (sparsity.size1(), sparsity.size2())
        self.row = np.asarray(sparsity.row(), dtype=np.int64)
        self.colind = np.asarray(sparsity.colind(), dtype=np.int64)
        self.col = np.repeat(np.arange(self.shape[1]), np.diff(self.colind))
        self.nnz = self.row.size

    def dense(self, nz, extra_rows: int = 0):
        A = np.zeros((self.shape[0] + extra_rows, self.shape[1]))
        A[self.row, self.col] = nz
        return A

    def csc(self, nz):
        import scipy.sparse as sp

        return sp.csc_matrix((nz, self.row, self.colind), shape=self.shape)

    def matrix(self, nz, sparse: bool):
        return self.csc(nz) if sparse else self.dense(nz)


class BorderedPattern:
    """``[[M], [b^T]]`` for an ``n x (n+1)`` pattern ``M`` and a dense border row ``b``."""

    def __init__(self, pat: Pattern):
        n, m = pat.shape
        assert m == n + 1
        self.pat, self.n = pat, n
        counts = np.diff(pat.colind) + 1
        self.colind = np.concatenate([[0], np.cumsum(counts)])
        total = int(self.colind[-1])
        pos_border = self.colind[1:] - 1  # last entry of each column holds the border
        mask = np.ones(total, bool)
        mask[pos_border] = False
        self.pos_M = np.flatnonzero(mask)
        self.pos_b = pos_border
        self.row = np.empty(total, dtype=np.int64)
        self.row[self.pos_M] = pat.row
        self.row[self.pos_b] = n
        self.total = total

    def data(self, nz, b):
        out = np.empty(self.total)
        out[self.pos_M] = nz
        out[self.pos_b] = b
        return out

    def dense(self, nz, b):
        A = self.pat.dense(nz, extra_rows=1)
        A[self.n, :] = b
        return A


class FastFunction:
    """Evaluate a CasADi Function through preallocated buffers (``Function.buffer``).

    Inputs are dense vectors; each output comes back as the flat array of its
    nonzeros (column-major), with its :class:`Pattern` in ``patterns``.
    """

    def __init__(self, fun: ca.Function):
        self.fun = fun
        self.patterns = [Pattern(fun.sparsity_out(i)) for i in range(fun.n_out())]
        self._buf = None
        try:
            buf, ev = fun.buffer()
            self._args = [np.zeros(fun.nnz_in(i)) for i in range(fun.n_in())]
            self._res = [np.zeros(fun.nnz_out(i)) for i in range(fun.n_out())]
            for i, a in enumerate(self._args):
                buf.set_arg(i, memoryview(a))
            for i, r in enumerate(self._res):
                buf.set_res(i, memoryview(r))
            self._buf, self._eval = buf, ev
        except Exception:  # older CasADi: the ordinary call
            self._buf = None

    def __call__(self, *args):
        if self._buf is None:
            return [np.asarray(v.nonzeros(), float) for v in self.fun.call([ca.DM(np.ravel(a)) for a in args])]
        for a, v in zip(self._args, args):
            a[:] = np.ravel(v)
        self._eval()
        return [r.copy() for r in self._res]


__all__ = ["csc", "dense", "Pattern", "BorderedPattern", "FastFunction"]
