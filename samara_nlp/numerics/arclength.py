"""Pseudo-arclength path following of r(x, p) = 0 given as a CasADi Function.

The predictor-corrector loop of Keller (1977) (Allgower & Georg 1990, ch. 2-3;
Seydel 2010, ch. 4), with exact derivatives from the graph, in scaled
coordinates ``u = x / x_scale`` on the scaled residual ``r / r_scale``
(scaling changes neither the solution set nor the location of folds and
branch points):

* predictor along the unit tangent t of the curve y = (u, p), computed from
  the bordered Jacobian ``A = [[J, Jp], [t_prev^T]]`` by ``A z = e_{n+1}``,
  ``t = z / |z|`` (so ``t . t_prev > 0``: the orientation stays consistent);
  after the first step it adds the curvature term ``ds^2/2 dt/ds``
  estimated from the last two tangents;
* Newton corrector (the engine's kernel, undamped, contracting updates) on
  ``[r(y); t . (y - y_pred)] = 0`` with the exact bordered Jacobian; a point
  is accepted only when ``|r|_inf <= tol`` and the next update is small;
* arclength in a weighted norm (:class:`PathOptions`, ``metric``): the
  unknowns enter as the root mean square of their changes relative to
  ``max(1, |u_i|)`` (the error weights of ODE step control), the parameter
  with weight 1, as AUTO weights the parameter against the state (THL/THU)
  and BifurcationKit divides the state part by its length, so that a step
  does not shrink with the number of unknowns or with a scale the model set
  too small;
* step length from the corrector and the curve: Newton's first contraction
  rate, the distance from the predictor to the curve (the curvature times
  ds^2, or the cubic term for the quadratic predictor) and the angle between
  successive tangents, each against a nominal value; the factor is bounded
  to [1/2, 2] (Allgower & Georg 1990, Sec. 6.1); failed or suspicious steps
  are halved, and the path stops with a recorded reason if ``ds < ds_min``;
  an exact landing on a parameter bound; detection of a closed loop.

:func:`follow` is the loop alone. Continuation (``samara_nlp.continuation``)
adds special points through its ``on_step`` hook; the solve layer's global
Newton homotopy uses it as it is.
"""
from __future__ import annotations

from . import TOLERANCE

from .errors import NotConvergedError

import math
from collections import OrderedDict
from dataclasses import dataclass, fields, replace
from functools import cached_property

import casadi as ca
import numpy as np

from .interrupt import check as check_stop
from .bridge import BorderedPattern, FastFunction, Pattern
from .linalg import DENSE_LIMIT, DenseLU, SparseFactory, lu as factor
from .newton import NewtonOptions, newton


class PathError(NotConvergedError):
    """A path-following, location or deflation step could not be carried out."""


def unit(v):
    nv = float(np.linalg.norm(v))
    return v / nv if nv > 0 else v


def as_vector(v, n, name):
    a = np.asarray(v, float).reshape(-1)
    if a.size == 1 and n != 1:
        a = np.full(n, float(a[0]))
    if a.size != n:
        raise ValueError(f"{name} has {a.size} entries, expected {n}")
    return a


def check_function(F: ca.Function, n_params: int = 1):
    if not isinstance(F, ca.Function):
        raise TypeError("F must be a casadi.Function F(x, p) -> r")
    if F.n_in() != 1 + n_params or F.n_out() < 1:
        raise ValueError(f"F must take {1 + n_params} inputs (x and {n_params} scalar parameter(s)) "
                         f"and return r; it has {F.n_in()} inputs and {F.n_out()} outputs")
    n = F.numel_in(0)
    if F.size2_in(0) != 1:
        raise ValueError("x must be a column vector")
    for k in range(1, 1 + n_params):
        if F.numel_in(k) != 1:
            raise ValueError(f"input {k} of F must be a scalar parameter")
    if F.numel_out(0) != n:
        raise ValueError(f"F returns {F.numel_out(0)} residuals for {n} unknowns")
    return n


