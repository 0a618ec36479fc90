"""Continuation, spin-rate curves and all roots, on the models' systems.

The engine in this package works on any CasADi Function ``F(x, p)``; this
module makes those Functions from an :class:`EquilibriumSystem`:

* in a case parameter: ``F(x, t) = r(x, p with p[name] = t)``;
* in an unknown (the spin rate): the system with that unknown held and the
  equation it settles released (``system.hold``), so the released residual
  (the torque) is traced against the spin rate; its zeros are the
  autorotation equilibria, the sign of its slope their spin stability.

Spin stability of an equilibrium: with the spin rate held and every other
equation satisfied, the released torque's derivative with respect to the
spin rate (exact, by the implicit function theorem on the held system);
negative means a faster spin meets a retarding torque (stable).
"""
from __future__ import annotations

from ..numerics.errors import NoEquilibriumError

import math

import casadi as ca
import numpy as np

from ..core.case import read_value
from ..core.errors import CaseError
from ..core.progress import nested, report
from ..solve import solve
from ..core.errors import CaseError
from ..core.limits import MAX_ROOTS, MAX_STEPS, check_tolerance, whole_number
from ..solve.scan import scan_roots
from ..solve.scan2d import scan2d_roots
from .deflation import deflate
from .trace import ContinuationOptions, trace


def _step_length(value, where):
    """A continuation step length: a number 0 < ds <= 1 (fractions of the way from the start to the target)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = float("nan")
    if isinstance(value, bool) or not (math.isfinite(v) and 1e-9 <= v <= 1.0):
        raise CaseError(where, str(value), "a step length 1e-9 <= ds <= 1, in units of the way from the start "
                        "to the target value")
    return v


def _completeness(branch, name, unit, to, value):
    """(complete, reason): a trace is incomplete when it stops short of its target without reaching a
    bound, a fold or a closed loop (it ran out of steps, or the step fell below its minimum)."""
    stop = branch.stop_reason
    if not (stop == "max_steps" or stop.startswith("ds < ds_min")):
        return True, ""
    if any(sp.kind == "fold" and sp.located for sp in branch.special_points):
        return True, ""
    last = value(float(branch.p[-1]))
    u = f" {unit}" if unit else ""
    why = (f"{branch.stats.get('steps', len(branch) - 1)} steps (max_steps)" if stop == "max_steps"
           else f"the step length falling below its minimum ({stop})")
    return False, (f"the trace stopped at {name} = {last:.6g}{u} after {why}, short of {to:.6g}{u} "
                   f"with no fold or bound reached")


def _tolerance(system):
    from ..solve import case_tolerance      # the one default: the case's numerics, else TOLERANCE

    return case_tolerance(system)


def parameter_function(system, name, origin=0.0, scale=1.0):
    """``F(x, t)``: the residual with parameter ``name`` = origin + scale t,
    and the outputs as ``Y(x, t)`` (t is a scaled parameter, so that the
    arclength weighs it like the scaled unknowns). Cached per (graph, name)."""
    cache = system.graph.__dict__.setdefault("_param_functions", {})
    if name not in cache:
        i = system.p_index(name)
        g = system.graph
        X = ca.MX.sym("x", g.nx)
        T = ca.MX.sym("t")
        P = ca.MX.sym("p", g.np_)
        A = ca.MX.sym("a", 2)
        pp = ca.vertcat(*[A[0] + A[1] * T if k == i else P[k] for k in range(g.np_)])   # any number of parameters
        cache[name] = (ca.Function("F", [X, T, P, A], [g.residual(X, pp)]),
                       ca.Function("Y", [X, T, P, A], [g.outputs(X, pp)]))
    F3, Y3 = cache[name]
    p = ca.DM(system.p0)
    a = ca.DM([origin, scale])
    X = ca.MX.sym("x", system.nx)
    T = ca.MX.sym("t")
    return ca.Function("F", [X, T], [F3(X, T, p, a)]), ca.Function("Y", [X, T], [Y3(X, T, p, a)])


def two_parameter_function(system, p_name, q_name):
    """``F2(x, p, q)``: the residual with parameters ``p_name`` = p and ``q_name`` = q, the others at
    ``system.p0`` (the form :func:`~samara_nlp.continuation.fold_curve.trace_fold` follows a fold in)."""
    g = system.graph
    ip, iq = system.p_index(p_name), system.p_index(q_name)
    X, P, Q = ca.MX.sym("x", system.nx), ca.MX.sym("p"), ca.MX.sym("q")
    p0 = ca.DM(system.p0)
    pp = ca.vertcat(*[P if k == ip else (Q if k == iq else p0[k]) for k in range(system.p0.size)])
    return ca.Function("F2", [X, P, Q], [g.residual(X, pp)])


def spin_spec(system):
    """(spin unknown, torque residual) when the model names them (its hints) and they exist."""
    spin = system.hints.spin
    if spin is not None and spin.unknown in system.x_names and spin.residual in system.r_names:
        return spin.unknown, spin.residual
    return None


def stability_spec(system):
    """(spin unknown, torque residual) of the model's spin-stability criterion (``hints.spin_stability``:
    the decelerator's omega_z1 where its spin rate is no unknown), as ``solve`` assesses it; None if none."""
    spin = system.hints.spin_stability
    if spin is not None and spin.unknown in system.x_names and spin.residual in system.r_names:
        return spin.unknown, spin.residual
    return None


