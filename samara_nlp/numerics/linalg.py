"""The one LU policy of the engine: dense LAPACK for small systems, SuperLU for large ones.

Policy (everything that factorises a Jacobian comes here):

* ``n <= DENSE_LIMIT``: LAPACK ``getrf``/``getrs`` called directly (small
  systems are bound by call overhead, not flops), or, for a matrix solved
  once without its determinant (a Newton step), NumPy's ``gesv``
  (:class:`DenseSolve`): a small solve then never imports scipy (0.3 s with
  scipy.sparse.linalg, more than a seed-001 solve; ``benchmarks/startup.py``),
  while continuation keeps the factors for its determinant and its solves;
* larger: SuperLU with a fill-reducing minimum-degree ordering on A + A^T,
  computed once per sparsity pattern where the pattern repeats
  (:class:`SparseFactory`), and partial pivoting only where a diagonal pivot
  falls below ``PIVOT_THRESHOLD`` of its column's largest entry, followed by
  one step of iterative refinement. A solve whose backward error after the
  refinement exceeds ``BACKWARD_ERROR`` (element growth from a small pivot)
  refactorises at ``SAFE_PIVOT_THRESHOLD`` and solves again.

SuperLU's default threshold (1.0: always the largest pivot) undoes the
minimum-degree ordering at the decelerator's solutions: at the 80 x 40 inner
problem one factorisation took 7.5 s at 0.1, 188 ms at 0.01 and 93 ms at
0.001, for the same residual of the solve; over the 104 factorisations of
the 80 x 40 level, 1e-6 costs 25 % less than 1e-3 (the factors 1.55 M ->
1.37 M nonzeros) at the same backward error, 1e-11 after the refinement
(docs/benchmarks.md, eighth pass).

Every factorisation reports ``singular`` (exactly singular to the
factorisation), the determinant's ``sign`` and ``logabsdet`` (for the
branch-point test of continuation).
"""
from __future__ import annotations

import numpy as np

from . import single_threaded_blas

DENSE_LIMIT = 200
PIVOT_THRESHOLD = 1e-6
SAFE_PIVOT_THRESHOLD = 1e-3     # the refactorisation of a solve that failed BACKWARD_ERROR
BACKWARD_ERROR = 1e-10
# factorisations made in this process, by kind: what a solve path costs, independent of the machine's speed
# (read with factorizations(); benchmarks and tests compare counts, never times)
_COUNT = {"sparse": 0, "dense": 0}


def factorizations() -> dict:
    """How many sparse (SuperLU) and dense LU factorisations this process has made so far."""
    return dict(_COUNT)
single_threaded_blas()     # the dense path: a second BLAS thread made a 162 x 162 LU 30-90 ms instead of 0.2


_LAPACK = []


def _lapack():
    """LAPACK getrf/getrs through scipy.linalg, imported on the first :class:`DenseLU`."""
    if not _LAPACK:
        from scipy.linalg import get_lapack_funcs

        _LAPACK.extend(get_lapack_funcs(("getrf", "getrs"), (np.zeros(1),)))
    return _LAPACK