def symbolic_call(F: ca.Function, xs, rs, n_params: int = 1):
    """Symbols (u, params) and the scaled residual; SX when F can be expanded, else MX."""
    n = F.numel_in(0)
    for cls in (ca.SX, ca.MX):
        try:
            u = cls.sym("u", n)
            ps = [cls.sym(f"p{k}") for k in range(n_params)]
            r = F(ca.DM(xs) * u, *ps)
            r = ca.reshape(r, n, 1) / ca.DM(rs)
            return cls, u, ps, r
        except Exception:  # F holds nodes SX cannot evaluate (externals, interpolants, ...)
            if cls is ca.MX:
                raise
    raise AssertionError


class SystemFun:
    """A square system G(z; args) with its exact sparse Jacobian, as one Function."""

    def __init__(self, fun: ca.Function, sparsity: ca.Sparsity):
        self.fun = fun
        self._fast = FastFunction(fun)
        self.pat = Pattern(sparsity)
        self.size = self.pat.shape[0]
        self.sparse = self.size > DENSE_LIMIT

    @cached_property
    def _factory(self):
        return SparseFactory(self.pat.shape, self.pat.row, self.pat.colind)

    def __call__(self, z, *args):
        """(G, factorisation of its Jacobian)."""
        G, nz = self._fast(z, *args)
        if not np.all(np.isfinite(nz)):
            return G, None
        if self.sparse:
            return G, self._factory.factor(nz)
        return G, DenseLU(self.pat.dense(nz))


class _SystemProblem:
    def __init__(self, sys: SystemFun, args):
        self.sys, self.args = sys, args

    def linearize(self, z):
        G, lu = self.sys(z, *self.args)
        return G, lu, None

    def residual(self, z):
        return self.sys._fast(z, *self.args)[0]


def solve_system(sys: SystemFun, z0, args=(), *, tol=TOLERANCE, max_iter=20, xtol=None, polish=False):
    """Newton's method (the engine's kernel, undamped) on a square extended system.

    Returns ``(z, converged, iterations, dz, |G|_inf)``; converged means
    ``|G|_inf <= tol`` and the next Newton update below ``xtol (1 + |z|_inf)``
    (default ``xtol = tol``). At a converged point ``dz`` is the update that
    would come next (not applied): its size estimates the remaining error of
    ``z``. ``polish`` takes that one further update and keeps it if the
    re-evaluated residual is no worse.
    """
    xtol = tol if xtol is None else xtol
    prob = _SystemProblem(sys, args)
    res = newton(prob, z0, NewtonOptions(tol=tol, max_iter=max_iter, step_tol=xtol, line_search=False,
                                         label="extended system"))
    if not res.converged:
        return res.x, False, res.iterations, res.step, res.norm
    z, dz, norm, it = res.x, res.step, res.norm, res.iterations
    if polish and dz is not None:
        z2 = z + dz
        G2, lu2 = sys(z2, *args)
        res2 = float(np.max(np.abs(G2))) if G2.size else 0.0
        if np.all(np.isfinite(G2)) and res2 <= max(norm, tol) and lu2 is not None and not lu2.singular:
            step2 = -lu2.solve(G2)
            if np.all(np.isfinite(step2)):
                return z2, True, it + 1, step2, res2
    return z, True, it, dz, norm