def spin_slope(system, x, p=None):
    """d(torque)/d(spin rate) along the equilibria of the held system (see the module docstring), the
    criterion and sense of :func:`samara_nlp.solve.stability.spin_slope` (one implementation: continue
    gave the decelerator no stability, its spin balance being named only for stability); NaN where the
    model names none or dr/dx is singular."""
    if stability_spec(system) is None:
        return float("nan")
    from ..solve.stability import spin_slope as slope

    v = slope(system, np.asarray(x, float), system.p0 if p is None else np.asarray(p, float))
    return float("nan") if v is None else v


def parameter_value(system, name, value, key="value"):
    """A value of parameter ``name`` in SI: a number is taken as SI, a string is read
    with its unit (``"0.45 g"``) against the model's parameter table, as case files are."""
    if not isinstance(value, str):
        v = float(value)
        if not np.isfinite(v):
            raise CaseError(key, name, f"a finite value of {name}, not {value!r}")
        return v
    spec = system.case.spec.parameter(name) if system.case is not None else None
    if spec is None:
        raise CaseError(key, name, "a number in SI (the system has no case whose model names the parameter's unit)")
    return read_value(spec, value, key, name)[0]


def _si_unit(system, name):
    spec = system.case.spec.parameter(name) if system.case is not None else None
    return spec.unit if spec is not None else ""


