"""Residuals and exact Jacobians assembled from element kernels, as finite-element codes do.

A model with many repeated elements (a fabric's cords, strips, triangles)
writes one small CasADi Function per kind of element, ``c = kernel(u, d, p)``:
``u`` the element's unknowns (gathered from ``x`` by a local-to-global map
``dofs``), ``d`` its numeric data (rest lengths, weights, ...), ``p`` the
model's parameters; ``c`` its contributions to the residual rows ``rows``.
Then

    r = sum_e P_e^T c_e(x[dofs_e], d_e, p),     dr/dx = sum_e P_e^T (dc_e/du) P_e

with each element Jacobian ``dc/du`` formed by CasADi from the kernel's graph
(no finite differences) and mapped over the group (``Function.map``). Only
the kernels are differentiated, so building the graph costs the same at
every mesh; the global Jacobian is a constant sparse sum of element
entries. The flat alternative (one SX graph of the whole residual,
differentiated whole) gives the same function and derivative, at a build
cost that grows with the mesh (docs/benchmarks.md).

Two ways keep the kernels small where the physics allows:

* a ``frame``: contributions that are K-vectors in some axes (a cord's
  force in body axes; a node's [m pt; m] for a load affine in its
  position) are summed per point and resolved once, ``r = R(x_f) B``,
  ``dr/dx = R dB/dx + (dR/dx_f) B``; the kernel no longer reads the frame's
  unknowns ``x_f`` nor rotates per element;
* a ``spread``: a kernel returns a few resultants q and a constant matrix
  D spreads them over many rows (a strip's load over its nodes),
  ``c = D q``, ``dc/du = D dq/du``.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True, eq=False)
class Frame:
    """Axes that elements' contributions are resolved from: ``R = matrix(x[dofs], p)``, 3 x K (K = 3: a
    rotation; K = 4, [A | b]: a load affine in a point, contributed as [m pt; m])."""

    matrix: ca.Function
    dofs: np.ndarray


@dataclass(frozen=True, eq=False)
class ElementGroup:
    """``n_e`` elements of one kind: ``kernel(u[n_in], d[n_d], p) -> c[n_out]``; ``dofs`` (n_e, n_in) indices
    into ``x``, ``rows`` (n_e, n_out) indices into ``r``, ``data`` (n_e, n_d).

    ``frame``: the contributions are K-vectors per point in the frame's axes, ``rows`` their points' row
    triples (x, y, z); they are summed per point and resolved once, ``r[point] = R sum c`` (a kernel then
    needs neither the frame's unknowns nor a rotation per element).

    ``spread``: a constant (n_out, n_q) matrix D; the kernel returns q[n_q] and the element contributes D q
    (a strip's load on its nodes from two resultants): the kernel and its Jacobian stay the size of q."""

    kernel: ca.Function
    dofs: np.ndarray
    rows: np.ndarray
    data: np.ndarray
    frame: Frame | None = None
    spread: np.ndarray | None = None

    @property
    def size(self) -> int:
        return int(self.dofs.shape[0])

    def gather(self, x, p):
        """The mapped kernel's inputs: (u as n_in x n_e, d as n_d x n_e)."""
        n_in = self.kernel.size1_in(0)
        u = ca.reshape(x[np.asarray(self.dofs, np.int64).ravel().tolist()], n_in, self.size) if n_in \
            else ca.MX(0, self.size)
        return u, ca.DM(np.asarray(self.data, float).reshape(self.size, -1).T)

    def evaluate(self, x, p):
        """The contributions of every element, n_out x n_e."""
        u, d = self.gather(x, p)
        return self.spreads(self.kernel.map(self.size)(u, d, p))

    def spreads(self, q):
        """Contributions (n_out x n_e) from the kernel's outputs (n_q x n_e)."""
        return q if self.spread is None else ca.mtimes(ca.DM(ca.sparsify(ca.DM(self.spread))), q)


# merging common subexpressions costs more to build than it saves for a kernel this large (a strip's,
# 42,000 instructions: 0.2 s per mesh); a cord's 623 -> 481 instructions (docs/benchmarks.md)
CSE_MAX_INSTRUCTIONS = 5000


def kernel_jacobian(kernel: ca.Function):
    """(Function (u, d, p) -> nonzeros of dc/du as a column, their rows, their columns), from the kernel's graph."""
    u, d, p, c, nz, rows, cols = _kernel_derivative(kernel)
    return ca.Function(f"{kernel.name()}_jac", [u, d, p], [nz]), rows, cols


def kernel_with_jacobian(kernel: ca.Function):
    """(Function (u, d, p) -> (c, nonzeros of dc/du), rows, columns): contribution and Jacobian in one
    pass, common subexpressions merged (the Jacobian repeats most of the contribution's operations)."""
    u, d, p, c, nz, rows, cols = _kernel_derivative(kernel)
    f = ca.Function(f"{kernel.name()}_rj", [u, d, p], [c, nz])
    if f.n_instructions() <= CSE_MAX_INSTRUCTIONS:
        f = ca.Function(f"{kernel.name()}_rj", [u, d, p], [c, nz], {"cse": True})
    return f, rows, cols


def _kernel_derivative(kernel):
    u = ca.SX.sym("u", kernel.size1_in(0))
    d = ca.SX.sym("d", kernel.size1_in(1))
    p = ca.SX.sym("p", kernel.size1_in(2))
    c = kernel(u, d, p)
    J = ca.jacobian(c, u)
    sp = J.sparsity()
    rows, cols = sp.get_triplet()
    nz = ca.vertcat(*[J.nz[k] for k in range(sp.nnz())]) if sp.nnz() else ca.SX(0, 1)
    return u, d, p, c, nz, np.asarray(rows, int), np.asarray(cols, int)


def assemble(x: ca.MX, p: ca.MX, groups, n_rows: int):
    """(r, dr/dx, r_J) of ``sum`` over ``groups`` as MX expressions of ``x`` and ``p`` (see the module
    docstring); the Jacobian's pattern is the union of the element patterns (entries of elements sharing a
    row and an unknown are summed). ``r_J`` is ``r`` from the same kernel calls as ``dr/dx`` (each kernel
    evaluated once for both: what a Newton iteration wants); ``r`` alone calls only the contributions."""
    outs, outs_j, out_rows, jacs, j_rows, j_cols = [], [], [], [], [], []
    resolved = {}
    for g in groups:
        if g.size == 0:
            continue
        if g.frame is not None:
            resolved.setdefault(g.frame, []).append(g)
            continue
        u, d = g.gather(x, p)
        outs.append(ca.vec(g.spreads(g.kernel.map(g.size)(u, d, p))))     # the one gather of this group
        out_rows.append(np.asarray(g.rows, int).ravel())        # column-major vec of n_out x n_e: rows row-major
        jf, jr, jc = kernel_with_jacobian(g.kernel)
        if len(jr) == 0:
            outs_j.append(outs[-1])
            continue
        c, jnz = jf.map(g.size)(u, d, p)
        if g.spread is not None:
            L, jr, jc = spread_jacobian(g.spread, jr, jc)
            jnz = ca.mtimes(L, jnz)
        outs_j.append(ca.vec(g.spreads(c)))
        jacs.append(ca.vec(jnz))
        j_rows.append(np.asarray(g.rows, int)[:, jr].ravel())
        j_cols.append(np.asarray(g.dofs, int)[:, jc].ravel())
    for frame, gs in resolved.items():
        o, oj, orows, js, jr, jc = _resolved(frame, gs, x, p)
        outs.append(o)
        outs_j.append(oj)
        out_rows.append(orows)
        jacs += js
        j_rows += jr
        j_cols += jc
    nx = x.numel()
    orow = np.concatenate(out_rows)
    S = one_per_column(n_rows, orow)
    r = ca.mtimes(S, ca.vertcat(*outs))
    r_j = ca.mtimes(S, ca.vertcat(*outs_j))
    rr, cc = np.concatenate(j_rows), np.concatenate(j_cols)
    key = cc.astype(np.int64) * n_rows + rr                  # column-major order: the CSC nonzero order
    uniq, where = np.unique(key, return_inverse=True)
    A = one_per_column(uniq.size, where)
    sp = ca.Sparsity(n_rows, nx, np.searchsorted(uniq // n_rows, np.arange(nx + 1)).tolist(), (uniq % n_rows).tolist())
    J = ca.MX(sp, ca.mtimes(A, ca.vertcat(*jacs)))
    return r, J, r_j


def one_per_column(n_rows, rows):
    """The constant matrix with a 1 at (rows[k], k) in each column k (a sum by index), built in the
    compressed-column form it has: no triplets sorted (80 x 40: a million entries)."""
    rows = np.asarray(rows, np.int64)
    return ca.DM(ca.Sparsity(int(n_rows), int(rows.size), np.arange(rows.size + 1).tolist(), rows.tolist()), 1.0)


def spread_jacobian(D, jr, jc):
    """(L, rows, columns): the nonzeros of d(D q)/du = L (nonzeros of dq/du at (jr, jc)), a constant sparse map."""
    D = np.asarray(D, float)
    a_of, b_of = np.nonzero(D)
    k_of_b = [np.flatnonzero(np.asarray(jr) == b) for b in range(D.shape[1])]
    key, src, val = [], [], []
    for a, b in zip(a_of, b_of):
        for k in k_of_b[b]:
            key.append(int(jc[k]) * D.shape[0] + int(a))
            src.append(int(k))
            val.append(float(D[a, b]))
    uniq, row = np.unique(np.asarray(key, np.int64), return_inverse=True)
    L = ca.DM.triplet(row.tolist(), src, ca.DM(val), uniq.size, len(jr))
    return L, uniq % D.shape[0], uniq // D.shape[0]


def _frame_function(frame: Frame):
    """(R, the nonzero columns of d vec(R) / du) of a frame as one Function, and those columns."""
    u = ca.SX.sym("u", frame.matrix.size1_in(0))
    p = ca.SX.sym("p", frame.matrix.size1_in(1))
    R = frame.matrix(u, p)
    dR = ca.jacobian(ca.vec(R), u)
    cols = [k for k in range(u.numel()) if dR[:, k].nnz()]
    return ca.Function("frame", [u, p], [R, dR[:, cols]]), cols


def _resolved(frame, groups, x, p):
    """Contributions, residual rows and Jacobian entries of groups in ``frame``'s axes: summed per point
    (B, 3 x points), then r = R B, dr/dx = R dB/dx + (dR/du B) in the frame's columns."""
    K = frame.matrix.size2_out(0)
    trip = [np.asarray(g.rows, int).reshape(g.size, -1, 3) for g in groups]
    first = np.concatenate([t[:, :, 0].ravel() for t in trip])
    points, where, slot = np.unique(first, return_index=True, return_inverse=True)
    point_rows = np.concatenate([t.reshape(-1, 3) for t in trip])[where]       # (points, 3)
    n_t = points.size
    # residual: entry (e, a) of a group's n_out x n_e contributions -> K t + a % K
    tgt, c, c_j, jt, jv, off = [], [], [], [], [], 0
    pair_key, pair_comp = [], []
    for g, t in zip(groups, trip):
        n_out = g.kernel.size1_out(0)
        s_e = slot[off:off + t[:, :, 0].size].reshape(g.size, -1)             # point slot of (e, a // 3)
        off += s_e.size
        a = np.arange(n_out)
        tgt.append((K * s_e[:, a // K] + a % K).ravel())
        u, d = g.gather(x, p)
        c.append(ca.vec(g.kernel.map(g.size)(u, d, p)))
        jf, jr, jcl = kernel_with_jacobian(g.kernel)
        cj, jnz = jf.map(g.size)(u, d, p)
        c_j.append(ca.vec(cj))
        if len(jr):
            jv.append(ca.vec(jnz))
            pt = s_e[:, jr // K]                                               # (n_e, n_jnz)
            col = np.asarray(g.dofs, int)[:, jcl]
            pair_key.append((pt.astype(np.int64) * x.numel() + col).ravel())
            pair_comp.append(np.broadcast_to(jr % K, pt.shape).ravel())
    tgt = np.concatenate(tgt)
    Sb = one_per_column(K * n_t, tgt)
    B = ca.reshape(ca.mtimes(Sb, ca.vertcat(*c)), K, n_t)
    B_j = ca.reshape(ca.mtimes(Sb, ca.vertcat(*c_j)), K, n_t)
    fun, cols = _frame_function(frame)
    R, dR = fun(x[[int(i) for i in frame.dofs]], p)
    rows_out = point_rows.ravel()
    jacs, j_rows, j_cols = [], [], []
    if jv:
        key, comp = np.concatenate(pair_key), np.concatenate(pair_comp)
        pairs, m = np.unique(key, return_inverse=True)
        k = K * m + comp
        Ab = one_per_column(K * pairs.size, k)
        Jb = ca.reshape(ca.mtimes(Ab, ca.vertcat(*jv)), K, pairs.size)
        jacs.append(ca.vec(ca.mtimes(R, Jb)))
        j_rows.append(point_rows[pairs // x.numel()].ravel())
        j_cols.append(np.repeat(pairs % x.numel(), 3))
    for j, kcol in enumerate(cols):
        jacs.append(ca.vec(ca.mtimes(ca.reshape(dR[:, j], 3, K), B_j)))
        j_rows.append(rows_out)
        j_cols.append(np.full(rows_out.size, int(frame.dofs[kcol])))
    return ca.vec(ca.mtimes(R, B)), ca.vec(ca.mtimes(R, B_j)), rows_out, jacs, j_rows, j_cols