class Problem:
    """Exact derivative Functions of one residual F(x, p) in scaled coordinates."""

    def __init__(self, F: ca.Function, x_scale=None, r_scale=None):
        n = check_function(F)
        self.F, self.n = F, n
        self.xs = np.ones(n) if x_scale is None else as_vector(x_scale, n, "x_scale")
        self.rs = np.ones(n) if r_scale is None else as_vector(r_scale, n, "r_scale")
        if np.any(self.xs <= 0) or np.any(self.rs <= 0):
            raise ValueError("scales must be positive")
        self.cls, self.u, (self.p,), self.r = symbolic_call(F, self.xs, self.rs)
        self.y = ca.vertcat(self.u, self.p)
        DH = ca.jacobian(self.r, self.y)
        self.pat = Pattern(DH.sparsity())
        self.bpat = BorderedPattern(self.pat)
        rd = ca.densify(self.r)
        self.f_r = FastFunction(ca.Function("r", [self.u, self.p], [rd]))
        self.f_rJ = FastFunction(ca.Function("rJ", [self.u, self.p], [rd, DH.nz[:]]))
        self.sparse = n + 1 > DENSE_LIMIT
        self.J_cols = self.pat.colind[n]  # nonzeros of the x-columns come first (column-major)
        self.counters = {"residual": 0, "jacobian": 0, "factorizations": 0}

    # -- evaluation -------------------------------------------------------
    def residual(self, u, p):
        self.counters["residual"] += 1
        return self.f_r(u, p)[0]

    def residual_jac(self, u, p):
        """(r, nonzeros of [J, Jp])."""
        self.counters["jacobian"] += 1
        r, nz = self.f_rJ(u, p)
        return r, nz

    @cached_property
    def _bordered_factory(self):
        bp = self.bpat
        return SparseFactory((self.n + 1, self.n + 1), bp.row, bp.colind)

    @cached_property
    def _x_factory(self):
        n, k = self.n, self.J_cols
        return SparseFactory((n, n), self.pat.row[:k], self.pat.colind[:n + 1])

    def bordered(self, nz, b):
        """The factorisation of ``[[J, Jp], [b^T]]``."""
        self.counters["factorizations"] += 1
        if not self.sparse:
            return DenseLU(self.bpat.dense(nz, b))
        return self._bordered_factory.factor(self.bpat.data(nz, b))

    def jac_x_lu(self, nz):
        """The factorisation of the square Jacobian dr/du (scaled)."""
        self.counters["factorizations"] += 1
        if not self.sparse:
            return DenseLU(self.jac_x(nz, sparse=False))
        return self._x_factory.factor(nz[:self.J_cols])

    def jac_x(self, nz, sparse=None):
        """The square Jacobian dr/du (scaled) from the nonzeros of [J, Jp]."""
        import scipy.sparse as sp

        sparse = self.sparse if sparse is None else sparse
        n = self.n
        if sparse:
            return sp.csc_matrix((nz[:self.J_cols], self.pat.row[:self.J_cols], self.pat.colind[:n + 1]),
                                 shape=(n, n))
        A = np.zeros((n, n))
        k = self.J_cols
        A[self.pat.row[:k], self.pat.col[:k]] = nz[:k]
        return A

    def jac_full(self, nz):
        return self.pat.csc(nz) if self.sparse else self.pat.dense(nz)

    def jac_x_unscaled(self, nz, sparse=None):
        """dF/dx in the user's coordinates: diag(r_scale) J_s diag(1/x_scale)."""
        import scipy.sparse as sp

        J = self.jac_x(nz, sparse)
        if sp.issparse(J):
            return sp.diags(self.rs) @ J @ sp.diags(1.0 / self.xs)
        return (self.rs[:, None] * J) / self.xs[None, :]

    # -- coordinates --------------------------------------------------------
    def to_y(self, x, p):
        return np.concatenate([np.asarray(x, float).reshape(-1) / self.xs, [float(p)]])

    def x_of(self, y):
        return y[:self.n] * self.xs

    def tangent_to_user(self, t):
        """A scaled-coordinate direction in the user's coordinates (x-part, p)."""
        return np.concatenate([t[:self.n] * self.xs, [t[self.n]]])

    def tangent_from_user(self, t):
        t = np.asarray(t, float).reshape(-1)
        return np.concatenate([t[:self.n] / self.xs, [t[self.n]]])

    @cached_property
    def blocks(self):
        """The symbolic J and Jp (for extended systems)."""
        return ca.jacobian(self.r, self.u), ca.jacobian(self.r, self.p)


