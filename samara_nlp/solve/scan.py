"""A robust fallback: scan one unknown, bracket the released equation's zeros.

A model may name an unknown that is easy to prescribe and the equation it
settles (spin rate and torque balance for an autorotating body): the
system is then solved with that unknown held, the released residual's sign
changes bracket the equilibria, and the full system is solved from each
bracket. This is the spin-rate sweep an aerodynamicist would do by hand.
Two ways to walk: a fixed grid (``values``), or adaptive steps from the
start value in both directions within ``bounds`` (halving on failure), for
models whose held problem needs small steps.
"""
from __future__ import annotations

from ..numerics import TOLERANCE

import numpy as np

from .inner_outer import inner_outer
from .newton import newton


def _default_solver(held, x, p, tol, max_iter):
    return newton(held, x, p, tol=tol, max_iter=max_iter)


def scan(system, x0=None, p=None, *, hold, release, values=None, bounds=None, step=None, min_step=None,
         tol=TOLERANCE, max_iter=50, solver=None, inner=None, max_points=400, full_solver=None, first_only=False):
    """Solutions of ``system`` found by scanning ``hold``.

    ``values``: a grid to walk in order; or ``bounds`` = (lo, hi) and
    ``step``: adaptive walk from the start value both ways. ``solver(held,
    x, p, tol, max_iter)`` solves the held system (default Newton); ``inner``
    (hold, release) names an inner problem for the held system's own
    inner/outer solver. ``full_solver(system, x, p, tol)`` solves the full
    system from a bracket (default Newton). Returns ``(solutions, table)``:
    converged full-system solutions (one per sign change, duplicates
    removed) and the scan table as ``(value, converged, released residual)``.
    """
    p = system.p0 if p is None else np.asarray(p, float)
    held = system.hold([hold], [release])
    if inner is not None:
        held.info["inner"] = inner
    solver = solver or _default_solver
    ih = system.x_index(hold)
    keep = [i for i in range(system.nx) if i not in (ih,)]
    xstart = system.x0 if x0 is None else np.asarray(x0, float)
    key = f"residual.{release}"

    def at(v, x):
        sol = solver(held, x, np.concatenate([p, [v]]), tol, max_iter)
        return sol if sol.converged else None

    pts = []
    if values is not None:
        x = xstart[keep]
        for v in values:
            sol = at(float(v), x)
            if sol is not None:
                x = sol.x_vec
                pts.append((float(v), True, float(sol.outputs[key]), sol.x_vec.copy()))
            else:
                pts.append((float(v), False, float("nan"), None))
    else:
        lo, hi = bounds
        v0 = float(np.clip(xstart[ih], lo, hi))
        sol = at(v0, xstart[keep])
        if sol is None:
            return [], [(v0, False, float("nan"))]
        first = (v0, True, float(sol.outputs[key]), sol.x_vec.copy())
        directions = [+1.0, -1.0]
        if first_only:
            probe = at(min(v0 + step / 4, hi), sol.x_vec)
            if probe is not None:
                slope = (float(probe.outputs[key]) - first[2]) / (step / 4)
                if np.sign(slope) == np.sign(first[2]):
                    directions = [-1.0, +1.0]
        walks = {}
        for direction in directions:
            walk, v, x, h = [], v0, sol.x_vec, step * direction
            last = first[2]
            while lo <= v + h <= hi and abs(h) >= (min_step or step / 64) and len(walk) < max_points:
                s2 = at(v + h, x)
                if s2 is None:
                    h /= 2
                    continue
                v, x = v + h, s2.x_vec
                r = float(s2.outputs[key])
                walk.append((v, True, r, x.copy()))
                h = min(abs(h) * 1.5, step) * direction
                if first_only and np.sign(r) != np.sign(last):
                    break
                last = r
            walks[direction] = walk
            if first_only and walk and np.sign(walk[-1][2]) != np.sign(walk[-2][2] if len(walk) > 1 else first[2]):
                break
        pts = walks.get(-1.0, [])[::-1] + [first] + walks.get(+1.0, [])
    found = []
    full_solver = full_solver or (lambda s, x, pp, t: newton(s, x, pp, tol=t, max_iter=max_iter))
    for a, b in zip(pts[:-1], pts[1:]):
        if not (a[1] and b[1]) or np.sign(a[2]) == np.sign(b[2]):
            continue
        t = a[2] / (a[2] - b[2])
        v = a[0] + t * (b[0] - a[0])
        xr = a[3] + t * (b[3] - a[3])
        xf = np.empty(system.nx)
        xf[keep] = xr
        xf[ih] = v
        sol = full_solver(system, xf, p, tol)
        if sol.converged and not any(np.allclose(sol.x_vec, s.x_vec, rtol=1e-7, atol=1e-12) for s in found):
            sol.method = f"scan in {hold} + {sol.method}"
            found.append(sol)
    return found, [(v, c, r) for v, c, r, _ in pts]


def scan_roots(system, spec, x0=None, p=None, *, tol=TOLERANCE, max_iter=50):
    """Roots of ``system`` bracketed by the scan a model declares (a :class:`~samara_nlp.core.spec.Scan` hint).

    The grid is in multiples of the model's estimate of the held unknown
    (``system.x0``); an adaptive walk's ``bounds`` and ``step`` in multiples
    of its value at the start ``x0``. A scan on a variant of the system
    (``spec.options``) is converted back and polished by Newton on the system
    itself. Returns ``(roots, table)``, the roots nearest the start first.
    """
    p = system.p0 if p is None else np.asarray(p, float)
    start = system.x0 if x0 is None else np.asarray(x0, float)
    if spec.options:
        case = system.case
        if case is None:
            return [], []
        vcase = case.with_overrides(spec.options, origin="scan")
        variant = vcase.spec.build(vcase)
        variant = variant.replace(p0=np.array([p[system.p_index(n)] for n in variant.p_names]))
        to_v = spec.to_variant or (lambda x: x)
        xv, x_est = to_v(start), to_v(system.x0)
    else:
        variant, xv, x_est = system, start, system.x0
    pv = variant.p0 if variant is not system else p
    ih = variant.x_index(spec.hold)
    kw = {}
    if spec.grid is not None:
        kw["values"] = np.asarray(spec.grid, float) * x_est[ih]
    else:
        v0 = float(xv[ih])
        kw.update(bounds=(spec.bounds[0] * v0, spec.bounds[1] * v0), step=spec.step * v0)
    solver = full_solver = None
    if spec.inner is not None:
        def solver(held, x, pp, tol_, max_iter_):
            return inner_outer(held, x, pp, hold=list(spec.inner.hold), release=list(spec.inner.release), tol=tol_,
                               max_outer=30)
    if spec.full_inner is not None:
        def full_solver(sysv, x, pp, tol_):
            return inner_outer(sysv, x, pp, hold=list(spec.full_inner.hold), release=list(spec.full_inner.release),
                               tol=tol_, max_outer=30)
    roots, table = scan(variant, xv, pv, hold=spec.hold, release=spec.release, tol=tol, max_iter=max_iter,
                        solver=solver, full_solver=full_solver, **kw)
    if variant is not system:
        back = []
        for r in roots:
            sol = newton(system, spec.from_variant(r.x_vec), p, tol=tol, max_iter=10)
            if sol.converged:
                sol.method = f"scan in {spec.hold} ({len(table)} points) + newton"
                back.append(sol)
        roots = back
    xs, _ = system.scales(p)
    roots.sort(key=lambda s: float(np.linalg.norm((s.x_vec - start) / xs)))
    return roots, table
