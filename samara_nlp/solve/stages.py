"""Parameter homotopy in stages: walk parameters from easy values to the real ones.

Each stage moves some parameters from their start to their end values
(linearly, or geometrically for scale factors), solving at each step from
the previous solution; a failed step is halved, down to a minimum fraction (a step whose Newton
iterations ran out while it was converging is finished, not halved); a step doubles after one that
took at most half the iteration cap; a step tried again from the very point it failed from (its halved
step needed no iteration) gets three times the cap once, then the stage fails. A stage may solve its points before the end to a looser
tolerance (``Stage.tol_between``): they are only starts for the next; once a step of the stage has
failed, its points are solved to the final tolerance.
This is how a stiff problem (tension-only cords, strains of 1e-5) is
reached from a rough start: soft two-way springs first, then the real ones.
"""
from __future__ import annotations

from ..numerics import TOLERANCE

import logging
from dataclasses import dataclass, field

import numpy as np

from .newton import newton

log = logging.getLogger(__name__)


@dataclass
class HomotopyResult:
    solution: object
    converged: bool
    trail: list = field(default_factory=list)   # (stage label, fraction, converged, iterations, residual)
    message: str = ""
    p: np.ndarray | None = None                  # the parameters at the end of the last stage


def resolve(stage, current: dict, target: dict) -> dict:
    """The stage's (start, end) per parameter as numbers: ``None`` is the current value, a
    function is given the target parameters (those of the problem being solved)."""
    out = {}
    for n, ab in stage.values.items():
        out[n] = tuple(float(current[n]) if v is None else float(v(target)) if callable(v) else float(v)
                       for v in ab)
    return out


def _point(stage, values, t):
    out = {}
    for name, (a, b) in values.items():
        if stage.geometric and a > 0 and b > 0:
            out[name] = a * (b / a) ** t
        else:
            out[name] = a + t * (b - a)
    return out


def _converging(sol) -> bool:
    """The last two Newton iterations each at least halved the residual: the step was stopped by its
    iteration cap while converging (a crawl along a sharp switch gains a few per cent an iteration)."""
    h = [v for v in sol.history if np.isfinite(v)]
    return len(h) >= 3 and h[-1] < 0.5 * h[-2] and h[-2] < 0.5 * h[-3]


def homotopy(system, stages, x0=None, p=None, *, tol=TOLERANCE, max_iter=30, min_fraction=1e-3, target=None,
             chords=0, verbose=False):
    """Follow ``stages`` from ``x0``; returns a :class:`HomotopyResult`.

    Parameters named in a stage are set on top of ``p`` (default the
    system's own); each stage starts where the previous one ended.
    ``target``: the parameters ({name: SI value}) stage functions see
    (default those of ``p``). ``chords``: as :func:`~samara_nlp.solve.newton.newton`'s.
    """
    p = (system.p0 if p is None else np.asarray(p, float)).copy()
    x = (system.x0 if x0 is None else np.asarray(x0, float)).copy()
    trail = []
    sol = None
    for si, stage in enumerate(stages):
        label = stage.label or f"stage {si + 1}"
        idx = {n: system.p_index(n) for n in stage.values}
        current = dict(zip(system.p_names, p))
        values = resolve(stage, current, current if target is None else target)
        t, dt = 0.0, 1.0 / max(stage.steps, 1)
        first = True
        failures = 0
        failed_from = None          # (t, x) of the last failed step
        while t < 1.0 or first:
            t_new = 0.0 if first else min(1.0, t + dt)
            pt = p.copy()
            for n, v in _point(stage, values, t_new).items():
                pt[idx[n]] = v
            # after a failed step the stage's points are solved to ``tol``: a retry from a point met only to
            # tol_between crawled at 160 x 80 (the sharp switch's last step, |r| 4.4e-5 after 26 iterations),
            # from one met to tol it converged in 5 (docs/benchmarks.md, eighth pass)
            tol_t = tol if t_new >= 1.0 or stage.tol_between is None or failures else stage.tol_between
            # the same step from the same point again (the halved step was met in 0 iterations: at 160 x 80
            # the narrowing's t = 1 then failed the same way until min_fraction): given three times the
            # iterations once, else the stage fails here
            again = failed_from is not None and failed_from[0] == t_new and np.array_equal(failed_from[1], x)
            sol = newton(system, x, pt, tol=tol_t, max_iter=3 * max_iter if again else max_iter, chords=chords)
            if not sol.converged and _converging(sol):     # cut off while converging: let it finish
                more = newton(system, sol.x_vec, pt, tol=tol_t, max_iter=max_iter, chords=chords)
                more.iterations += sol.iterations
                sol = more
            trail.append((label, t_new, sol.converged, sol.iterations, sol.residual_norm))
            log.debug("%s: t = %.4f  %s  (%d it, |r| = %.2e)", label, t_new, "ok" if sol.converged else "fail",
                      sol.iterations, sol.residual_norm)
            if sol.converged:
                x, t = sol.x_vec, t_new
                # the step doubles only after an easy one: not after the stage's start (t = 0 re-solves the
                # point reached, which says nothing of the step), nor after a step that took more than half
                # the iteration cap (twice as long, it fails and is halved: a decelerator narrowing's
                # trial steps at 80 x 40, docs/benchmarks.md)
                if not first and sol.iterations <= max_iter // 2:
                    dt *= 2
                dt = min(dt, 1.0 - t) if t < 1 else dt
                first = False
            else:
                failures += 1
                failed_from = (t_new, x.copy())
                if first or again or dt / 2 < min_fraction or (stage.max_failures is not None
                                                               and failures > stage.max_failures):
                    return HomotopyResult(sol, False, trail, f"{label} failed at t = {t_new:.4g}: {sol.message}")
                dt /= 2
        for n, v in _point(stage, values, 1.0).items():
            p[idx[n]] = v
    return HomotopyResult(sol, True, trail, "converged", p)
