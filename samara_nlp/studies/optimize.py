"""Design optimisation with the equilibrium as constraints: one full-space NLP.

    min_{d, x}  f(y(x, p(d)))     (or max)
    s.t.        r(x, p(d)) / r_scale = 0            the equilibrium
                g_lo <= c(y(x, p(d)), p(d)) <= g_hi  output / parameter constraints
                lo <= d <= hi,  x_lb <= x <= x_ub

The variables are the design parameters ``d`` (entries of p; the rest of p
stays at the case's values) and all unknowns ``x``, scaled by the system's
``x_scale`` and by the design box. IPOPT solves it with the exact Hessian of
the Lagrangian from the graph (``formulation="full"``, the default).

A model whose equilibrium is too stiff for that (the decelerator: cords of
1e6 lbf/ft with a tension-only switch smoothed over a strain of 1e-7, where
IPOPT's steps leave the equilibrium manifold, with Hessian regularisations
of 1e10 and more in its log) can use ``formulation="reduced"``: IPOPT over the
design alone, the equilibrium solved to tolerance at every evaluation by the
sweep's warm-started Newton and continuation, exact gradients through the
implicit function theorem, a limited-memory Hessian. ``"auto"`` tries the
full space first. Both give the same multipliers for the same bounds.

Every run starts from a converged equilibrium (the
case's design, clipped into the box, solved first); ``multistart=N`` adds N
Latin-hypercube designs over the box, solved as equilibria by the sweep
machinery, the converged ones used as further starts, because these
problems have several equilibria. The best successful run is re-solved by
Newton at its design; the result is ``converged`` only if IPOPT succeeded,
that re-check converged and the constraints hold there.

Constraints and the objective are expressions in output names (in the unit
their name gives), parameter names (SI) and unknown names:
``"spin_rate_hz>=12.38"``, ``"cone_angle_deg<=30"``,
``"mass/span^2 == 0.2585 kg/m^2"`` (a right-hand side with a unit is
converted to the SI unit of a parameter expression).

Sensitivities come from the multipliers: for each bound B of a constraint
or a design variable, ``dF*/dB = -s * lam * f_scale / g_scale`` (s = +1 when
minimising, -1 when maximising), the change of the optimal objective per
unit increase of the bound, in objective units per bound unit. Positive
means raising that bound raises the optimum; an inactive bound has zero.
"""
from __future__ import annotations

import ast
import math
import re
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd

from ..numerics import interrupt as _interrupt
from ..core.case import Case, CaseError, load_case, read_value
from ..core.progress import report
from ..core.serialize import jsonable
from ..core.limits import MAX_EXPRESSION_CHARS, MAX_EXPRESSION_TERMS, check_fold_margin, distinct
from ..core.units import UnitError, magnitude_in, parse_quantity, ureg
from ..solve.derivatives import SingularJacobianError, solution_derivative
from .. import build
from ..solve import solve
from ..solve import case_tolerance
from ..solve.follow import SAME_ROOT, follow
from .reduced import IterationRecorder, ReducedFunction
from .sampling import latin_hypercube
from .sweep import parameter_columns, sweep
from .sweep.grid import parse_range

OPS = (">=", "<=", "==", "=", ">", "<")
FUNCTIONS = {"sqrt": (ca.sqrt, np.sqrt), "exp": (ca.exp, np.exp), "log": (ca.log, np.log),
             "sin": (ca.sin, np.sin), "cos": (ca.cos, np.cos), "tan": (ca.tan, np.tan), "abs": (ca.fabs, np.abs)}
# unit of an output from the end of its name (the project's naming convention)
_SUFFIX_UNITS = [("_n_m", "N*m"), ("_rad_s", "rad/s"), ("_m_s", "m/s"), ("_ft_s", "ft/s"), ("_per_rad", "1/rad"),
                 ("_hz", "Hz"), ("_deg", "deg"), ("_rad", "rad"), ("_n", "N"), ("_m", "m")]
IPOPT_OPTIONS = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-10,
                 "ipopt.constr_viol_tol": 1e-10, "ipopt.acceptable_tol": 1e-7, "show_eval_warnings": False}


# ============================================================================ expressions
def output_unit(name: str) -> str:
    """The unit an output's name gives (``sink_rate_m_s`` -> ``m/s``), or ``""``."""
    for suffix, unit in _SUFFIX_UNITS:
        if name.endswith(suffix):
            return unit
    return ""


def _check_size(text, where):
    """Bounded expressions (docs/limits.md): the parser and the checks recurse over the tree."""
    text = str(text)
    short = text if len(text) <= 40 else text[:37] + "..."
    if len(text) > MAX_EXPRESSION_CHARS:
        raise CaseError(where, short, f"an expression of at most {MAX_EXPRESSION_CHARS} characters, not {len(text)}")
    terms = len(re.findall(r"[A-Za-z_][\w.]*|\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+", text))
    if terms > MAX_EXPRESSION_TERMS:
        raise CaseError(where, short, f"an expression of at most {MAX_EXPRESSION_TERMS} names and numbers, not {terms}")
    depth = level = 0
    for ch in text:
        level += (ch == "(") - (ch == ")")
        depth = max(depth, level)
    if depth > 20:
        raise CaseError(where, short, "an expression nested at most 20 parentheses deep")


