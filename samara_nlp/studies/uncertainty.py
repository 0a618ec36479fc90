"""Propagating the uncertainty of assumed values to the outputs.

A case file may give an ``assumed:`` value a ``range: [low, high]``
(uniform over the range), an ``sd:`` (normal about the value), or both (a
normal truncated to the range). :func:`with_uncertainty` adds the same from
the command line (``--range NAME=LO:HI``, ``--sd NAME=SD``).

Two estimates, side by side:

* **linearised**, from the exact sensitivities at the nominal solution:
  ``y ~ y0 + sum_i dy/dp_i (p_i - p0_i)``, so the mean is
  ``y0 + sum_i dy/dp_i (E[p_i] - p0_i)`` (the nominal output when every
  range is centred on its value) and ``sd = sqrt(sum_i (dy/dp_i sd_i)^2)``
  with ``sd_i = (hi - lo) / sqrt(12)`` for a uniform range. Its percentiles
  are those of the linear model: exact for normal inputs, otherwise from
  2^16 Latin-hypercube draws of the linear model (cheap: no solves).
* **sampled**: a Latin hypercube (``scipy.stats.qmc``, optimised for low
  discrepancy up to 2000 samples) over the uncertain parameters, solved by
  :func:`samara_nlp.studies.sweep.sweep`, each sample warm-started from its nearest
  converged neighbour (the nominal equilibrium first). Unconverged samples, and draws of a normal outside
  the parameter's physical bounds, are counted and left out of every
  statistic.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import stats

from ..core.case import CaseError, read_value
from .. import build
from ..solve import solve
from .sampling import OPTIMISE_LIMIT
from .sampling import latin_hypercube as _lhs
from .sensitivity import UnconvergedError, derivatives
from . import sweep as sweeps
from .sweep import parameter_columns
from ..core.limits import distinct
from .sweep.grid import split_range
from ..core.units import UnitError, to_si

PERCENTILES = (5, 50, 95)
LINEAR_DRAWS = 2 ** 16


@dataclass(frozen=True)
class Uncertain:
    """One uncertain parameter (SI)."""

    name: str
    nominal: float
    distribution: str            # "uniform" | "normal" | "truncated normal"
    low: float | None
    high: float | None
    sd_given: float | None       # the case's sd (normal); None for a uniform range
    unit: str = ""
    kind: str = "assumed"
    provenance: str = ""
    spec: object = None          # the model's ParamSpec (physical bounds)

    def inside(self, v) -> np.ndarray:
        """Whether values lie within the parameter's physical bounds."""
        v = np.asarray(v, float)
        ok = np.isfinite(v)
        ps = self.spec
        if ps is not None and ps.min is not None:
            ok &= (v >= ps.min) if ps.min_inclusive else (v > ps.min)
        if ps is not None and ps.max is not None:
            ok &= (v <= ps.max) if ps.max_inclusive else (v < ps.max)
        return ok

    @property
    def _dist(self):
        if self.distribution == "uniform":
            return stats.uniform(loc=self.low, scale=self.high - self.low)
        if self.distribution == "normal":
            return stats.norm(loc=self.nominal, scale=self.sd_given)
        a, b = (self.low - self.nominal) / self.sd_given, (self.high - self.nominal) / self.sd_given
        return stats.truncnorm(a, b, loc=self.nominal, scale=self.sd_given)

    @property
    def mean(self) -> float:
        return float(self._dist.mean())

    @property
    def sd(self) -> float:
        """Standard deviation; (hi - lo)/sqrt(12) for a uniform range."""
        if self.distribution == "uniform":
            return (self.high - self.low) / math.sqrt(12.0)
        return float(self._dist.std())

    def ppf(self, u):
        return self._dist.ppf(u)

    def describe(self) -> dict:
        return {"parameter": self.name, "distribution": self.distribution, "nominal": self.nominal,
                "low": self.low, "high": self.high, "sd": self.sd, "mean": self.mean, "unit": self.unit,
                "kind": self.kind, "provenance": self.provenance}


# ----------------------------------------------------------------------------
_LEFT_OUT: set = set()      # (case, parameter) whose range was said to be left out (said once)