def continue_parameter(system, name, to, *, start=None, frm=None, ds=None, ds_max=None, max_steps=400,
                       direction=None, tol=None, outputs=None, detect=True, progress=None):
    """Trace the equilibria of ``system`` as parameter ``name`` goes to ``to``.

    ``to`` and ``frm`` are SI numbers or strings with units (``"0.45 g"``).
    ``frm`` moves the parameter first (solving there); ``start`` is a
    converged state at the start value (else the system is solved).
    The parameter is traced as ``t = (value - start) / |to - start|``, so
    ``ds`` (default 0.02) and ``ds_max`` (default 0.1) are arclengths in units
    of the way from the start to ``to`` (the unknowns weighed as in
    :class:`~samara_nlp.numerics.arclength.PathOptions`); ``max_steps`` bounds
    the accepted steps. ``direction`` (+1/-1) is the way the parameter moves at
    the start, default toward ``to``; pointing away from ``to``, the range
    extends as far on that side of the start (within the parameter's physical
    limits), so a branch that turns at a fold can come back toward ``to``.
    Returns ``(branch, start_solution)``; ``branch.points`` carries the
    outputs (or the listed ones) and, where the model names a spin rate and
    has no dynamics, ``spin_torque_slope``. Stability: for a system with dynamics
    (``system.dynamics``), from the eigenvalues of ``J v = lambda M v`` with
    its mass matrix (``stable``, ``n_unstable``, ``hopf_test``; Hopf points
    are located); otherwise, where the model names a spin rate, spin
    stability (``stable``: the torque's slope is negative).
    ``progress``: a callback ``(stage, done, total, note)``
    (:mod:`samara_nlp.core.progress`), told the start solve and then the
    share of the way from the start to ``to``. An interrupt (a deferred
    Ctrl-C) during the trace keeps the points traced (``stop_reason ==
    "interrupted"``); during the start solve it raises ``KeyboardInterrupt``.
    """
    tol = check_tolerance(tol or _tolerance(system), "tol")
    max_steps = whole_number(max_steps, "max_steps", 1, MAX_STEPS)
    ds = _step_length(0.02 if ds is None else ds, "ds")
    ds_max = _step_length(0.1 if ds_max is None else ds_max, "ds_max")
    if ds > ds_max:
        raise CaseError("ds", f"{ds:g}", f"a first step no longer than ds_max = {ds_max:g}")
    if direction is not None and (isinstance(direction, bool) or direction not in (1, -1)):
        raise CaseError("direction", str(direction), "+1 (the parameter increasing at the start) or -1")
    unknown = [n for n in (outputs or []) if n not in system.y_names]
    if unknown:
        raise CaseError("outputs", unknown[0], f"an output of model '{system.name}' ({', '.join(system.y_names)})")
    i = system.p_index(name)
    to = parameter_value(system, name, to, "to")
    frm = None if frm is None else parameter_value(system, name, frm, "frm")
    unit = _si_unit(system, name)
    sysp = system.with_parameters({name: frm}) if frm is not None else system
    p0 = float(sysp.p0[i])
    if start is None:
        sol = solve(sysp, progress=nested(progress, "continue", 0, 100, "start solve:"))
        if not sol.converged:
            raise NoEquilibriumError(f"no equilibrium at {name} = {p0:g} to start from: {sol.message}")
        start = sol.x_vec
    else:
        sol = None
    span = abs(to - p0) or max(abs(p0), 1.0)
    F, Y = parameter_function(sysp, name, p0, span)      # t = (value - start) / |to - start|
    xs, rs = sysp.scales()
    names = outputs or sysp.y_names
    idx = [sysp.y_names.index(n) for n in names]

    def value(t):
        return p0 + span * t

    def record(x, t):
        y = np.asarray(Y(x, t), float).ravel()
        rec = {name: value(t)}
        rec.update({n: float(y[j]) for n, j in zip(names, idx)})
        if stability_spec(sysp) and sysp.dynamics is None:     # with dynamics, the eigenvalues say it
            pp = sysp.p0.copy()
            pp[i] = value(t)
            rec["spin_torque_slope"] = spin_slope(sysp, x, pp)
        return rec

    def on_progress(t, steps):
        v = value(t)
        frac = (v - p0) / (to - p0) if to != p0 else 0.0
        report(progress, "continue", int(round(100 * min(max(frac, 0.0), 1.0))), 100,
               f"step {steps}/{max_steps}, {name} = {v:.6g}{' ' + unit if unit else ''}")

    stability, mass = None, None
    if sysp.dynamics is not None:
        stability, mass = "eigenvalues", sysp.dynamics.mass
    elif stability_spec(sysp):
        def stability(x, t):
            pp = sysp.p0.copy()
            pp[i] = value(t)
            return bool(spin_slope(sysp, x, pp) < 0)
    t_end = (to - p0) / span
    toward = 1 if t_end >= 0 else -1
    direction = toward if direction is None else int(direction)
    lo, hi = min(0.0, t_end), max(0.0, t_end)
    if direction != toward:          # as far on the other side, inside the parameter's physical range
        lo, hi = -1.0, 1.0
        ps = system.case.spec.parameter(name) if system.case is not None else None
        for lim in (None if ps is None else ps.min, None if ps is None else ps.max):
            if lim is not None:
                t_lim = (lim - p0) / span * (1 - 1e-9)     # just inside an open limit (a mass > 0)
                lo, hi = (max(lo, t_lim), hi) if t_lim < 0 else (lo, min(hi, t_lim))
    opts = ContinuationOptions(ds=ds, ds_max=ds_max, ds_min=min(1e-9, ds), max_steps=max_steps, tol=tol,
                               direction=direction, detect=detect)
    branch = trace(F, start, 0.0, lo, hi, opts, record=record, stability=stability, x_scale=xs, r_scale=rs,
                   mass=mass, progress=on_progress if progress is not None else None, r_names=list(sysp.r_names),
                   p_text=f"{name} = {p0:.9g}{' ' + unit if unit else ''}")
    if progress is not None:
        last = value(float(branch.p[-1]))
        report(progress, "continue", 100 if branch.stop_reason.startswith("reached") else
               int(round(100 * min(max((last - p0) / (to - p0) if to != p0 else 1.0, 0.0), 1.0))), 100,
               f"{branch.stop_reason}, {name} = {last:.6g}{' ' + unit if unit else ''}")
    for sp in branch.special_points:       # report special points in the parameter's own units
        sp.extra["t"] = sp.p
        sp.p = value(sp.p)
        sp.p_error_estimate *= span
    branch.meta.update({"parameter": name, "system": sysp.name, "origin": p0, "scale": span, "tolerance": tol,
                        "unit": unit, "to": to, "x_names": list(sysp.x_names)})
    branch.meta["complete"], branch.meta["incomplete_reason"] = _completeness(branch, name, unit, to, value)
    return branch, sol


