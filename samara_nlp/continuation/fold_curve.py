"""Two-parameter continuation of a fold, with cusp detection and location.

The fold curve of F(x, p, q) = 0 is traced in (p, q) by pseudo-arclength
continuation (q the continuation parameter) of the Moore-Spence system

    G(x, p, v; q) = [F; F_x v; <v0, v> - 1] = 0

(Moore & Spence 1980; Govaerts 2000, Sec. 4.1 and 6.1), with exact second
derivatives from the graph. Cusps are zeros of the normal-form coefficient

    a = <w, F_xx[v, v]> / (|w| |v|^2),   F_x^T w = 0,

with w oriented continuously along the curve (bordered solves with the
previous w, Govaerts 2000, Sec. 3.3), and are located by Newton on the
regular system (unknowns x, p, q, v, w, mu)

    F = 0, F_x v = 0, <v0, v> = 1, F_x^T w + mu c = 0, <w0, w> = 1, <w, F_xx[v, v]> = 0,

where mu = 0 at a solution because <c, v> != 0 (the slack makes the
overdetermined left-null-vector equations square; cf. the branch-point
system of Govaerts 2000, Sec. 4.2).
"""
from __future__ import annotations

from ..numerics import TOLERANCE

import casadi as ca
import numpy as np

from ..numerics.arclength import PathError as ContinuationError, SystemFun, as_vector as _as_vec, check_function, solve_system as newton_system, symbolic_call, unit as _unit
from ..numerics.linalg import DENSE_LIMIT, lu as LU
from .branch import Branch, SpecialPoint, make_table, state_columns
from .trace import trace


class _FoldProblem:
    """Compiled pieces of F(x, p, q) in scaled coordinates."""

    def __init__(self, F2, x_scale, r_scale):
        n = check_function(F2, n_params=2)
        self.n = n
        self.xs = np.ones(n) if x_scale is None else _as_vec(x_scale, n, "x_scale")
        self.rs = np.ones(n) if r_scale is None else _as_vec(r_scale, n, "r_scale")
        self.cls, self.u, (self.p, self.q), self.r = symbolic_call(F2, self.xs, self.rs, n_params=2)
        cls = self.cls
        self.J = ca.jacobian(self.r, self.u)
        self.v = cls.sym("v", n)
        self.w = cls.sym("w", n)
        self.f_J = ca.Function("J", [self.u, self.p, self.q], [self.J])
        self.d2v = ca.jtimes(ca.jtimes(self.r, self.u, self.v), self.u, self.v)
        self.f_d2 = ca.Function("d2", [self.u, self.p, self.q, self.v], [self.d2v])

    def fold_system(self, v0):
        """G(z, q) as a Function for the generic tracer, z = (u, p, v)."""
        Jv = ca.mtimes(self.J, self.v)
        G = ca.vertcat(self.r, Jv, ca.dot(ca.DM(v0), self.v) - 1)
        z = ca.vertcat(self.u, self.p, self.v)
        return ca.Function("fold_system", [z, self.q], [G])

    def J_at(self, u, p, q):
        J = self.f_J(u, p, q)
        return J.sparse() if self.n > DENSE_LIMIT else np.asarray(J.full())

    def left_null(self, u, p, q, v, b):
        """w with J^T w + s v = 0, <b, w> = 1 (so J^T w = 0 at a fold)."""
        n = self.n
        J = self.J_at(u, p, q)
        if hasattr(J, "tocsc"):
            import scipy.sparse as sp
            M = sp.bmat([[J, sp.csc_matrix(b.reshape(-1, 1))], [sp.csc_matrix(v.reshape(1, -1)), None]], "csc")
        else:
            M = np.zeros((n + 1, n + 1))
            M[:n, :n], M[:n, n], M[n, :n] = J, b, v
        lu = LU(M)
        if lu.singular:
            return None
        e = np.zeros(n + 1)
        e[n] = 1.0
        return lu.solve(e, trans=True)[:n]

    def right_null(self, u, p, q, b, c):
        """v with J v + s b = 0, <c, v> = 1 (so J v = 0 at a fold when b is the left null vector)."""
        n = self.n
        J = self.J_at(u, p, q)
        if hasattr(J, "tocsc"):
            import scipy.sparse as sp
            M = sp.bmat([[J, sp.csc_matrix(b.reshape(-1, 1))], [sp.csc_matrix(c.reshape(1, -1)), None]], "csc")
        else:
            M = np.zeros((n + 1, n + 1))
            M[:n, :n], M[:n, n], M[n, :n] = J, b, c
        lu = LU(M)
        if lu.singular:
            return None
        e = np.zeros(n + 1)
        e[n] = 1.0
        return lu.solve(e)[:n]

    def cusp_test(self, u, p, q, v, w):
        d2 = np.asarray(self.f_d2(u, p, q, v)).reshape(-1)
        return float(w @ d2) / (np.linalg.norm(w) * float(v @ v))

    def cusp_system(self):
        cls, n = self.cls, self.n
        par = cls.sym("par", 3 * n)
        v0, c, w0 = par[:n], par[n:2 * n], par[2 * n:]
        mu = cls.sym("mu")
        Jv = ca.mtimes(self.J, self.v)
        G = ca.vertcat(self.r, Jv, ca.dot(v0, self.v) - 1, ca.mtimes(self.J.T, self.w) + mu * c,
                       ca.dot(w0, self.w) - 1, ca.dot(self.w, self.d2v))
        Z = ca.vertcat(self.u, self.p, self.q, self.v, self.w, mu)
        DG = ca.jacobian(G, Z)
        return SystemFun(ca.Function("cusp", [Z, par], [ca.densify(G), DG.nz[:]]), DG.sparsity())