def uncertain_parameters(case, system=None) -> list[Uncertain]:
    """The parameters of ``case`` that carry a ``range:`` or an ``sd:``, in
    the order of the case. With ``system``, each must be one of its
    parameters (a structural one, such as a mesh count, cannot vary)."""
    out = []
    for name, prm in case.parameters.items():
        if prm.range is None and prm.sd is None:
            continue
        ps = case.spec.parameter(name)
        if system is not None and name not in system.p_names:
            if ps is not None and not ps.structural:    # an initial state of `simulate` (release.*): the
                if (case.where, name) not in _LEFT_OUT:     # equilibrium does not depend on it (every drop case
                    import logging                          # was refused, its release ranges called structural)

                    _LEFT_OUT.add((case.where, name))
                    logging.getLogger(__name__).warning("%s: parameters.%s: its range is left out: the equilibrium "
                                                        "does not depend on it", case.where, name)
                continue
            raise CaseError(case.where, f"parameters.{name}",
                            "a parameter that can vary without rebuilding the model; this one is structural, "
                            "so it cannot be given a range or an sd")
        lo, hi = prm.range if prm.range is not None else (None, None)
        if prm.sd is not None:
            dist = "normal" if prm.range is None else "truncated normal"
        else:
            dist = "uniform"
        out.append(Uncertain(name, prm.value, dist, lo, hi, prm.sd, prm.unit, prm.kind, prm.provenance, ps))
    return out


def require_uncertain(case, system=None) -> list[Uncertain]:
    """:func:`uncertain_parameters`, or a :class:`CaseError` naming what is missing."""
    params = uncertain_parameters(case, system)
    if not params:
        assumed = [n for n, p in case.parameters.items() if p.assumed]
        which = (f"assumed without one: {', '.join(assumed)}" if assumed else "the case has no assumed values")
        raise CaseError(case.where, None, f"nothing to propagate: no parameter gives a 'range: [low, high]' or an "
                        f"'sd:' ({which}); add them to the case, or give them here with --range NAME=LO:HI "
                        "or --sd NAME=SD (units as in --set)")
    return params


def parse_range(text: str, origin="range"):
    """``"NAME=LO:HI"`` -> ``(name, lo_text, hi_text)``. A unit written
    only after HI applies to both (``mass=0.3:0.4 g``)."""
    return split_range(text, origin, "NAME=LO:HI", 'air_density="1.1 kg/m^3:1.3 kg/m^3"')


def with_uncertainty(case, ranges=None, sds=None, *, origin="range", sd_origin="sd"):
    """A copy of ``case`` with ranges and standard deviations given outside
    the case file. ``ranges``: ``{name: (lo, hi)}`` (values with units, as
    ``--set`` takes them; or strings ``"NAME=LO:HI"`` in a list); ``sds``:
    ``{name: sd}``. A parameter keeps its kind and provenance; a ``--range``
    replaces a file's ``sd:`` and the other way round."""
    if isinstance(ranges, (list, tuple)):
        ranges = _once(((n, (lo, hi)) for n, lo, hi in map(lambda t: parse_range(t, origin), ranges)), origin)
    if isinstance(sds, (list, tuple)):
        parsed = []
        for t in sds:
            if "=" not in t:
                raise CaseError(sd_origin, t, 'NAME=SD, for example mass="0.01 g"')
            k, v = (s.strip() for s in t.split("=", 1))
            parsed.append((k, v.strip("\"'")))
        sds = _once(parsed, sd_origin)
    ranges, sds = dict(ranges or {}), dict(sds or {})
    if not ranges and not sds:
        return case
    new = dataclasses.replace(case)
    new.parameters = dict(case.parameters)
    for name, (lo_raw, hi_raw) in ranges.items():
        ps = _spec(case, name, origin)
        lo, _ = read_value(ps, lo_raw, origin, f"{name} (low)")
        hi, _ = read_value(ps, hi_raw, origin, f"{name} (high)")
        if not (lo < hi and distinct(lo, hi)):
            raise CaseError(origin, name, f"LO < HI; got {lo_raw!r}:{hi_raw!r}")
        value = float(new.parameters[name].value)
        if not lo <= value <= hi:      # as a case file's range: it holds the value (0.30:0.34 g about 0.35 g ran)
            raise CaseError(origin, name, f"a range that holds the case's value ({value:g} SI is outside "
                            f"{lo_raw}:{hi_raw}); move the value with --set")
        new.parameters[name] = dataclasses.replace(new.parameters[name], range=(lo, hi), sd=None)
    for name, raw in sds.items():
        ps = _spec(case, name, sd_origin)
        try:
            sd, _ = to_si(raw, ps.unit)
        except UnitError as exc:
            raise CaseError(sd_origin, name, f"a standard deviation with a unit of {ps.unit or 'none'}; got {exc}") from None
        if not sd > 0:
            raise CaseError(sd_origin, name, "a positive standard deviation")
        from ..core.case import MAX_MAGNITUDE, MIN_MAGNITUDE

        if not MIN_MAGNITUDE <= sd <= MAX_MAGNITUDE:     # as a case file's sd: ("1e-320 g" was sampled from)
            raise CaseError(sd_origin, name, f"a standard deviation of magnitude {MIN_MAGNITUDE:g} to "
                            f"{MAX_MAGNITUDE:g} in SI units, not {sd:.3g} {ps.unit}".rstrip())
        # both on the command line: a normal truncated to the range
        rng = new.parameters[name].range if name in ranges else None
        new.parameters[name] = dataclasses.replace(new.parameters[name], sd=sd, range=rng)
    return new


