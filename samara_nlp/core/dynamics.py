"""DynamicSystem: a model's dynamics, declared once.

A model with dynamics writes, once per structure, as CasADi expressions of
its differential states ``xd``, algebraic unknowns ``z`` and symbolic
parameters ``p`` (the same convention as :class:`EquilibriumSystem`)::

    xd' = f(xd, z, p)          (the right-hand side)
     0  = g(xd, z, p)          (the algebraic equations, e.g. a quasi-steady inflow)

with named outputs ``y(xd, z, p)``, scales and bounds. From that one
declaration the engine derives

* :meth:`DynamicSystem.equilibrium`: the :class:`EquilibriumSystem` every
  method uses (unknowns ``[xd; z]``, residuals ``[f; g]`` named
  ``"d/dt <state>"`` and the ``g`` names), whose ``dynamics`` attribute
  points back here; its mass matrix is ``diag(1 for xd, 0 for z)``
  (:attr:`DynamicSystem.mass`), so the eigenvalues of an equilibrium are
  those of ``J v = lambda M v``;
* :meth:`DynamicSystem.integrator`: a CasADi ``integrator`` (CVODES for an
  ODE, IDAS for a DAE) with exact Jacobians, built once per structure and
  options and cached on the graph. The parameters are an input of the
  integrator, so a new parameter value never rebuilds it; so is the chunk
  duration (the integrator runs on ``tau`` in [0, 1] with ``d/dtau = T f``),
  so any end time reuses it too. It integrates the scaled states
  ``xd / xd_scale`` (the absolute tolerance is in units of each state's scale).

Units: ``units`` maps state and algebraic names to their SI unit (``"m/s"``,
``"rad"``, ...); trajectory columns carry them (``sink_rate_m_s``). A name that
already ends in its unit suffix is used as it is.
"""
from __future__ import annotations

from ..numerics.errors import NoEquilibriumError

from functools import cached_property

import casadi as ca
import numpy as np

from .spec import SolveHints
from .system import EquilibriumSystem, NamedParameters, _as_expr

METHODS = ("auto", "cvodes", "idas")
JACOBIANS = ("exact", "fd")


def unit_suffix(unit: str) -> str:
    """``"m/s" -> "m_s"``, ``"rad/s" -> "rad_s"``, ``"kg m^2" -> "kg_m2"``, ``"" -> ""``."""
    u = (unit or "").strip()
    if not u:
        return ""
    return u.replace("/", "_").replace("^", "").replace("*", "_").replace(" ", "_")


def column_name(name: str, unit: str) -> str:
    suf = unit_suffix(unit)
    if not suf or name.endswith("_" + suf):
        return name
    return f"{name}_{suf}"


