"""EquilibriumSystem: the one object every method works on.

A model builds, once per structure, the residual ``r(x, p)`` of its steady
equilibrium as a CasADi graph, with named unknowns ``x``, named parameters
``p`` (symbolic, so a new parameter value never rebuilds anything), named
residuals, named outputs ``y(x, p)`` whose names carry their unit, scales and
bounds. Solving, continuation, sweeps, optimisation and sensitivities all use
the Functions exposed here, and nothing else.

Copies made by :meth:`EquilibriumSystem.replace` (a new parameter vector, a
new start) share the compiled Functions of the original.

A model with dynamics declares them once in a
:class:`~samara_nlp.core.dynamics.DynamicSystem`, which derives this object
(its ``dynamics`` attribute points back) and the integrator.
"""
from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from .spec import SolveHints


# Merging common subexpressions (CasADi's ``cse``) halves the decelerator's
# 10 x 5 Jacobian evaluation but costs 1-2 s of build per Function, which pays
# back after about 8,000 evaluations; a solve uses about 150. So it is off,
# and a study that expects many evaluations asks for it (``prefer_cse``).
CSE_EVALUATIONS = 8000


class _HeldNewton:
    """A held system's (r, nonzeros of J) from its parent's ``fast_newton``, sliced by index: one
    evaluation Function and one set of work buffers for both (a held Function calling the parent's
    has its own, 30 MB at the decelerator's 80 x 40)."""

    def __init__(self, block):
        from ..numerics.bridge import Pattern

        parent, _, _, rows, cols, held = block
        self._parent = parent.fast_newton
        self._np, self._nx = parent.np_, parent.nx
        self._rows, self._cols, self._held = (np.asarray(v, dtype=np.int64) for v in (rows, cols, held))
        sub, where = parent.newton_data.sparsity_out(1).sub(list(rows), list(cols), False)
        self._where = np.asarray(where, dtype=np.int64)
        self.patterns = [Pattern(ca.Sparsity.dense(len(rows), 1)), Pattern(sub)]

    def __call__(self, x, p):
        p = np.asarray(p, float).ravel()
        full = np.empty(self._nx)
        full[self._cols] = np.ravel(x)
        full[self._held] = p[self._np:]
        r, nz = self._parent(full, p[:self._np])
        return [r[self._rows], nz[self._where]]


class _HeldDense:
    """A held system's residual or outputs (the parent's outputs, then its released residuals) from the
    parent's own evaluations, sliced by index: no work buffers of its own (a held Function calling the
    parent's has them: 10 MB for the residual and as much again for the outputs at the decelerator's
    lifted 80 x 40)."""

    def __init__(self, block, released, name):
        from ..numerics.bridge import Pattern

        parent, _, _, rows, cols, held = block
        self._g, self._name = parent, name
        self._np, self._nx = parent.np_, parent.nx
        self._rows, self._cols, self._held = (np.asarray(v, dtype=np.int64) for v in (rows, cols, held))
        self._released = np.asarray(released, dtype=np.int64)
        n = self._rows.size if name == "residual" else parent.outputs.numel_out(0) + self._released.size
        self.patterns = [Pattern(ca.Sparsity.dense(n, 1))]

    def __call__(self, x, p):
        p = np.asarray(p, float).ravel()
        full = np.empty(self._nx)
        full[self._cols] = np.ravel(x)
        full[self._held] = p[self._np:]
        pb = p[:self._np]
        r = self._g.fast_residual(full, pb)[0]
        if self._name == "residual":
            return [r[self._rows]]
        return [np.concatenate([self._g.fast("outputs")(full, pb)[0], r[self._released]])]