def spin_curve(system, lo, hi, *, start=None, ds=None, max_steps=400, tol=None, progress=None, runaway=1e3):
    """The torque (released) against the spin rate (held), all else in
    equilibrium: two Branches in the spin rate (down from the start to
    ``lo``, up to ``hi``), with ``torque`` recorded.

    A branch stops early, with the reason as its ``stop_reason``, where the
    held equilibrium leaves the system's bounds or runs off (an unknown
    beyond ``runaway`` times its scale): past that point the curve is no
    longer about this body's autorotation. ``progress``: a callback
    ``(stage, done, total, note)``, told the share of [lo, hi] covered.
    """
    spec = spin_spec(system)
    if spec is None:
        raise ValueError(f"{system.name}: the model names no spin rate and torque balance")
    lo, hi = float(lo), float(hi)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise CaseError("range", f"{lo:g}:{hi:g}", "a spin-rate range LO < HI of finite numbers (rad/s)")
    max_steps = whole_number(max_steps, "max_steps", 1, MAX_STEPS)
    held = system.hold([spec[0]], [spec[1]])
    name = spec[0]
    x_start = system.x0 if start is None else np.asarray(start, float)
    iw = system.x_index(name)
    w0 = min(max(float(x_start[iw]), lo), hi)    # a start outside the range: from the range's nearer end
    keep = [i for i in range(system.nx) if i != iw]
    h0 = held.replace(p0=np.concatenate([system.p0, [w0]]), x0=x_start[keep])
    sol = solve(h0)
    if not sol.converged:
        raise NoEquilibriumError(f"the held problem does not converge at {name} = {w0:g}: {sol.message}")
    tol = check_tolerance(tol or _tolerance(system), "tol")
    F, Y = parameter_function(h0, name)
    key = h0.y_names.index(f"residual.{spec[1]}")
    xs, rs = h0.scales()
    lb, ub = system.x_lb[keep], system.x_ub[keep]
    names = [system.x_names[i] for i in keep]
    units = {u.name: u.unit for u in system.case.spec.unknowns} if system.case is not None else {}
    limit = runaway * np.maximum(np.abs(np.asarray(xs, float)), np.abs(x_start[keep]))

    def record(x, t):
        return {"torque": float(np.asarray(Y(x, t), float).ravel()[key])}

    def stop_when(x, w):
        for j in np.flatnonzero((x < lb) | (x > ub)):
            side, b = (">", ub[j]) if x[j] > ub[j] else ("<", lb[j])
            u = units.get(names[j], "")
            return (f"the held equilibrium leaves the bounds at {name} = {w:.6g}: {names[j]} = {x[j]:.4g} {side} "
                    f"{b:g}{' ' + u if u else ''}")
        for j in np.flatnonzero(np.abs(x) > limit):
            u = units.get(names[j], "")
            return (f"the held equilibrium runs off at {name} = {w:.6g}: {names[j]} = {x[j]:.4g}"
                    f"{' ' + u if u else ''} (over {runaway:g} times its scale)")
        return None

    covered = {"dn": w0, "up": w0}

    def tell(which):
        def on_progress(w, steps):
            covered[which] = min(covered[which], w) if which == "dn" else max(covered[which], w)
            frac = (covered["up"] - covered["dn"]) / (hi - lo) if hi > lo else 1.0
            report(progress, "spin", int(round(100 * min(max(frac, 0.0), 1.0))), 100,
                   f"{'down' if which == 'dn' else 'up'}, step {steps}/{max_steps}, {name} = {w:.6g}")
        return on_progress if progress is not None else None

    common = dict(ds=ds or (hi - lo) / 60, ds_max=(hi - lo) / 15, ds_min=(hi - lo) * 1e-9, max_steps=max_steps,
                  tol=tol, record=record, x_scale=xs, r_scale=rs, stop_when=stop_when)
    b_up = trace(F, sol.x_vec, w0, lo, hi, direction=1, progress=tell("up"), **common)
    b_dn = trace(F, sol.x_vec, w0, lo, hi, direction=-1, progress=tell("dn"), **common)
    for b in (b_dn, b_up):
        b.meta.update({"held": name, "released": spec[1], "keep": keep})
    if progress is not None:
        lo_got, hi_got = float(b_dn.points["p"].iloc[-1]), float(b_up.points["p"].iloc[-1])
        report(progress, "spin", int(round(100 * min(max((hi_got - lo_got) / (hi - lo), 0.0), 1.0))), 100,
               f"{name} {lo_got:.6g} to {hi_got:.6g}")
    return b_dn, b_up