class ProblemCache:
    """Reuse compiled Problems for the same Function and scales (compiling can dominate for big n)."""

    def __init__(self, size=16):
        self.size = size
        self._d: OrderedDict = OrderedDict()

    def get(self, F, x_scale=None, r_scale=None, factory=Problem):
        key = (id(F), factory,
               None if x_scale is None else np.asarray(x_scale, float).tobytes(),
               None if r_scale is None else np.asarray(r_scale, float).tobytes())
        hit = self._d.get(key)
        if hit is not None and hit[0] is F:
            self._d.move_to_end(key)
            return hit[1]
        prob = factory(F, x_scale, r_scale)
        self._d[key] = (F, prob)
        while len(self._d) > self.size:
            self._d.popitem(last=False)
        return prob


problems = ProblemCache()


# --------------------------------------------------------------------------- Newton at fixed p, the corrector
class _FixedP:
    def __init__(self, prob, p):
        self.prob, self.p = prob, p

    def linearize(self, u):
        r, nz = self.prob.residual_jac(u, self.p)
        if not np.all(np.isfinite(r)):
            return r, None, nz
        return r, self.prob.jac_x_lu(nz), nz

    def residual(self, u):
        return self.prob.residual(u, self.p)


def newton_fixed_p(prob, u0, p, *, tol, max_iter=50):
    """Damped Newton on r(u, p) = 0 at fixed p (scaled coordinates).

    Returns ``(u, converged, iterations, r)``. A converged point may sit on a
    singular Jacobian (a fold, a branch point).
    """
    res = newton(_FixedP(prob, float(p)), u0,
                 NewtonOptions(tol=tol, max_iter=max_iter, step_tol=tol, armijo=0.5e-4, min_step=1e-6,
                               singular_ok=True, label="fixed p"))
    r = prob.residual(res.x, float(p))
    return res.x, res.converged, res.iterations, r


def worst(r, k=5):
    order = np.argsort(-np.nan_to_num(np.abs(r), nan=np.inf))[:k]
    return [(int(i), float(r[i])) for i in order]


def start_point(prob, x0, p0, tol, max_iter=50, r_names=None, p_text=None):
    """Converge the first point at fixed p0 or raise naming the worst residuals (``r_names``: the
    equations' names; ``p_text``: the parameter's value as the user knows it, for the message)."""
    u0 = np.asarray(x0, float).reshape(-1) / prob.xs
    if u0.size != prob.n:
        raise ValueError(f"x0 has {u0.size} entries, F expects {prob.n}")
    u, ok, it, r = newton_fixed_p(prob, u0, float(p0), tol=tol, max_iter=max_iter)
    if not ok:
        res = float(np.max(np.abs(r))) if np.all(np.isfinite(r)) else float("nan")
        bad = ", ".join(f"{r_names[i] if r_names is not None else f'r[{i}]'} = {v:.3g}" for i, v in worst(r))
        why = (f"scaled |r|_inf = {res:.3g} > tol = {tol:g}" if not res <= tol else
               f"scaled |r|_inf = {res:.3g} <= tol = {tol:g}, but the next Newton update is not below tol")
        raise PathError(
            f"the start point did not converge: Newton at {p_text or f'fixed p = {float(p0):.9g}'} from x0 "
            f"stopped after {it} iterations with {why}; worst (scaled) residuals: {bad}")
    return u, it


class _Corrector:
    """[r(y); normal . (y - anchor)] with the bordered Jacobian."""

    def __init__(self, prob, normal, anchor):
        self.prob, self.normal, self.anchor, self.n = prob, normal, anchor, prob.n

    def linearize(self, y):
        n = self.n
        r, nz = self.prob.residual_jac(y[:n], y[n])
        f = np.concatenate([r, [float(self.normal @ (y - self.anchor))]])
        if not np.all(np.isfinite(r)):
            return f, None, nz
        return f, self.prob.bordered(nz, self.normal), nz

    def residual(self, y):  # not used: the corrector is undamped
        n = self.n
        return np.concatenate([self.prob.residual(y[:n], y[n]), [float(self.normal @ (y - self.anchor))]])