def _sparse():
    """scipy.sparse and its linalg, imported on first sparse use (0.5 s a dense-only command need not pay)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    if not _HEAP_KEPT:
        _keep_heap()
    return sp, spla


_HEAP_KEPT = []
HEAP_KEEP_BYTES = 256 * 2 ** 20
HEAP_TRIM_BYTES = 64 * 2 ** 20     # free memory above this at the heap's top goes back to the system


def _keep_heap():
    """Large blocks stay in the C heap once freed (glibc only; elsewhere nothing is changed).

    A Newton iteration on a large mesh frees the last LU's factors (tens of MB) and allocates the next's.
    By default glibc maps blocks of this size on their own and unmaps them when freed, so every
    factorisation faults its pages in afresh: at the decelerator's 80 x 40, 1.2 s of system time in a
    12 s solve, 0.4 s with the blocks kept (peak memory 399 -> 483 MB; docs/benchmarks.md). What lies free
    at the heap's top beyond ``HEAP_TRIM_BYTES`` is returned: with 512 MB kept there the 80 x 40 process
    peaked at 542-556 MiB, with 64 MB at 494-495 MiB for 0.3 s more system time (twelfth pass)."""
    _HEAP_KEPT.append(True)
    import ctypes
    import ctypes.util
    import os
    import sys

    if not sys.platform.startswith("linux") or os.environ.get("MALLOC_MMAP_THRESHOLD_"):
        return                      # not glibc, or the user has chosen
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return
    M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
    mallopt(M_MMAP_THRESHOLD, HEAP_KEEP_BYTES)
    mallopt(M_TRIM_THRESHOLD, HEAP_TRIM_BYTES)


def _perm_parity(perm: np.ndarray) -> int:
    """+1 for an even permutation, -1 for odd (cycle count by pointer jumping, vectorised)."""
    n = perm.size
    if n == 0:
        return 1
    m = np.arange(n)
    q = np.asarray(perm, dtype=np.int64)
    for _ in range(int(np.ceil(np.log2(n))) + 1):
        m = np.minimum(m, m[q])
        q = q[q]
    cycles = int(np.count_nonzero(m == np.arange(n)))
    return -1 if (n - cycles) % 2 else 1


class _Factors:
    sparse = False
    singular = False
    _diag = np.zeros(0)
    _perm_sign = 1

    @property
    def sign(self) -> float:
        if self.singular:
            return 0.0
        return float(self._perm_sign * np.prod(np.sign(self._diag)))

    @property
    def logabsdet(self) -> float:
        if self.singular:
            return -np.inf
        return float(np.sum(np.log(np.abs(self._diag))))

    def _check(self):
        if not np.all(np.isfinite(self._diag)) or np.any(self._diag == 0.0):
            self.singular = True


class DenseSolve(_Factors):
    """A dense square matrix to be solved once (a Newton step): NumPy's LAPACK ``gesv`` (LU with partial
    pivoting) at the solve, the determinant by ``slogdet`` only when asked. Needs no scipy.linalg (0.2-0.3 s
    to import, more than a seed-001 solve); a second solve or the determinant refactorises."""

    def __init__(self, A):
        _COUNT["dense"] += 1
        self._A = np.array(A, dtype=float)
        self.n = self._A.shape[0]
        self._finite = bool(np.all(np.isfinite(self._A)))
        self._sd = None

    def _slogdet(self):
        if self._sd is None:
            if self.n == 0:
                self._sd = (1.0, 0.0)
            elif not self._finite:
                self._sd = (0.0, -np.inf)
            else:
                sign, logdet = np.linalg.slogdet(self._A)
                self._sd = (float(sign), float(logdet))
        return self._sd

    @property
    def singular(self) -> bool:
        sign, logdet = self._slogdet()
        return not (sign != 0.0 and np.isfinite(logdet))

    @property
    def sign(self) -> float:
        return 0.0 if self.singular else self._slogdet()[0]

    @property
    def logabsdet(self) -> float:
        return -np.inf if self.singular else self._slogdet()[1]

    def solve(self, b, trans: bool = False):
        """Raises LinAlgError for a matrix exactly singular to the factorisation (or not finite)."""
        if not self._finite:
            raise np.linalg.LinAlgError("singular matrix")
        return np.linalg.solve(self._A.T if trans else self._A, np.asarray(b, float))


class DenseLU(_Factors):
    """LAPACK LU of a dense square matrix (``getrf`` once, ``getrs`` per solve, the determinant from the
    factors): for continuation, which needs the determinant's sign at every point and several solves."""

    def __init__(self, A):
        _COUNT["dense"] += 1
        A = np.array(A, dtype=float, order="F")
        self.n = A.shape[0]
        getrf, _ = _lapack()
        lu, piv, info = getrf(A, overwrite_a=1)
        self._lu, self._piv = lu, piv
        self._diag = np.diag(lu)
        self._perm_sign = -1 if int(np.count_nonzero(piv != np.arange(piv.size))) % 2 else 1
        self._check()

    def solve(self, b, trans: bool = False):
        if self.singular:
            raise np.linalg.LinAlgError("singular matrix")
        _, getrs = _lapack()
        x, info = getrs(self._lu, self._piv, np.asarray(b, float), trans=1 if trans else 0)
        return x