def _constant(node):
    """The value of a subexpression of numbers alone (None where it holds a name or a function)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return float(node.value)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
        v = _constant(node.operand)
        return None if v is None else (-v if isinstance(node.op, ast.USub) else v)
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult)):
        a, b = _constant(node.left), _constant(node.right)
        if a is None or b is None:
            return None
        return a + b if isinstance(node.op, ast.Add) else a - b if isinstance(node.op, ast.Sub) else a * b
    return None


class Expression:
    """A formula in output, parameter and unknown names (``+ - * / ** ^``,
    numbers, sqrt/exp/log/sin/cos/tan/abs, pi), parsed once with :mod:`ast`."""

    def __init__(self, text: str, names: dict, where: str):
        self.text = text.strip()
        self.where = where
        _check_size(text, where)
        src = self.text.replace("^", "**")
        try:
            self.tree = ast.parse(src, mode="eval").body
        except SyntaxError:
            raise CaseError(where, text, "an expression in output and parameter names with + - * / ^ "
                            "(e.g. spin_rate_hz, mass/span^2)") from None
        self.names = []
        self._src = src
        self._check(self.tree, names)
        if not self.names:        # "1e308": a constant has no optimum and is no constraint
            raise CaseError(where, text, "an expression of at least one output or parameter name "
                            "(e.g. sink_rate_m_s), not a constant")

    def _dotted(self, node):
        if isinstance(node, ast.Name):
            return node.id
        if isinstance(node, ast.Attribute):
            head = self._dotted(node.value)
            return None if head is None else f"{head}.{node.attr}"
        return None

    def _check(self, node, names):
        if isinstance(node, (ast.Name, ast.Attribute)):
            n = self._dotted(node)
            if n == "pi":
                return
            if n not in names:
                raise CaseError(self.where, self.text, f"names of outputs, parameters or unknowns; {n!r} is none of "
                                f"them (outputs: {', '.join(k for k, v in names.items() if v[0] == 'output')})")
            if n not in self.names:
                self.names.append(n)
        elif isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            written = ast.get_source_segment(self._src, node) or ""
            if not re.fullmatch(r"(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", written) \
                    or not math.isfinite(float(node.value)):   # 0x10, 1_000, 1e999 (inf)
                raise CaseError(self.where, self.text, f"plain decimal numbers; {written!r} is not one")
            return
        elif isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)):
            self._check(node.left, names)
            self._check(node.right, names)
            if isinstance(node.op, ast.Div) and _constant(node.right) == 0.0:
                # 'sink_rate_m_s/0' reached IPOPT as Invalid_Number_Detected, exit 3, as a solver failure
                raise CaseError(self.where, self.text, "a divisor other than zero; "
                                f"{ast.get_source_segment(self._src, node.right)!r} is zero")
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
            self._check(node.operand, names)
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in FUNCTIONS \
                and len(node.args) == 1 and not node.keywords:
            self._check(node.args[0], names)
        else:
            raise CaseError(self.where, self.text, "an expression with + - * / ^, numbers, names and "
                            f"{', '.join(FUNCTIONS)} only")

    def evaluate(self, env: dict, lib: str = "casadi"):
        """The value with ``env[name]`` substituted; ``lib`` picks the functions."""
        k = 0 if lib == "casadi" else 1

        def ev(node):
            if isinstance(node, (ast.Name, ast.Attribute)):
                n = self._dotted(node)
                return math.pi if n == "pi" else env[n]
            if isinstance(node, ast.Constant):
                return float(node.value)
            if isinstance(node, ast.UnaryOp):
                v = ev(node.operand)
                return -v if isinstance(node.op, ast.USub) else v
            if isinstance(node, ast.Call):
                return FUNCTIONS[node.func.id][k](ev(node.args[0]))
            a, b = ev(node.left), ev(node.right)
            op = node.op
            if isinstance(op, ast.Add):
                return a + b
            if isinstance(op, ast.Sub):
                return a - b
            if isinstance(op, ast.Mult):
                return a * b
            if isinstance(op, ast.Div):
                return a / b
            return a ** b

        return ev(self.tree)


@dataclass
class Constraint:
    """``lhs OP bound``; ``bound`` in the unit of the left-hand side (``unit``)."""

    text: str
    expr: Expression
    op: str          # ">=", "<=", "=="
    bound: float
    unit: str
    kind: str        # "output" (involves outputs/unknowns) or "parameter"

    @property
    def name(self) -> str:
        return f"{self.expr.text} {self.op} {self.bound:.10g}" + (f" {self.unit}" if self.unit else "")


def _names(system, case) -> dict:
    out = {n: ("output", i) for i, n in enumerate(system.y_names)}
    for i, n in enumerate(system.p_names):
        out.setdefault(n, ("parameter", i))
    for i, n in enumerate(system.x_names):
        out.setdefault(n, ("unknown", i))
    return out


def _expr_unit(expr: Expression, names: dict, case) -> str:
    """SI unit of an expression of parameters (pint), or the output's unit for a lone output."""
    kinds = {names[n][0] for n in expr.names}
    if kinds <= {"parameter"}:
        env = {}
        for n in expr.names:
            ps = case.spec.parameter(n)
            env[n] = ureg.Quantity(1.0, ps.unit if ps is not None and ps.unit else "dimensionless")
        try:
            q = expr.evaluate(env, lib="numpy")
        except Exception:
            return ""
        if not hasattr(q, "units") or q.unitless:
            return ""
        return f"{q.to_base_units().units:~}".replace(" ", "")
    if len(expr.names) == 1 and isinstance(expr.tree, (ast.Name, ast.Attribute)) and kinds == {"output"}:
        return output_unit(expr.names[0])
    return ""


def parse_constraint(text: str, system, case, where: str = "constraint") -> Constraint:
    """``"spin_rate_hz>=12.38"``, ``"cone_angle_deg <= 30"``, ``"mass/span^2 = 0.2585 kg/m^2"``."""
    _check_size(text, where)
    m = re.match(r"^(.*?)(>=|<=|==|=|>|<)(.*)$", str(text).strip())
    if not m or not m.group(1).strip() or not m.group(3).strip() or m.group(3).strip()[0] in "<>=!":
        raise CaseError(where, str(text), "EXPRESSION>=VALUE, EXPRESSION<=VALUE or EXPRESSION==VALUE "
                        "(e.g. spin_rate_hz>=12.38)")
    lhs, op, rhs = m.group(1), m.group(2), m.group(3).strip()
    op = {"=": "==", ">": ">=", "<": "<="}.get(op, op)
    names = _names(system, case)
    expr = Expression(lhs, names, where)
    kinds = {names[n][0] for n in expr.names}
    kind = "parameter" if kinds <= {"parameter"} else "output"
    unit = _expr_unit(expr, names, case)
    try:
        q = parse_quantity(rhs)
    except UnitError as exc:
        raise CaseError(where, str(text), f"a number (with a unit for a parameter expression) after {op}; {exc}") \
            from None
    if q.unitless:  # a bare number: SI for parameter expressions, the name's unit for outputs
        bound = float(q.magnitude)
    else:
        target = unit if (unit or kind == "parameter") else None
        if target is None:
            raise CaseError(where, str(text), f"a bare number after {op}: an expression of outputs is in the "
                            "units their names give")
        try:
            bound = magnitude_in(q, target or "dimensionless")   # Hz: revolutions per second
        except Exception:
            raise CaseError(where, str(text), f"a value convertible to {target or 'a pure number'} "
                            f"(the unit of {lhs.strip()}), not {rhs!r}") from None
    if not math.isfinite(bound):
        raise CaseError(where, str(text), "a finite bound")
    return Constraint(str(text), expr, op, bound, unit, kind)


def parse_design(text: str, spec, where: str = "design"):
    """``"span=30 mm:45 mm"`` -> (name, (lo, hi)) in SI."""
    return parse_range(text, spec, where=where)