def correct(prob, y0, normal, anchor, tol, max_iter, xtol=None, info=None):
    """Newton on [r(y); normal . (y - anchor)] = 0 from y0.

    Converged when ``|r|_inf <= tol`` and the next Newton update (one solve
    with the factorisation already made) is below ``xtol (1 + |y|_inf)``.
    Returns (y, nz, lu, iterations) with lu the bordered factorisation at y
    (border ``normal``), or None; the updates must contract. ``info`` (a
    dict) receives the residual norms of the iterations (``history``).
    """
    n = prob.n
    xtol = tol if xtol is None else xtol
    res = newton(_Corrector(prob, normal, anchor), y0,
                 NewtonOptions(tol=tol, max_iter=max_iter, step_tol=xtol, line_search=False, contraction=True,
                               label="corrector"),
                 measure=lambda f: float(np.max(np.abs(f[:n]))) if n else 0.0)
    if info is not None:
        info["history"] = res.history
    if not res.converged:
        return None
    return res.x, res.extra, res.lu, res.iterations


# --------------------------------------------------------------------------- the loop
class Entry:
    """A point of the path: scaled y = (u, p), unit tangent t, its table row, the
    bordered factorisation, the determinant-sign test value tau and the nonzeros of [J, Jp]."""

    __slots__ = ("y", "t", "row", "lu", "tau", "nz", "pending")

    def __init__(self, y, t, row, lu=None, tau=0.0, nz=None):
        self.y, self.t, self.row, self.lu, self.tau, self.nz = y, t, row, lu, tau, nz
        self.pending = ""  # label of an unlocated special point reported at this entry


def first_tangent(prob, u, p0, tangent, direction):
    """The converged start's tangent (user ``tangent`` or along ``direction`` in p), its factorisation and tau."""
    n = prob.n
    e_last = np.zeros(n + 1)
    e_last[n] = 1.0
    _, nz = prob.residual_jac(u, p0)
    b = unit(prob.tangent_from_user(tangent)) if tangent is not None else direction * e_last
    lu = prob.bordered(nz, b)
    if lu.singular:  # e.g. a start exactly on a fold: border with a generic vector
        b = unit(np.random.default_rng(0).standard_normal(n + 1))
        lu = prob.bordered(nz, b)
        if lu.singular:
            raise PathError("the start point is singular: [J, Jp] has rank < n there")
    t = unit(lu.solve(e_last))
    if tangent is None and t[n] * direction < 0:
        t = -t
    tau = lu.sign * np.sign(b @ t)
    return t, lu, tau, nz


@dataclass(frozen=True)
class PathOptions:
    """How the path follower steps: every default in one place (like AUTO's constants file or
    BifurcationKit's ContinuationPar). Lengths are arclengths in the ``metric``.

    ``metric``: ``"relative"`` (the default) measures a change (du, dp) as
    ``sqrt(mean_i (du_i / max(1, |u_i|))^2 + dp^2)`` at the current point (u the
    scaled unknowns), so the parameter weighs like the typical unknown whatever
    their number; ``"euclidean"`` as ``|(du, dp)|``. The step control compares
    the corrector's first contraction rate with ``nominal_contraction``, the
    distance from the predictor to the converged point with
    ``nominal_distance`` and the turning angle with ``nominal_angle`` (rad);
    the worst of the three sets the next ds (a factor in [1/2, 2]). A step is
    rejected (halved) when its corrector fails, its tangent turns by more than
    ``max_angle`` or the corrector moves farther than the step.
    """

    ds: float = 0.01
    ds_min: float = 1e-8
    ds_max: float = 0.1
    max_steps: int = 1000
    tol: float = TOLERANCE
    max_corrector: int = 7
    max_angle: float = 0.35
    nominal_angle: float = 0.35 / 3
    nominal_contraction: float = 0.25
    nominal_distance: float = 0.1
    predictor: str = "quadratic"
    metric: str = "relative"
    closed_loop: bool = True

    def __post_init__(self):
        for name in ("ds", "ds_min", "ds_max", "tol", "max_angle", "nominal_angle", "nominal_contraction",
                     "nominal_distance"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive finite number, not {v!r}")
        if not self.ds_min <= self.ds <= self.ds_max:
            raise ValueError(f"need 0 < ds_min <= ds <= ds_max (ds_min = {self.ds_min:g}, ds = {self.ds:g}, "
                             f"ds_max = {self.ds_max:g})")
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) or self.max_steps < 1:
            raise ValueError(f"max_steps must be a whole number >= 1, not {self.max_steps!r}")
        if isinstance(self.max_corrector, bool) or not isinstance(self.max_corrector, int) or self.max_corrector < 1:
            raise ValueError(f"max_corrector must be a whole number >= 1, not {self.max_corrector!r}")
        if self.predictor not in ("quadratic", "tangent"):
            raise ValueError("predictor must be 'quadratic' or 'tangent'")
        if self.metric not in ("relative", "euclidean"):
            raise ValueError("metric must be 'relative' or 'euclidean'")

    def with_(self, **changes):
        """A copy with ``changes`` (names of fields; ``None`` keeps the default)."""
        changes = {k: v for k, v in changes.items() if v is not None}
        known = {f.name for f in fields(self)}
        bad = sorted(set(changes) - known)
        if bad:
            raise TypeError(f"unknown option {bad[0]!r} (known: {', '.join(sorted(known))})")
        return replace(self, **changes)