class _DynGraph:
    """The symbols, expressions and compiled Functions of one dynamic structure (shared)."""

    def __init__(self, name, xd, z, p, f, g, y, xd_scale, z_scale, f_scale, g_scale, profiles, tables):
        self.name = name
        self.xd, self.z, self.p, self.f, self.g, self.y = xd, z, p, f, g, y
        self.nxd, self.nz, self.np_ = xd.numel(), z.numel(), p.numel()
        self.xd_scale, self.z_scale, self.f_scale, self.g_scale = xd_scale, z_scale, f_scale, g_scale
        self.profiles, self.tables = profiles, tables
        self.rhs = ca.Function("rhs", [xd, z, p], [f, g], ["xd", "z", "p"], ["f", "g"])
        self.outputs = ca.Function("outputs", [xd, z, p], [y], ["xd", "z", "p"], ["y"])
        self.scales = ca.Function("scales", [p], [xd_scale, z_scale], ["p"], ["xd_scale", "z_scale"])
        self.integrators = {}

    @cached_property
    def equilibrium_graph(self):
        """The residual ``[f; g]`` of ``x = [xd; z]`` as an equilibrium graph (built once)."""
        from .system import _Graph

        sym = ca.SX if isinstance(self.xd, ca.SX) else ca.MX
        x = sym.sym("x", self.nxd + self.nz)
        xd, z = x[:self.nxd], x[self.nxd:]
        f, g = self.rhs(xd, z, self.p)
        y = self.outputs(xd, z, self.p)

        def call(expr):
            return ca.Function("e", [self.xd, self.z, self.p], [expr])(xd, z, self.p)

        prof = None if self.profiles is None else call(self.profiles)
        tables = {k: (call(e), cols) for k, (e, cols) in (self.tables or {}).items()}
        return _Graph(self.name, x, self.p, ca.vertcat(f, g), y, prof,
                      ca.vertcat(self.xd_scale, self.z_scale), ca.vertcat(self.f_scale, self.g_scale), tables)

    @cached_property
    def algebraic_newton(self):
        """(g, dg/dz) for a consistent z at given xd, p (DAEs only)."""
        return ca.Function("g_newton", [self.xd, self.z, self.p], [ca.densify(self.g), ca.densify(ca.jacobian(self.g, self.z))])

    @cached_property
    def ode_jacobian(self):
        """(f, df/dxd) for an ODE: what peers (scipy's BDF) are given."""
        return ca.Function("ode_jac", [self.xd, self.p], [self.f, ca.densify(ca.jacobian(self.f, self.xd))])

    def integrator(self, method, jacobian, rtol, atol, points, max_num_steps):
        key = (method, jacobian, float(rtol), float(atol), int(points), int(max_num_steps))
        if key not in self.integrators:
            self.integrators[key] = self._build_integrator(*key)
        return self.integrators[key]

    def _build_integrator(self, method, jacobian, rtol, atol, points, max_num_steps):
        sym = ca.SX if isinstance(self.xd, ca.SX) else ca.MX
        u = sym.sym("u", self.nxd)             # scaled differential states xd / xd_scale
        T = sym.sym("T")                        # the chunk duration [s]
        pe = ca.vertcat(self.p, T)
        xs = self.xd_scale
        xd = u * xs
        f, g = self.rhs(xd, self.z, self.p)
        ode = T * f / xs
        tau = list(np.linspace(0.0, 1.0, points + 1)[1:])
        opts = {"abstol": float(atol), "reltol": float(rtol), "max_num_steps": int(max_num_steps),
                "linear_solver": "csparse", "disable_internal_warnings": True}
        if jacobian == "exact":
            dae = {"x": u, "p": pe, "ode": ode}
            if self.nz:
                dae.update(z=self.z, alg=g)
            return ca.integrator("integrator", method, dae, 0.0, tau, opts)
        # the same DAE behind a Function whose derivatives are finite differences: the integrator's
        # Newton matrices then come from differences of the right-hand side (a benchmark peer)
        zz = self.z if self.nz else sym(0, 1)
        inner = ca.Function("dae_fd", [u, zz, pe], [ode, g if self.nz else sym(0, 1)],
                            {"enable_fd": True, "enable_forward": False, "enable_reverse": False,
                             "enable_jacobian": False, "fd_method": "central"})
        M = ca.MX
        t_, x_, z_, p_, u_ = (M.sym("t"), M.sym("x", self.nxd), M.sym("z", self.nz), M.sym("p", self.np_ + 1),
                              M.sym("u", 0))
        o, a = inner(x_, z_, p_)
        oracle = ca.Function("dae", [t_, x_, z_, p_, u_], [o, a, M(0, 1), M(0, 1)], ca.dyn_in(), ca.dyn_out())
        return ca.integrator("integrator_fd", method, oracle, 0.0, tau, opts)


