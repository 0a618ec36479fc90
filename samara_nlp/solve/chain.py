"""The automatic chain: the methods of a model's ``hints.chain`` in order, one dispatch table.

Start steps that solve a variant or a coarser mesh call back into :func:`solve`; they are given
it as an argument, so :mod:`.start` never imports this module.
"""
from __future__ import annotations

from ..numerics import TOLERANCE

import logging
import time

import numpy as np

from ..core.errors import CaseError
from ..core.limits import MAX_ITERATIONS, check_tolerance, whole_number
from ..core.progress import report
from ..core.spec import METHODS
from ..numerics import interrupt as _interrupt
from .homotopy import global_homotopy
from .inner_outer import inner_outer
from .ipopt import ipopt
from .newton import attach_stability, finish, newton
from .result import SolverError, Solution
from .scan import scan_roots
from .scan2d import scan2d_roots
from .start import initial_point

log = logging.getLogger(__name__)
DEFAULTS = {"method": "auto", "tolerance": TOLERANCE, "max_iterations": 50}
WATCHDOG = 3   # relaxed full steps the full-system Newton may take before it must have reduced the residual
LABELS = {"newton": "newton", "scan": "scan", "inner_outer": "inner/outer", "homotopy": "global homotopy",
          "ipopt": "IPOPT"}


def solve(system, x0=None, p=None, *, method=None, tol=None, max_iter=None, raise_on_failure=False,
          warm=False, verbose=False, progress=None, time_budget=None, stability=True) -> Solution:
    """Solve the equilibrium; an unconverged point is never marked converged.

    ``method``: ``"newton"`` (the full system at once), ``"homotopy"`` (the
    global Newton homotopy followed by pseudo-arclength path following),
    ``"inner_outer"`` (the seed's scheme, where the model names an inner
    problem), ``"ipopt"``, or ``"auto"``: the methods of the model's
    ``hints.chain`` in order (Newton, then its scan or 2-D scan, its inner/outer
    scheme, the global homotopy, IPOPT, each where the model's hints allow
    it), until one converges. Without ``x0`` the start is the model's
    (its start steps or mesh sequencing, :mod:`.start`). Defaults come from
    the case's ``numerics:`` block, then from :data:`DEFAULTS`.

    ``time_budget`` (seconds; default the case's ``numerics: time_budget``,
    else none): once spent, the chain stops between (or inside) methods and
    returns the unconverged result, saying so in its message.
    ``stability=False``: the solution is not assessed (a coarser mesh solved only as a start).
    ``progress``: a callback ``(stage, done, total, note)`` told which method
    runs (:mod:`samara_nlp.core.progress`).
    """
    t_start = time.monotonic()
    numerics = dict(DEFAULTS)
    if system.case is not None:
        numerics.update(system.case.numerics)
    if method is None and system.case is not None and "method" in system.case.numerics:
        check_method(system, numerics["method"], system.case.where, "numerics.method")
    method = method or numerics["method"]
    check_method(system, method)
    pp = system.p0 if p is None else np.asarray(p, float)
    tol = check_tolerance(tol if tol is not None else numerics["tolerance"], "tol")
    max_iter = whole_number(max_iter if max_iter is not None else numerics["max_iterations"], "max_iter", 0,
                            MAX_ITERATIONS)
    budget = time_budget if time_budget is not None else numerics.get("time_budget")
    t0 = time.perf_counter()
    spent = None
    with _interrupt.time_budget(budget, f"solving {system.name}"):
        try:
            if x0 is None:
                report(progress, "solve", None, None, "start point")
                x0 = initial_point(system, pp, solve)
            sol = _run(system, method, x0, p, pp, tol, max_iter, progress, warm)
        except _interrupt.TimeBudgetExceeded as exc:
            spent, sol = exc, None
    if sol is None:            # the budget ran out before any method had a result to report
        x_at = system.x0 if x0 is None else np.asarray(x0, float)
        sol = finish(system, x_at, pp, "none", 0, f"stopped: {spent}", tol)
    elif isinstance(sol, tuple):
        sol, spent = sol
    if spent is not None and not sol.converged:
        log.info("%s: %s after %.1f s", system.name, spent, time.perf_counter() - t0)
    if raise_on_failure and not sol.converged:
        raise SolverError(sol)
    return attach_stability(sol, system) if stability else sol


def check_method(system, method, where: str = "method", key: str | None = None):
    """``method`` is one of :data:`METHODS` that ``system``'s model supports; CaseError naming ``where`` if not."""
    if method not in METHODS:
        raise CaseError(where, key or str(method), f"one of {', '.join(METHODS)}, not {method!r}")
    if method == "inner_outer" and system.hints.inner is None:
        raise CaseError(where, key or str(method), f"a method model '{system.name}' supports: it names no inner "
                        "problem for the inner/outer scheme (use auto, newton, homotopy or ipopt)")
    return method


