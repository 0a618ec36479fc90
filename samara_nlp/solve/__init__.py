"""Solvers for ``r(x, p) = 0``, and the automatic chain that reads a model's hints.

This layer never imports ``continuation``: path following comes from the
numerics core.
"""
from __future__ import annotations

import time

import numpy as np

from ..core.spec import METHODS
from .homotopy import global_homotopy
from .inner_outer import inner_outer
from .ipopt import ipopt
from .newton import newton
from .result import Solution, SolverError
from .scan import scan, scan_roots
from .stages import Stage, homotopy
from .start import initial_point, run_start

DEFAULTS = {"method": "auto", "tolerance": 1e-10, "max_iterations": 50, "time_limit": None}
WATCHDOG = 3   # relaxed full steps the full-system Newton may take before it must have reduced the residual
LABELS = {"newton": "newton", "scan": "scan", "inner_outer": "inner/outer", "homotopy": "global homotopy",
          "ipopt": "IPOPT"}


def solve(system, x0=None, p=None, *, method=None, tol=None, max_iter=None, raise_on_failure=False,
          verbose=False) -> Solution:
    """Solve the equilibrium; an unconverged point is never marked converged.

    ``method``: ``"newton"`` (the full system at once), ``"homotopy"`` (the
    global Newton homotopy followed by pseudo-arclength path following),
    ``"inner_outer"`` (the seed's scheme, where the model names an inner
    problem), ``"ipopt"``, or ``"auto"``: the methods of the model's
    ``hints.chain`` in order (Newton, then its scan, its inner/outer
    scheme, the global homotopy, IPOPT, each where the model's hints allow
    it), until one converges. Without ``x0`` the start is the model's
    (its start steps or mesh sequencing, :mod:`.start`). Defaults come from
    the case's ``numerics:`` block, then from :data:`DEFAULTS`; its
    ``time_limit`` (seconds, from the call) bounds the automatic chain: no
    further method is started after it and the scan stops walking.
    """
    t_start = time.monotonic()
    numerics = dict(DEFAULTS)
    if system.case is not None:
        numerics.update(system.case.numerics)
    method = method or numerics["method"]
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r} ({', '.join(METHODS)})")
    pp = system.p0 if p is None else np.asarray(p, float)
    if x0 is None:
        x0 = initial_point(system, pp)
    tol = float(tol if tol is not None else numerics["tolerance"])
    max_iter = int(max_iter if max_iter is not None else numerics["max_iterations"])
    hints = system.hints
    if method == "newton":
        sol = newton(system, x0, p, tol=tol, max_iter=max_iter, watchdog=WATCHDOG)
    elif method == "ipopt":
        sol = ipopt(system, x0, p, tol=tol)
    elif method == "homotopy":
        sol = global_homotopy(system, x0, p, tol=tol)
    elif method == "inner_outer":
        if hints.inner is None:
            raise ValueError(f"{system.name}: the model names no inner problem for the inner/outer scheme")
        sol = inner_outer(system, x0, p, hold=list(hints.inner.hold), release=list(hints.inner.release), tol=tol)
    else:
        limit = numerics.get("time_limit")
        sol = _chain(system, x0, pp, tol, max_iter, None if limit is None else t_start + float(limit), limit)
    if raise_on_failure and not sol.converged:
        raise SolverError(sol)
    return sol


def _chain(system, x0, p, tol, max_iter, deadline=None, limit=None):
    hints = system.hints
    failed, notes, sol = [], [], None
    for m in hints.chain:
        if m == "scan" and hints.scan is None or m == "inner_outer" and hints.inner is None:
            continue
        if deadline is not None and time.monotonic() > deadline:
            notes.append(f"the time limit of {limit:g} s (numerics.time_limit) was reached before {LABELS[m]}")
            break
        if m == "newton":
            new = newton(system, x0, p, tol=tol, max_iter=max_iter, watchdog=WATCHDOG)
        elif m == "scan":
            roots, table = scan_roots(system, hints.scan, x0, p, tol=tol, max_iter=max_iter, deadline=deadline)
            new = roots[0] if roots else None
            if new is None:
                late = deadline is not None and time.monotonic() > deadline
                notes.append(f"the scan in {hints.scan.hold} ({len(table)} points) bracketed no root"
                             + (f" before the time limit of {limit:g} s (numerics.time_limit)" if late else ""))
        elif m == "inner_outer":
            new = inner_outer(system, x0, p, hold=list(hints.inner.hold), release=list(hints.inner.release), tol=tol)
        elif m == "homotopy":
            new = global_homotopy(system, x0, p, tol=tol)
        else:
            new = ipopt(system, x0, p, tol=tol)
        if new is not None and new.converged:
            if failed:
                new.method = f"{_join(failed)} failed; {new.method}"
            return new
        if new is not None:
            if sol is None:
                sol = new
            elif m != "newton":
                notes.append(f"{LABELS[m]}: {new.message.split(' after ')[0] if m == 'homotopy' else new.message}")
        failed.append(LABELS[m])
    if sol is None:       # nothing ran (an empty chain): report the start
        sol = newton(system, x0, p, tol=tol, max_iter=0)
    if notes:
        sol.message += "; " + "; ".join(notes)
    return sol


def _join(names):
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


__all__ = ["solve", "newton", "ipopt", "scan", "scan_roots", "inner_outer", "global_homotopy", "homotopy", "Stage",
           "initial_point", "run_start", "Solution", "SolverError", "DEFAULTS", "METHODS"]
