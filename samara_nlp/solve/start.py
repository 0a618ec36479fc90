"""From a model's estimate to a first solution, by the steps its hints declare.

A model declares, as data (:class:`~samara_nlp.core.spec.StartStep`,
:class:`~samara_nlp.core.spec.Refinement`), how a cold start is reached: a
homotopy on its inner problem, Newton at a widened smoothing, the solution
of a simpler variant, a coarser mesh first. This module carries the steps
out; a step that fails ends the recipe with the best point reached, which
the solver then starts from.
"""
from __future__ import annotations

import logging

import numpy as np

from .inner_outer import inner_outer
from .newton import newton
from .stages import homotopy

log = logging.getLogger(__name__)


def initial_point(system, p, solve):
    """The start a solve uses when none is given: mesh sequencing, else the start steps, else ``system.x0``.
    ``solve`` is the whole chain (:func:`samara_nlp.solve.solve`), for steps that solve another system."""
    h = system.hints
    if h.refinement is not None and system.case is not None:
        x = _sequenced(system, p, h.refinement, solve)
        if x is not None:
            return x
    if h.start:
        x, _ = run_start(system, p, h.start, solve=solve)
        return x
    return system.x0


def run_start(system, p, steps, x=None, *, solve=None, _pc=None):
    """Carry out ``steps`` from ``x`` (default ``system.x0``) at parameters ``p``; ``solve`` (the whole
    chain) is needed by a step that solves a variant.

    Returns ``(x, completed)``: the point reached and how many steps succeeded.
    """
    p = np.asarray(p, float)
    pc = p.copy() if _pc is None else np.asarray(_pc, float).copy()     # ``otherwise`` steps: where it stood
    target = dict(zip(system.p_names, p))
    x = (system.x0 if x is None else np.asarray(x, float)).copy()
    kept = None         # (lift, the lifted point) after a lifted step: the next step of the same lift goes on from it
    for k, step in enumerate(steps):
        for name, v in step.set.items():
            i = system.p_index(name)
            pc[i] = float(v(target)) if callable(v) else float(v)
        xs = step.start(system) if step.start is not None else x
        on, down = system, None
        if step.lift is not None:
            on, up, down = step.lift(system)
            same = kept is not None and kept[0] is step.lift and step.start is None
            xs = kept[1] if same else up(xs, pc)
        kept = None
        tol = step.tol if step.tol is not None else 1e-9
        label = step.label or f"{step.method} ({step.problem})"
        x_new = None
        if step.method == "variant":
            if solve is None:
                raise ValueError(f"{system.name}: start step {label!r} solves a variant: run_start needs solve=")
            case = system.case.with_overrides(step.options, origin="start")
            var = case.spec.build(case)
            pv = np.array([pc[system.p_index(n)] for n in var.p_names])
            sol = solve(var.replace(p0=pv))
            if sol.converged:
                x_new = np.asarray(step.transfer(sol.x_vec, system), float)
        elif step.problem == "inner":
            hold, release = list(on.hints.inner.hold), list(on.hints.inner.release)
            inner = on.hold(hold, release)
            hi = [on.x_index(n) for n in hold]
            keep = [i for i in range(on.nx) if i not in hi]
            ph = np.concatenate([pc, xs[hi]])
            if step.method == "homotopy":
                res = homotopy(inner, step.stages, xs[keep], ph, tol=tol, target=target, max_iter=step.max_iter,
                               chords=step.chords)
                ok, xk = res.converged, (res.solution.x_vec if res.converged else None)
                if ok:
                    pc = res.p[:system.p0.size].copy()
            else:
                sol = newton(inner, xs[keep], ph, tol=tol, max_iter=step.max_iter, chords=step.chords)
                ok, xk = sol.converged, sol.x_vec
            if ok:
                x_new = xs.copy()
                x_new[keep] = xk
        elif step.method == "newton":
            sol = newton(on, xs, pc, tol=tol, max_iter=step.max_iter, chords=step.chords)
            x_new = sol.x_vec if sol.converged else None
        elif step.method == "inner_outer":
            hold, release = list(on.hints.inner.hold), list(on.hints.inner.release)
            sol = inner_outer(on, xs, pc, hold=hold, release=release, tol=tol, max_outer=step.max_iter,
                              chords=step.chords)
            x_new = sol.x_vec if sol.converged else None
        elif step.method == "homotopy":
            res = homotopy(on, step.stages, xs, pc, tol=tol, target=target, max_iter=step.max_iter,
                           chords=step.chords)
            if res.converged:
                x_new, pc = res.solution.x_vec, res.p.copy()
        else:
            raise ValueError(f"{system.name}: unknown start step {step.method!r}")
        if x_new is not None and down is not None:
            kept = (step.lift, x_new)
            x_new = down(x_new)
        log.debug("start step %s: %s", label, "ok" if x_new is not None else "failed")
        if x_new is None and step.otherwise:
            x_alt, done = run_start(system, p, step.otherwise, x, solve=solve, _pc=pc)
            log.debug("start step %s otherwise: %d of %d steps", label, done, len(step.otherwise))
            if done == len(step.otherwise):
                x_new = x_alt
        if x_new is None:
            return x, k
        x = x_new
    return x, len(steps)


def _sequenced(system, p, ref, solve, steps=None):
    """Solve the coarser mesh, then start this one from it by ``steps`` (default ``ref.then``; ``None``
    if that fails). A coarser mesh that has a coarser one itself is only brought as far as
    ``ref.between`` asks for this one (solved, if that fails): it must then carry out all of them."""
    whole = steps is None       # this mesh is the one asked for: the steps done so far are its start
    steps = ref.then if whole else tuple(steps)
    coarse_case = ref.coarser(system.case)
    if coarse_case is None:
        return None
    coarse = coarse_case.spec.build(coarse_case)
    coarse = coarse.replace(p0=np.array([p[system.p_index(n)] for n in coarse.p_names]),
                            x0=ref.coarse_start(coarse, system))
    xc = None
    between = ref.between(system.case) if ref.between is not None else None
    if between is not None and ref.coarser(coarse.case) is not None:
        xc = _sequenced(coarse, coarse.p0, ref, solve, steps=between)
        log.debug("coarser mesh %s, as a start: %s", coarse.name, "reached" if xc is not None else "failed")
    if xc is None:
        sol = solve(coarse, stability=False)        # only a start: its stability is not asked
        log.debug("coarser mesh %s: %s", coarse.name, sol.message)
        if not sol.converged:
            return None
        xc = sol.x_vec
    x0 = np.asarray(ref.transfer(coarse, xc, system.replace(p0=p)), float)
    x, done = run_start(system, p, steps, x0, solve=solve)
    if not whole:
        return x if done == len(steps) else None
    return None if done == 0 else x


__all__ = ["initial_point", "run_start"]