class _SumNewton:
    """(r, nonzeros of J) of a system whose equations are a base graph's on its first unknowns and rows
    plus an extra graph's, from the two graphs' own evaluations summed by index: the base's work buffers
    and (r, J) are its own (the lifted cord net calls the model's, 30 MB of buffers not repeated)."""

    def __init__(self, base, extra: ca.Function, total: ca.Sparsity, residual: bool = False):
        from ..numerics.bridge import FastFunction, Pattern

        self._base = base.fast_residual if residual else base.fast_newton
        self._extra = FastFunction(extra)
        self._nb, self._npb = base.nx, base.np_
        self._n = total.size1()
        self.patterns = [Pattern(ca.Sparsity.dense(self._n, 1))]
        if residual:
            return
        self.patterns.append(Pattern(total))
        key = self.patterns[1].col * self._n + self.patterns[1].row
        pb, pe = self._base.patterns[1], self._extra.patterns[1]
        self._where_b = np.searchsorted(key, pb.col * self._n + pb.row)
        self._where_e = np.searchsorted(key, pe.col * self._n + pe.row)

    def __call__(self, x, p):
        x = np.ravel(x)
        out_b = self._base(x[:self._nb], np.ravel(p)[:self._npb])
        out_e = self._extra(x, p)
        r = out_e[0]
        r[:self._nb] += out_b[0]
        if len(self.patterns) == 1:
            return [r]
        nz = np.zeros(self.patterns[1].nnz)
        nz[self._where_e] = out_e[1]
        nz[self._where_b] += out_b[1]
        return [r, nz]