# SuperLU's supernode relaxation and panel size for the engine's ordered matrices: smaller than its defaults
# (10 and 20), 7-11 % less time per factorisation of the decelerator's Jacobians from 608 to 9 612 unknowns
# (medians of 15, interleaved; docs/benchmarks.md, fourteenth pass)
SUPERNODE_RELAX = 1
PANEL_SIZE = 8


class SparseLU(_Factors):
    """SuperLU of a CSC matrix with the engine's pivot threshold and one refinement step.

    ``ordered``: the matrix is already in a fill-reducing order (from a
    :class:`SparseFactory`), so SuperLU keeps it. ``refine=False``: no
    refinement step (a Newton direction needs a backward-stable solve, not
    the last digits of an ill-conditioned one); the backward-error test stays.
    """

    sparse = True

    def __init__(self, A, ordered: bool = False, refine: bool = True):
        _COUNT["sparse"] += 1
        sp, spla = _sparse()
        self.A = sp.csc_matrix(A)
        self.n = self.A.shape[0]
        self._ordered = ordered
        self.refine = refine
        self._lu = None
        self._verified = False
        self.threshold = PIVOT_THRESHOLD
        if not np.all(np.isfinite(self.A.data)):
            self.singular = True
            return
        self._factor()
        # U's diagonal and the permutations' parity only for the determinant (continuation's sign test):
        # copying U out of SuperLU costs about as much as a solve at 80 x 40

    def _factor(self):
        _, spla = _sparse()
        self.__dict__.pop("_d", None)
        try:
            if self._ordered:
                self._lu = spla.splu(self.A, permc_spec="NATURAL", diag_pivot_thresh=self.threshold,
                                     relax=SUPERNODE_RELAX, panel_size=PANEL_SIZE, options=dict(SymmetricMode=True))
            else:
                self._lu = spla.splu(self.A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=self.threshold)
        except RuntimeError:  # "Factor is exactly singular": a zero pivot
            self.singular = True
            self._lu = None

    @property
    def _diag(self):
        if "_d" not in self.__dict__:
            if self._lu is not None and not self._verified:
                # the determinant only from factors that have passed the backward-error test (a solve with
                # a known answer refactorises them if they have not)
                try:
                    self.solve(self.A @ np.ones(self.n))
                except np.linalg.LinAlgError:    # singular after all, at the safe threshold
                    pass
            self._d = self._lu.U.diagonal() if self._lu is not None else np.zeros(0)
            self._check()       # a pivot overflowed to inf or underflowed to zero: singular after all
        return self._d

    @property
    def _perm_sign(self):
        return _perm_parity(self._lu.perm_r) * _perm_parity(self._lu.perm_c) if self._lu is not None else 1

    @property
    def sign(self) -> float:
        d = self._diag
        return 0.0 if self.singular else float(self._perm_sign * np.prod(np.sign(d)))

    @property
    def logabsdet(self) -> float:
        d = self._diag
        return -np.inf if self.singular else float(np.sum(np.log(np.abs(d))))

    def solve(self, b, trans: bool = False):
        if self.singular:
            raise np.linalg.LinAlgError("singular matrix")
        b = np.asarray(b, float)
        t = "T" if trans else "N"
        A = self.A.T if trans else self.A
        x = self._lu.solve(b, trans=t)
        res = b - A @ x
        if self.refine and np.linalg.norm(res) > 1e-12 * np.linalg.norm(b):
            x = x + self._lu.solve(res, trans=t)
            res = b - A @ x
        # normwise backward error |r| / (|A| |x| + |b|) (infinity norms): at the size of rounding for a stable
        # factorisation; far above it, a small pivot has grown the factors' entries
        scale = self._norm(trans) * float(np.max(np.abs(x), initial=0.0)) + float(np.max(np.abs(b), initial=0.0))
        err = float(np.max(np.abs(res), initial=0.0))
        if not err <= BACKWARD_ERROR * scale and self.threshold < SAFE_PIVOT_THRESHOLD:
            _COUNT["sparse"] += 1
            self.threshold = SAFE_PIVOT_THRESHOLD
            self._factor()
            if self.singular:
                raise np.linalg.LinAlgError("singular matrix")
            return self.solve(b, trans)
        self._verified = True
        return x

    def _norm(self, trans: bool) -> float:
        """|A|_inf (|A^T|_inf for ``trans``), once per matrix"""
        key = "_norm_t" if trans else "_norm_n"
        if key not in self.__dict__:
            absA = abs(self.A)
            sums = np.asarray(absA.sum(axis=0 if trans else 1)).ravel()
            self.__dict__[key] = float(np.max(sums, initial=0.0))
        return self.__dict__[key]