class DynamicSystem(NamedParameters):
    """``xd' = f(xd, z, p)``, ``0 = g(xd, z, p)`` with names, scales, bounds and outputs.

    ``xd``, ``z``, ``p`` are CasADi symbols (column vectors; ``z`` may be
    omitted for an ODE), ``f`` and ``g`` expressions of them. ``initial`` is
    the state at t = 0 (from the case: a drop from rest, say), ``z_initial``
    a guess for the consistent algebraic unknowns there; ``guess`` the start
    of an equilibrium solve (``[xd; z]``). ``xd_scale``/``z_scale`` are
    typical magnitudes of the unknowns, ``f_scale``/``g_scale`` of the
    equations (default: ``xd_scale`` per second and 1); all may be
    expressions of ``p``. ``hints``, ``case``, ``info``, ``profiles`` and
    ``tables`` are handed to the derived :class:`EquilibriumSystem`.
    """

    def __init__(self, name, xd, p, f, *, z=None, g=None, xd_names, z_names=(), g_names=(), p_names, p0,
                 initial=None, z_initial=None, guess=None, y=None, y_names=(), units=None,
                 xd_scale=None, z_scale=None, f_scale=None, g_scale=None, x_lb=None, x_ub=None,
                 hints=None, case=None, info=None, profiles=None, profile_columns=(), tables=None, _graph=None):
        xd_names, z_names, g_names, p_names, y_names = map(list, (xd_names, z_names, g_names, p_names, y_names))
        if _graph is None:
            sym = type(xd)
            z = sym(0, 1) if z is None else z
            g = sym(0, 1) if g is None else g
            y = sym(0, 1) if y is None else y
            nxd, nz = xd.numel(), z.numel()
            if f.numel() != nxd:
                raise ValueError(f"{name}: {f.numel()} right-hand sides for {nxd} differential states")
            if g.numel() != nz:
                raise ValueError(f"{name}: {g.numel()} algebraic equations for {nz} algebraic unknowns")
            for what, n, names in (("differential states", nxd, xd_names), ("algebraic unknowns", nz, z_names),
                                   ("algebraic equations", nz, g_names or [f"g{i}" for i in range(nz)]),
                                   ("parameters", p.numel(), p_names), ("outputs", y.numel(), y_names)):
                if len(names) != n:
                    raise ValueError(f"{name}: {len(names)} names for {n} {what}")
            xd_scale = _as_expr(np.ones(nxd) if xd_scale is None else xd_scale, nxd, sym)
            z_scale = _as_expr(np.ones(nz) if z_scale is None else z_scale, nz, sym) if nz else sym(0, 1)
            f_scale = xd_scale if f_scale is None else _as_expr(f_scale, nxd, sym)
            g_scale = (_as_expr(np.ones(nz) if g_scale is None else g_scale, nz, sym)) if nz else sym(0, 1)
            _graph = _DynGraph(name, xd, z, p, f, g, y, xd_scale, z_scale, f_scale, g_scale, profiles, tables)
        self._graph = _graph
        self.name = name
        self.xd_names, self.z_names, self.p_names, self.y_names = xd_names, z_names, p_names, y_names
        self.g_names = g_names or [f"g{i}" for i in range(_graph.nz)]
        self.units = dict(units or {})
        self.p0 = np.asarray(p0, float).reshape(-1).copy()
        n, nz = _graph.nxd, _graph.nz
        self.initial = np.zeros(n) if initial is None else np.asarray(initial, float).reshape(-1).copy()
        self.z_initial = np.zeros(nz) if z_initial is None else np.asarray(z_initial, float).reshape(-1).copy()
        self.guess = (np.concatenate([self.initial, self.z_initial]) if guess is None
                      else np.asarray(guess, float).reshape(-1).copy())
        self.x_lb = np.full(n + nz, -np.inf) if x_lb is None else np.asarray(x_lb, float).reshape(-1).copy()
        self.x_ub = np.full(n + nz, np.inf) if x_ub is None else np.asarray(x_ub, float).reshape(-1).copy()
        if self.initial.size != n or self.z_initial.size != nz or self.guess.size != n + nz:
            raise ValueError(f"{name}: initial has {self.initial.size} entries for {n} states, z_initial "
                             f"{self.z_initial.size} for {nz}, guess {self.guess.size} for {n + nz}")
        if self.p0.size != len(p_names):
            raise ValueError(f"{name}: p0 has {self.p0.size} entries for {len(p_names)} parameters")
        self.hints = hints if hints is not None else SolveHints()
        self.case = case
        self.info = dict(info or {})
        self.profile_columns = list(profile_columns)

    # -- structure -----------------------------------------------------------
    @property
    def graph(self) -> _DynGraph:
        return self._graph

    @property
    def nxd(self) -> int:
        return self._graph.nxd

    @property
    def nz(self) -> int:
        return self._graph.nz

    @property
    def x_names(self) -> list:
        return self.xd_names + self.z_names

    @property
    def r_names(self) -> list:
        return [f"d/dt {n}" for n in self.xd_names] + self.g_names

    @property
    def mass(self) -> np.ndarray:
        """The diagonal of the mass matrix of ``[xd; z]``: 1 for each differential state, 0 for each algebraic."""
        return np.concatenate([np.ones(self.nxd), np.zeros(self.nz)])

    @property
    def method(self) -> str:
        """The integrator the structure needs: CVODES for an ODE, IDAS for a DAE."""
        return "idas" if self.nz else "cvodes"

    def unit(self, name: str) -> str:
        return self.units.get(name, "")

    # -- copies ----------------------------------------------------------------
    def replace(self, *, p0=None, initial=None, z_initial=None, guess=None, case=None, hints=None) -> "DynamicSystem":
        new = object.__new__(DynamicSystem)
        new.__dict__.update(self.__dict__)
        for k, v in (("p0", p0), ("initial", initial), ("z_initial", z_initial), ("guess", guess)):
            setattr(new, k, getattr(self, k).copy() if v is None else np.asarray(v, float).reshape(-1).copy())
        new.info = dict(self.info)
        if case is not None:
            new.case = case
        if hints is not None:
            new.hints = hints
        return new

    # -- evaluation ------------------------------------------------------------
    def rhs(self, xd, z=None, p=None):
        """(f, g) as arrays."""
        z = np.zeros(0) if z is None else z
        f, g = self._graph.rhs(xd, z, self.p0 if p is None else p)
        return np.asarray(f, float).reshape(-1), np.asarray(g, float).reshape(-1)

    def scales(self, p=None):
        xs, zs = self._graph.scales(self.p0 if p is None else p)
        return np.abs(np.asarray(xs, float).reshape(-1)), np.abs(np.asarray(zs, float).reshape(-1))

    def consistent_z(self, xd, p=None, z0=None, *, tol=1e-12, max_iter=50):
        """Algebraic unknowns satisfying ``g(xd, z, p) = 0`` (Newton on the exact dg/dz); raises if none found."""
        if not self.nz:
            return np.zeros(0)
        p = self.p0 if p is None else p
        z = (self.z_initial if z0 is None else np.asarray(z0, float)).copy()
        fun = self._graph.algebraic_newton
        zs = self.scales(p)[1]
        for _ in range(max_iter):
            gv, G = (np.asarray(v, float) for v in fun(xd, z, p))
            gv = gv.reshape(-1)
            if not np.all(np.isfinite(gv)):
                break
            try:
                dz = np.linalg.solve(G, -gv)
            except np.linalg.LinAlgError:
                break
            z = z + dz
            if np.max(np.abs(dz) / np.maximum(zs, 1e-300)) <= tol:
                return z
        gv = np.asarray(fun(xd, z, p)[0], float).reshape(-1)
        worst = int(np.argmax(np.abs(np.nan_to_num(gv, nan=np.inf))))
        raise NoEquilibriumError(f"{self.name}: no consistent algebraic state at the initial state: "
                           f"{self.g_names[worst]} = {gv[worst]:.3g} after {max_iter} Newton steps")

    def integrator(self, *, method="auto", jacobian="exact", rtol=1e-8, atol=1e-8, points=10,
                   max_num_steps=100000) -> ca.Function:
        """The cached CasADi integrator over one chunk: inputs ``x0`` (scaled states), ``z0``, ``p`` = [p; T];
        outputs at ``points`` equally spaced times of the chunk (the last is its end)."""
        method = self.method if method == "auto" else method
        if method not in METHODS[1:]:
            raise ValueError(f"integrator method must be one of {', '.join(METHODS)}, not {method!r}")
        if method == "cvodes" and self.nz:
            raise ValueError(f"{self.name}: CVODES integrates ODEs; this system has {self.nz} algebraic unknowns (use idas)")
        if jacobian not in JACOBIANS:
            raise ValueError(f"jacobian must be one of {', '.join(JACOBIANS)}, not {jacobian!r}")
        return self._graph.integrator(method, jacobian, rtol, atol, points, max_num_steps)

    # -- the equilibrium -------------------------------------------------------
    def equilibrium(self) -> EquilibriumSystem:
        """The steady states ``f = 0, g = 0`` as the EquilibriumSystem every method uses
        (its graph is built once per structure; ``.dynamics`` is this object)."""
        eg = self._graph.equilibrium_graph
        return EquilibriumSystem(
            self.name, eg.x_sym, eg.p_sym, eg.r_expr,
            x_names=self.x_names, p_names=self.p_names, r_names=self.r_names, y_names=self.y_names,
            x0=self.guess, p0=self.p0, x_lb=self.x_lb, x_ub=self.x_ub, profile_columns=self.profile_columns,
            case=self.case, info=self.info, hints=self.hints, dynamics=self, _graph=eg)

    def __repr__(self):
        return (f"DynamicSystem({self.name!r}, {self.nxd} differential states, {self.nz} algebraic, "
                f"{len(self.p_names)} parameters, {len(self.y_names)} outputs)")


__all__ = ["DynamicSystem", "unit_suffix", "column_name", "METHODS", "JACOBIANS"]