class _Graph:
    """The compiled CasADi Functions of one model structure (shared)."""

    _DERIVED = ("jacobian", "jacobian_p", "outputs_jacobians", "newton_data", "fast_newton", "residual_p_direction",
                "jacobian_direction_derivatives")

    def __init__(self, name, x, p, r, y, prof, x_scale, r_scale, tables=None, block=None, jac=None, r_jac=None,
                 base=None, released=()):
        self.name = name
        self._released = list(released)      # a held system's released rows, in its outputs' order
        # (base graph, extra r, extra dr/dx, extra r from the Jacobian's calls): the equations are the base's
        # on the first unknowns plus the extra ones (fast_newton and fast_residual evaluate them apart)
        self._base = base
        # dr/dx given by the model (assembled from element Jacobians, core/assembly.py), else formed here;
        # r_jac: r from the same kernel calls as dr/dx, for newton_data (one pass over the elements for both)
        self._jac = jac
        self._r_jac = r_jac
        self.cse = False
        # a held system's Jacobian is a block of its parent's: (parent graph, full x, parent p, rows, columns,
        # the held unknowns in the order of the held system's extra parameters)
        self._block = block
        self.nx, self.np_ = x.numel(), p.numel()
        self.x_sym, self.p_sym = x, p
        self.r_expr, self.y_expr, self.prof_expr = r, y, prof
        self.residual = ca.Function("residual", [x, p], [r], ["x", "p"], ["r"])
        self.outputs = ca.Function("outputs", [x, p], [y], ["x", "p"], ["y"])
        self.scales = ca.Function("scales", [p], [x_scale, r_scale], ["p"], ["x_scale", "r_scale"])
        self.profiles = None if prof is None else ca.Function("profiles", [x, p], [prof], ["x", "p"], ["table"])
        # further named tables of a solution (mesh nodes, ...): name -> (Function, column names)
        self.tables = {k: (ca.Function(k, [x, p], [e], ["x", "p"], ["table"]), list(cols))
                       for k, (e, cols) in (tables or {}).items()}

    @cached_property
    def _dr_dx(self):
        """The symbolic Jacobian, formed once and shared by ``jacobian`` and ``newton_data``."""
        if self._jac is not None:
            return self._jac
        if self._block is not None:          # no second differentiation: the parent's, called and sliced
            parent, xf, pb, rows, cols, _ = self._block
            return parent.jacobian(xf, pb)[rows, cols]
        return ca.jacobian(self.r_expr, self.x_sym)

    def prefer_cse(self, evaluations=None):
        """Build the derivative Functions with common subexpressions merged, if ``evaluations``
        (the expected number of Jacobian evaluations; None: always) pays for it."""
        if self.cse or (evaluations is not None and evaluations < CSE_EVALUATIONS):
            return
        self.cse = True
        for k in self._DERIVED:
            self.__dict__.pop(k, None)

    def _options(self):
        return {"cse": self.cse}

    @cached_property
    def jacobian(self):
        x, p = self.x_sym, self.p_sym
        return ca.Function("jacobian", [x, p], [self._dr_dx], ["x", "p"], ["J"], self._options())

    @cached_property
    def jacobian_p(self):
        x, p = self.x_sym, self.p_sym
        return ca.Function("jacobian_p", [x, p], [ca.jacobian(self.r_expr, p)], ["x", "p"], ["Jp"],
                           self._options())

    @cached_property
    def residual_p_direction(self):
        """(dr/dp) dp by forward differentiation of the graph: a path's tangent without forming dr/dp."""
        x, p = self.x_sym, self.p_sym
        dp = (ca.SX if isinstance(p, ca.SX) else ca.MX).sym("dp", p.numel())
        return ca.Function("residual_p_direction", [x, p, dp], [ca.jtimes(self.r_expr, p, dp)], ["x", "p", "dp"],
                           ["dr"], self._options())

    @cached_property
    def jacobian_direction_derivatives(self):
        """(d(J w)/dx, d(J w)/dp) for a vector w: how dr/dx applied to w changes (a singular value's gradient)."""
        x, p = self.x_sym, self.p_sym
        w = (ca.SX if isinstance(x, ca.SX) else ca.MX).sym("w", x.numel())
        jw = ca.jtimes(self.r_expr, x, w)
        return ca.Function("jacobian_direction_derivatives", [x, p, w], [ca.jacobian(jw, x), ca.jacobian(jw, p)],
                           ["x", "p", "w"], ["Jw_x", "Jw_p"], self._options())

    @cached_property
    def outputs_jacobians(self):
        """(dy/dx, dy/dp): for sensitivities and optimisation."""
        x, p = self.x_sym, self.p_sym
        return ca.Function("outputs_jac", [x, p], [ca.jacobian(self.y_expr, x), ca.jacobian(self.y_expr, p)],
                           ["x", "p"], ["Yx", "Yp"], self._options())

    @cached_property
    def compiled(self):
        """This structure's Newton Functions compiled by ``samara compile`` (None: not compiled, or a held
        system, which evaluates through its parent's)."""
        if self._block is not None or self._base is not None:
            return None
        from ..numerics.compiled import lookup

        return lookup(self.residual)

    @cached_property
    def newton_data(self):
        """(r, J) in one call: what a Newton iteration needs."""
        if self._block is not None and not self.cse:
            return self._held_newton_data()
        if self.compiled is not None:
            return self.compiled["newton_data"]
        return self._newton_data_vm()

    def _newton_data_vm(self):
        x, p = self.x_sym, self.p_sym
        r = self.r_expr if self._r_jac is None else self._r_jac
        return ca.Function("newton_data", [x, p], [ca.densify(r), self._dr_dx],
                           ["x", "p"], ["r", "J"], self._options())

    def compile(self, x, p):
        """Compile this structure's Newton Functions to C and cache them on disk
        (:mod:`samara_nlp.numerics.compiled`); this process uses them from now on."""
        from ..numerics.compiled import compile_functions

        if self._block is not None:
            raise ValueError(f"{self.name}: a held system evaluates through its parent's Functions; compile that")
        path, timings = compile_functions(
            self.residual, lambda: {"newton_data": self._newton_data_vm(), "residual_dense": self._dense("residual")},
            x, p)
        for k in ("compiled", "newton_data", "fast_newton", "fast_residual"):
            self.__dict__.pop(k, None)
        self.__dict__.get("_fast", {}).pop("residual", None)
        return path, timings

    def _held_newton_data(self):
        """A held system's (r, J): its parent's ``newton_data`` called and sliced, so the held system
        builds no Jacobian graph of its own (the parent's is built once for both)."""
        parent, _, _, rows, cols, _ = self._block
        xk, ph = ca.MX.sym("x", self.nx), ca.MX.sym("p", self.np_)
        r, J = parent.newton_data(self._parent_x(xk, ph), ph[:parent.np_])
        return ca.Function("newton_data", [xk, ph], [r[rows], J[rows, cols]], ["x", "p"], ["r", "J"])

    def _parent_x(self, xk, ph):
        """The parent's unknowns from a held system's unknowns and its extra parameters."""
        parent, _, _, _, cols, held = self._block
        return _interleaved(parent.nx, cols, xk, held, ph[parent.np_:])

    @cached_property
    def fast_newton(self):
        """``newton_data`` through buffers: (r, nonzeros of J), with J's pattern in ``.patterns[1]``."""
        from ..numerics.bridge import FastFunction
        if self._block is not None and not self.cse:
            return _HeldNewton(self._block)
        if self._base is not None:
            g, _, J_e, rJ_e = self._base
            x, p = self.x_sym, self.p_sym
            return _SumNewton(g, ca.Function("extra_newton_data", [x, p], [ca.densify(rJ_e), J_e]),
                              self._dr_dx.sparsity())
        return FastFunction(self.newton_data)

    @cached_property
    def fast_residual(self):
        from ..numerics.bridge import FastFunction

        if self._block is not None:          # the parent's residual, sliced (compiled if the parent is)
            return self.fast("residual")
        if self.compiled is not None:
            return FastFunction(self.compiled["residual_dense"])
        if self._base is not None:
            g, r_e, J_e, _ = self._base
            return _SumNewton(g, ca.Function("extra_residual", [self.x_sym, self.p_sym], [ca.densify(r_e)]),
                              J_e.sparsity(), residual=True)
        return self.fast("residual")

    def fast(self, name):
        """The Function ``name`` (residual, outputs, scales, ...) through buffers, outputs dense (cached)."""
        cache = self.__dict__.setdefault("_fast", {})
        if name not in cache and self._block is not None and name in ("residual", "outputs"):
            cache[name] = _HeldDense(self._block, self._released, name)
        if name not in cache:
            from ..numerics.bridge import FastFunction

            cache[name] = FastFunction(self._dense(name))
        return cache[name]

    def _dense(self, name):
        f = getattr(self, name)
        args = [f.mx_in(i) for i in range(f.n_in())]
        return ca.Function(f"{name}_dense", args, [ca.densify(o) for o in f.call(args)])



