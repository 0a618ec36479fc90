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
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True, eq=False)
class ElementGroup:
    """``n_e`` elements of one kind: ``kernel(u[n_in], d[n_d], p) -> c[n_out]``; ``dofs`` (n_e, n_in) indices
    into ``x``, ``rows`` (n_e, n_out) indices into ``r``, ``data`` (n_e, n_d)."""

    kernel: ca.Function
    dofs: np.ndarray
    rows: np.ndarray
    data: np.ndarray

    @property
    def size(self) -> int:
        return int(self.dofs.shape[0])

    def gather(self, x, p):
        """The mapped kernel's inputs: (u as n_in x n_e, d as n_d x n_e)."""
        n_in = self.kernel.size1_in(0)
        u = ca.reshape(x[[int(i) for i in self.dofs.ravel()]], n_in, self.size) if n_in else ca.MX(0, self.size)
        return u, ca.DM(np.asarray(self.data, float).reshape(self.size, -1).T)

    def evaluate(self, x, p):
        """The contributions of every element, n_out x n_e."""
        u, d = self.gather(x, p)
        return self.kernel.map(self.size)(u, d, p)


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
    for g in groups:
        if g.size == 0:
            continue
        u, d = g.gather(x, p)
        outs.append(ca.vec(g.kernel.map(g.size)(u, d, p)))
        out_rows.append(np.asarray(g.rows, int).ravel())        # column-major vec of n_out x n_e: rows row-major
        jf, jr, jc = kernel_with_jacobian(g.kernel)
        if len(jr) == 0:
            outs_j.append(outs[-1])
            continue
        c, jnz = jf.map(g.size)(u, d, p)
        outs_j.append(ca.vec(c))
        jacs.append(ca.vec(jnz))
        j_rows.append(np.asarray(g.rows, int)[:, jr].ravel())
        j_cols.append(np.asarray(g.dofs, int)[:, jc].ravel())
    nx = x.numel()
    orow = np.concatenate(out_rows)
    S = ca.DM(ca.Sparsity.triplet(n_rows, orow.size, orow.tolist(), list(range(orow.size))), 1.0)
    r = ca.mtimes(S, ca.vertcat(*outs))
    r_j = ca.mtimes(S, ca.vertcat(*outs_j))
    rr, cc = np.concatenate(j_rows), np.concatenate(j_cols)
    key = cc.astype(np.int64) * n_rows + rr                  # column-major order: the CSC nonzero order
    uniq, where = np.unique(key, return_inverse=True)
    A = ca.DM(ca.Sparsity.triplet(uniq.size, key.size, where.tolist(), list(range(key.size))), 1.0)
    sp = ca.Sparsity.triplet(n_rows, nx, (uniq % n_rows).tolist(), (uniq // n_rows).tolist())
    J = ca.MX(sp, ca.mtimes(A, ca.vertcat(*jacs)))
    return r, J, r_j