def lu(A, once: bool = False):
    """The factorisation of one square matrix (dense array or SciPy sparse) by the policy; ``once``: a
    dense matrix will be solved once and its determinant is not needed (:class:`DenseSolve`)."""
    dense = DenseSolve if once else DenseLU
    if hasattr(A, "tocsc"):     # a SciPy sparse matrix
        if A.shape[0] <= DENSE_LIMIT:
            return dense(A.toarray())
        return SparseLU(A)
    return dense(A)


class _PermutedLU:
    """LU of P D A P^T (P a symmetric permutation, D > 0 diagonal); solves and det sign refer to A."""

    sparse = True

    def __init__(self, inner: SparseLU, q: np.ndarray, d: np.ndarray | None):
        self._lu, self._q, self._d = inner, q, d
        self.n = inner.n

    singular = property(lambda self: self._lu.singular)
    sign = property(lambda self: self._lu.sign)  # det(D) > 0 and det(P)^2 = 1
    logabsdet = property(lambda self: self._lu.logabsdet)

    def solve(self, b, trans: bool = False):
        b = np.asarray(b, float)
        d = self._d
        if not trans and d is not None:
            b = d * b
        y = self._lu.solve(b[self._q], trans=trans)
        x = np.empty_like(y)
        x[self._q] = y
        if trans and d is not None:
            x = d * x
        return x


class SparseFactory:
    """Sparse LU for one fixed pattern: the fill-reducing order computed once, dense rows scaled down.

    Minimum degree on A + A^T (computed once per pattern) orders the unknowns,
    so a Newton iteration pays SuperLU's symbolic analysis once. Dense rows
    (the border of a bordered Jacobian, normalisation rows) are scaled by a
    tiny positive factor before factorising: partial pivoting then never
    selects them early, which would otherwise fill the factors completely
    once a pivot of an indefinite J passes near zero (past a fold). Row
    scaling keeps the solution and the sign of the determinant.
    """

    def __init__(self, shape, row, colind):
        sp, spla = _sparse()
        n = shape[0]
        nnz = len(row)
        A = sp.csc_matrix((np.arange(1, nnz + 1, dtype=float), row, colind), shape=shape)
        S = (A != 0).astype(float)
        S = (S + S.T + sp.eye(n) * (n + 1.0)).tocsc()
        # SuperLU's ordering (minimum degree, then its elimination tree's postorder) from an incomplete
        # factorisation that drops every entry: the same perm_c as the complete one's, without its fill
        # (80 x 40: 0.05 s against 0.13 s)
        order = spla.spilu(S, drop_tol=1e300, fill_factor=1, permc_spec="MMD_AT_PLUS_A",
                           options=dict(SymmetricMode=True)).perm_c
        q = np.argsort(order)  # new position k holds old index q[k]
        Ap = A[q][:, q].tocsc()
        Ap.sort_indices()
        self.q = q
        self.map = Ap.data.astype(np.int64) - 1
        self.row, self.colind, self.shape = Ap.indices, Ap.indptr, shape
        counts = np.bincount(np.asarray(row), minlength=n)
        self.dense_rows = np.flatnonzero(counts > max(16, int(4 * np.sqrt(n))))
        self._row_of_data = np.asarray(row)
        self._dense_mask = np.isin(self._row_of_data, self.dense_rows)

    def factor(self, data, refine: bool = True):
        """The factorisation of the matrix with this pattern and nonzeros ``data`` (column-major);
        ``refine``: as :class:`SparseLU`'s."""
        data = np.asarray(data, float)
        d = None
        if self.dense_rows.size:
            big = float(np.max(np.abs(data[~self._dense_mask]), initial=0.0)) or 1.0
            d = np.ones(self.shape[0])
            for i in self.dense_rows:
                m = float(np.max(np.abs(data[self._row_of_data == i]), initial=0.0)) or 1.0
                d[i] = 1e-8 * big / m
            data = data * d[self._row_of_data]
        sp, _ = _sparse()
        Ap = sp.csc_matrix((data[self.map], self.row, self.colind), shape=self.shape)
        return _PermutedLU(SparseLU(Ap, ordered=True, refine=refine), self.q, d)