class NamedParameters:
    """Parameters by name, shared by the equilibrium and the dynamic system: ``p_names``, ``p0``, ``replace``."""

    def with_parameters(self, values: dict):
        """A copy with some parameters set (SI values by name)."""
        p = self.p0.copy()
        for k, v in values.items():
            p[self.p_index(k)] = float(v)
        return self.replace(p0=p)

    def p_index(self, name: str) -> int:
        try:
            return self.p_names.index(name)
        except ValueError:
            raise KeyError(f"{self.name}: no parameter {name!r} (known: {', '.join(self.p_names)})") from None


class EquilibriumSystem(NamedParameters):
    """Steady equilibrium ``r(x, p) = 0`` with names, scales and bounds.

    Parameters are CasADi symbols (SX or MX column vectors) and expressions:
    ``x`` unknowns, ``p`` parameters, ``r`` residuals (as many as unknowns),
    ``y`` outputs. ``x_scale`` and ``r_scale`` may be numbers or expressions
    of ``p`` (a typical magnitude of each unknown and each equation).
    ``profiles`` is an optional matrix expression (one row per station, one
    column per ``profile_columns`` name) for spanwise or per-strip tables.
    ``jacobian`` is an optional expression of dr/dx (a model that assembles it
    from element Jacobians, :mod:`samara_nlp.core.assembly`), ``jacobian_residual``
    ``r`` from the same element calls (evaluated with it in one pass); by default it is
    formed from ``r``. With ``base`` (another system), the equations are ``base``'s on the
    first ``base.nx`` unknowns and rows plus ``r`` (with ``jacobian`` and
    ``jacobian_residual`` given): each is evaluated by its own graph and summed.
    """

    def __init__(self, name, x, p, r, *, x_names, p_names, r_names, x0, p0,
                 y=None, y_names=(), x_scale=None, r_scale=None, x_lb=None, x_ub=None,
                 profiles=None, profile_columns=(), tables=None, case=None, info=None, hints=None,
                 dynamics=None, jacobian=None, jacobian_residual=None, base=None, _graph=None):
        x_names, p_names, r_names, y_names = map(list, (x_names, p_names, r_names, y_names))
        if _graph is None:
            sym = type(x)
            if y is None:
                y = sym(0, 1)
            if x_scale is None:
                x_scale = np.ones(x.numel())
            if r_scale is None:
                r_scale = np.ones(r.numel())
            x_scale = _as_expr(x_scale, x.numel(), sym)
            r_scale = _as_expr(r_scale, r.numel(), sym)
            _check_sizes(x, p, r, y, x_names, p_names, r_names, y_names)
            if r.numel() != x.numel():
                raise ValueError(f"{name}: {r.numel()} residuals for {x.numel()} unknowns; the system must be square")
            if jacobian is not None and jacobian.shape != (r.numel(), x.numel()):
                raise ValueError(f"{name}: a Jacobian of shape {jacobian.shape} for {r.numel()} residuals and "
                                 f"{x.numel()} unknowns")
            split = None
            if base is not None:     # r, jacobian, jacobian_residual are the extra equations'
                nb, m = base.nx, r.numel() - base.nx
                split = (base.graph, r, jacobian, jacobian_residual)
                r_b, (rJ_b, J_b) = base.graph.residual(x[:nb], p[:base.graph.np_]), \
                    base.graph.newton_data(x[:nb], p[:base.graph.np_])
                r = r + ca.vertcat(r_b, sym(m, 1))
                jacobian = jacobian + ca.diagcat(J_b, sym(m, m))
                jacobian_residual = jacobian_residual + ca.vertcat(rJ_b, sym(m, 1))
            _graph = _Graph(name, x, p, r, y, profiles, x_scale, r_scale, tables, jac=jacobian,
                            r_jac=jacobian_residual, base=split)
        self._graph = _graph
        self.name = name
        self.x_names, self.p_names, self.r_names, self.y_names = x_names, p_names, r_names, y_names
        self.profile_columns = list(profile_columns)
        self.x0 = np.asarray(x0, dtype=float).reshape(-1).copy()
        self.p0 = np.asarray(p0, dtype=float).reshape(-1).copy()
        n = len(x_names)
        self.x_lb = np.full(n, -np.inf) if x_lb is None else np.asarray(x_lb, float).reshape(-1).copy()
        self.x_ub = np.full(n, np.inf) if x_ub is None else np.asarray(x_ub, float).reshape(-1).copy()
        if self.x0.size != n or self.p0.size != len(p_names):
            raise ValueError(f"{name}: x0 has {self.x0.size} entries for {n} unknowns, "
                             f"p0 {self.p0.size} for {len(p_names)} parameters")
        self.case = case
        self.info = dict(info or {})        # the model's own description of the structure (mesh size, ...)
        self.hints = hints if hints is not None else SolveHints()
        self.dynamics = dynamics            # the DynamicSystem this equilibrium comes from, if any

    # -- the Functions --------------------------------------------------------
    @property
    def residual(self) -> ca.Function:
        return self._graph.residual

    @property
    def jacobian(self) -> ca.Function:
        """Exact sparse dr/dx from the graph."""
        return self._graph.jacobian

    @property
    def jacobian_p(self) -> ca.Function:
        """Exact sparse dr/dp from the graph."""
        return self._graph.jacobian_p

    @property
    def outputs(self) -> ca.Function:
        return self._graph.outputs

    @property
    def profiles(self) -> ca.Function | None:
        return self._graph.profiles

    @property
    def graph(self) -> _Graph:
        return self._graph

    @property
    def nx(self) -> int:
        return len(self.x_names)

    # -- copies that share the graph -----------------------------------------
    def replace(self, *, p0=None, x0=None, case=None, x_lb=None, x_ub=None, hints=None) -> "EquilibriumSystem":
        new = object.__new__(EquilibriumSystem)
        new.__dict__.update(self.__dict__)
        new.x0 = self.x0.copy() if x0 is None else np.asarray(x0, float).reshape(-1).copy()
        new.p0 = self.p0.copy() if p0 is None else np.asarray(p0, float).reshape(-1).copy()
        new.x_lb = self.x_lb.copy() if x_lb is None else np.asarray(x_lb, float).copy()
        new.x_ub = self.x_ub.copy() if x_ub is None else np.asarray(x_ub, float).copy()
        new.info = dict(self.info)
        if case is not None:
            new.case = case
        if hints is not None:
            new.hints = hints
        return new

    def x_index(self, name: str) -> int:
        try:
            return self.x_names.index(name)
        except ValueError:
            raise KeyError(f"{self.name}: no unknown {name!r} (known: {', '.join(self.x_names)})") from None

    def r_index(self, name: str) -> int:
        try:
            return self.r_names.index(name)
        except ValueError:
            raise KeyError(f"{self.name}: no residual {name!r}") from None

    def parameters(self) -> dict:
        return dict(zip(self.p_names, map(float, self.p0)))

    # -- evaluation helpers ------------------------------------------------
    def scales(self, p=None):
        xs, rs = self._graph.fast("scales")(self.p0 if p is None else p)
        return np.abs(xs), np.abs(rs)

    def eval_residual(self, x, p=None) -> np.ndarray:
        return self._graph.fast_residual(x, self.p0 if p is None else p)[0]

    def eval_outputs(self, x, p=None) -> dict:
        y = self._graph.fast("outputs")(x, self.p0 if p is None else p)[0]
        return dict(zip(self.y_names, map(float, y)))

    def profile_table(self, x, p=None):
        """The distributions (one row per station) as a DataFrame, or None."""
        if self.profiles is None:
            return None
        import pandas as pd

        m = np.asarray(self.profiles(x, self.p0 if p is None else p), float)
        return pd.DataFrame(m, columns=self.profile_columns)

    def table(self, name, x, p=None):
        """A further named table of the model (``system.graph.tables``) as a DataFrame."""
        import pandas as pd

        fun, cols = self._graph.tables[name]
        return pd.DataFrame(np.asarray(fun(x, self.p0 if p is None else p), float), columns=cols)

    # -- derived systems -------------------------------------------------------
    def hold(self, unknowns, release) -> "EquilibriumSystem":
        """Hold some unknowns as parameters and drop as many residuals.

        ``system.hold(["spin_rate"], release=["torque"])`` gives the system
        solved at a prescribed spin rate, without the torque balance: its
        parameters are the original ones followed by the held unknowns, and
        the released residuals become outputs named ``residual.<name>``, so a
        continuation in the held value traces them. Built once per choice.
        """
        unknowns, release = list(unknowns), list(release)
        if len(unknowns) != len(release):
            raise ValueError("hold as many unknowns as residuals released")
        key = (tuple(unknowns), tuple(release))
        cache = self._graph.__dict__.setdefault("_held", {})
        hi = [self.x_index(u) for u in unknowns]
        ri = [self.r_index(r) for r in release]
        if key not in cache:
            g = self._graph
            sym = ca.SX if isinstance(g.x_sym, ca.SX) else ca.MX
            keep_x = [i for i in range(self.nx) if i not in hi]
            keep_r = [i for i in range(self.nx) if i not in ri]
            xk = sym.sym("x", len(keep_x))
            ph = sym.sym("p", g.np_ + len(hi))
            xf = _interleaved(self.nx, keep_x, xk, hi, ph[g.np_:])
            pb = ph[:g.np_]
            r = g.residual(xf, pb)
            y = ca.vertcat(g.outputs(xf, pb), r[ri])
            xs, rs = g.scales(pb)
            prof = None if g.profiles is None else g.profiles(xf, pb)
            cache[key] = (_Graph(f"{g.name}[hold {','.join(unknowns)}]", xk, ph, r[keep_r], y, prof,
                                 xs[keep_x], rs[keep_r], block=(g, xf, pb, keep_r, keep_x, hi), released=ri), keep_x, keep_r)
        graph, keep_x, keep_r = cache[key]
        held = EquilibriumSystem(
            graph.name, graph.x_sym, graph.p_sym, graph.r_expr,
            x_names=[self.x_names[i] for i in keep_x],
            p_names=self.p_names + unknowns,
            r_names=[self.r_names[i] for i in keep_r],
            y_names=self.y_names + [f"residual.{r}" for r in release],
            x0=self.x0[keep_x], p0=np.concatenate([self.p0, self.x0[hi]]),
            x_lb=self.x_lb[keep_x], x_ub=self.x_ub[keep_x],
            profile_columns=self.profile_columns, case=self.case, info=self.info, _graph=graph)
        return held

    def __repr__(self):
        return (f"EquilibriumSystem({self.name!r}, {self.nx} unknowns, {len(self.p_names)} parameters, "
                f"{len(self.y_names)} outputs)")


def _interleaved(n, at_a, a, at_b, b):
    """The vector v of length n with v[at_a] = a and v[at_b] = b, by one index operation (one element at a
    time, the decelerator's 80 x 40 held systems took 0.15 s to build)."""
    order = np.empty(n, dtype=np.int64)
    order[np.asarray(at_a, dtype=np.int64)] = np.arange(len(at_a))
    order[np.asarray(at_b, dtype=np.int64)] = len(at_a) + np.arange(len(at_b))
    return ca.vertcat(a, b)[order.tolist()]


def _as_expr(v, n, sym):
    if isinstance(v, (ca.SX, ca.MX, ca.DM)):
        return v
    arr = np.asarray(v, float).reshape(-1)
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    return sym(ca.DM(arr))


def _check_sizes(x, p, r, y, xn, pn, rn, yn):
    for what, expr, names in (("unknowns", x, xn), ("parameters", p, pn), ("residuals", r, rn), ("outputs", y, yn)):
        if expr.numel() != len(names):
            raise ValueError(f"{len(names)} names for {expr.numel()} {what}")
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise ValueError(f"duplicate {what} names: {', '.join(dup[:5])}")

