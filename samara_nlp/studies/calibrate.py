"""Calibrating inputs shared by several cases on their measurements: one IPOPT problem over all the equilibria.

    min_theta  1/2 sum_i sum_k w_k ((y_ik(x_i, p_i(theta)) - m_ik) / m_ik)^2
    s.t.       r_i(x_i, p_i(theta)) = 0        for every case i
               theta in the box where every case's value stays inside its ``range:``

``theta`` are the shared inputs: each names a parameter that every case
gives as ``assumed:`` with a ``range:``, and how the one fitted number
enters every case (``offset``: p_i = v_i + theta, the same shift for all;
``scale``: p_i = v_i (1 + theta); ``value``: p_i = theta). ``m_ik`` is the
case's ``reference`` (default ``measured``) value of output k.

It is the reduced-space formulation of :mod:`.optimize`: IPOPT over
``theta`` alone, each case's equilibrium solved to tolerance at every
evaluation (warm-started from the nearest solved theta by the sweep's
predictor, Newton and continuation, :mod:`.neighbour`), exact gradients by
the implicit function theorem on each case's own sparse Jacobian, a
limited-memory Hessian. Because the residuals are few and the equilibria
stiff and nearly singular, this is what converges where the full-space NLP
(all unknowns of all cases as variables) does not (see :mod:`.optimize`).
(:mod:`.fit` fits a model to many measured points of one case in the full
space; this module shares inputs across different cases.)

:func:`leave_one_out` refits without each case in turn and predicts it at
the inputs fitted on the others: the honest score of a calibration.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd

from ..core.case import Case, CaseError, load_case
from ..numerics.bridge import csc, dense
from ..numerics.linalg import lu as factor
from ..solve import case_tolerance
from ..solve.follow import follow
from .reduced import ReducedFunction

MODES = ("offset", "scale", "value")
IPOPT = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "show_eval_warnings": False,
         "ipopt.hessian_approximation": "limited-memory", "ipopt.tol": 1e-8, "ipopt.acceptable_tol": 1e-6,
         "ipopt.max_iter": 100, "ipopt.bound_relax_factor": 0.0}


@dataclass
class CalibrationResult:
    """The fitted shared inputs ``theta`` and, per case, its parameters and outputs there."""

    converged: bool
    theta: dict                 # name -> fitted shift / relative change / value (SI)
    box: dict                   # name -> (lo, hi) admissible
    modes: dict
    objective: float            # 1/2 sum of squared weighted relative errors
    start_objective: float
    table: pd.DataFrame         # case, output, computed, reference, relative error (at theta)
    parameters: dict            # case -> {name: value used (SI)}
    message: str
    ipopt: dict = field(default_factory=dict)
    equilibria: dict = field(default_factory=dict)   # case -> x at theta
    wall_s: float = 0.0

    def to_dict(self):
        from ..core.serialize import jsonable
        return jsonable({"converged": self.converged, "theta": self.theta, "box": self.box, "modes": self.modes,
                         "objective": self.objective, "start_objective": self.start_objective,
                         "parameters": self.parameters, "message": self.message, "ipopt": self.ipopt,
                         "table": self.table.to_dict(orient="records"), "wall_s": self.wall_s})


class _Case:
    """One case of the fit: its system, the map theta -> p, its targets, its solved equilibria."""

    def __init__(self, case, system, names, modes, outputs, reference, weights):
        self.case, self.system = case, system
        self.names = names
        self.idx = [system.p_index(n) for n in names]
        self.v = np.array([case[n] for n in names])
        self.modes = modes
        ref = case.reference.get(reference)
        if ref is None:
            raise CaseError(case.where, f"reference.{reference}", "the reference values the fit is made to")
        self.outputs = [o for o in outputs if o in ref.values]
        if not self.outputs:
            raise CaseError(case.where, f"reference.{reference}", f"a value of at least one of {', '.join(outputs)}")
        self.m = np.array([ref.values[o] for o in self.outputs])
        self.w = np.sqrt(np.array([weights.get(o, 1.0) for o in self.outputs]))
        self.yi = [system.y_names.index(o) for o in self.outputs]
        self.cache = []             # (theta, x)
        self.solves = 0

    def p(self, theta):
        p = self.system.p0.copy()
        p[self.idx] = self.values(theta)
        return p

    def values(self, theta):
        out = []
        for v, t, m in zip(self.v, theta, self.modes):
            out.append(v + t if m == "offset" else v * (1 + t) if m == "scale" else t)
        return np.array(out)

    def dp_dtheta(self):
        """d p[idx] / d theta (diagonal)."""
        return np.array([1.0 if m != "scale" else v for v, m in zip(self.v, self.modes)])

    def equilibrium(self, theta):
        for tc, xc in self.cache:
            if np.array_equal(tc, theta):
                return xc
        tc, xc = min(self.cache, key=lambda e: float(np.sum((e[0] - theta) ** 2)))
        # on the branch of the case's equilibrium: followed from the nearest evaluated theta (all of them
        # reached so), never a cold solve; None beyond a fold (the fit then steps back)
        res = follow(self.system, xc, self.p(tc), self.p(theta), tol=case_tolerance(self.system))
        self.solves += 1
        if not res.reached:
            return None
        self.cache.append((np.array(theta, float), res.solution.x_vec.copy()))
        return res.solution.x_vec

    def residuals(self, theta):
        """Weighted relative errors of the targets at theta (None if the equilibrium is lost)."""
        x = self.equilibrium(theta)
        if x is None:
            return None
        y = np.asarray(self.system.outputs(x, self.p(theta)), float).reshape(-1)[self.yi]
        return self.w * (y - self.m) / self.m

    def jacobian(self, theta):
        """d residuals / d theta by the implicit function theorem (exact, sparse)."""
        x = self.equilibrium(theta)
        p = self.p(theta)
        s = self.system
        J = csc(s.jacobian(x, p))
        Jp = dense(s.jacobian_p(x, p))[:, self.idx] * self.dp_dtheta()[None, :]
        f = factor(J)
        if f.singular:
            return None
        dx = -f.solve(Jp)
        Yx, Yp = s.graph.outputs_jacobians(x, p)
        Yx = dense(Yx)[self.yi]
        Yp = dense(Yp)[self.yi][:, self.idx] * self.dp_dtheta()[None, :]
        dy = Yx @ dx + Yp
        return (self.w / self.m)[:, None] * dy


class _Fit:
    """theta scaled by the box: z = theta / width."""

    def __init__(self, members, names, box):
        self.members, self.names = members, names
        self.n = len(names)
        self.lo = np.array([box[n][0] for n in names])
        self.hi = np.array([box[n][1] for n in names])
        self.width = np.where(self.hi > self.lo, self.hi - self.lo, 1.0)
        self.failed = 0

    def value(self, z):
        theta = z * self.width
        total = 0.0
        for m in self.members:
            r = m.residuals(theta)
            if r is None:
                self.failed += 1
                return math.inf
            total += 0.5 * float(r @ r)
        return total

    def gradient(self, z):
        theta = z * self.width
        g = np.zeros(self.n)
        for m in self.members:
            r = m.residuals(theta)
            J = m.jacobian(theta) if r is not None else None
            if J is None:
                return np.full(self.n, np.nan)
            g += J.T @ r
        return g * self.width


def _read(cases, shared, overrides):
    out = []
    for c in cases:
        if not isinstance(c, Case):
            c = load_case(c, overrides=overrides, origin="fit")
        elif overrides:
            c = c.with_overrides(overrides, origin="fit")
        out.append(c)
    names = list(shared)
    modes = {}
    for n in names:
        m = shared[n]
        if m not in MODES:
            raise CaseError("fit", n, f"one of {', '.join(MODES)} (how the shared value enters each case), not {m!r}")
        modes[n] = m
    box = {}
    for n in names:
        lo, hi = -math.inf, math.inf
        for c in out:
            prm = c.parameters.get(n)
            if prm is None or not prm.assumed or prm.range is None:
                raise CaseError(c.where, f"parameters.{n}", "an assumed value with a range: (the fit keeps it there)")
            a, b = prm.range
            v = prm.value
            if modes[n] == "offset":
                a, b = a - v, b - v
            elif modes[n] == "scale":
                if v == 0:
                    raise CaseError(c.where, f"parameters.{n}", "a non-zero value (it is fitted as a relative change)")
                a, b = sorted((a / v - 1, b / v - 1))
            lo, hi = max(lo, a), min(hi, b)
        if not lo < hi:
            raise CaseError("fit", n, "ranges that overlap once shifted by each case's value (no common "
                            f"{modes[n]} keeps every case inside its range)")
        box[n] = (lo, hi)
    return out, names, modes, box


def calibrate(cases, shared: dict, outputs=("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg"), *,
        reference="measured", weights=None, overrides=None, start=None, solutions=None, max_iter=60) -> CalibrationResult:
    """Fit the ``shared`` inputs ({parameter: "offset" | "scale" | "value"}) of ``cases`` (paths or
    Cases, ``overrides`` applied to each) to their ``reference`` values of ``outputs``, jointly (see the
    module docstring). ``start``: theta to start from (default: every case as written, clipped into the
    box); ``solutions``: {case name: x} converged equilibria at ``start`` (else each case is solved).
    """
    from .. import build, solve

    t0 = time.perf_counter()
    cases, names, modes, box = _read(cases, shared, overrides)
    weights = weights or {}
    members = []
    theta0 = np.array([0.0 if modes[n] != "value" else np.nan for n in names])
    if start is not None:
        theta0 = np.array([float(start[n]) for n in names])
    for c in cases:
        system = build(c)
        m = _Case(c, system, names, [modes[n] for n in names], list(outputs), reference, weights)
        th = np.where(np.isnan(theta0), m.v, theta0)
        th = np.clip(th, [box[n][0] for n in names], [box[n][1] for n in names])
        x = (solutions or {}).get(c.name)
        sol = None
        if x is not None:
            sol = solve(system, x0=np.asarray(x, float), p=m.p(th), method="newton")
        if sol is None or not sol.converged:
            case_t = c.with_overrides({n: f"{float(v)!r} {c.spec.parameter(n).unit}".strip()
                                       for n, v in zip(names, m.values(th))}, origin="fit start")
            s_t = build(case_t)
            sol = solve(s_t)
            if not sol.converged:
                raise CaseError(c.where, None, f"a converged equilibrium to start the fit from: {sol.message}")
        m.cache.append((th, sol.x_vec.copy()))
        members.append(m)
        theta0 = np.where(np.isnan(theta0), th, theta0)
    prob = _Fit(members, names, box)
    z0 = theta0 / prob.width
    f0 = prob.value(z0)
    obj = ReducedFunction("fit_objective", prob.n, [1], lambda z: [prob.value(z)],
                          lambda z: [np.asarray(prob.gradient(z), float).reshape(1, -1)])
    Z = ca.MX.sym("z", prob.n)
    solver = ca.nlpsol("fit", "ipopt", {"x": Z, "f": obj(Z)}, dict(IPOPT, **{"ipopt.max_iter": max_iter}))
    res = solver(x0=z0, lbx=prob.lo / prob.width, ubx=prob.hi / prob.width)
    st = solver.stats()
    z = np.clip(np.asarray(res["x"], float).reshape(-1), prob.lo / prob.width, prob.hi / prob.width)
    theta = z * prob.width
    rows, params, eq = [], {}, {}
    ok = bool(st.get("success"))
    for m in members:
        x = m.equilibrium(theta)
        if x is None:
            ok = False
            continue
        # the re-check: Newton at exactly these parameters
        sol = solve(m.system, x0=x, p=m.p(theta), method="newton")
        ok = ok and sol.converged
        y = sol.outputs if sol.converged else m.system.eval_outputs(x, m.p(theta))
        eq[m.case.name] = sol.x_vec
        params[m.case.name] = dict(zip(names, map(float, m.values(theta))))
        for o, meas in zip(m.outputs, m.m):
            rows.append({"case": m.case.name, "output": o, "computed": y[o], reference: meas,
                         "relative_error": (y[o] - meas) / meas})
    f = prob.value(z) if ok else float(res["f"])
    msg = (f"fit {'converged' if ok else 'not converged'} (IPOPT: {st.get('return_status')}, "
           f"{st.get('iter_count')} iterations, {sum(m.solves for m in members)} equilibrium solves)")
    del obj
    return CalibrationResult(converged=ok, theta=dict(zip(names, map(float, theta))), box=box, modes=modes,
                     objective=f, start_objective=f0, table=pd.DataFrame(rows), parameters=params, message=msg,
                     ipopt={"status": st.get("return_status"), "iterations": st.get("iter_count"),
                            "success": bool(st.get("success"))},
                     equilibria=eq, wall_s=time.perf_counter() - t0)


def predict(case, shared_values: dict, modes: dict, outputs, *, reference="measured", overrides=None, x0=None):
    """The outputs of ``case`` with the shared inputs set (as a fit gives them): rows like a fit's table.
    From ``x0`` (an equilibrium at the case's own values) the branch is followed there, as in the fit."""
    from .. import build, solve

    c = case if isinstance(case, Case) else load_case(case, overrides=overrides, origin="predict")
    if overrides and isinstance(case, Case):
        c = c.with_overrides(overrides, origin="predict")
    over = {}
    for n, t in shared_values.items():
        v = c[n]
        val = v + t if modes[n] == "offset" else v * (1 + t) if modes[n] == "scale" else t
        lo, hi = c.parameters[n].range or (-math.inf, math.inf)
        val = min(max(val, lo), hi)           # round-off at the box's edge
        over[n] = f"{float(val)!r} {c.spec.parameter(n).unit}".strip()
    ct = c.with_overrides(over, origin="predict")
    system = build(ct)
    sol = None
    if x0 is not None:
        own = build(c)
        res = follow(own, np.asarray(x0, float), own.p0, system.p0, tol=case_tolerance(own))   # one structure
        sol = res.solution if res.reached else None
    if sol is None or not sol.converged:
        sol = solve(system)
    ref = c.reference.get(reference)
    rows = []
    for o in outputs:
        if ref is None or o not in ref.values:
            continue
        meas = ref.values[o]
        comp = sol.outputs.get(o) if sol.converged else None
        rows.append({"case": c.name, "output": o, "computed": comp, reference: meas,
                     "relative_error": None if comp is None else (comp - meas) / meas})
    return sol, rows


def leave_one_out(cases, shared: dict, outputs=("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg"), *,
                  reference="measured", weights=None, overrides=None, journal=None, progress=None, solutions=None,
                  starts=None):
    """Each case predicted with the shared inputs fitted on the others.

    Returns (table of predictions, {left-out case: CalibrationResult}). ``journal``: a directory where each
    left-out fit is written as it finishes (a rerun reuses them); ``solutions``: {case name: x} converged
    equilibria at the cases' own values, the starts of every fit and prediction; ``starts``: {left-out case
    name: theta} to start that fit from (e.g. the same fit on a coarser mesh; never anything fitted with the
    left-out case, or the prediction is no longer out of sample)."""
    import json
    from pathlib import Path

    cases, names, modes, _ = _read(cases, shared, overrides)
    rows, fits = [], {}
    for i, c in enumerate(cases):
        rec = None
        f = Path(journal) / f"loo_{c.name}.json" if journal else None
        if f is not None and f.exists():
            rec = json.loads(f.read_text())
        if rec is None or "rows" not in rec:
            from ..core.serialize import jsonable
            if rec is None:
                others = [o for j, o in enumerate(cases) if j != i]
                res = calibrate(others, shared, outputs, reference=reference, weights=weights, solutions=solutions,
                                start=(starts or {}).get(c.name))
                fits[c.name] = res
                rec = {"theta": res.theta, "fit_converged": res.converged, "fit_message": res.message}
                if f is not None:            # the fit is kept before the prediction is tried
                    f.parent.mkdir(parents=True, exist_ok=True)
                    f.write_text(json.dumps(jsonable(rec)))
            x0 = (solutions or {}).get(c.name)
            sol, pred = predict(c, rec["theta"], modes, outputs, reference=reference, x0=x0)
            rec.update({"predicted_converged": bool(sol.converged), "rows": pred})
            if f is not None:
                f.write_text(json.dumps(jsonable(rec)))
        for r in rec["rows"]:
            rows.append(dict(r, **{f"theta.{k}": v for k, v in rec["theta"].items()},
                             fit_converged=rec["fit_converged"]))
        if progress:
            progress(c.name, rec)
    return pd.DataFrame(rows), fits


__all__ = ["calibrate", "predict", "leave_one_out", "CalibrationResult", "MODES"]