# ============================================================================ result
@dataclass
class OptimizationResult:
    """The optimum: ``design`` (SI), ``objective``, its equilibrium (``x``,
    ``outputs``, from the Newton re-check), the ``active_constraints`` and
    the ``sensitivities`` of the optimum objective to every bound."""

    converged: bool
    design: dict
    objective: float
    objective_name: str
    sense: str
    outputs: dict
    x: dict
    active_constraints: list
    sensitivities: list
    constraints: list
    message: str
    start_design: dict
    start_objective: float
    ipopt: dict = field(default_factory=dict)
    starts: list = field(default_factory=list)
    equilibrium: object = None
    wall_s: float = 0.0
    tolerance: float = float("nan")   # of the Newton re-check of the equilibrium at the optimum
    interrupted: bool = False
    design_units: dict = field(default_factory=dict)
    x_units: dict = field(default_factory=dict)
    on_start_branch: bool | None = None    # connected to the start design's equilibrium (branch_check)
    branch_reason: str = ""
    stable: bool | None = None
    stability: dict | None = None
    fold_distance: dict | None = None      # the nearest fold along each design parameter (fold_distance)
    best_sample: dict | None = None        # the best feasible start design on the start's branch
    branch: str = "start"
    fold_guard: dict | None = None         # sigma_min of the scaled dr/dx at the start and the optimum, its floor
    history: object = None                 # every IPOPT iterate of every run (DataFrame: run, iteration, ...)

    def to_dict(self) -> dict:
        """The JSON contract of ``samara optimize --json`` (keep field names stable)."""
        from ..core.names import SCHEMA_VERSION

        return jsonable({
            "schema_version": SCHEMA_VERSION,
            "converged": bool(self.converged),
            "interrupted": bool(self.interrupted),
            "message": self.message,
            "objective": {"name": self.objective_name, "sense": self.sense, "value": self.objective,
                          "unit": output_unit(self.objective_name), "start": self.start_objective},
            "design": self.design,
            "design_units": self.design_units,
            "start_design": self.start_design,
            "outputs": self.outputs,
            "x": self.x,
            "x_units": self.x_units,
            "constraints": self.constraints,
            "active_constraints": self.active_constraints,
            "sensitivities": self.sensitivities,
            "on_start_branch": self.on_start_branch,
            "branch_reason": self.branch_reason,
            "branch": self.branch,
            "stable": self.stable,
            "stability": self.stability,
            "fold_distance": self.fold_distance,
            "best_sample": self.best_sample,
            "fold_guard": self.fold_guard,
            "ipopt": self.ipopt,
            "starts": self.starts,
            "wall_s": self.wall_s,
            "tolerance": self.tolerance,
        })

    def table(self) -> pd.DataFrame:
        return pd.DataFrame(self.sensitivities)