def _spec(case, name, origin):
    ps = case.spec.parameter(name)
    if ps is None or name not in case.parameters:
        known = ", ".join(case.parameters)
        raise CaseError(origin, name, f"a parameter of case '{case.name}' (known: {known})")
    if ps.needed is not None and not ps.needed(case.options):
        shown = ", ".join(f"{k}: {v}" for k, v in sorted(case.options.items())) or "the defaults"
        raise CaseError(origin, name, f"a parameter the case's options use; {name} is not used with {shown}")
    if ps.structural:
        raise CaseError(origin, name, "a parameter that can vary without rebuilding the model (this one is structural)")
    return ps


def _once(pairs, origin):
    """{name: value} of (name, value) pairs, each name once (a second --range or --sd for one
    parameter was taken silently, the last one counting)."""
    out = {}
    for name, value in pairs:
        if name in out:
            raise CaseError(origin, name, "one range (or sd) per parameter; this one is given twice")
        out[name] = value
    return out


# ----------------------------------------------------------------------------
def latin_hypercube(params, n: int, seed=0, *, optimise: bool | None = None) -> pd.DataFrame:
    """``n`` Latin-hypercube samples of the uncertain parameters (SI), optimised for low
    discrepancy up to :data:`~samara_nlp.studies.sampling.OPTIMISE_LIMIT` samples by default."""
    if n < 1:
        raise ValueError("at least one sample")
    return _lhs(params, n, seed, optimise=(n <= OPTIMISE_LIMIT) if optimise is None else optimise)


def _linear_model(system, solution, params, outputs):
    """(outputs, y0, G = dy/dp over the uncertain parameters, p0) at the solution (exact)."""
    _, dydp = derivatives(system, solution)
    outs = list(system.y_names) if outputs is None else list(outputs)
    yi = [system.y_names.index(o) for o in outs]
    pj = [system.p_index(q.name) for q in params]
    G = dydp[np.ix_(yi, pj)]
    y0 = np.asarray(system.outputs(solution.x_vec, solution.p_vec), float).reshape(-1)[yi]
    p0 = np.asarray(solution.p_vec, float)[pj]
    return outs, y0, G, p0


def linear_covariance(system, solution, params, *, outputs=None) -> pd.DataFrame:
    """The linearised covariance of the outputs, ``G diag(sd_i^2) G^T`` (the inputs independent, as
    they are sampled): an output x output table, for the uncertainty ellipse of two outputs."""
    outs, _, G, _ = _linear_model(system, solution, params, outputs)
    sd = np.array([q.sd for q in params])
    C = (G * sd[None, :] ** 2) @ G.T
    return pd.DataFrame(C, index=outs, columns=outs)


def range_width(q) -> float:
    """The width an input's effect is measured over: its range ``hi - lo``, or 4 sd (+-2 sd) for a
    normal without one."""
    if q.low is not None and q.high is not None:
        return float(q.high - q.low)
    return 4.0 * q.sd


