"""Pseudo-arclength continuation of r(x, p) = 0 with fold and branch-point detection.

The path is followed by the engine's one path follower
(:func:`samara_nlp.numerics.arclength.follow`: Keller's predictor-corrector
with exact bordered Jacobians, step control, exact landing on the bounds);
this module adds, between every two accepted points,

* folds: sign change of the p-component of the tangent;
* simple branch points: sign change of ``det [[J, Jp], [t^T]]`` (its sign,
  from the LU, is invariant under the consistent orientation everywhere
  except at branch points, Allgower & Georg 1990, Sec. 8.1);
* Hopf points (with ``stability="eigenvalues"``): sign change of the
  bialternate-product test function with a complex critical pair
  (:mod:`.hopf`);

each located by Newton on its extended system (:mod:`.locate`), and the
recorded indicators and stability of every point.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..numerics.arclength import Entry, PathError, PathOptions, first_tangent, follow, problems, start_point, unit
from ..numerics.spectrum import as_mass, eigenvalues, hopf_test, stability as spectral_stability
from .branch import Branch, SpecialPoint, make_table, state_columns
from .hopf import is_hopf_bracket, locate_hopf
from .locate import bp_nullspace, fold_left_null, locate_branch_point, locate_fold, stability_of

ContinuationError = PathError
_Entry = Entry
_unit = unit


@dataclass(frozen=True)
class ContinuationOptions(PathOptions):
    """Options of :func:`trace`: the path follower's (:class:`~samara_nlp.numerics.arclength.PathOptions`:
    ``ds``, ``ds_min``, ``ds_max``, ``max_steps``, ``tol``, the corrector, the metric and the nominal
    values of the step control) and ``direction`` (+1/-1: increasing or decreasing p at the start),
    ``detect``/``locate`` (special points), ``start_max_iter`` (Newton at the start)."""

    direction: int = +1
    detect: bool = True
    locate: bool = True
    start_max_iter: int = 50

    def __post_init__(self):
        super().__post_init__()
        if self.direction not in (1, -1) or isinstance(self.direction, bool):
            raise ValueError(f"direction must be +1 or -1, not {self.direction!r}")
        if isinstance(self.start_max_iter, bool) or not isinstance(self.start_max_iter, int) \
                or self.start_max_iter < 1:
            raise ValueError(f"start_max_iter must be a whole number >= 1, not {self.start_max_iter!r}")


def trace(F, x0, p0, p_min, p_max, options: ContinuationOptions | None = None, *, record=None, stability=None,
          x_scale=None, r_scale=None, x_names=None, tangent=None, mass=None, progress=None, stop_when=None,
          r_names=None, p_text=None, **overrides) -> Branch:
    """Trace the branch of ``F(x, p) = 0`` through ``(x0, p0)`` by pseudo-arclength continuation.

    ``F`` is a CasADi Function ``(x[n], p) -> r[n]``. ``options``
    (:class:`ContinuationOptions`; any of its fields may also be given as a
    keyword, e.g. ``ds_max=1.0``) says how to step. The first point is
    converged by Newton at fixed ``p0`` (``ContinuationError`` names the worst
    residual indices if it fails). ``direction`` (+1/-1) picks increasing or
    decreasing p at the start, unless ``tangent`` (x-part, p) is given.
    Tracing stops at ``max_steps`` accepted steps, on landing exactly on
    ``p_min``/``p_max``, when a closed loop returns to the start, or when the
    step falls below ``ds_min``, or on an interrupt (Ctrl-C), keeping the
    points traced so far (``Branch.stop_reason`` says which).

    ``tol`` bounds ``|r / r_scale|_inf`` at every reported point. Arclength is
    measured in ``(x / x_scale, p)`` with the options' ``metric``. ``record(x, p) -> dict`` adds scalar
    columns; ``stability`` is None, ``"eigenvalues"`` (M x' = F; stable iff all
    finite eigenvalues of ``dF/dx v = lambda M v`` have negative real part;
    ``n_unstable`` counts the others, ``hopf_test`` is the Hopf test function,
    and Hopf points are detected and located) or a callable ``(x, p) -> bool``.
    ``mass`` is the diagonal of M (a vector or a diagonal matrix; default the
    identity: x' = F). ``predictor`` is ``"quadratic"``
    (tangent plus curvature estimated from the last two tangents) or
    ``"tangent"`` (Keller's Euler predictor). ``detect``/``locate`` switch
    special-point detection and their Newton location off.
    ``progress(p, steps)`` is called before every step (for a progress bar);
    ``r_names`` and ``p_text`` (the start's parameter as its user knows it) name the equations and the
    value in the start point's failure.
    ``stop_when(x, p)`` may return a reason to stop after an accepted point
    (e.g. the branch running off to infinity), which becomes the stop reason.
    """
    opts = (options if options is not None else ContinuationOptions()).with_(**overrides)
    direction, tol, detect, locate = opts.direction, opts.tol, opts.detect, opts.locate
    t_start = time.perf_counter()
    if not p_min <= p0 <= p_max:
        raise ValueError(f"p0 = {p0} lies outside [p_min, p_max] = [{p_min}, {p_max}]")
    prob = problems.get(F, x_scale, r_scale)
    c0 = dict(prob.counters)
    n = prob.n
    names = state_columns(n, x_names)
    mass = as_mass(mass, n)
    if mass is not None and stability != "eigenvalues":
        raise ValueError("a mass matrix is used by stability='eigenvalues' only")

    u, it0 = start_point(prob, x0, p0, tol, opts.start_max_iter, r_names, p_text)
    y = np.concatenate([u, [float(p0)]])
    t, lu, tau, nz = first_tangent(prob, u, float(p0), tangent, direction)
    extras = _Extras(prob, record, stability, mass)
    first = Entry(y, t, dict(p=float(y[n]), step=0, ds=0.0, corrector_iterations=it0, label="start",
                             **extras(y, nz)), lu, tau, nz)
    specials = []

    def row(yc, nzc, step, ds_used, itc, label):
        return dict(p=float(yc[n]), step=step, ds=ds_used, corrector_iterations=itc, label=label,
                    **extras(yc, nzc))

    halt = {}

    def on_step(cur, new, step):
        if stop_when is not None and not halt:
            why = stop_when(prob.x_of(new.y), float(new.y[n]))
            if why:
                halt["reason"] = why
        if not detect:
            return []
        inserted = []
        for sp_, entry in _detect(prob, cur, new, tol, locate, step, extras):
            specials.append(sp_)
            if entry is not None:
                inserted.append(entry)
        return inserted

    entries, stop, fstats = follow(prob, first, p_min, p_max, opts, row=row, on_step=on_step,
                                   progress=None if progress is None else (lambda y, k: progress(float(y[n]), k)),
                                   halt=halt)
    if halt:
        stop = halt["reason"]
    xs = np.array([prob.x_of(e.y) for e in entries])
    rows = [e.row for e in entries]
    where = {id(e): i for i, e in enumerate(entries)}
    for s_ in specials:
        s_.index = where.get(id(s_.extra.pop("_entry", None)), -1)
    table = make_table(rows, xs, names)
    tangents = np.array([prob.tangent_to_user(e.t) for e in entries])
    c1 = prob.counters
    stats = {k: c1[k] - c0[k] for k in c1}
    stats.update(steps=fstats["steps"], rejected_steps=fstats["rejected_steps"],
                 elapsed_s=time.perf_counter() - t_start, linear_solver="superlu" if prob.sparse else "lapack",
                 arclength=fstats["arclength"], final_ds=fstats["final_ds"])
    meta = dict(F=F, x_scale=x_scale, r_scale=r_scale, tol=tol, mass=mass, options=opts)
    return Branch(table, xs, tangents, specials, stop, stats, meta=meta)


class _Extras:
    """Recorded indicators and stability columns for one point."""

    def __init__(self, prob, record, stability, mass=None):
        self.prob, self.record, self.stability, self.mass = prob, record, stability, mass
        self.hopf = stability == "eigenvalues"
        self._spectra = {}

    def spectrum(self, y, nz=None):
        """Finite eigenvalues at the scaled point y (cached for the few latest points)."""
        key = y.tobytes()
        ev = self._spectra.get(key)
        if ev is None:
            n = self.prob.n
            if nz is None:
                _, nz = self.prob.residual_jac(y[:n], y[n])
            ev = eigenvalues(self.prob.jac_x_unscaled(nz), self.mass)
            if len(self._spectra) > 8:
                self._spectra.pop(next(iter(self._spectra)))
            self._spectra[key] = ev
        return ev

    def hopf_value(self, entry):
        if entry.row is not None and "hopf_test" in entry.row:
            return entry.row["hopf_test"]
        return hopf_test(self.spectrum(entry.y, entry.nz))

    def __call__(self, y, nz):
        prob = self.prob
        out = {}
        x, p = prob.x_of(y), float(y[prob.n])
        if self.record is not None:
            d = self.record(x, p)
            if not isinstance(d, dict):
                raise TypeError("record(x, p) must return a dict of scalars")
            out.update({k: float(v) for k, v in d.items()})
        if self.stability == "eigenvalues":
            ev = self.spectrum(y, nz)
            out["stable"], out["n_unstable"] = spectral_stability(ev)
            out["hopf_test"] = hopf_test(ev)
            return out
        st = stability_of(prob, self.stability, x, p, nz)
        if st is not None:
            out["stable"] = st[0]
            if st[1] is not None:
                out["n_unstable"] = st[1]
        return out


def _detect(prob, A, B, tol, locate, step, extras):
    """Special points between consecutive entries A and B: [(SpecialPoint, new _Entry or None)], in order."""
    n = prob.n
    found = []
    if A.t[n] * B.t[n] < 0:
        found.append(_fold_point(prob, A, B, tol, locate, step, extras))
    if A.tau * B.tau < 0:
        found.append(_bp_point(prob, A, B, tol, locate, step, extras))
    if extras.hopf:
        hA, hB = extras.hopf_value(A), extras.hopf_value(B)
        if hA * hB < 0 and is_hopf_bracket(prob, A.y, B.y, hA, hB, extras.mass):
            found.append(_hopf_point(prob, A, B, hA, hB, tol, locate, step, extras))
    found.sort(key=lambda f: f[2])
    return [(f[0], f[1]) for f in found]


def _hopf_point(prob, A, B, hA, hB, tol, locate, step, extras):
    n = prob.n
    loc = locate_hopf(prob, A.y, B.y, hA, hB, extras.mass, tol=tol) if locate else None
    if loc is None:
        return _unlocated(prob, "hopf", A if abs(hA) <= abs(hB) else B, A, B, (float(hA), float(hB)))
    y, omega, v1, v2, it, dp, res = loc
    t = _unit(A.t + B.t)
    _, nz = prob.residual_jac(y[:n], y[n])
    q = (v1 + 1j * v2) * prob.xs                  # the critical eigenvector in the user's coordinates
    q = q / np.linalg.norm(q)
    sp_ = SpecialPoint("hopf", float(y[n]), prob.x_of(y), True, dp, tangent=prob.tangent_to_user(t),
                       test_values=(float(hA), float(hB)), residual_norm=res, iterations=it,
                       extra={"omega": omega, "period": 2 * np.pi / omega, "eigenvector": q})
    row = dict(p=float(y[n]), step=step, ds=float("nan"), corrector_iterations=it, label="hopf",
               **extras(y, nz))
    entry = Entry(y, t, row)
    sp_.extra["_entry"] = entry
    return sp_, entry, _theta(A, B, y)


def _theta(A, B, y):
    d = B.y - A.y
    return float((y - A.y) @ d) / max(float(d @ d), 1e-300)


def _fold_point(prob, A, B, tol, locate, step, extras):
    n = prob.n
    loc = locate_fold(prob, A.y, A.t, B.y, B.t, tol=tol) if locate else None
    tv = (float(A.t[n]), float(B.t[n]))
    if loc is None:
        E = A if abs(A.t[n]) <= abs(B.t[n]) else B
        return _unlocated(prob, "fold", E, A, B, tv)
    y, v, it, dp, res = loc
    if v @ (A.t[:n] + B.t[:n]) < 0:
        v = -v
    t = np.concatenate([_unit(v), [0.0]])
    w = fold_left_null(prob, y, v)
    _, nz = prob.residual_jac(y[:n], y[n])
    sp_ = SpecialPoint("fold", float(y[n]), prob.x_of(y), True, dp, tangent=prob.tangent_to_user(t),
                       null_vector=_unit(v * prob.xs),
                       left_null_vector=None if w is None else _unit(w / prob.rs),
                       test_values=tv, residual_norm=res, iterations=it)
    row = dict(p=float(y[n]), step=step, ds=float("nan"), corrector_iterations=it, label="fold",
               **extras(y, nz))
    entry = Entry(y, t, row)
    sp_.extra["_entry"] = entry
    return sp_, entry, _theta(A, B, y)


def _bp_point(prob, A, B, tol, locate, step, extras):
    n = prob.n
    tv = (float(A.tau), float(B.tau))
    loc = None
    if locate and A.lu is not None and B.lu is not None and not A.lu.singular and not B.lu.singular:
        loc = locate_branch_point(prob, A.y, A.t, A.lu, A.tau, B.y, B.t, B.lu, B.tau, tol=tol)
    if loc is None:
        return _unlocated(prob, "branch_point", A, A, B, tv)
    y, psi, mu, it, dp, res = loc
    t_hint = _unit(A.t + B.t)
    try:
        phi1, phi2 = bp_nullspace(prob, y, psi, t_hint)
        nv = np.array([prob.tangent_to_user(phi1), prob.tangent_to_user(phi2)])
    except ContinuationError:
        nv = None
    _, nz = prob.residual_jac(y[:n], y[n])
    sp_ = SpecialPoint("branch_point", float(y[n]), prob.x_of(y), True, dp,
                       tangent=prob.tangent_to_user(t_hint), left_null_vector=_unit(psi / prob.rs),
                       null_vectors=nv, test_values=tv, residual_norm=res, iterations=it, extra={"mu": mu})
    row = dict(p=float(y[n]), step=step, ds=float("nan"), corrector_iterations=it, label="branch_point",
               **extras(y, nz))
    entry = Entry(y, t_hint, row)
    sp_.extra["_entry"] = entry
    return sp_, entry, _theta(A, B, y)


def _unlocated(prob, kind, E, A, B, tv):
    """A special point that was detected but not located: reported at the converged bracketing point E."""
    n = prob.n
    sp_ = SpecialPoint(kind, float(E.y[n]), prob.x_of(E.y), False, float(abs(B.y[n] - A.y[n])),
                       tangent=prob.tangent_to_user(E.t), test_values=tv)
    sp_.extra["_entry"] = E
    if E.row is not None:
        E.row["label"] = E.row["label"] or kind
    else:
        E.pending = E.pending or kind
    return sp_, None, 0.0 if E is A else 1.0