# ============================================================================ the NLP
class _Problem:
    """The design problem of one call: scaled variables zx = x / x_scale,
    zd = d / d_scale; the full-space NLP is built once and solved from every
    start, the reduced one on demand."""

    def __init__(self, system, case, dnames, box, objective: Expression, sense, constraints, x_ref, d_ref):
        self.system, self.case = system, case
        g = system.graph
        sym = ca.SX if isinstance(g.x_sym, ca.SX) else ca.MX
        nx, nd = system.nx, len(dnames)
        self.dnames, self.nd, self.nx = dnames, nd, nx
        from ..core.names import column

        # the iterates' columns of the design, by the naming rule: its name with its SI unit (mass_kg)
        self.design_columns = [column(n, case.spec.parameter(n).unit if case.spec.parameter(n) else "")
                               for n in dnames]
        self.didx = [system.p_index(n) for n in dnames]
        self.sign = 1.0 if sense == "min" else -1.0
        self.p_base = system.p0.copy()
        xs, rs = system.scales(self.p(d_ref))
        self.xs = np.where(xs > 0, xs, 1.0)
        self.rs = np.where(rs > 0, rs, 1.0)
        self.lo = np.array([box[n][0] for n in dnames])
        self.hi = np.array([box[n][1] for n in dnames])
        ds = np.maximum(np.abs(self.lo), np.abs(self.hi))
        self.ds = np.where(ds > 0, ds, 1.0)

        zx, zd = sym.sym("zx", nx), sym.sym("zd", nd)
        x = zx * ca.DM(self.xs)
        d = zd * ca.DM(self.ds)
        parts = [sym(float(v)) for v in self.p_base]
        for j, i in enumerate(self.didx):
            parts[i] = d[j]
        p = ca.vertcat(*parts)
        r = g.residual(x, p) / ca.DM(self.rs)
        y = g.outputs(x, p)
        env = {}
        for n, (kind, i) in _names(system, case).items():
            env[n] = y[i] if kind == "output" else (p[i] if kind == "parameter" else x[i])
        fexpr = objective.evaluate(env)
        cexpr = ca.vertcat(*[c.expr.evaluate(env) for c in constraints]) if constraints else sym(0, 1)
        self.value_fun = ca.Function("values", [zx, zd], [fexpr, cexpr])
        f0, c0 = self.values(x_ref, d_ref)
        self.fs = abs(f0) if (math.isfinite(f0) and abs(f0) > 0) else 1.0
        cs = [max(abs(c.bound), abs(v) if math.isfinite(v) else 0.0) for c, v in zip(constraints, c0)]
        self.cs = np.array([v if v > 0 else 1.0 for v in cs])
        self.constraints = constraints
        lbc = [c.bound / s if c.op in (">=", "==") else -np.inf for c, s in zip(constraints, self.cs)]
        ubc = [c.bound / s if c.op in ("<=", "==") else np.inf for c, s in zip(constraints, self.cs)]
        self.lbc, self.ubc = np.array(lbc), np.array(ubc)
        self.lbz = np.where(np.isfinite(system.x_lb), system.x_lb / self.xs, -np.inf)
        self.ubz = np.where(np.isfinite(system.x_ub), system.x_ub / self.xs, np.inf)
        self._sym = (zx, zd, r, fexpr, cexpr)
        self._full = None
        self.reduced_evaluations = 0
        self.tol = case_tolerance(system)
        self.sigma_floor = None     # the reduced space's fold margin (a floor on the scaled sigma_min)
        self.history, self.run_id, self._recorders, self._iteration = [], 0, [], 0

    def _record(self, formulation, zd, f, g, eq=0.0):
        """One IPOPT iterate of run ``run_id`` in SI: design, objective, constraints, worst violation."""
        d = np.asarray(zd, float) * self.ds
        c = np.asarray(g, float) * self.cs if len(self.constraints) else np.zeros(0)
        viol = 0.0
        for con, v in zip(self.constraints, c):
            if con.op in (">=", "=="):
                viol = max(viol, (con.bound - v) / max(abs(con.bound), 1e-300))
            if con.op in ("<=", "=="):
                viol = max(viol, (v - con.bound) / max(abs(con.bound), 1e-300))
        row = {"run": self.run_id, "formulation": formulation, "iteration": len([h for h in self.history
                                                                                  if h["run"] == self.run_id]),
               "objective": float(f) * self.fs * self.sign, "constraint_violation": float(max(viol, 0.0)),
               # the scaled equilibrium residual at the iterate (the reduced space solves it at every one)
               "equilibrium_residual": float(eq)}
        # columns named by the rule (a design parameter with its SI unit, mass_kg; a constraint by its number,
        # its text and unit in the table's notes): they were "mass" and "mass/span^2 == 0.25845 kg/m**2"
        row.update({n: float(v) for n, v in zip(self.design_columns, d)})
        row.update({f"constraint_{k + 1}": float(v) for k, v in enumerate(c)})
        self.history.append(row)

    def p(self, d):
        p = self.p_base.copy()
        p[self.didx] = d
        return p

    def values(self, x, d):
        f, c = self.value_fun(np.asarray(x, float) / self.xs, np.asarray(d, float) / self.ds)
        return float(f), np.asarray(c, float).reshape(-1)

    # -- the full-space NLP: variables (zx, zd), constraints r = 0 and c ---------------------------
    def full(self, x0, d0):
        zx, zd, r, fexpr, cexpr = self._sym
        if self._full is None:
            nlp = {"x": ca.vertcat(zx, zd), "f": self.sign * fexpr / self.fs,
                   "g": ca.vertcat(r, cexpr / ca.DM(self.cs))}
            rec = IterationRecorder("design_full_iterates", self.nx + self.nd, self.nx + len(self.constraints), 0,
                                    lambda w, f, g: self._record("full-space", w[self.nx:], f, g[self.nx:],
                                                                 float(np.max(np.abs(g[:self.nx])))))
            self._recorders.append(rec)
            self._full = ca.nlpsol("design_full", "ipopt", nlp, dict(IPOPT_OPTIONS, **{"ipopt.max_iter": 1000,
                                                                                    "iteration_callback": rec}))
        solver, nx = self._full, self.nx
        lbw = np.concatenate([self.lbz, self.lo / self.ds])
        ubw = np.concatenate([self.ubz, self.hi / self.ds])
        w0 = np.clip(np.concatenate([np.asarray(x0, float) / self.xs, np.asarray(d0, float) / self.ds]), lbw, ubw)
        t0 = time.perf_counter()
        res = solver(x0=w0, lbx=lbw, ubx=ubw, lbg=np.concatenate([np.zeros(nx), self.lbc]),
                     ubg=np.concatenate([np.zeros(nx), self.ubc]))
        w = np.asarray(res["x"], float).reshape(-1)
        return self._run(solver, res, w[:nx] * self.xs, w[nx:] * self.ds,
                         np.asarray(res["lam_g"], float).reshape(-1)[nx:],
                         np.asarray(res["lam_x"], float).reshape(-1)[nx:], t0, "full-space")

    # -- the reduced NLP: variables zd; x(d) solved to tolerance at every evaluation ---------------
    def sigma(self, x, zdv, grad=False):
        """The smallest singular value of the scaled dr/dx at (x, zd) (scales fixed at the reference design)
        and, with ``grad``, its gradient in zd along the equilibrium (exact second derivatives of the graph)."""
        from ..numerics.bridge import csc

        p = self.p(np.asarray(zdv, float) * self.ds)
        J = csc(self.system.jacobian(x, p)).toarray()
        Js = J / self.rs[:, None] * self.xs[None, :]
        U, S, Vt = np.linalg.svd(Js)
        sig = float(S[-1])
        if not grad:
            return sig, None
        u, v = U[:, -1], Vt[-1]
        Fx, Fp = (np.asarray(ca.DM(m).full(), float) for m in
                  self.system.graph.jacobian_direction_derivatives(x, p, self.xs * v))
        dxdp = solution_derivative(self.system, x, p, self.didx)
        w = u / self.rs
        return sig, (w @ (Fx @ dxdp + Fp[:, self.didx])) * self.ds

    def reduced(self, x0, d0):
        zx, zd, r, fexpr, cexpr = self._sym
        if not hasattr(self, "_red_jac"):
            # dr/dx and dr/dp come from the graph's own (cached, sparse) Jacobians; only the objective's
            # and the constraints' small gradients are formed here
            self._red_jac = ca.Function("reduced_jac", [zx, zd], [
                ca.jacobian(fexpr, zx), ca.jacobian(fexpr, zd), ca.jacobian(cexpr, zx), ca.jacobian(cexpr, zd)])
        self._cache = [(np.asarray(d0, float) / self.ds, np.asarray(x0, float).copy())]
        self.reduced_evaluations = 0
        nc = len(self.constraints) + (self.sigma_floor is not None)
        fun = ReducedFunction("reduced", self.nd, [1, nc], self.reduced_values, self.reduced_gradients)
        Z = ca.MX.sym("zd", self.nd)
        f, c = fun(Z)
        cs = np.concatenate([self.cs, [1.0]]) if self.sigma_floor is not None else self.cs
        lbc = np.concatenate([self.lbc, [0.0]]) if self.sigma_floor is not None else self.lbc
        ubc = np.concatenate([self.ubc, [np.inf]]) if self.sigma_floor is not None else self.ubc
        opts = dict(IPOPT_OPTIONS)
        opts.update({"ipopt.hessian_approximation": "limited-memory", "ipopt.max_iter": 300,
                     "ipopt.tol": 1e-8, "ipopt.constr_viol_tol": 1e-9, "ipopt.acceptable_tol": 1e-6})
        rec = IterationRecorder("design_reduced_iterates", self.nd, nc, 0,
                                lambda z, fv, g: self._record("reduced-space", z, fv, g[:len(self.constraints)]))
        self._recorders.append(rec)
        opts["iteration_callback"] = rec
        solver = ca.nlpsol("design_reduced", "ipopt",
                           {"x": Z, "f": self.sign * f / self.fs, "g": c / ca.DM(cs)}, opts)
        t0 = time.perf_counter()
        res = solver(x0=np.clip(np.asarray(d0, float) / self.ds, self.lo / self.ds, self.hi / self.ds),
                     lbx=self.lo / self.ds, ubx=self.hi / self.ds, lbg=lbc, ubg=ubc)
        zdo = np.asarray(res["x"], float).reshape(-1)
        x = self.equilibrium(zdo)
        out = self._run(solver, res, x if x is not None else np.full(self.nx, np.nan), zdo * self.ds,
                        np.asarray(res["lam_g"], float).reshape(-1)[:len(self.constraints)],
                        np.asarray(res["lam_x"], float).reshape(-1), t0, "reduced-space")
        out["evaluations"]["equilibria"] = self.reduced_evaluations
        fun.release()
        return out

    def equilibrium(self, zdv):
        """x at the scaled design zdv on the start's branch: followed from the nearest design solved
        so far (every one of them reached the same way from the start, :func:`follow`), never a cold
        start; None where the branch does not reach (beyond a fold: IPOPT then steps back)."""
        zdv = np.asarray(zdv, float).reshape(-1)
        for zc, xc in self._cache:
            if np.array_equal(zc, zdv):
                return xc
        zc, xc = min(self._cache, key=lambda e: float(np.sum((e[0] - zdv) ** 2)))
        self.reduced_evaluations += 1
        res = follow(self.system, xc, self.p(zc * self.ds), self.p(zdv * self.ds), tol=self.tol)
        if not res.reached:
            return None
        self._cache.append((zdv.copy(), res.solution.x_vec.copy()))
        return res.solution.x_vec

    def reduced_values(self, zdv):
        x = self.equilibrium(zdv)
        extra = self.sigma_floor is not None
        if x is None:
            return np.nan, np.full(len(self.constraints) + extra, np.nan)
        f, c = self.values(x, np.asarray(zdv, float) * self.ds)
        if extra:      # the fold margin: log(sigma_min / floor) >= 0, smooth where sigma_min is simple
            c = np.concatenate([c, [math.log(max(self.sigma(x, zdv)[0], 1e-300) / self.sigma_floor)]])
        return f, c

    def reduced_gradients(self, zdv):
        """d(f, c)/dzd along the equilibrium (implicit function theorem, exact Jacobians)."""
        x = self.equilibrium(zdv)
        nc = len(self.constraints)
        ncs = nc + (self.sigma_floor is not None)
        if x is None:
            return np.full((1, self.nd), np.nan), np.full((ncs, self.nd), np.nan)
        Fx, Fd, Cx, Cd = (np.asarray(ca.DM(m).full(), float)
                          for m in self._red_jac(x / self.xs, np.asarray(zdv, float)))
        # implicit function theorem in scaled variables, one sparse LU: dzx/dzd = -Rx^-1 Rd with
        # Rx = diag(1/rs) J diag(xs), Rd = diag(1/rs) Jp[:, design] diag(ds)
        p = self.p(np.asarray(zdv, float) * self.ds)
        try:
            dzx = solution_derivative(self.system, x, p, self.didx) * self.ds[None, :] / self.xs[:, None]
        except SingularJacobianError:
            return np.full((1, self.nd), np.nan), np.full((ncs, self.nd), np.nan)
        gc = (Cd + Cx @ dzx) if nc else np.zeros((0, self.nd))
        if self.sigma_floor is not None:
            sig, dsig = self.sigma(x, zdv, grad=True)
            gc = np.vstack([gc, (dsig / max(sig, 1e-300)).reshape(1, -1)])
        return Fd + Fx @ dzx, gc

    def _run(self, solver, res, x, d, lam_c, lam_d, t0, formulation):
        st = solver.stats()
        return {"x": x, "d": d, "f": float(res["f"]) * self.fs * self.sign, "lam_c": lam_c, "lam_d": lam_d,
                "success": bool(st.get("success")), "status": str(st.get("return_status")),
                "iterations": int(st.get("iter_count", 0)), "formulation": formulation,
                "evaluations": {k[len("n_call_nlp_"):]: int(v) for k, v in st.items() if k.startswith("n_call_nlp_")},
                "seconds": time.perf_counter() - t0}


