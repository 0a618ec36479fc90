"""All equilibria in a rectangle of two unknowns: a grid scan with winding numbers.

A model may name two unknowns that are easy to prescribe and two equations they settle
(a :class:`~samara_nlp.core.spec.Scan2D` hint: the angle of attack and spin rate of a spinning
airplane, settled by its pitch and yaw balances). The system is solved with both held at every node of a grid and both equations
released; the rest (here the sideslip and speed) is solved by Newton, warm-started from the
neighbouring node. The released residuals R = (R_1, R_2) are then a plane vector field on
the grid, and its zeros are the equilibria.

Completeness. On every cell whose four corners converged, the winding number of R around
the cell (the turning angles between successive corner values, each taken in (-pi, pi],
summed over 2 pi) is +-1 around a simple zero inside the cell and 0 around a cell without
zeros, as long as the grid resolves R (Poincare index; the sum over cells is the winding
number around the scanned region). Newton on the full system is started in every cell with
a nonzero winding number, in every cell where both released residuals change sign (two
zeros of opposite index in one cell wind 0 but usually still change sign), and in cells at
the edge of the converged region (where the inner problem fails at some corners) whose
solved corners show both signs of both residuals. A cell
with a nonzero winding number that no root explains is reported; so is every root found
outside the scanned rectangle. This is the "generalised bisection" count of Stenger (1975)
and Kearfott (1979) on a fixed grid, not a proof: two roots closer than a cell can hide.
"""
from __future__ import annotations

from ..numerics import TOLERANCE

from dataclasses import dataclass, field

import numpy as np

from ..numerics.newton import NewtonOptions
from ..numerics.newton import newton as newton_kernel
from .newton import SystemNewton, newton


@dataclass
class Scan2DResult:
    """What :func:`scan2d` found and the evidence that it is all."""

    solutions: list
    hold: tuple
    release: tuple
    values: tuple                       # the two grids (SI)
    released: np.ndarray                # (na, nb, 2) scaled released residuals, NaN where the inner solve failed
    converged: np.ndarray               # (na, nb) bool
    winding: np.ndarray                 # (na - 1, nb - 1) int; 0 in cells with a failed corner
    complete: np.ndarray                # (na - 1, nb - 1) bool: all four corners converged
    cells: list = field(default_factory=list)    # candidate cells: dict(i, j, winding, reason, root)
    unexplained: list = field(default_factory=list)
    outside: list = field(default_factory=list)  # indices of solutions outside the rectangle

    def summary(self) -> dict:
        na, nb = self.converged.shape
        return {
            "hold": list(self.hold), "release": list(self.release),
            "grid": [[float(v[0]), float(v[-1]), int(len(v))] for v in self.values],
            "nodes": int(na * nb), "nodes_converged": int(self.converged.sum()),
            "cells": int((na - 1) * (nb - 1)), "cells_complete": int(self.complete.sum()),
            "cells_winding": int(np.count_nonzero(self.winding)),
            "total_winding": int(self.winding.sum()),
            "candidates_tried": len(self.cells),
            "roots": len(self.solutions), "roots_outside": len(self.outside),
            "unexplained_cells": [dict(c) for c in self.unexplained],
        }

    def statement(self, units=None) -> str:
        """One paragraph: how the search knows it found them all. ``units``: the held
        unknowns' SI units by name (angles are then shown in degrees)."""
        s = self.summary()
        units = units or {}

        def rng(name, lo, hi):
            if units.get(name) == "rad":
                return f"[{np.degrees(lo):.4g}, {np.degrees(hi):.4g}] deg"
            u = f" {units[name]}" if units.get(name) else ""
            return f"[{lo:.4g}, {hi:.4g}]{u}"

        (a0, a1, na), (b0, b1, nb) = s["grid"]
        text = (f"scanned {self.hold[0]} in {rng(self.hold[0], a0, a1)} ({na} values) x {self.hold[1]} in "
                f"{rng(self.hold[1], b0, b1)} ({nb} values), {self.release[0]} and {self.release[1]} released: "
                f"{s['nodes_converged']} of {s['nodes']} nodes solved, {s['cells_complete']} of {s['cells']} cells "
                f"complete; {s['cells_winding']} cells wind around a zero (total winding {s['total_winding']}); "
                f"Newton from {s['candidates_tried']} candidate cells gave {s['roots']} distinct roots"
                + (f" ({s['roots_outside']} outside the rectangle)" if s["roots_outside"] else "") + "; ")
        if s["unexplained_cells"]:
            text += (f"{len(s['unexplained_cells'])} winding cells are NOT explained by a root found: the list may be "
                     "incomplete there")
        else:
            text += "every winding cell holds a root found"
        if s["cells_complete"] < s["cells"]:
            text += (f"; {s['cells'] - s['cells_complete']} cells have a corner where the held problem was not solved "
                     "(no solution there, or none Newton reached from any solved neighbour: an equilibrium needs one, "
                     "so only roots inside such cells could be missed; their edge cells were tried)")
        return text + "."