def linearised(system, solution, params, *, outputs=None, seed=0):
    """Linearised propagation: ``(statistics, contributions)``.

    ``statistics``: one row per output with ``nominal``, ``mean``, ``sd``
    and ``p5``, ``p50``, ``p95``. ``contributions``: one row per (output,
    parameter), ranked within each output (``rank`` 1 = largest), with ``sd``
    (= |dy/dp_i| sd_i), ``share`` of the variance and ``change_over_range``
    (``dy/dp_i`` times the input's :func:`range_width`: the linearised change of the output as the
    input crosses its whole range, signed; the ranking normalised by each input's range, which
    orders as ``share`` for uniform ranges).
    """
    outs, y0, G, p0 = _linear_model(system, solution, params, outputs)
    mu = np.array([q.mean for q in params])
    sd = np.array([q.sd for q in params])
    mean = y0 + G @ (mu - p0)
    parts = np.abs(G) * sd
    var = np.sum(parts ** 2, axis=1)
    ysd = np.sqrt(var)
    if all(q.distribution == "normal" for q in params):
        z = stats.norm.ppf(np.array(PERCENTILES) / 100.0)
        pct = mean[:, None] + ysd[:, None] * z[None, :]
    else:  # percentiles of the linear model of non-normal inputs, by cheap sampling
        draws = latin_hypercube(params, LINEAR_DRAWS, seed=np.random.default_rng(seed).integers(2 ** 31),
                                optimise=False).to_numpy()
        ylin = y0[None, :] + (draws - p0[None, :]) @ G.T
        pct = np.percentile(ylin, PERCENTILES, axis=0).T
    st = pd.DataFrame({"output": outs, "nominal": y0, "mean": mean, "sd": ysd})
    for k, q in enumerate(PERCENTILES):
        st[f"p{q}"] = pct[:, k]
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.where(var[:, None] > 0, parts ** 2 / np.where(var[:, None] > 0, var[:, None], 1.0), 0.0)
    width = np.array([range_width(q) for q in params])
    contrib = pd.DataFrame({
        "output": np.repeat(outs, len(params)), "parameter": [q.name for q in params] * len(outs),
        "derivative": G.reshape(-1), "sd": parts.reshape(-1), "share": share.reshape(-1),
        "change_over_range": (G * width[None, :]).reshape(-1)})
    contrib = contrib.sort_values(["output", "share"], ascending=[True, False], kind="stable")
    order = {o: i for i, o in enumerate(outs)}
    contrib = contrib.sort_values("output", key=lambda s: s.map(order), kind="stable").reset_index(drop=True)
    contrib.insert(2, "rank", contrib.groupby("output", sort=False).cumcount() + 1)
    return st, contrib


# ----------------------------------------------------------------------------
def solve_samples(case, samples: pd.DataFrame, *, workers: int = 1, params=None, system=None,
                  progress=None, start=None):
    """Solve one equilibrium per row of ``samples`` (columns: parameter names,
    SI) with :func:`samara_nlp.studies.sweep.sweep`: each sample reached on the case's
    branch from its equilibrium (``start``: the unknowns of a chosen one, a root of several) by
    branch-true steps between neighbouring samples; a
    sample beyond a fold is not converged (columns ``branch``, ``stable``).

    Returns ``(table, backend)``: one row per sample, ``sample`` (its
    index), each parameter in SI with its unit in the name (``mass_kg``),
    ``inside_bounds`` (false for a draw outside a parameter's physical
    bounds, which is not solved), ``converged``, ``iterations``, ``method``
    (how the sweep reached it), ``reason`` (why not; empty when converged)
    and one column per output (NaN unless converged): the naming rule of
    :mod:`samara_nlp.core.names`, as the sweep's rows."""
    table = samples.reset_index(drop=True).copy()
    inside = np.ones(len(table), bool)
    for q in params or []:
        inside &= q.inside(table[q.name].to_numpy(float))
    reason = np.where(inside, "", "outside the parameter's bounds").astype(object)
    if case.spec.check is not None:
        # values each in bounds but impossible together (ModelSpec.check): left out as a draw outside its
        # bounds is, and said (the shipped airplane's own ranges give 6 % of such bodies, solved and averaged)
        from ..core.case import check_at
        from ..core.errors import CaseError

        cols = [str(c) for c in table.columns]
        for i in np.flatnonzero(inside):
            try:
                check_at(case, {c: table.at[i, c] for c in cols}, "a sample")
            except CaseError as exc:
                inside[i] = False
                reason[i] = f"an impossible body: {exc}"
    y_names = list((system or build(case)).y_names)
    converged = np.zeros(len(table), bool)
    iterations = np.zeros(len(table), int)
    method = np.full(len(table), "", dtype=object)
    branch = np.full(len(table), "", dtype=object)
    stable = np.full(len(table), None, dtype=object)
    Y = np.full((len(table), len(y_names)), np.nan)
    backend = "none (no sample inside the bounds)"
    interrupted = False
    if inside.any():
        res = sweeps.sweep(case, samples=table[inside].reset_index(drop=True), workers=workers,
                    progress=None if progress is None else
                    (lambda st, d, t, note="": progress("uncertainty samples", d, t, note)), partial=True,
                    start=None if start is None else tuple(np.asarray(start, float)))
        interrupted = bool(res.attrs.get("summary", {}).get("interrupted"))
        if interrupted:
            reason[inside] = "not solved: interrupted"
        rows = np.flatnonzero(inside)[res["point"].to_numpy(int)]
        ok = res["converged"].to_numpy(bool)
        converged[rows] = ok
        iterations[rows] = res["iterations"].to_numpy(int)
        reason[rows] = res["reason"].to_numpy(object)
        method[rows] = res["method"].to_numpy(object)
        branch[rows] = res["branch"].to_numpy(object)
        stable[rows] = [None if v is pd.NA or v is None else bool(v) for v in res["stable"].astype(object)]
        Y[rows[ok]] = res.loc[ok, y_names].to_numpy(float)
        n = res.attrs.get("summary", {}).get("workers", workers)
        backend = f"samara_nlp.studies.sweep, {n} worker{'s' if n != 1 else ''}"
    table = table.rename(columns=parameter_columns(case.spec, [str(c) for c in table.columns]))
    table.insert(0, "sample", np.arange(len(table)))
    table["inside_bounds"] = inside
    table["converged"] = converged
    table["iterations"] = iterations
    table["method"] = method
    table["reason"] = reason
    # every sample is reached on the case's branch from its equilibrium (the sweep's rule): a sample beyond
    # a fold is not converged, never another root; its stability by the model's criterion
    table["branch"] = branch
    table["stable"] = pd.array(list(stable), dtype="boolean")
    for k, o in enumerate(y_names):
        table[o] = Y[:, k]
    table.attrs["interrupted"] = interrupted
    return table, backend