# ============================================================================ branch identity


def branch_check(prob, x_ref, d_ref, x_opt, d_opt):
    """Is ``(x_opt, d_opt)`` on the branch of the start equilibrium ``(x_ref, d_ref)``? Followed
    (:func:`follow`) along the straight segment in the design, then along paths that move one design
    parameter at a time (every order, up to three parameters). Returns (True/False, how, x reached)."""
    import itertools

    d_ref, d_opt = np.asarray(d_ref, float), np.asarray(d_opt, float)
    paths = [[d_opt]]
    if 1 < prob.nd <= 3:
        for order in itertools.permutations(range(prob.nd)):
            way, w = [], d_ref.copy()
            for j in order:
                w = w.copy()
                w[j] = d_opt[j]
                way.append(w)
            paths.append(way)
    why, other = "", None
    for k, path in enumerate(paths):
        x, d = np.asarray(x_ref, float), d_ref
        for w in path:
            if np.array_equal(w, d):
                continue
            res = follow(prob.system, x, prob.p(d), prob.p(w), tol=prob.tol)
            if not res.reached:
                why = why or res.reason
                break
            x, d = res.solution.x_vec, w
        else:
            gap = float(np.max(np.abs((x - np.asarray(x_opt, float)) / prob.xs)))
            how = "the straight segment" if k == 0 else "a path one design parameter at a time"
            if gap <= SAME_ROOT:
                return True, f"followed from the start equilibrium along {how} in the design", x
            other = other or (f"the start's branch reaches the optimum design along {how} at another equilibrium "
                              f"(scaled distance {gap:.3g} from the optimum's)", x)
    if other is not None:
        return False, other[0], other[1]
    return False, f"not reached from the start equilibrium: {why}", None


def fold_distance(prob, x, d):
    """How far the equilibrium ``(x, d)`` is from the nearest fold along each design parameter, up
    and down to the box's edge (followed; ``None`` where the branch reaches the edge)."""
    d = np.asarray(d, float)
    rows = []
    for j, n in enumerate(prob.dnames):
        for sign, edge in ((+1, prob.hi[j]), (-1, prob.lo[j])):
            span = abs(edge - d[j])
            if span <= 1e-12 * max(prob.ds[j], 1e-300):
                continue
            w = d.copy()
            w[j] = edge
            res = follow(prob.system, np.asarray(x, float), prob.p(d), prob.p(w), tol=prob.tol)
            dist = None if res.reached else float(res.t * span)
            if res.reached:
                note = "no fold up to the box's edge"
            elif "sub-steps did not reach" in res.reason:
                note = (f"followed this far and no further in {res.steps} sub-steps: a lower bound of the "
                        "distance to a fold (the branch may go on)")
            else:
                note = "the branch ends here: " + res.reason.split(" (")[0]
            rows.append({"parameter": n, "direction": "+" if sign > 0 else "-", "distance": dist,
                         "fraction_of_box": None if dist is None else dist / float(prob.hi[j] - prob.lo[j]),
                         "note": note})
    found = [r for r in rows if r["distance"] is not None and r["note"].startswith("the branch ends")]
    nearest = min(found, key=lambda r: r["fraction_of_box"]) if found else None
    return {"nearest": nearest, "directions": rows}


# ============================================================================ the optimiser
FORMULATIONS = ("full", "reduced", "auto")


BRANCHES = ("start", "any")
COMPARE_MARGIN = 1e-6             # ... kept when better by more than this (relative): not by its constraints' tolerance
COMPARE_REDUCED_MAX_NX = 200      # up to this many unknowns an accepted full-space optimum is compared with the reduced space's
FOLD_GUARD = 0.1                   # the reduced space keeps sigma_min(scaled dr/dx) >= this x its start value
FOLD_GUARD_MAX_UNKNOWNS = 3000     # a dense SVD per evaluation: meshes up to this size
AUTO_MULTISTART_MAX_DESIGN = 4     # boxes of up to this many design parameters get a sampled global start
AUTO_SAMPLES_PER_PARAMETER = 12
MAX_SAMPLE_STARTS = 3              # IPOPT runs from the best feasible samples (besides the case's design)


@dataclass(frozen=True)
class OptimizeOptions:
    """How an optimisation runs; its defaults in one place (``optimize(..., options=OptimizeOptions(...))``
    or the same names as keywords). The meaning of each is in :func:`optimize`."""

    multistart: int | None = None
    seed: int = 0
    formulation: str = "auto"
    active_tol: float = 1e-6
    feas_tol: float = 1e-7
    branch: str = "start"
    require_stable: bool = False
    fold_margin: float | None = None
    fold_guard: float | None = FOLD_GUARD