def spin_zeros(system, branches, *, tol=None):
    """The equilibria at the torque curve's sign changes: each bracket's linear
    interpolate (spin rate and held state) refined by Newton on the full
    system. Returns ``(solutions, unrefined)``: converged, distinct
    Solutions sorted by spin rate, and the spin rates of sign changes Newton
    did not converge from (a pole of the torque, or a bracket too coarse),
    which are not equilibria."""
    tol = tol or _tolerance(system)
    spec = spin_spec(system)
    iw = system.x_index(spec[0])
    found, unrefined = [], []
    for b in branches:
        keep = b.meta["keep"]
        w = b.points["p"].to_numpy(float)
        q = b.points["torque"].to_numpy(float)
        for k in range(len(w) - 1):
            if not (np.isfinite(q[k]) and np.isfinite(q[k + 1])) or np.sign(q[k]) == np.sign(q[k + 1]):
                continue
            th = q[k] / (q[k] - q[k + 1]) if q[k] != q[k + 1] else 0.5
            x = np.empty(system.nx)
            x[keep] = b.x[k] + th * (b.x[k + 1] - b.x[k])
            x[iw] = w[k] + th * (w[k + 1] - w[k])
            s = solve(system, x0=x, method="newton", tol=tol)
            if not s.converged:
                unrefined.append(float(x[iw]))
                continue
            if not any(np.allclose(s.x_vec, f.x_vec, rtol=1e-6, atol=1e-9) for f in found):
                s.method = "spin curve + newton"
                found.append(s)
    found.sort(key=lambda s: s.x_vec[iw])
    return found, unrefined


class Roots(list):
    """The distinct equilibria found, with ``search``: the 2-D scan's evidence
    (:class:`samara_nlp.solve.scan2d.Scan2DResult`) where the model names one, else None."""

    search = None