def case_tolerance(system_or_case) -> float:
    """The tolerance a solve uses by default: the case's ``numerics.tolerance``, else :data:`DEFAULTS`."""
    case = getattr(system_or_case, "case", system_or_case)
    numerics = getattr(case, "numerics", None) or {}
    return float(numerics.get("tolerance", DEFAULTS["tolerance"]))


def _newton(system, x0, p, tol, max_iter, hints, notes, warm=False):
    return newton(system, x0, p, tol=tol, max_iter=max_iter, watchdog=WATCHDOG, warm=warm)


def _scan(system, x0, p, tol, max_iter, hints, notes, warm=False):
    if hints.scan is None:          # the 2-D scan: the root of the rectangle nearest the start
        res = scan2d_roots(system, hints.scan2d, x0, p, tol=tol, max_iter=max_iter)
        if not res.solutions:
            notes.append(f"the 2-D scan in {', '.join(hints.scan2d.hold)} found no root")
        return res.solutions[0] if res.solutions else None
    roots, table = scan_roots(system, hints.scan, x0, p, tol=tol, max_iter=max_iter)
    if not roots:
        notes.append(f"the scan in {hints.scan.hold} ({len(table)} points) bracketed no root")
    return roots[0] if roots else None


def _inner_outer(system, x0, p, tol, max_iter, hints, notes, warm=False):
    # the case's max_iterations caps the outer steps and each inner Newton (it was ignored: "converged in
    # 12 iterations" with max_iterations 1)
    return inner_outer(system, x0, p, hold=list(hints.inner.hold), release=list(hints.inner.release), tol=tol,
                       max_outer=min(40, max_iter), inner_max_iter=min(40, max_iter))


def _homotopy(system, x0, p, tol, max_iter, hints, notes, warm=False):
    return global_homotopy(system, x0, p, tol=tol, max_iter=max_iter)


def _ipopt(system, x0, p, tol, max_iter, hints, notes, warm=False):
    return ipopt(system, x0, p, tol=tol, max_iter=max_iter)     # the one cap: solve(max_iter=1) is 1


# method name (as in case files and ``--method``) -> how it is run
DISPATCH = {"newton": _newton, "scan": _scan, "inner_outer": _inner_outer, "homotopy": _homotopy, "ipopt": _ipopt}


def _run(system, method, x0, p, pp, tol, max_iter, progress, warm=False):
    if method == "auto":
        return _chain(system, x0, pp, tol, max_iter, progress)
    report(progress, "solve", None, None, LABELS.get(method, method))
    return DISPATCH[method](system, x0, p, tol, max_iter, system.hints, [], warm)


def _chain(system, x0, p, tol, max_iter, progress=None):
    """The model's chain of methods; returns a Solution, or (Solution, TimeBudgetExceeded)
    when the time budget stopped it."""
    hints = system.hints
    failed, notes, sol = [], [], None
    spent = None
    methods = [m for m in hints.chain if not (m == "scan" and hints.scan is None and hints.scan2d is None
                                              or m == "inner_outer" and hints.inner is None)]
    for k, m in enumerate(methods):
        report(progress, "solve", k, len(methods), LABELS[m] + (f" (after {_join(failed)})" if failed else ""))
        try:
            new = DISPATCH[m](system, x0, p, tol, max_iter, hints, notes)
        except _interrupt.TimeBudgetExceeded as exc:
            spent = exc
            failed.append(LABELS[m])
            if sol is None:   # nothing to report but the start
                sol = finish(system, x0, p, _join(failed), 0, f"{LABELS[m]} stopped: {exc}", tol)
            else:
                notes.append(f"{LABELS[m]} stopped: {exc}")
            break
        if new is not None and new.converged:
            if failed:     # how it converged, and what was tried first (not an alarm: the result converged)
                new.method = f"{new.method} (after {_join(failed)})"
            return new
        if new is not None:
            if sol is None:
                sol = new
            elif m != "newton":
                notes.append(f"{LABELS[m]}: {new.message.split(' after ')[0] if m == 'homotopy' else new.message}")
        failed.append(LABELS[m])
    if sol is None:       # nothing ran (an empty chain, or the budget ran out first): report the start
        with _interrupt.unbounded():
            sol = newton(system, x0, p, tol=tol, max_iter=0)
    if notes:
        sol.message += "; " + "; ".join(notes)
    return (sol, spent) if spent is not None else sol


def _join(names):
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


__all__ = ["solve", "check_method", "case_tolerance", "DEFAULTS", "DISPATCH"]