def _winding(v):
    """Winding number of the closed polygon through the 2-vectors ``v`` (in order)."""
    ang = np.arctan2(v[:, 1], v[:, 0])
    d = np.diff(np.concatenate([ang, ang[:1]]))
    d = (d + np.pi) % (2 * np.pi) - np.pi
    return int(np.round(d.sum() / (2 * np.pi)))


def _bilinear_zero(c):
    """(s, t) in [0, 1]^2 where the bilinear interpolant of the corner vectors c[(0,0), (1,0),
    (1,1), (0,1)] vanishes (a few Newton steps from the centre; clipped)."""
    c00, c10, c11, c01 = c
    st = np.array([0.5, 0.5])
    for _ in range(8):
        s, t = st
        f = (1 - s) * (1 - t) * c00 + s * (1 - t) * c10 + s * t * c11 + (1 - s) * t * c01
        J = np.column_stack([(1 - t) * (c10 - c00) + t * (c11 - c01), (1 - s) * (c01 - c00) + s * (c11 - c10)])
        try:
            st = np.clip(st - np.linalg.solve(J, f), 0.0, 1.0)
        except np.linalg.LinAlgError:
            break
    return st


def _node_newton(held, x, p, tol, max_iter):
    """The held system at one node by the engine's Newton kernel, without the
    Solution bookkeeping (the nodes are many; a failed node is only a gap in the
    field): the converged state or None. It gives up early when the residual
    stops falling fast (``stall``), since a gap usually means no solution."""
    res = newton_kernel(SystemNewton(held, p), x, NewtonOptions(tol=tol, max_iter=max_iter, stall=4, min_step=1e-3,
                                                                label=f"scan2d[{held.name}]"),
                        lb=held.x_lb, ub=held.x_ub)
    return res.x if res.converged else None