def optimize(case, design: dict, objective: str = "sink_rate_m_s", sense: str = "min", constraints=(), *,
             starts=None, overrides: dict | None = None, progress=None, options: OptimizeOptions | None = None,
             **settings) -> OptimizationResult:
    """Optimise ``objective`` over the ``design`` box subject to the equilibrium and ``constraints``.

    ``design``: ``{name: (lo, hi)}`` with SI numbers or strings with units,
    or ``{name: "LO:HI"}``. ``objective``: an output name or expression;
    ``sense``: ``"min"``/``"max"``. ``constraints``: strings such as
    ``"spin_rate_hz>=12.38"`` (see :func:`parse_constraint`).
    ``multistart``: Latin-hypercube designs over the box (seeded by
    ``seed``), solved as equilibria, used as further starts; ``starts``: a
    table (or list of dicts) of designs (SI) to start from as well.
    ``formulation``: ``"full"`` (one NLP in design and unknowns, exact
    Hessian), ``"reduced"`` (IPOPT over the design alone, the equilibrium
    solved by warm-started Newton/continuation at every evaluation, exact
    gradients by the implicit function theorem, limited-memory Hessian: for
    models too stiff for the full-space NLP) or ``"auto"`` (full, then
    reduced from the same starts if no full-space run passes the re-check).
    ``branch``: ``"start"`` (default) accepts only an optimum connected to the start design's
    equilibrium through equilibria with a regular Jacobian (:func:`branch_check`; the reduced
    formulation follows the branch by construction), ``"any"`` any equilibrium (then said whether
    it is on the start's branch). ``require_stable``: accept only a stable optimum (the model's
    criterion); ``fold_margin``: only one at least that fraction of the box from the nearest fold
    along every design parameter. ``multistart=None`` (default): a box of at most
    :data:`AUTO_MULTISTART_MAX_DESIGN` parameters gets :data:`AUTO_SAMPLES_PER_PARAMETER` Latin-hypercube
    designs per parameter, reached on the start's branch by the sweep; IPOPT then starts from the case's
    design and the best feasible samples, and the result is never worse than the best feasible sample.
    ``fold_guard``: in the reduced space, the smallest singular value of the scaled dr/dx is kept at
    least this fraction of its value at the start design (a smooth constraint, its gradient from the
    graph's second derivatives): minimum sink drives designs into the fold where the branch ends, and
    there the reduced functions have unbounded derivatives (docs/studies.md); None: no guard.
    ``progress``: a callback ``(stage, done, total, note)`` told the start
    designs' equilibria and each IPOPT run. An interrupt (a deferred Ctrl-C)
    between runs keeps the best run so far (``interrupted`` is then set); one
    before the first run raises ``KeyboardInterrupt``.
    """
    import dataclasses

    try:
        opts = dataclasses.replace(options or OptimizeOptions(), **settings)
    except TypeError as exc:
        raise CaseError("optimize", None, "options among " + ", ".join(f.name for f in dataclasses.fields(
            OptimizeOptions)) + f" ({exc})") from None
    multistart, seed, formulation, active_tol, feas_tol = (opts.multistart, opts.seed, opts.formulation,
                                                           opts.active_tol, opts.feas_tol)
    branch, require_stable, fold_margin, fold_guard = opts.branch, opts.require_stable, opts.fold_margin, opts.fold_guard
    t0 = time.perf_counter()
    if not isinstance(case, Case):
        case = load_case(case, overrides=overrides, origin="overrides")
    elif overrides:
        case = case.with_overrides(overrides, origin="overrides")
    if sense not in ("min", "max"):
        raise CaseError("sense", str(sense), "'min' or 'max'")
    if formulation not in FORMULATIONS:
        raise CaseError("formulation", str(formulation), f"one of {', '.join(FORMULATIONS)}")
    system = build(case)
    box = _read_box(design, case, system)
    dnames = list(box)
    names = _names(system, case)
    obj = Expression(objective, names, "objective")
    cons = [c if isinstance(c, Constraint) else parse_constraint(c, system, case) for c in constraints]
    if branch not in BRANCHES:
        raise CaseError("branch", str(branch), f"one of {', '.join(BRANCHES)}")
    if fold_margin is not None:
        fold_margin = check_fold_margin(fold_margin)
    if multistart is None:
        multistart = AUTO_SAMPLES_PER_PARAMETER * len(box) if len(box) <= AUTO_MULTISTART_MAX_DESIGN else 0
    if isinstance(multistart, bool) or not isinstance(multistart, (int, np.integer)) or multistart < 0:
        raise CaseError("multistart", str(multistart), "a whole number >= 0")

    # -- starts: the case's design clipped into the box, samples, given designs; solved as equilibria
    d_case = np.array([case[n] if n in case.parameters else system.p0[system.p_index(n)] for n in dnames])
    d_start = np.clip(d_case, [box[n][0] for n in dnames], [box[n][1] for n in dnames])
    designs = [dict(zip(dnames, d_start))]
    if multistart:
        designs += latin_hypercube(box, multistart, seed).to_dict(orient="records")
    if starts is not None:
        extra = starts.to_dict(orient="records") if isinstance(starts, pd.DataFrame) else list(starts)
        for row in extra:
            missing = [n for n in dnames if n not in row]
            if missing:
                raise CaseError("starts", None, f"a value for every design parameter (missing: {', '.join(missing)})")
            designs.append({n: float(row[n]) for n in dnames})
    eq = sweep(case, samples=pd.DataFrame(designs, columns=dnames), progress=_starts_progress(progress),
               with_x=True)
    eq = eq.rename(columns={c: n for n, c in parameter_columns(case.spec, dnames).items()})
    ok = eq[eq["converged"]]
    if ok.empty:
        raise CaseError("optimize", None, "a converged equilibrium to start from; none of the "
                        f"{len(eq)} start designs converged (the case's: {eq['reason'].iloc[0]})")
    ref = ok.iloc[0]
    d_ref = np.array([ref[n] for n in dnames], float)
    x_ref = np.asarray(ref["x"], float)
    prob = _Problem(system, case, dnames, box, obj, sense, cons, ref["x"], d_ref)
    f_start = prob.values(ref["x"], d_ref)[0] if bool(eq["converged"].iloc[0]) else float("nan")
    sigma_start = None
    if fold_guard is not None and system.nx <= FOLD_GUARD_MAX_UNKNOWNS:
        sigma_start = prob.sigma(x_ref, d_ref / prob.ds)[0]
        prob.sigma_floor = float(fold_guard) * sigma_start if sigma_start > 0 else None
    # every start is on the start's branch (the sweep reached it from the case's equilibrium); the
    # feasible samples ranked by objective, the best few kept as IPOPT starts
    scored = []
    for k, r in ok.iterrows():
        xr, dr = np.asarray(r["x"], float), np.array([r[n] for n in dnames], float)
        fv, cv = prob.values(xr, dr)
        ok_r = bool(math.isfinite(fv) and _feasible(cons, cv, prob.cs, feas_tol))
        if ok_r and prob.sigma_floor is not None:     # nearer the fold than the guard holds the optimum: not a
            ok_r = prob.sigma(xr, dr / prob.ds)[0] >= prob.sigma_floor      # candidate (it "beat" the optimum)
        scored.append((k, xr, dr, fv, ok_r))
    first = [sc for sc in scored if sc[0] == ref.name]
    samples = sorted((sc for sc in scored if sc[0] != ref.name and sc[4]), key=lambda sc: prob.sign * sc[3])
    if starts is None and len(samples) > MAX_SAMPLE_STARTS:
        samples = samples[:MAX_SAMPLE_STARTS]
    start_list = [(sc[1], sc[2]) for sc in first + samples]
    best_sample = None
    feasible = [sc for sc in scored if sc[4]]
    if feasible:
        b = min(feasible, key=lambda sc: prob.sign * sc[3])
        best_sample = {"design": {n: float(v) for n, v in zip(dnames, b[2])}, "objective": float(b[3]),
                       "samples": int(len(eq)), "feasible": len(feasible)}

    def rank(o):
        return (not o["success"], prob.sign * o["f"] if math.isfinite(o["f"]) else math.inf)

    stopped = []

    def attempt(kind):
        runs = []
        for k, (x0, d0) in enumerate(start_list):
            report(progress, "optimize", k, len(start_list), f"{kind} IPOPT from start {k + 1}")
            try:
                if runs and _interrupt.requested():
                    raise KeyboardInterrupt
                prob.run_id += 1
                o = prob.full(x0, d0) if kind == "full" else prob.reduced(x0, d0)
                o["run"] = prob.run_id
            except KeyboardInterrupt:
                if not runs:
                    raise
                _interrupt.consume()        # the re-check of the best run below must run
                stopped.append(f"interrupted after {len(runs)} of {len(start_list)} starts")
                break
            o["start"] = {n: float(v) for n, v in zip(dnames, d0)}
            runs.append(o)
        report(progress, "optimize", len(runs), len(start_list), f"{kind}: re-checking the best run")
        best = checked = None
        for o in sorted(runs, key=rank):  # the best successful run that passes the re-check
            sol = solve(system, x0=np.nan_to_num(o["x"]), p=prob.p(o["d"]), method="newton")
            c_chk = prob.values(sol.x_vec, o["d"])[1] if sol.converged else None
            feas = sol.converged and _feasible(cons, c_chk, prob.cs, feas_tol)
            o["recheck"] = {"converged": bool(sol.converged), "feasible": bool(feas), "message": sol.message}
            ok_run = o["success"] and feas
            if sol.converged:
                on, how, _ = branch_check(prob, x_ref, d_ref, sol.x_vec, o["d"])
                if not on and o["formulation"] == "reduced-space" and np.all(np.isfinite(o["x"])) and \
                        float(np.max(np.abs((sol.x_vec - o["x"]) / prob.xs))) <= SAME_ROOT:
                    # the reduced space follows the branch at every evaluation, each from the nearest design
                    # evaluated before: a path of branch-true steps from the start (the straight one failed)
                    on, how = True, ("followed from the start equilibrium through the reduced optimiser's "
                                     f"evaluations (the straight segment: {how})")
                o["recheck"].update(on_start_branch=bool(on), branch_reason=how, stable=sol.stable)
                if branch == "start" and not on:
                    ok_run = False
                if require_stable and sol.stable is not True:
                    ok_run = False
                if ok_run and fold_margin is not None:
                    near = fold_distance(prob, sol.x_vec, o["d"])["nearest"]
                    o["recheck"]["fold_distance"] = near
                    if near is not None and near["fraction_of_box"] < fold_margin:
                        ok_run = False
            o["accepted"] = bool(ok_run)
            if best is None or ok_run:
                best, checked = o, (sol, feas)
            if ok_run:
                break
        return runs, best, checked

    runs, best, (sol, feas) = attempt("reduced" if formulation == "reduced" else "full")
    notes = []
    if formulation == "auto" and not stopped and not best.get("accepted"):
        notes.append(f"the full-space NLP gave no acceptable optimum ({_why(best, sol, feas)}); solved in the "
                     "reduced space, which follows the start's branch")
        more, best2, checked2 = attempt("reduced")
        runs += more
        if best2.get("accepted") or not best.get("accepted"):
            best, (sol, feas) = best2, checked2
    elif formulation == "auto" and not stopped and best.get("accepted") and system.nx <= COMPARE_REDUCED_MAX_NX:
        # IPOPT's optimum is local: on the seed, the full space stopped at the span's bound (1.31024 m/s) where
        # the reduced space, which follows the branch, reached 1.30694 m/s inside the box (an audit); the
        # better of the two accepted optima is kept, and said
        more, best2, checked2 = attempt("reduced")
        runs += more
        if best2.get("accepted") and prob.sign * (best2["f"] - best["f"]) < -COMPARE_MARGIN * max(abs(best["f"]), prob.fs):
            notes.append(f"the reduced space found a better optimum on the same branch than the full space "
                         f"({best2['f']:.6g} against {best['f']:.6g})")
            best, (sol, feas) = best2, checked2
    elif formulation == "auto" and not stopped and best.get("accepted"):
        notes.append(f"a local optimum of the full-space NLP (not compared with the reduced space: {system.nx} "
                     f"unknowns, above {COMPARE_REDUCED_MAX_NX})")
    converged = bool(best.get("accepted"))
    if sol.converged and sol.stability_criterion is None:      # a large system's stability, once
        from ..solve.newton import attach_stability

        attach_stability(sol, system)
    rc = best.get("recheck", {})
    on_branch = rc.get("on_start_branch")
    folds = fold_distance(prob, sol.x_vec, best["d"]) if sol.converged else None
    if best_sample is not None and converged and prob.sign * (prob.values(sol.x_vec, best["d"])[0]
                                                              - best_sample["objective"]) > 1e-9 * prob.fs:
        notes.append(f"the optimum is worse than the best feasible sample ({best_sample['objective']:.6g} at "
                     f"{best_sample['design']})")
    if converged:
        message = (f"optimum found ({best['formulation']} IPOPT: {best['status']}, {best['iterations']} "
                   f"iterations); the equilibrium re-solved by Newton at the optimum design: {sol.message}")
    else:
        message = f"not converged ({best['formulation']}): {_why(best, sol, feas, branch, require_stable, fold_margin)}"
    if converged and prob.sigma_floor is not None and sol.converged:
        sig = prob.sigma(sol.x_vec, best["d"] / prob.ds)[0]
        if sig <= 1.0001 * prob.sigma_floor:
            message += (f"; the fold guard is active (sigma_min of the scaled Jacobian {sig:.3g} = "
                        f"{fold_guard:g} x its start value): without it the design would move on toward the fold")
    if notes:
        message = "; ".join(notes) + "; " + message
    if stopped:
        message = f"{stopped[0]}: the best of those; " + message
    x_fin = sol.x_vec if sol.converged else best["x"]
    f_val, c_val = prob.values(x_fin, best["d"])
    outputs = system.eval_outputs(x_fin, prob.p(best["d"]))
    active, sens, table = _report(prob, case, cons, best, c_val, active_tol, obj.text)
    if not converged:  # multipliers of a failed run say nothing about the optimum
        for e in sens:
            e["d_objective_d_bound"] = e["objective_change_per_percent"] = None
    return OptimizationResult(
        converged=converged, design={n: float(v) for n, v in zip(dnames, best["d"])}, objective=f_val,
        objective_name=obj.text, sense=sense, outputs=outputs, x=dict(zip(system.x_names, map(float, x_fin))),
        active_constraints=active, sensitivities=sens, constraints=table, message=message,
        start_design={n: float(v) for n, v in zip(dnames, d_start)}, start_objective=f_start,
        ipopt={k: best[k] for k in ("formulation", "status", "success", "iterations", "evaluations", "seconds")},
        starts=[{"design": o["start"], "formulation": o["formulation"], "status": o["status"],
                 "success": o["success"], "objective": o["f"], "recheck": o.get("recheck"),
                 "accepted": bool(o.get("accepted"))} for o in runs],
        equilibrium=sol, wall_s=time.perf_counter() - t0, tolerance=float(sol.tolerance), interrupted=bool(stopped),
        on_start_branch=on_branch, branch_reason=rc.get("branch_reason", ""), stable=sol.stable if sol.converged
        else None, stability={"criterion": sol.stability_criterion, "stable": sol.stable, "n_unstable": sol.n_unstable,
                              "value": sol.stability_value} if sol.converged else None,
        fold_distance=folds, best_sample=best_sample, branch=branch,
        history=_history(prob.history, cons, output_unit(obj.text) if re.fullmatch(r"[\w.]+", obj.text) else None),
        fold_guard={"sigma_start": sigma_start, "sigma_min": prob.sigma(sol.x_vec, best["d"] / prob.ds)[0]
                    if sol.converged and sigma_start is not None else None, "floor": prob.sigma_floor},
        design_units={n: case.spec.parameter(n).unit if case.spec.parameter(n) else "" for n in dnames},
        x_units={n: next((u.unit for u in case.spec.unknowns if u.name == n), "") for n in system.x_names})