def roots(system, *, max_roots=8, starts=None, tol=None, progress=None):
    """All distinct equilibria deflation finds at the system's parameters.

    The first root is the ordinary solve. Where the model's hints name a 2-D
    scan (``hints.scan2d``: two unknowns, the two equations they settle,
    their grids) every root in that rectangle is found by the scan and its
    winding-number count (:mod:`samara_nlp.solve.scan2d`), which also says
    whether anything was missed; a 1-D scan (``hints.scan``) adds the zeros
    it brackets. Deflation then restarts Newton from ``starts`` (default: the
    system's start and the 1-D scan grid) with every root found so far
    deflated. Each root is re-solved on the undeflated system; returns
    Solutions (a :class:`Roots` list). ``progress``: a callback ``(stage,
    done, total, note)``, told each start.
    """
    tol = check_tolerance(tol or _tolerance(system), "tol")
    max_roots = whole_number(max_roots, "max_roots", 1, MAX_ROOTS)
    first = solve(system, progress=nested(progress, "roots", 0, None, "first solve:"))
    found = Roots([first] if first.converged else [])
    spec2 = system.hints.scan2d
    if spec2 is not None and spec2.complete:   # every root of the rectangle, with the count that says so
        xs0, _ = system.scales()
        report(progress, "roots", 0, None, "2-D scan")
        res = scan2d_roots(system, spec2, system.x0, system.p0, tol=tol)
        for s in res.solutions:
            if not any(np.max(np.abs((s.x_vec - f.x_vec) / xs0)) < 1e-6 for f in found):
                found.append(s)
        found.search = res
    spec = system.hints.scan
    if spec is not None and spec.complete:    # every torque zero the scan brackets
        report(progress, "roots", 0, None, "scan")
        for s in scan_roots(system, spec, system.x0, system.p0, tol=tol)[0]:
            if not any(np.allclose(s.x_vec, f.x_vec, rtol=1e-6, atol=1e-9) for f in found):
                found.append(s)
    xs, rs = system.scales()
    X = ca.MX.sym("x", system.nx)
    T = ca.MX.sym("t")
    F = ca.Function("F", [X, T], [system.residual(X, ca.DM(system.p0))])
    if starts is None:
        starts = [system.x0]
        if spec is not None and spec.complete and spec.grid is not None and not spec.options:
            ih = system.x_index(spec.hold)
            for v in np.asarray(spec.grid, float)[::4] * system.x0[ih]:
                s = system.x0.copy()
                s[ih] = v
                starts.append(s)
    known = [f.x_vec for f in found]
    def tell(k, n, nfound):
        report(progress, "roots", k, n, f"deflation, {len(found) + nfound} found")

    sols = deflate(F, starts[0], 0.0, max_solutions=max_roots, starts=starts, known=known, tol=tol,
                   x_scale=xs, r_scale=rs, progress=tell if progress is not None else None)
    for x in sols:
        s = solve(system, x0=np.asarray(x, float), method="newton")
        if s.converged and not any(np.allclose(s.x_vec, f.x_vec, rtol=1e-6, atol=1e-9) for f in found):
            s.method = "deflation + newton"
            found.append(s)
    out = Roots(found[:max_roots])
    out.search = found.search
    return out


def fold_curves(system, branch, q_name, q_lo, q_hi, *, max_steps=300):
    """Every located fold of ``branch`` (from :func:`continue_parameter`) followed in (p, ``q_name``) over
    ``[q_lo, q_hi]`` (SI), both ways; a list of (fold, [curve, curve]) with each curve's points in SI
    (columns ``p``, ``q``, the states, ``cusp_test``) and its cusps among its special points."""
    from .fold_curve import trace_fold

    name = branch.meta["parameter"]
    system.p_index(q_name)         # an unknown name raises naming it
    F2 = two_parameter_function(system, name, q_name)
    xs, rs = system.scales()
    q0 = float(system.p0[system.p_index(q_name)])
    tol = branch.meta.get("tolerance") or _tolerance(system)
    out = []
    for sp in branch.special_points:
        if sp.kind != "fold" or not sp.located:
            continue
        curves = []
        for d in (+1, -1):
            try:
                curves.append(trace_fold(F2, sp, q0, q_lo, q_hi, direction=d, ds=0.01, ds_max=0.05, x_scale=xs,
                                         r_scale=rs, tol=tol, max_steps=max_steps))
            except Exception as exc:       # a fold the Moore-Spence system cannot start from: said, not fatal
                curves.append(exc)
        out.append((sp, curves))
    return out


def switched_branches(system, branch, *, max_steps=200):
    """The other branch through every located simple branch point of ``branch``, both halves, traced over
    the same parameter range; each a Branch in the parameter's SI values (``branch.meta['origin']`` etc.)."""
    import copy

    from .switching import switch_branch

    name, p0, span = branch.meta["parameter"], branch.meta["origin"], branch.meta["scale"]
    F, _ = parameter_function(system, name, p0, span)
    xs, rs = system.scales()
    ts = np.asarray(branch.p, float)
    lo, hi = float(min(ts.min(), 0.0)), float(max(ts.max(), 0.0))
    out = []
    for sp in branch.special_points:
        if sp.kind != "branch_point" or not sp.located:
            continue
        bp = copy.copy(sp)
        bp.p = sp.extra.get("t", (sp.p - p0) / span)
        for d in (+1, -1):
            try:
                b = switch_branch(F, bp, lo, hi, direction=d, x_scale=xs, r_scale=rs,
                                  tol=branch.meta.get("tolerance") or _tolerance(system), max_steps=max_steps)
            except Exception as exc:
                out.append((sp, d, exc))
                continue
            out.append((sp, d, b))
    return out