def scan2d(system, x0=None, p=None, *, hold, release, values, tol=TOLERANCE, max_iter=30, full_solver=None,
           dedup=1e-6) -> Scan2DResult:
    """Equilibria of ``system`` in the rectangle ``values`` of the unknowns ``hold`` (see the
    module docstring). ``full_solver(system, x, p, tol)`` solves the full system from a cell
    (default: Newton)."""
    p = system.p0 if p is None else np.asarray(p, float)
    hold, release = tuple(hold), tuple(release)
    va, vb = (np.asarray(v, float) for v in values)
    held = system.hold(list(hold), list(release))
    ih = [system.x_index(h) for h in hold]
    ir = [system.r_index(r) for r in release]
    keep = [i for i in range(system.nx) if i not in ih]
    xstart = (system.x0 if x0 is None else np.asarray(x0, float))
    inner0 = xstart[keep]
    _, rs = system.scales(p)
    na, nb = len(va), len(vb)
    R = np.full((na, nb, 2), np.nan)
    X = np.full((na, nb, system.nx), np.nan)
    ok = np.zeros((na, nb), bool)

    def solve_at(i, j, start):
        pp = np.concatenate([p, [va[i], vb[j]]])
        xi = _node_newton(held, start, pp, tol, max_iter)
        if xi is None:
            return None
        x = np.empty(system.nx)
        x[keep] = xi
        x[ih] = [va[i], vb[j]]
        return x

    last = None
    for i in range(na):
        cols = range(nb) if i % 2 == 0 else range(nb - 1, -1, -1)
        for j in cols:
            starts = [s for s in (last, X[i - 1, j][keep] if i and ok[i - 1, j] else None, inner0) if s is not None]
            x = None
            for s in starts:
                x = solve_at(i, j, s)
                if x is not None:
                    break
            if x is None:
                last = None
                continue
            r = system.eval_residual(x, p)
            R[i, j] = r[ir] / rs[ir]
            X[i, j] = x
            ok[i, j] = True
            last = x[keep]

    # second pass: a failed node from every solved neighbour (a gap should mean "no solution",
    # not "the warm start was poor")
    for i, j in zip(*np.nonzero(~ok)):
        for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            k = (i + di, j + dj)
            if 0 <= k[0] < na and 0 <= k[1] < nb and ok[k]:
                x = solve_at(i, j, X[k][keep])
                if x is not None:
                    r = system.eval_residual(x, p)
                    R[i, j], X[i, j], ok[i, j] = r[ir] / rs[ir], x, True
                    break

    wind = np.zeros((na - 1, nb - 1), int)
    complete = ok[:-1, :-1] & ok[1:, :-1] & ok[1:, 1:] & ok[:-1, 1:]
    candidates = []
    for i in range(na - 1):
        for j in range(nb - 1):
            idx = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
            good = [ok[k] for k in idx]
            vals = np.array([R[k] for k in idx])
            if all(good):
                wind[i, j] = _winding(vals)
                sign_change = all(np.nanmin(vals[:, m]) <= 0 <= np.nanmax(vals[:, m]) for m in range(2))
                if wind[i, j] != 0 or sign_change:
                    candidates.append(dict(i=i, j=j, winding=int(wind[i, j]),
                                           reason="winding" if wind[i, j] else "sign change", corners=idx))
            elif any(good):
                v = vals[good]
                if sum(good) >= 2 and all(v[:, m].min() <= 0 <= v[:, m].max() for m in range(2)):
                    candidates.append(dict(i=i, j=j, winding=0, reason="edge of the solved region", corners=idx))

    full_solver = full_solver or (lambda s, x, pp, t: newton(s, x, pp, tol=t, max_iter=50))
    xs, _ = system.scales(p)
    found, cells = [], []
    for c in candidates:
        idx = c["corners"]
        good = [k for k in idx if ok[k]]
        if len(good) == 4:
            s, t = _bilinear_zero(np.array([R[k] for k in idx]))
            w = np.array([(1 - s) * (1 - t), s * (1 - t), s * t, (1 - s) * t])
            xstart_c = sum(wk * X[k] for wk, k in zip(w, idx))
        else:
            xstart_c = np.mean([X[k] for k in good], axis=0)
        sol = full_solver(system, xstart_c, p, tol)
        entry = {k: v for k, v in c.items() if k != "corners"}
        entry["root"] = None
        if sol.converged:
            for n, f in enumerate(found):
                if np.max(np.abs((sol.x_vec - f.x_vec) / xs)) <= dedup * (1 + np.max(np.abs(f.x_vec / xs))):
                    entry["root"] = n
                    break
            else:
                sol.method = f"2-D scan in {hold[0]}, {hold[1]} + {sol.method}"
                found.append(sol)
                entry["root"] = len(found) - 1
        cells.append(entry)

    def cell_of(sol):
        a, b = sol.x_vec[ih[0]], sol.x_vec[ih[1]]
        if not (va[0] <= a <= va[-1] and vb[0] <= b <= vb[-1]):
            return None
        return (int(min(np.searchsorted(va, a, side="right") - 1, na - 2)),
                int(min(np.searchsorted(vb, b, side="right") - 1, nb - 2)))

    homes = [cell_of(s) for s in found]
    outside = [n for n, h in enumerate(homes) if h is None]
    unexplained = []
    for i, j in zip(*np.nonzero(wind)):
        near = any(h is not None and abs(h[0] - i) <= 1 and abs(h[1] - j) <= 1 for h in homes)
        if not near:
            unexplained.append({"i": int(i), "j": int(j), "winding": int(wind[i, j]),
                                hold[0]: [float(va[i]), float(va[i + 1])], hold[1]: [float(vb[j]), float(vb[j + 1])]})
    return Scan2DResult(found, hold, release, (va, vb), R, ok, wind, complete, cells, unexplained, outside)


def scan2d_roots(system, spec, x0=None, p=None, *, tol=TOLERANCE, max_iter=None) -> Scan2DResult:
    """The 2-D scan a model declares (a :class:`~samara_nlp.core.spec.Scan2D` hint), its roots
    nearest the start ``x0`` first."""
    if max_iter is None:
        res = scan2d(system, x0, p, hold=spec.hold, release=spec.release, values=spec.grids, tol=tol)
    else:   # a case's max_iterations caps every node's Newton and the full system's
        m = int(max_iter)
        res = scan2d(system, x0, p, hold=spec.hold, release=spec.release, values=spec.grids, tol=tol,
                     max_iter=min(30, m), full_solver=lambda s, x, pp, t: newton(s, x, pp, tol=t, max_iter=min(50, m)))
    start = system.x0 if x0 is None else np.asarray(x0, float)
    xs, _ = system.scales(system.p0 if p is None else np.asarray(p, float))
    res.solutions.sort(key=lambda s: float(np.linalg.norm((s.x_vec - start) / xs)))
    return res