def _starts_progress(progress):
    """The start designs' equilibria (a sweep) as the optimisation's first stage."""
    if progress is None:
        return None
    return lambda stage, done, total, note="": progress("start designs", done, total, note)


def _why(run, sol, feas, branch="any", require_stable=False, fold_margin=None):
    why = [] if run["success"] else [f"IPOPT: {run['status']}"]
    rc = run.get("recheck", {})
    if not sol.converged:
        why.append(f"Newton re-check at the design: {sol.message}")
    elif not feas:
        why.append("a constraint is violated at the re-solved equilibrium")
    elif branch == "start" and not rc.get("on_start_branch", True):
        why.append(f"the optimum is not on the start's branch ({rc.get('branch_reason')}; branch='any' accepts it)")
    elif require_stable and sol.stable is not True:
        why.append("the optimum is not stable")
    elif fold_margin is not None and rc.get("fold_distance") and \
            rc["fold_distance"]["fraction_of_box"] < fold_margin:
        why.append(f"the optimum is {rc['fold_distance']['fraction_of_box']:.3g} of the box from a fold "
                   f"(< {fold_margin:g})")
    return "; ".join(why) or "no run passed the re-check"


def _feasible(cons, c, cs, tol):
    if c is None:
        return False
    for con, v, s in zip(cons, c, cs):
        if not math.isfinite(v):
            return False
        slack = tol * s
        if con.op in (">=", "==") and v < con.bound - slack:
            return False
        if con.op in ("<=", "==") and v > con.bound + slack:
            return False
    return True