def sampled_statistics(table: pd.DataFrame, outputs) -> pd.DataFrame:
    """mean, sd (ddof 1) and percentiles of each output over the converged samples."""
    ok = table[table["converged"].astype(bool)]
    rows = []
    for o in outputs:
        v = ok[o].to_numpy(float)
        row = {"output": o, "n": int(v.size),
               "mean": float(np.mean(v)) if v.size else np.nan,
               "sd": float(np.std(v, ddof=1)) if v.size > 1 else np.nan}
        for q, val in zip(PERCENTILES, np.percentile(v, PERCENTILES) if v.size else [np.nan] * 3):
            row[f"p{q}"] = float(val)
        rows.append(row)
    return pd.DataFrame(rows)


# ----------------------------------------------------------------------------
@dataclass
class UncertaintyResult:
    """Both estimates for one case. ``table``: one row per output, the
    linearised (``linear_*``) and sampled (``sampled_*``) statistics side by
    side; ``contributions``: each parameter's share of the linearised
    variance; ``samples``: every sample with its status and outputs."""

    case: object
    system: object
    nominal: object
    parameters: list
    outputs: list
    table: pd.DataFrame
    linear: pd.DataFrame
    sampled: pd.DataFrame
    contributions: pd.DataFrame
    samples: pd.DataFrame
    seed: int
    backend: str
    seconds: dict = field(default_factory=dict)
    interrupted: bool = False         # a Ctrl-C stopped the sampling: the statistics are of the samples solved
    covariance: pd.DataFrame | None = None   # linearised, output x output (:func:`linear_covariance`)
    chosen: object = None             # the root followed (:class:`~samara_nlp.studies.sensitivity.ChosenRoot`)

    def sigmas(self, point: dict) -> dict:
        """Where ``point`` (``{output: value}``) falls in the linearised band: each output's
        ``(value - mean) / sd`` and, for all of them together, the Mahalanobis distance under the
        linearised covariance (``"joint"``; the number of sd along the worst direction)."""
        lin = self.linear.set_index("output")
        keys = list(point)
        d = np.array([point[k] - lin.loc[k, "mean"] for k in keys], float)
        out = {k: float(d[i] / lin.loc[k, "sd"]) if lin.loc[k, "sd"] > 0 else math.inf * np.sign(d[i])
               for i, k in enumerate(keys)}
        C = self.covariance.loc[keys, keys].to_numpy(float)
        try:
            out["joint"] = float(math.sqrt(max(d @ np.linalg.solve(C, d), 0.0)))
        except np.linalg.LinAlgError:
            out["joint"] = math.nan
        return out

    @property
    def n_samples(self) -> int:
        return len(self.samples)

    @property
    def n_converged(self) -> int:
        return int(self.samples["converged"].astype(bool).sum())

    @property
    def n_unconverged(self) -> int:
        s = self.samples
        return int((s["inside_bounds"].astype(bool) & ~s["converged"].astype(bool)).sum())

    @property
    def n_outside(self) -> int:
        return int((~self.samples["inside_bounds"].astype(bool)).sum())

    @property
    def n_impossible(self) -> int:
        """Samples inside every parameter's bounds but impossible together (left out, as those outside)."""
        return int(self.samples["reason"].astype(str).str.startswith("an impossible body").sum())