_FACTORIES: dict = {}
FACTORIES_KEPT = 8


def factory_for(shape, row, colind, local: int = 0):
    """The :class:`SparseFactory` of a pattern (:class:`CondensedFactory` with ``local`` unknowns), shared
    by every caller with the same pattern: a lifted system's Schur complement has its model's Jacobian's
    pattern, and the inner/outer iteration's inner block its held system's (one ordering and one copy for
    each). The last ``FACTORIES_KEPT`` patterns are kept."""
    import hashlib

    row, colind = np.ascontiguousarray(row, np.int64), np.ascontiguousarray(colind, np.int64)
    key = (tuple(shape), local, hashlib.blake2b(row.tobytes() + b"|" + colind.tobytes(), digest_size=16).digest())
    f = _FACTORIES.pop(key, None) or (CondensedFactory(shape, row, colind, local) if local
                                      else SparseFactory(shape, row, colind))
    _FACTORIES[key] = f
    while len(_FACTORIES) > FACTORIES_KEPT:
        _FACTORIES.pop(next(iter(_FACTORIES)))
    return f


class CondensedLU:
    """The factors of [A B; C D] (D diagonal, the last ``m`` unknowns local) from the LU of the Schur
    complement S = A - B D^-1 C; det = det S det D."""

    sparse = True

    def __init__(self, factory, nz, s_lu):
        self._f, self._nz, self._s = factory, nz, s_lu
        self._D = nz[factory.kD]
        self.n = factory.n

    @property
    def singular(self) -> bool:
        return bool(self._s.singular or not np.all(self._D != 0))

    @property
    def sign(self) -> float:
        return 0.0 if self.singular else float(self._s.sign * np.prod(np.sign(self._D)))

    @property
    def logabsdet(self) -> float:
        return -np.inf if self.singular else float(self._s.logabsdet + np.sum(np.log(np.abs(self._D))))

    def solve(self, b, trans: bool = False):
        if self.singular:
            raise np.linalg.LinAlgError("singular matrix")
        f, nz = self._f, self._nz
        b = np.asarray(b, float)
        D = self._D if b.ndim == 1 else self._D[:, None]
        B, C = f.block(nz, f.kB, f.B_rc), f.block(nz, f.kC, f.C_rc)
        if trans:       # [A' C'; B' D]
            B, C = C.T, B.T
        y = b[f.nx:] / D
        rhs = b[:f.nx] - B @ y
        dx = self._s.solve(rhs, trans) if b.ndim == 1 else np.column_stack(
            [self._s.solve(rhs[:, j], trans) for j in range(rhs.shape[1])])
        return np.concatenate([dx, y - (C @ dx) / D])


