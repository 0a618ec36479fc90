"""Fitting a model's parameters to measured drops: least squares on the
equilibrium outputs, with every data point's equilibrium as constraints,
as one IPOPT problem ([samara-dyn] "Steady-state: compute C_L and C_D").

    min_{theta, x_1..x_K}  1/2 sum_k sum_j ((y_j(x_k, p_k(theta)) - y_kj) / sigma_kj)^2
    s.t.                   r(x_k, p_k(theta)) / r_scale = 0,   k = 1..K

``theta`` are the free parameters (shared by all points); ``p_k`` is the
case's parameter vector with the point's conditions (columns of the data
table naming model parameters, e.g. ``mass_g``) and theta put in. IPOPT
gets the exact Hessian of the Lagrangian from the graph. Any model works:
only ``residual``, ``outputs`` and their Jacobians are used.

Weights: a column ``<output>_sd`` (or the kinematics' ``<name>_sd_<unit>``)
gives sigma_kj; without one, sigma_kj = |y_kj| (relative errors). Every
fitted output has its sds or none does: a mixture is refused (the outputs
without one were weighted by 100 % of their value and the misfit test was
lost for all).

Confidence intervals: the reduced residuals e(theta) = (y(x*(theta),
p(theta)) - y_meas) / sigma have the exact Jacobian J = (Y_x dx/dtheta +
Y_p dp/dtheta) / sigma, with dx/dtheta = -R_x^{-1} R_p from the implicit
function theorem at every converged equilibrium. With measured sigmas the
covariance is (J^T J)^{-1} (J^T W J with W = 1/sigma^2: weighted least
squares, not rescaled by the misfit, which the chi-square test judges) and
intervals are theta +- 1.96 sd; with relative weights it is s^2 (J^T J)^{-1},
s^2 = SSR / (n - m), and theta +- t_{0.975, n-m} sd, no interval without
residual degrees of freedom.

Measured names are matched to model outputs directly (``sink_rate_m_s``,
``spin_rate_hz``, ``cone_angle_deg``, ...) or through the kinematics'
names (:data:`ALIASES`).

Rotation sense: ``samara kinematics`` counts a rotation counter-clockwise
seen from above as positive (from the orientation), or reports an unsigned
rate (from tip tracks in one side view); the models count their spin in
their own sense (samara_controls: phi_dot > 0 is clockwise seen from
above). A clockwise seed would then meet its model with the opposite sign.
A rate that comes from the kinematics' ``rotation_rate_hz`` is therefore
fitted as a rate, |measured| against |model| (``rate_outputs`` in the
result); outputs named directly keep their signs.

Honesty (``FitResult.problems``, each a sentence; the command exits 3 on
any): with measured errors (``<output>_sd`` columns) the weighted misfit
SSR follows chi-square with n - m degrees of freedom when the model fits;
an SSR beyond its 99.9 % quantile (with no degrees of freedom left: a
weighted residual beyond 3.29) is a misfit far beyond the data's errors,
named with its worst points; one below its 0.1 % quantile is a misfit far
within them (the sds overstated: the intervals, unscaled, too wide). A 95 % interval reaching past a parameter's
bound (``ParamSpec.min``/``max``) says the data do not hold the parameter
inside its admissible values. Without measured errors no misfit test is
possible, and the result says so (``misfit_test``).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd
from scipy import stats

from ..core.case import CaseError
from ..core.units import UnitError, to_si, ureg
from ..core.yamlread import listed, shown
from ..solve import case_tolerance, solve
from ..solve.follow import SAME_ROOT, follow
from ..solve.derivatives import solution_derivative

log = logging.getLogger(__name__)

ALIASES = {"descent_speed_m_s": "sink_rate_m_s", "rotation_rate_hz": "spin_rate_hz"}
IPOPT = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-12,
         "ipopt.constr_viol_tol": 1e-12, "ipopt.max_iter": 500, "show_eval_warnings": False}


@dataclass
class FitResult:
    converged: bool
    message: str
    parameters: dict
    sd: dict
    ci: dict                       # name -> (low, high), SI
    covariance: np.ndarray | None
    correlation: np.ndarray | None
    ssr: float
    dof: int
    s2: float | None
    covariance_kind: str
    points: pd.DataFrame = field(repr=False)
    iterations: int = 0
    jacobian: np.ndarray | None = field(default=None, repr=False)
    tolerance: float = float("nan")   # of the Newton re-check of every point's equilibrium
    problems: list = field(default_factory=list)      # why the fit is not to be used (empty: none found)
    misfit_test: dict = field(default_factory=dict)   # the chi-square test of the misfit, or why none
    rate_outputs: list = field(default_factory=list)  # outputs fitted as |measured| against |model|

    @property
    def acceptable(self) -> bool:
        return self.converged and not self.problems

    def as_dict(self):
        return {"converged": self.converged, "message": self.message, "parameters": self.parameters,
                "sd": self.sd, "ci95": {k: list(v) if v is not None else None for k, v in self.ci.items()},
                "correlation": None if self.correlation is None else self.correlation.tolist(),
                "ssr": self.ssr, "dof": self.dof, "s2": self.s2, "covariance_kind": self.covariance_kind,
                "iterations": self.iterations, "tolerance": self.tolerance, "acceptable": self.acceptable,
                "problems": list(self.problems), "misfit_test": self.misfit_test,
                "rate_outputs": list(self.rate_outputs), "points": self.points.to_dict(orient="records")}


# ---------------------------------------------------------------------------- data
def _sd_column(df, name):
    for c in (f"{name}_sd",):
        if c in df.columns:
            return c
    # kinematics style: descent_speed_m_s -> descent_speed_sd_m_s
    for suffix in ("_m_s", "_hz", "_deg", "_n", "_m", "_rad_s", "_rad"):
        if name.endswith(suffix):
            c = name[: -len(suffix)] + "_sd" + suffix
            if c in df.columns:
                return c
    return None


def read_points(system, case, df: pd.DataFrame, outputs=None, *, where="data"):
    """Conditions (parameter values per point, SI) and measurements from a table."""
    y_names = list(system.y_names)
    measured = {}
    for c in df.columns:
        target = c if c in y_names else ALIASES.get(c)
        if target in y_names and (outputs is None or target in outputs):
            if target in measured.values():       # sink_rate_m_s beside descent_speed_m_s: the second was ignored
                first = next(k for k, t in measured.items() if t == target)
                if not _same(_measured(df[first], where, first), _measured(df[c], where, c)):
                    raise CaseError(where, c, f"one column per measured output, or columns that agree ({first} "
                                    f"gives another {target})")
                continue
            measured[c] = target
    if outputs is not None:
        missing = [o for o in outputs if o not in measured.values()]
        if missing:
            raise CaseError(where, ",".join(missing), f"a column of measured values for each output to fit "
                            f"(model outputs: {', '.join(y_names)})")
    if not measured:
        raise CaseError(where, None, f"columns of measured model outputs (e.g. sink_rate_m_s, spin_rate_hz; "
                        f"columns: {listed(df.columns)})")
    cond, cond_col = {}, {}
    for c in df.columns:
        for pn in system.p_names:
            if c == pn or c.startswith(pn + "_"):
                unit_text = c[len(pn) + 1:] if c != pn else ""
                spec = case.spec.parameter(pn)
                if c != pn and not _is_unit(unit_text):
                    continue
                vals = []
                for k, v in enumerate(df[c]):
                    try:
                        x = float(v)
                    except (TypeError, ValueError):
                        x = float("nan")
                    if spec is not None:      # the parameter's own range, as in a case (a negative mass was a traceback)
                        vals.append(_condition(spec, x, unit_text, where, f"{c} row {k + 1}"))
                        continue
                    try:
                        vals.append(to_si(f"{x!r} {unit_text}" if unit_text else x, "")[0])
                    except (UnitError, ValueError):
                        raise CaseError(where, c, "values convertible to a number") from None
                if pn in cond:                # mass_g beside mass_kg: the last one was used, whatever it held
                    if not _same(cond[pn], np.array(vals)):
                        raise CaseError(where, c, f"one column per condition, or columns that agree ({cond_col[pn]} "
                                        f"gives another {pn})")
                    continue
                cond[pn], cond_col[pn] = np.array(vals), c
    if cond and case.spec.check is not None:
        # each row's conditions a body can have (ModelSpec.check): a 0.3 g blade of A41's pitch inertia was fitted
        from ..core.case import check_at

        for k in range(len(df)):
            check_at(case, {pn: v[k] for pn, v in cond.items()}, f"{where} row {k + 1}")
    Y = np.column_stack([_measured(df[c], where, c) for c in measured])
    S = []
    for c, target in measured.items():
        sc = _sd_column(df, c)
        S.append(_measured(df[sc], where, sc, sd=True) if sc else np.full(len(df), np.nan))
    S = np.column_stack(S)
    return measured, cond, Y, S


def _all_or_no_sds(df, measured, finite, S, where) -> bool:
    """True when every measured value has its sd, False when none has; a mixture is bad input."""
    has = np.isfinite(S) & finite
    cols = list(measured)
    with_sd = [c for j, c in enumerate(cols) if has[:, j].any()]
    without = [c for j, c in enumerate(cols) if finite[:, j].any() and not has[:, j].any()]
    if with_sd and without:      # the outputs without were weighted by 100 % of their value, the misfit test off
        raise CaseError(where, ",".join(without), f"an sd column for every fitted output or for none (sds are given "
                        f"for {', '.join(with_sd)}; without, these would be weighted by 100 % of their value and the "
                        "misfit test lost): add their sds, or leave them out with --outputs")
    gap = finite & ~np.isfinite(S) & has.any(axis=0)[None, :]
    if gap.any():
        k, j = (int(v[0]) for v in np.nonzero(gap))
        sc = _sd_column(df, cols[j])
        raise CaseError(where, f"{sc} row {k + 1}", f"the sd of every measured {cols[j]} (this row's value is given, "
                        "its sd is empty)")
    return bool(with_sd)


def _same(a, b) -> bool:
    """Two columns of one quantity (in SI) agree: empty in the same rows, equal to 1e-6."""
    fa, fb = np.isfinite(a), np.isfinite(b)
    return bool(np.array_equal(fa, fb) and np.allclose(a[fa], b[fb], rtol=1e-6, atol=0.0))


def _condition(spec, x, unit_text, where, key):
    from ..core.case import read_value

    if not np.isfinite(x):
        raise CaseError(where, key, f"values convertible to {spec.unit or 'a number'} in every row (this one is "
                        "empty or not a number)")
    return read_value(spec, f"{x!r} {unit_text}" if unit_text else x, where, key)[0]


def _measured(col, where, name, sd=False):
    """A measured column (or its standard deviations) as floats: empty cells are NaN (not measured); text
    ("fast", fullwidth digits), infinities and magnitudes beyond 1e30 are refused (they were dropped as NaN,
    silently, or fitted); a standard deviation is positive."""
    if col.dtype.kind == "b":       # a Parquet true/false column was read as 1 and 0
        raise CaseError(where, f"{name} row 1", f"a finite number or an empty cell, not "
                            f"{str(col.iloc[0])!r} (a true/false column)")
    vals = pd.to_numeric(col, errors="coerce").to_numpy(float)
    text = col.astype(str).str.strip()
    junk = col.notna().to_numpy() & ~np.isfinite(vals) & (text.str.lower() != "nan").to_numpy()
    big = np.isfinite(vals) & (np.abs(vals) > 1e30)
    bad = (vals <= 0) if sd else np.zeros(len(vals), bool)
    for mask, what in ((junk, "a finite number or an empty cell"), (big, "a magnitude of at most 1e30"),
                       (bad, "a positive standard deviation")):
        if mask.any():
            k = int(np.flatnonzero(mask)[0])
            raise CaseError(where, f"{name} row {k + 1}", f"{what}, not {shown(str(col.iloc[k]))}")
    return vals


def _is_unit(text):
    try:
        ureg.Unit(text)
        return True
    except Exception:
        return False


# ---------------------------------------------------------------------------- the NLP
def fit(system, case, df: pd.DataFrame, free, *, outputs=None, where="data", tol=1e-9) -> FitResult:
    """Least-squares fit of parameters ``free`` (names of p) to the table."""
    free = list(free)
    for f in free:
        if f not in system.p_names:
            raise CaseError("free", f, f"a parameter of the model ({', '.join(system.p_names)})")
    measured, cond, Y, S = read_points(system, case, df, outputs, where=where)
    for f in free:
        if f in cond:
            raise CaseError(where, f, "a free parameter cannot also be a condition column")
    K, J_out = Y.shape
    out_idx = [system.y_names.index(t) for t in measured.values()]
    # rates from the kinematics: the video's sense is not the model's (module docstring)
    as_rate = np.array([ALIASES.get(c) == t and c == "rotation_rate_hz" for c, t in measured.items()])
    Y = np.where(as_rate[None, :], np.abs(Y), Y)
    finite = np.isfinite(Y)
    if finite.sum() < len(free):
        raise CaseError(where, None, f"at least as many measured values ({int(finite.sum())}) as free parameters "
                        f"({len(free)})")
    sigma_measured = _all_or_no_sds(df, measured, finite, S, where)
    W = np.where(np.isfinite(S) & (S > 0), S, np.abs(Y))
    W = np.where(W > 0, W, 1.0)
    fi = [system.p_index(f) for f in free]
    P = np.tile(system.p0, (K, 1))
    for pn, v in cond.items():
        P[:, system.p_index(pn)] = v
    theta0 = system.p0[fi].copy()
    tscale = np.where(np.abs(theta0) > 0, np.abs(theta0), 1.0)
    # starts: each point's equilibrium at the case's parameters
    X0 = []
    for k in range(K):
        sol = solve(system.replace(p0=P[k]))
        if not sol.converged:
            raise CaseError(where, f"row {k + 1}", f"an equilibrium at the starting parameters to begin from; "
                            f"the solve failed ({sol.message})")
        X0.append(sol.x_vec)
    X0 = np.array(X0)
    # the graph: built once for (system structure, K, free, outputs)
    g = system.graph
    nx = g.nx
    u = ca.SX.sym("u", len(free))
    Z = ca.SX.sym("z", nx, K)
    Pk = ca.SX.sym("pk", g.np_, K)
    Ym = ca.SX.sym("ym", J_out, K)
    Wm = ca.SX.sym("w", J_out, K)
    Mk = ca.SX.sym("mask", J_out, K)
    t0 = ca.DM(theta0)
    ts = ca.DM(tscale)
    theta = t0 + ts * u
    obj = 0
    cons = []
    for k in range(K):
        p = Pk[:, k]
        parts = [p[i] for i in range(g.np_)]
        for j, i in enumerate(fi):
            parts[i] = theta[j]
        p = ca.vertcat(*parts)
        xs, rs = g.scales(p)
        x = Z[:, k] * ca.fabs(xs)
        cons.append(g.residual(x, p) / ca.fabs(rs))
        y = g.outputs(x, p)[out_idx]
        if as_rate.any():
            y = ca.vertcat(*[ca.fabs(y[j]) if as_rate[j] else y[j] for j in range(J_out)])
        e = (y - Ym[:, k]) / Wm[:, k] * Mk[:, k]
        obj += 0.5 * ca.sumsqr(e)
    w = ca.vertcat(u, ca.vec(Z))
    par = ca.vertcat(ca.vec(Pk), ca.vec(Ym), ca.vec(Wm), ca.vec(Mk))
    solver = ca.nlpsol("fit", "ipopt", {"x": w, "p": par, "f": obj, "g": ca.vertcat(*cons)}, IPOPT)
    xs0 = np.array([system.scales(P[k])[0] for k in range(K)])
    z0 = (X0 / xs0).reshape(-1)             # vec(Z): point after point
    lbz = np.concatenate([np.where(np.isfinite(system.x_lb), system.x_lb / xs0[k], -np.inf) for k in range(K)])
    ubz = np.concatenate([np.where(np.isfinite(system.x_ub), system.x_ub / xs0[k], np.inf) for k in range(K)])
    lbu, ubu = [], []
    for f, t, s in zip(free, theta0, tscale):
        spec = case.spec.parameter(f)
        lo = -np.inf if spec is None or spec.min is None else (spec.min - t) / s
        hi = np.inf if spec is None or spec.max is None else (spec.max - t) / s
        lbu.append(lo)
        ubu.append(hi)
    Yf = np.where(finite, Y, 0.0)
    parv = np.concatenate([P.T.reshape(-1, order="F"), Yf.T.reshape(-1, order="F"), W.T.reshape(-1, order="F"),
                           finite.T.astype(float).reshape(-1, order="F")])
    res = solver(x0=np.concatenate([np.zeros(len(free)), z0]), p=parv, lbx=np.concatenate([lbu, lbz]),
                 ubx=np.concatenate([ubu, ubz]), lbg=0, ubg=0)
    st = solver.stats()
    wopt = np.asarray(res["x"], float).reshape(-1)
    theta_opt = theta0 + tscale * wopt[:len(free)]
    Xopt = wopt[len(free):].reshape(K, nx) * xs0
    # re-check every equilibrium by Newton at the fitted parameters
    P_opt = P.copy()
    P_opt[:, fi] = theta_opt
    sols = [solve(system.replace(p0=P_opt[k]), Xopt[k], P_opt[k], method="newton") for k in range(K)]
    converged = bool(st.get("success")) and all(s.converged for s in sols)
    message = "converged" if converged else (
        f"IPOPT: {st.get('return_status')}" if not st.get("success") else
        "an equilibrium did not re-converge at the fitted parameters: " +
        "; ".join(f"row {k + 1}: {s.message}" for k, s in enumerate(sols) if not s.converged))
    # the fitted parameters with each row's conditions a possible body (IPOPT knows only the bounds: a pitch
    # inertia above m R^2 is inside them)
    if converged:
        from ..core.case import check_at
        for k in range(K):
            try:
                check_at(case, {**{f: float(v) for f, v in zip(free, theta_opt)},
                                **{pn: float(v[k]) for pn, v in cond.items()}}, f"the fit's optimum, row {k + 1}")
            except CaseError as exc:
                converged, message = False, f"the fitted parameters are not a possible body: {exc}"
                break
    # branch identity: every point's fitted equilibrium must be the one its starting equilibrium is followed to
    # (the full-space NLP may have moved a point onto another root of the model)
    on_branch = []
    for k, s in enumerate(sols):
        if not s.converged:
            on_branch.append(None)
            continue
        fr = follow(system, X0[k], P[k], P_opt[k], tol=case_tolerance(system))
        on_branch.append(bool(fr.reached and np.max(np.abs((fr.solution.x_vec - s.x_vec) / xs0[k])) <= SAME_ROOT))
    off = [k + 1 for k, b in enumerate(on_branch) if b is False]
    if converged and off:
        converged = False
        message = (f"the fitted equilibria of row(s) {', '.join(map(str, off))} are not on the branch of their "
                   "starting equilibria (another root of the model): not a fit of the case's branch")
    # exact Jacobian of the reduced residuals (implicit function theorem)
    rows, resid, table = [], [], []
    for k, s in enumerate(sols):
        x, p = s.x_vec, P_opt[k]
        Yx, Yp = (np.asarray(m.full(), float) for m in system.graph.outputs_jacobians(x, p))
        dxdt = solution_derivative(system, x, p, fi)
        dy = (Yx @ dxdt + Yp[:, fi])[out_idx]
        ymod = np.asarray(system.outputs(x, p), float).reshape(-1)[out_idx]
        sgn = np.where(as_rate & (ymod < 0), -1.0, 1.0)          # d|y| = sign(y) dy
        dy, ymod = dy * sgn[:, None], ymod * sgn
        for j, (col, target) in enumerate(measured.items()):
            if not finite[k, j]:
                continue
            rows.append(dy[j] / W[k, j])
            resid.append((ymod[j] - Y[k, j]) / W[k, j])
            table.append({"row": k + 1, "output": target, "measured": Y[k, j], "model": ymod[j],
                          "sigma": W[k, j], "weighted_residual": (ymod[j] - Y[k, j]) / W[k, j],
                          "branch": "A" if on_branch[k] else ("other" if on_branch[k] is False else ""),
                          "stable": s.stable})
    Jr = np.array(rows)
    e = np.array(resid)
    ssr = float(e @ e)
    n, m = e.size, len(free)
    dof = n - m
    JTJ = Jr.T @ Jr
    cov = None
    kind = "none"
    # identifiable? (J in the scaled parameters; a fit that ran off to where
    # the outputs no longer depend on theta is not a solution)
    Js = Jr * tscale
    sv = np.linalg.svd(Js, compute_uv=False) if Js.size else np.zeros(1)
    if converged and (sv.min() <= 1e-8 * max(sv.max(), 1e-300) or sv.max() < 1e-10):
        converged = False
        message = ("not identifiable at the optimum (J^T J singular): the outputs no longer depend on "
                   f"{', '.join(free)}; the data are outside what these parameters can reach")
    s2 = ssr / dof if dof > 0 else None
    try:
        inv = np.linalg.inv(JTJ)
        # measured sigmas: their scale is the data's, not SSR's (s2 made sds of 100 m/s give the interval of
        # sds of 0.01 m/s); relative weights have no scale but s2's
        if sigma_measured:
            cov, kind = inv, "(J^T W J)^-1, W from the measured sds (unscaled)"
        elif dof > 0:
            cov, kind = s2 * inv, "s2 (J^T W J)^-1, relative weights scaled by s2 = SSR / dof"
    except np.linalg.LinAlgError:
        kind = "singular J^T J: parameters not identifiable from these data"
    sd, ci, corr = {}, {}, None
    q = stats.t.ppf(0.975, dof) if dof > 0 and not sigma_measured else 1.959963984540054   # known sigmas: normal
    for j, f in enumerate(free):
        if cov is not None and cov[j, j] >= 0:
            sd[f] = float(math.sqrt(cov[j, j]))
            ci[f] = (float(theta_opt[j] - q * sd[f]), float(theta_opt[j] + q * sd[f]))
        else:
            sd[f], ci[f] = None, None
    if cov is not None:
        d = np.sqrt(np.maximum(np.diag(cov), 1e-300))
        corr = cov / np.outer(d, d)
    problems, test = _honesty(case, free, theta_opt, ci, e, table, ssr, dof, sigma_measured)
    unstable = [k + 1 for k, s in enumerate(sols) if s.stable is False]
    if unstable:
        problems.append(f"the fitted equilibrium of row(s) {', '.join(map(str, unstable))} is unstable "
                        "(an eigenvalue with positive real part): no drop settles there")
    return FitResult(converged, message, dict(zip(free, map(float, theta_opt))), sd, ci, cov, corr, ssr, dof, s2,
                     kind, pd.DataFrame(table), int(st.get("iter_count", 0)), Jr,
                     tolerance=max((float(s.tolerance) for s in sols), default=float("nan")),
                     problems=problems, misfit_test=test,
                     rate_outputs=[t for (c, t), r in zip(measured.items(), as_rate) if r])


CHI2_ALPHA = 1e-3          # a misfit whose chi-square tail probability is below this is far beyond the errors


def _honesty(case, free, theta, ci, e, table, ssr, dof, sigma_measured):
    """Reasons not to use the fit: a misfit far beyond the data's errors
    (chi-square), intervals reaching past the parameters' bounds."""
    problems = []
    if not sigma_measured:
        test = {"done": False, "reason": "no measured errors (<output>_sd columns): the weights are relative and "
                                         "SSR cannot be compared with chi-square"}
    else:
        worst = sorted(table, key=lambda r: -abs(r["weighted_residual"]))[:3]
        names = ", ".join(f"row {r['row']} {r['output']} {r['weighted_residual']:+.3g} sd" for r in worst)
        if dof > 0:
            limit, low = float(stats.chi2.ppf(1 - CHI2_ALPHA, dof)), float(stats.chi2.ppf(CHI2_ALPHA, dof))
            pval, below = float(stats.chi2.sf(ssr, dof)), float(stats.chi2.cdf(ssr, dof))
            test = {"done": True, "ssr": ssr, "dof": dof, "chi2_limit": limit, "p_value": pval,
                    "chi2_lower_limit": low, "p_value_below": below}
            if ssr > limit:
                problems.append(f"misfit far beyond the data's errors: SSR {ssr:.4g} on {dof} degrees of freedom "
                                f"(chi-square 99.9 % limit {limit:.3g}, p = {pval:.2g}); worst: {names}; the "
                                "intervals, from the measured sds, hold only for a model that fits")
            elif ssr < low:     # 3.5e-8 on 7 passed: sds of 100 m/s on 1.5 m/s sink rates
                problems.append(f"misfit far within the data's errors: SSR {ssr:.4g} on {dof} degrees of freedom "
                                f"(chi-square 0.1 % limit {low:.3g}, P(chi2 <= SSR) = {below:.2g}): the sds are "
                                "overstated, and the intervals from them too wide")
        else:
            limit = float(stats.norm.ppf(1 - CHI2_ALPHA / 2))
            big = float(np.max(np.abs(e))) if e.size else 0.0
            test = {"done": True, "ssr": ssr, "dof": 0, "residual_limit": limit}
            if big > limit:
                problems.append(f"misfit far beyond the data's errors: as many data as parameters, yet a weighted "
                                f"residual of {big:.3g} sd (limit {limit:.3g}); worst: {names}")
    for j, f in enumerate(free):
        spec = case.spec.parameter(f)
        if ci.get(f) is None or spec is None:
            continue
        lo, hi = ci[f]
        if spec.min is not None and lo < spec.min:
            problems.append(f"the 95 % interval of {f} [{lo:.4g}, {hi:.4g}] reaches below its bound {spec.min:g}: "
                            "the data do not hold it inside its admissible values")
        if spec.max is not None and hi > spec.max:
            problems.append(f"the 95 % interval of {f} [{lo:.4g}, {hi:.4g}] reaches above its bound {spec.max:g}: "
                            "the data do not hold it inside its admissible values")
    return problems, test