def uncertainty(case, *, samples: int = 100, seed: int = 0, outputs=None, workers: int = 1,
                system=None, nominal=None, progress=None, root: int | None = None,
                near: dict | None = None, chosen=None) -> UncertaintyResult:
    """Linearised and sampled propagation of the case's ranges and sds.

    Raises :class:`CaseError` if the case has no ``range:``/``sd:`` entries
    and :class:`~samara_nlp.sensitivity.UnconvergedError` if the nominal
    solve does not converge. ``samples=0`` gives the linearised estimate only.
    ``progress``: a callback ``(stage, done, total, note)`` counting the
    samples solved (:mod:`samara_nlp.core.progress`).
    ``root`` (1-based, the order of ``samara roots``) or ``near`` (``{output or unknown: value}``):
    the study of one equilibrium of several (:func:`~samara_nlp.studies.sensitivity.chosen_root`, or
    ``chosen``, its result, found already): the nominal is that root and every sample is reached on its
    branch from it; ``chosen`` on the result says which.
    """
    t0 = time.perf_counter()
    system = build(case) if system is None else system
    params = require_uncertain(case, system)
    outs = list(system.y_names) if outputs is None else list(outputs)
    bad = [o for o in outs if o not in system.y_names]
    if bad:
        raise CaseError("outputs", bad[0], f"an output of model '{case.model}' (known: {', '.join(system.y_names)})")
    start = None
    if chosen is None and (root is not None or near is not None):
        from .sensitivity import chosen_root

        chosen = chosen_root(system, root=root, near=near, progress=progress)
    if chosen is not None:
        nominal = chosen.solution
        start = np.asarray(nominal.x_vec, float)
    if nominal is None:
        nominal = solve(system)
    if not nominal.converged:
        raise UnconvergedError(nominal, "uncertainty")
    t1 = time.perf_counter()
    lin, contrib = linearised(system, nominal, params, outputs=outs, seed=seed)
    cov = linear_covariance(system, nominal, params, outputs=outs)
    t2 = time.perf_counter()
    if samples:
        pts = latin_hypercube(params, samples, seed=seed)
        table, backend = solve_samples(case, pts, workers=workers, params=params, system=system,
                                       progress=progress, start=start)
        smp = sampled_statistics(table, outs)
    else:
        cols = parameter_columns(case.spec, [q.name for q in params])
        table = pd.DataFrame(columns=["sample"] + [cols[q.name] for q in params] + [
            "inside_bounds", "converged", "iterations", "method", "reason"] + list(system.y_names))
        backend = "none"
        smp = sampled_statistics(table, outs)
    t3 = time.perf_counter()
    side = pd.DataFrame({"output": outs, "nominal": lin["nominal"].to_numpy()})
    for col in ("mean", "sd") + tuple(f"p{q}" for q in PERCENTILES):
        side[f"linear_{col}"] = lin[col].to_numpy()
    for col in ("mean", "sd") + tuple(f"p{q}" for q in PERCENTILES):
        side[f"sampled_{col}"] = smp[col].to_numpy()
    side["n_converged"] = smp["n"].to_numpy()
    return UncertaintyResult(case, system, nominal, params, outs, side, lin, smp, contrib, table, seed, backend,
                             {"nominal": t1 - t0, "linearised": t2 - t1, "sampled": t3 - t2},
                             interrupted=bool(table.attrs.get("interrupted")), covariance=cov, chosen=chosen)


__all__ = ["Uncertain", "uncertain_parameters", "require_uncertain", "with_uncertainty", "parse_range",
           "latin_hypercube", "linearised", "linear_covariance", "range_width", "solve_samples", "sampled_statistics", "uncertainty",
           "UncertaintyResult", "PERCENTILES"]