class CondensedFactory:
    """Sparse LU for one fixed pattern whose last ``m`` unknowns are local: their equations' block on
    them is diagonal (a cord's own tension, an element's internal state). Each factorisation
    eliminates them and factorises the Schur complement on the other unknowns
    (:class:`SparseFactory`, whose pattern is that of A plus B C): the size and fill of the
    unlifted Jacobian, not of the lifted one (whose SuperLU pivots off the small local diagonal:
    6.4 M factor entries and 0.8-1.3 s at the decelerator's 40 x 20 against 0.26 M and 10 ms,
    docs/benchmarks.md, twelfth pass)."""

    def __init__(self, shape, row, colind, m):
        sp, _ = _sparse()
        n = shape[0]
        nx = n - m
        self.n, self.nx, self.m = n, nx, m
        row = np.asarray(row, np.int64)
        col = np.repeat(np.arange(n, dtype=np.int64), np.diff(np.asarray(colind, np.int64)))
        loc_r, loc_c = row >= nx, col >= nx
        d = loc_r & loc_c
        if not np.all(row[d] == col[d]) or np.unique(row[d]).size != m:
            raise ValueError("the local unknowns' block is not diagonal with a full diagonal")
        self.kD = np.empty(m, np.int64)
        self.kD[row[d] - nx] = np.flatnonzero(d)
        kA = np.flatnonzero(~loc_r & ~loc_c)
        self.kB, self.kC = np.flatnonzero(~loc_r & loc_c), np.flatnonzero(loc_r & ~loc_c)
        self.B_rc = (row[self.kB], col[self.kB] - nx, (nx, m))
        self.C_rc = (row[self.kC] - nx, col[self.kC], (m, nx))
        # every (B entry of column nx + i, C entry of row nx + i) pair contributes to S[row_B, col_C]
        bi, ci = col[self.kB] - nx, row[self.kC] - nx
        kb, kc = self.kB[np.argsort(bi, kind="stable")], self.kC[np.argsort(ci, kind="stable")]
        nb, nc = np.bincount(bi, minlength=m), np.bincount(ci, minlength=m)
        sb, sc = np.concatenate([[0], np.cumsum(nb)]), np.concatenate([[0], np.cumsum(nc)])
        per = nb * nc
        owner = np.repeat(np.arange(m), per)
        k = np.arange(per.sum()) - np.repeat(np.concatenate([[0], np.cumsum(per)[:-1]]), per)
        self.pb = kb[sb[owner] + k // nc[owner]]
        self.pc = kc[sc[owner] + k % nc[owner]]
        self.pd = self.kD[owner]
        key = np.concatenate([col[kA] * nx + row[kA], col[self.pc] * nx + row[self.pb]])
        uniq, where = np.unique(key, return_inverse=True)
        self.kA, self.whereA, self.whereP = kA, where[:kA.size], where[kA.size:]
        self.nnz_s = uniq.size
        colind_s = np.concatenate([[0], np.cumsum(np.bincount(uniq // nx, minlength=nx))])
        self.schur = factory_for((nx, nx), uniq % nx, colind_s)
        self._sp = sp
        for k in ("kD", "kA", "kB", "kC", "pb", "pc", "pd", "whereA", "whereP"):     # kept per pattern: half the bytes
            setattr(self, k, getattr(self, k).astype(np.int32))
        self.B_rc = tuple(v.astype(np.int32) for v in self.B_rc[:2]) + self.B_rc[2:]
        self.C_rc = tuple(v.astype(np.int32) for v in self.C_rc[:2]) + self.C_rc[2:]

    def block(self, nz, k, rc):
        r, c, shape = rc
        return self._sp.csr_matrix((nz[k], (r, c)), shape=shape)

    def factor(self, data, refine: bool = True):
        nz = np.asarray(data, float)
        s = np.bincount(self.whereA, nz[self.kA], minlength=self.nnz_s)
        with np.errstate(divide="ignore", invalid="ignore"):
            s -= np.bincount(self.whereP, nz[self.pb] * nz[self.pc] / nz[self.pd], minlength=self.nnz_s)
        return CondensedLU(self, nz, self.schur.factor(s, refine=refine))


__all__ = ["DENSE_LIMIT", "CondensedFactory", "CondensedLU", "factory_for", "PIVOT_THRESHOLD", "DenseLU", "DenseSolve", "SparseLU", "SparseFactory", "lu",
           "factorizations"]