def _report(prob, case, cons, run, c_val, active_tol, obj_text):
    """Active constraints and d(objective*)/d(bound) for every bound, from the multipliers."""
    f_unit = output_unit(obj_text) if re.fullmatch(r"[\w.]+", obj_text) else ""
    lam_g = run["lam_c"]
    lam_x = run["lam_d"]
    s = prob.sign
    sens, active, table = [], [], []
    for k, (c, v) in enumerate(zip(cons, c_val)):
        lam = float(lam_g[k]) if k < len(lam_g) else 0.0
        d = -s * lam * prob.fs / prob.cs[k]
        at = c.op == "==" or abs(v - c.bound) <= active_tol * prob.cs[k]
        entry = {"name": c.name, "kind": f"{c.kind} constraint", "bound": c.bound, "op": c.op, "value": v,
                 "unit": c.unit, "active": bool(at), "multiplier": lam,
                 "d_objective_d_bound": d if at else 0.0,
                 "units": f"({f_unit or 'objective unit'}) per ({c.unit or 'bound unit'})",
                 "objective_change_per_percent": (d * abs(c.bound) / 100.0) if at else 0.0}
        table.append({k2: entry[k2] for k2 in ("name", "kind", "op", "bound", "value", "unit", "active")})
        sens.append(entry)
        if at:
            active.append(entry)
    for j, n in enumerate(prob.dnames):
        d_val = float(run["d"][j])
        unit = case.spec.parameter(n).unit or "1"
        lam = float(lam_x[j])
        for side, b in (("lower", prob.lo[j]), ("upper", prob.hi[j])):
            at = abs(d_val - b) <= active_tol * prob.ds[j]
            # lam_x < 0 at an active lower bound, > 0 at an upper one (CasADi's sign convention)
            lam_side = lam if ((side == "lower" and lam < 0) or (side == "upper" and lam > 0)) else 0.0
            d = -s * lam_side * prob.fs / prob.ds[j] if at else 0.0
            entry = {"name": f"{n} {'>=' if side == 'lower' else '<='} {b:.10g}" + (f" {unit}" if unit != "1" else ""),
                     "kind": f"design {side} bound", "bound": float(b), "op": ">=" if side == "lower" else "<=",
                     "value": d_val, "unit": unit, "active": bool(at), "multiplier": lam_side if at else 0.0,
                     "d_objective_d_bound": d, "units": f"({f_unit or 'objective unit'}) per ({unit})",
                     "objective_change_per_percent": d * abs(b) / 100.0}
            sens.append(entry)
            if at:
                active.append(entry)
    return active, sens, table


def _history(rows, constraints, objective_unit=None):
    """The iterates as a table; its notes say what the constraint columns are (``constraint_1: TEXT [unit]``);
    ``attrs["units"]`` the objective's and the constraints' units (they had none in the file)."""
    df = pd.DataFrame(rows)
    df.attrs["notes"] = [f"constraint_{k + 1}: {con.text} [{con.unit or '-'}]" for k, con in enumerate(constraints)]
    units = {f"constraint_{k + 1}": con.unit for k, con in enumerate(constraints) if con.unit}
    if objective_unit:
        units["objective"] = objective_unit
    df.attrs["units"] = units
    return df


def _read_box(design, case, system) -> dict:
    if not design:
        raise CaseError("design", None, "at least one NAME=LOW:HIGH (e.g. span=30 mm:45 mm)")
    box = {}
    for name, b in design.items():
        ps = case.spec.parameter(name)
        if ps is None or ps.structural:
            what = "a structural parameter (not in p)" if ps is not None else "not a parameter of the model"
            raise CaseError("design", name, f"a continuous parameter of model '{case.spec.name}'; {name!r} is {what}")
        if name not in system.p_names:
            raise CaseError("design", name, f"a parameter the system takes ({', '.join(system.p_names)})")
        if isinstance(b, str):
            _, (lo, hi) = parse_range(f"{name}={b}", case.spec, where="design")
        else:
            if len(b) != 2:
                raise CaseError("design", name, "a pair (low, high)")
            lo, hi = (read_value(ps, v, "design", name)[0] if isinstance(v, str) else float(v) for v in b)
            if not (lo < hi and distinct(lo, hi)):
                raise CaseError("design", name, "low < high")
        box[name] = (float(lo), float(hi))
    _check_box(case, box)
    return box


def _check_box(case, box):
    """The model's checks across parameters (ModelSpec.check) at the design box's corners: IPOPT keeps only
    the bounds, so a box holding bodies no one can build gave one as the optimum (pitch_inertia at 2 x m R^2,
    exit 0, an audit)."""
    from ..core.case import check_corners

    check_corners(case, box, "design")


__all__ = ["optimize", "OptimizeOptions", "OptimizationResult", "parse_constraint", "parse_design", "Expression", "Constraint",
           "output_unit"]