def trace_fold(F2, fold, q0, q_min, q_max, *, ds=0.01, ds_min=1e-8, ds_max=0.1, max_steps=500, direction=+1,
               tol=TOLERANCE, x_scale=None, r_scale=None, x_names=None, locate=True, **trace_kwargs) -> Branch:
    """Trace the fold curve of ``F2(x, p, q) = 0`` through a fold at ``q = q0`` in (p, q).

    ``F2`` is a CasADi Function ``(x[n], p, q) -> r[n]``; ``fold`` is a fold
    :class:`SpecialPoint` (or any object with ``.x``, ``.p`` and optionally
    ``.null_vector``) of ``x -> F2(x, p, q0)``. ``direction`` picks
    increasing or decreasing q. Returns a Branch whose points have columns
    ``p``, ``q``, the states, ``cusp_test`` (the coefficient a), ``step``,
    ``ds``, ``corrector_iterations``, ``label``; special points of kind
    ``"cusp"`` carry ``p``, ``q``, ``x``, ``null_vector`` and
    ``left_null_vector``. ``Branch.meta["null_vectors"]`` holds v per point.
    """
    fp = _FoldProblem(F2, x_scale, r_scale)
    n = fp.n
    u0 = np.asarray(fold.x, float).reshape(-1) / fp.xs
    p0 = float(fold.p)
    q0 = float(q0)
    nv = getattr(fold, "null_vector", None)
    if nv is not None:
        v0 = _unit(np.asarray(nv, float).reshape(-1) / fp.xs)
    else:  # null vector of J at the fold from bordered solves (no SVD: n may be large)
        rng = np.random.default_rng(5)
        c = _unit(rng.standard_normal(n))
        w = fp.left_null(u0, p0, q0, c, _unit(rng.standard_normal(n)))
        v = None if w is None else fp.right_null(u0, p0, q0, _unit(w), c)
        if v is None:
            raise ContinuationError("could not compute the fold's null vector")
        v0 = _unit(v)
    G = fp.fold_system(v0)
    # w continuity: one left null vector per recorded point, in order along the curve
    wl = []
    w_init = fp.left_null(u0, p0, q0, v0, _unit(np.random.default_rng(6).standard_normal(n)))
    state = {"w": _unit(w_init) if w_init is not None else _unit(np.ones(n))}

    def record(z, q):
        u, p, v = z[:n], float(z[n]), z[n + 1:]
        w = fp.left_null(u, p, q, v, state["w"])
        if w is None:
            w = state["w"]
        w = _unit(w)
        state["w"] = w
        wl.append(w)
        return {"fold_p": p, "cusp_test": fp.cusp_test(u, p, q, v, w)}

    inner = trace(G, np.concatenate([u0, [p0], v0]), q0, q_min, q_max, ds=ds, ds_min=ds_min, ds_max=ds_max,
                  max_steps=max_steps, direction=direction, tol=tol, record=record, detect=False,
                  **trace_kwargs)
    Z = inner.x
    qs = inner.points["p"].to_numpy(float)
    ps = inner.points["fold_p"].to_numpy(float)
    a = inner.points["cusp_test"].to_numpy(float)
    X = Z[:, :n] * fp.xs
    V = Z[:, n + 1:]
    rows = []
    for i in range(len(qs)):
        src = inner.points.iloc[i]
        rows.append(dict(p=ps[i], q=qs[i], cusp_test=a[i], step=int(src["step"]), ds=float(src["ds"]),
                         corrector_iterations=int(src["corrector_iterations"]), label=src["label"]))
    specials = []
    inserts = []
    cusp_sys = fp.cusp_system() if np.any(a[:-1] * a[1:] < 0) else None
    for i in range(1, len(qs)):
        if a[i - 1] * a[i] >= 0:
            continue
        th = a[i - 1] / (a[i - 1] - a[i])
        zg = (1 - th) * Z[i - 1] + th * Z[i]
        qg = (1 - th) * qs[i - 1] + th * qs[i]
        wg = _unit((1 - th) * wl[i - 1] + th * wl[i])
        vg = zg[n + 1:]
        Z0 = np.concatenate([zg[:n + 1], [qg], vg, wg / float(wg @ wg), [0.0]])
        loc = None
        if locate:
            sol, ok, it, dz, res = newton_system(cusp_sys, Z0, (np.concatenate([v0, vg, wg]),), tol=tol,
                                                 max_iter=30, polish=True)
            if ok:
                uc, pc, qc = sol[:n], float(sol[n]), float(sol[n + 1])
                vc, wc = sol[n + 2:2 * n + 2], sol[2 * n + 2:3 * n + 2]
                width = abs(qs[i] - qs[i - 1]) + abs(ps[i] - ps[i - 1]) + np.linalg.norm(Z[i] - Z[i - 1])
                near = abs(qc - qg) + abs(pc - zg[n]) <= 2 * width + 1e-12
                if near:
                    dpe = max(abs(float(dz[n])), abs(float(dz[n + 1])), np.finfo(float).eps) if dz is not None \
                        else width
                    loc = (uc, pc, qc, vc, wc, it, dpe, res)
        if loc is not None:
            uc, pc, qc, vc, wc, it, dpe, res = loc
            s = SpecialPoint("cusp", pc, uc * fp.xs, True, dpe, q=qc, null_vector=_unit(vc * fp.xs),
                             left_null_vector=_unit(wc / fp.rs), test_values=(a[i - 1], a[i]),
                             residual_norm=res, iterations=it)
            inserts.append((i, dict(p=pc, q=qc, cusp_test=0.0, step=rows[i]["step"], ds=float("nan"),
                                    corrector_iterations=it, label="cusp"), uc * fp.xs, vc))
        else:
            j = i - 1 if abs(a[i - 1]) <= abs(a[i]) else i
            s = SpecialPoint("cusp", ps[j], X[j], False, abs(ps[i] - ps[i - 1]) + abs(qs[i] - qs[i - 1]),
                             q=qs[j], test_values=(a[i - 1], a[i]))
            s.extra["row"] = j
            rows[j]["label"] = rows[j]["label"] or "cusp"
        specials.append(s)
    # insert located cusps as rows
    X_rows, V_rows = list(X), list(V)
    for k, (i, row, xc, vc) in enumerate(sorted(inserts, key=lambda t: t[0], reverse=True)):
        rows.insert(i, row)
        X_rows.insert(i, xc)
        V_rows.insert(i, vc)
    for s in specials:
        if s.located:
            s.index = next(j for j, r in enumerate(rows) if r["label"] == "cusp" and r["p"] == s.p and r["q"] == s.q)
        else:
            j = s.extra.pop("row")
            s.index = j + sum(1 for (i, *_rest) in inserts if i <= j)
    Xa = np.array(X_rows)
    table = make_table(rows, Xa, state_columns(n, x_names), lead=("p", "q"))
    meta = dict(F2=F2, null_vectors=np.array(V_rows) * fp.xs, inner=inner)
    return Branch(table, Xa, None, specials, inner.stop_reason, inner.stats, params=("p", "q"), meta=meta)