def path_weights(y, n, metric):
    """Diagonal of the arclength metric at the scaled point y (see :class:`PathOptions`)."""
    w = np.ones(n + 1)
    if metric == "relative" and n:
        w[:n] = 1.0 / (n * np.maximum(1.0, np.abs(y[:n])) ** 2)
    return w


def _wnorm(v, w):
    return math.sqrt(float(v @ (w * v)))


def follow(prob, first: Entry, p_min, p_max, opts: PathOptions = PathOptions(), *, row=None, on_step=None,
           progress=None, halt=None):
    """Follow the path from the converged ``first`` entry; returns ``(entries, stop_reason, stats)``.

    ``opts`` (:class:`PathOptions`) says how to step. ``row(y, nz, step, ds,
    iterations, label)`` makes each accepted point's table row; ``on_step(previous,
    new, step)`` may return entries to insert between them (located special
    points) and set ``new.pending``; ``progress(y, steps)`` is called before
    every step; a reason put into the dict ``halt`` (by ``on_step``) stops after
    that point. Stops at ``max_steps`` accepted steps, on landing exactly on
    ``p_min``/``p_max``, at a closed loop, when the step falls below ``ds_min``,
    or on an interrupt (Ctrl-C), keeping the points traced so far. Entries keep
    Euclidean unit tangents; the metric only measures steps.
    """
    n = prob.n
    tol, ds, ds_min, ds_max = opts.tol, opts.ds, opts.ds_min, opts.ds_max
    max_corrector, max_angle = opts.max_corrector, opts.max_angle
    order = 2 if opts.predictor == "quadratic" else 1      # the predictor's error is O(ds^(order + 1))
    e_last = np.zeros(n + 1)
    e_last[n] = 1.0
    row = row or (lambda y, nz, step, ds_, it, label: dict(p=float(y[n]), step=step, ds=ds_,
                                                             corrector_iterations=it, label=label))
    entries = [first]
    stop = "max_steps"
    steps = rejected = 0
    tw_prev = h_prev = None
    y_start, t_start_vec = first.y.copy(), first.t.copy()
    arclength = 0.0
    try:
        while steps < opts.max_steps:
            check_stop()      # a deferred Ctrl-C stops here (kept points), a spent time budget raises
            if progress is not None:
                progress(entries[-1].y, steps)
            cur = entries[-1]
            y = cur.y
            w = path_weights(y, n, opts.metric)
            tw = cur.t / _wnorm(cur.t, w)                  # the tangent of unit length in the metric
            pred = y + ds * tw
            if order == 2 and tw_prev is not None and h_prev:
                curv = 0.5 * ds * ds * (tw - tw_prev) / h_prev
                if _wnorm(curv, w) <= 0.25 * ds:
                    pred = pred + curv
            normal = w * tw                               # <tw, y - pred>_w = 0: the pseudo-arclength plane
            info = {}
            out = correct(prob, pred, normal, pred, tol, max_corrector, info=info)
            reason = None
            if out is None:
                reason = "corrector did not converge"
            else:
                yc, nzc, luc, itc = out
                border = normal
                t_new = unit(luc.solve(e_last))            # <tw, t_new>_w > 0: the orientation is kept
                cosang = float(t_new @ (w * tw)) / _wnorm(t_new, w)
                dist = _wnorm(yc - pred, w)
                if cosang < math.cos(max_angle):
                    reason = f"tangent turned by {math.degrees(math.acos(max(-1.0, min(1.0, cosang)))):.1f} deg"
                elif dist > ds:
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
                landed = correct(prob, yg, e_last.copy(), yg, tol, max_corrector + 3)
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
                border = normal
                luc = prob.bordered(nzc, border)
                if luc.singular:
                    border = unit(normal + 1e-3 * np.random.default_rng(2).standard_normal(n + 1))
                    luc = prob.bordered(nzc, border)
                zb = luc.solve(e_last)
                t_new = unit(zb) * np.sign(zb @ (w * tw))
                label = "bound"
                if np.linalg.norm(yc - y) <= 1e-14 * max(1.0, np.linalg.norm(y)):
                    cur.row["label"] = cur.row["label"] or "bound"
                    stop = f"reached p_{'max' if bound == p_max else 'min'}"
                    break
            # sign of det [[J, Jp], [t_new^T]] from the factorisation with any border b: det is linear in
            # b's component along the kernel (Allgower & Georg 1990, 8.1)
            tau_new = luc.sign * np.sign(float(border @ t_new))
            steps += 1
            h = _wnorm(yc - y, w)
            ds_used = ds

            new_entry = Entry(yc, t_new, None, luc, tau_new, nzc)
            if on_step is not None:
                entries.extend(on_step(cur, new_entry, steps))
            new_entry.row = row(yc, nzc, steps, ds_used, itc, label or new_entry.pending)
            entries.append(new_entry)
            cur.lu = cur.nz = None  # only the newest factorisation is needed (for the next bracket)
            arclength += h
            tw_prev, h_prev = tw, h

            if bound is not None:
                stop = f"reached p_{'max' if bound == p_max else 'min'}"
                break
            if halt:
                stop = halt.get("reason", "halted")
                break
            # ---- closed loop: the last segment passes the start point again
            if opts.closed_loop and steps >= 3 and arclength > 2 * ds_used:
                d = yc - y
                s = float((y_start - y) @ (w * d)) / max(float(d @ (w * d)), 1e-300)
                if 0.0 <= s <= 1.0 and _wnorm(y + s * d - y_start, w) <= 0.05 * h + 10 * tol \
                        and t_new @ t_start_vec > 0.5:
                    stop = "closed loop"
                    break
            # ---- next step length: the worst of contraction, distance to the curve and turning angle
            hist = info.get("history") or []
            kappa = hist[1] / hist[0] if len(hist) >= 2 and hist[0] > 0 else 0.0
            ang = math.acos(max(-1.0, min(1.0, cosang)))
            f = max(math.sqrt(kappa / opts.nominal_contraction),
                    (dist / opts.nominal_distance) ** (1.0 / (order + 1)) if dist > 0 else 0.0,
                    ang / opts.nominal_angle, 0.5)
            ds = min(max(ds / min(f, 2.0), ds_min), ds_max)
    except KeyboardInterrupt:      # keep what is traced so far: the caller writes it out
        stop = "interrupted"
    stats = dict(steps=steps, rejected_steps=rejected, arclength=arclength, final_ds=ds)
    return entries, stop, stats


__all__ = ["PathError", "Problem", "ProblemCache", "problems", "SystemFun", "solve_system", "newton_fixed_p",
           "start_point", "correct", "Entry", "first_tangent", "follow", "PathOptions", "path_weights", "unit", "check_function",
           "symbolic_call", "as_vector", "factor", "worst"]
