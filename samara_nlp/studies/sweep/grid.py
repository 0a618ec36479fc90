"""The sweep's grid language: axes, ranges and samples of case parameters, in SI.

``"mass=0.30 g:0.38 g:9"`` (N points from START to STOP), ``"mass=0.30 g,0.34 g"``
(a list), ``"span=30 mm:45 mm"`` (a range), and Latin-hypercube samples of
ranges. A unit written only after the high end of a range applies to both
(``mass=0.3:0.4 g``). Errors name the argument ``where`` they came from (the
interface passes its option's name) and what was expected.
"""
from __future__ import annotations

import re

import numpy as np
import pandas as pd

from ...core.case import CaseError, read_value
from ...core.limits import MAX_GRID_POINTS, distinct
from ..sampling import latin_hypercube

def parse_grid(text: str, spec, where: str = "grid"):
    """``"mass=0.30 g:0.38 g:9"`` or ``"mass=0.30 g,0.34 g"`` -> (name, SI values).

    ``spec`` is the model's :class:`~samara_nlp.core.spec.ModelSpec` (or a case).
    Bad text raises :class:`CaseError` naming the argument and what was
    expected.
    """
    spec = getattr(spec, "spec", spec)
    name, body = _split_assignment(text, where, "NAME=START:STOP:N (e.g. mass=0.30 g:0.38 g:9) or NAME=V1,V2,...")
    ps = _sweepable(spec, name, where, text)
    if ":" in body:
        parts = [s.strip() for s in body.split(":")]
        if len(parts) != 3 or not all(parts):
            raise CaseError(where, text, "NAME=START:STOP:N with three parts separated by ':' "
                            f"(e.g. {name}=START:STOP:9 with units), or NAME=V1,V2,...")
        try:
            n = int(parts[2])
        except ValueError:
            n = None
        if n is None or str(n) != parts[2].lstrip("+") or n < 1:
            raise CaseError(where, text, f"a whole number of points N >= 1 after the second ':', not {parts[2]!r}")
        if n > MAX_GRID_POINTS:
            raise CaseError(where, text, f"at most {MAX_GRID_POINTS} points in a sweep, not N = {n}")
        lo, _ = read_value(ps, parts[0], where, f"{name} START")
        hi, _ = read_value(ps, parts[1], where, f"{name} STOP")
        if n == 1 and distinct(lo, hi):
            raise CaseError(where, text, "N >= 2 when START and STOP differ (N = 1 gives one point: START = STOP)")
        if n > 1 and not distinct(lo, hi):    # "0.3 g:300 mg:3": one point solved and written N times
            raise CaseError(where, text, f"START and STOP that differ for N = {n} points (START = STOP is one "
                            "point: N = 1)")
        values = np.linspace(lo, hi, n)
    else:
        items = [s.strip() for s in body.split(",")]
        if len(items) > MAX_GRID_POINTS:
            raise CaseError(where, text[:40] + "...", f"at most {MAX_GRID_POINTS} points in a sweep")
        if not all(items):
            raise CaseError(where, text, "NAME=V1,V2,... with a value (and its unit) between the commas")
        values = np.array([read_value(ps, s, where, name)[0] for s in items])
        for k in range(1, len(values)):       # "0.3 g,300 mg": one point solved and written twice
            if any(not distinct(values[k], values[j]) for j in range(k)):
                raise CaseError(where, text, f"each value once ({items[k]!r} is the value of an earlier one)")
    if ps.integer:
        values = _integers(values, where, text)
    return name, values



def split_range(text: str, where: str = "range", form: str = "NAME=LOW:HIGH", example: str = "span=30 mm:45 mm"):
    """``"NAME=LO:HI"`` -> ``(name, lo_text, hi_text)``; a unit written only after HI applies to both."""
    expectation = f"{form}: two values with units separated by one ':' (e.g. {example})"
    name, body = _split_assignment(text, where, expectation)
    parts = [s.strip() for s in body.split(":")]
    if len(parts) != 2 or not all(parts):
        raise CaseError(where, text, expectation)
    lo, hi = parts
    # LOW a bare number and HIGH with a unit: HIGH's unit is LOW's. "100%:120 %" had LOW's glued unit (no
    # space) taken for none: read "100% %", 0.01, exit 0
    m = _NUMBER.match(hi)
    if _NUMBER.fullmatch(lo) and m is not None and hi[m.end():].strip():
        lo = f"{lo} {hi[m.end():].strip()}"
    return name, lo, hi


_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")



def parse_range(text: str, spec, where: str = "range"):
    """``"span=30 mm:45 mm"`` -> (name, (lo, hi)) in SI, lo < hi."""
    spec = getattr(spec, "spec", spec)
    name, lo_t, hi_t = split_range(text, where)
    ps = _sweepable(spec, name, where, text)
    lo, _ = read_value(ps, lo_t, where, f"{name} LOW")
    hi, _ = read_value(ps, hi_t, where, f"{name} HIGH")
    if not (lo < hi and distinct(lo, hi)):
        raise CaseError(where, text, "LOW < HIGH")
    return name, (lo, hi)


def grid_frame(grid: dict, spec) -> tuple[pd.DataFrame, list]:
    """The cartesian product of ``{name: values | "START:STOP:N" | "V1,V2"}``
    (first name slowest), as a table of SI values, and the grid's shape."""
    spec = getattr(spec, "spec", spec)
    if not grid:
        raise CaseError("grid", None, "at least one NAME=START:STOP:N")
    axes = {}
    for name, v in grid.items():
        if isinstance(v, str):
            k, vals = parse_grid(f"{name}={v}", spec)
        else:
            ps = _sweepable(spec, name, "grid", name)
            vals = np.asarray(v, float).reshape(-1)
            if vals.size == 0 or not np.all(np.isfinite(vals)):
                raise CaseError("grid", name, "a non-empty list of finite SI values")
            for x in vals:
                _check_si(ps, float(x), "grid", name)
            if ps.integer:
                vals = _integers(vals, "grid", name)
            k = name
        axes[k] = vals
    shape = [len(v) for v in axes.values()]
    total = int(np.prod([float(n) for n in shape]))
    if total > MAX_GRID_POINTS:
        raise CaseError("grid", " x ".join(map(str, shape)), f"at most {MAX_GRID_POINTS} points in a sweep "
                        f"(this grid has {total})")
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    return pd.DataFrame({k: m.reshape(-1) for k, m in zip(axes, mesh)}), shape


def serpentine_order(shape) -> np.ndarray:
    """Flat (C-order) indices of a grid in reflected mixed-radix Gray order:
    consecutive points differ by one step in one coordinate."""
    shape = [int(s) for s in shape]
    out = []
    for idx in np.ndindex(*shape):
        g, parity = [], 0
        for d, i in enumerate(idx):
            j = i if parity % 2 == 0 else shape[d] - 1 - i
            g.append(j)
            parity += j
        out.append(np.ravel_multi_index(g, shape))
    return np.asarray(out, dtype=int)


def nearest_neighbour_order(u: np.ndarray, start=None) -> np.ndarray:
    """Greedy nearest-neighbour tour through the rows of ``u`` (already
    normalised), beginning at the row nearest ``start`` (default row 0)."""
    u = np.asarray(u, float)
    n = len(u)
    if n == 0:
        return np.zeros(0, dtype=int)
    left = np.ones(n, bool)
    cur = 0 if start is None else int(np.argmin(np.sum((u - start) ** 2, axis=1)))
    order = [cur]
    left[cur] = False
    from ...numerics.interrupt import check as check_stop

    for k in range(n - 1):
        if k % 256 == 0:
            check_stop()     # O(n^2): 100 000 samples take minutes, a Ctrl-C must not wait for them
        d = np.sum((u - u[cur]) ** 2, axis=1)
        d[~left] = np.inf
        cur = int(np.argmin(d))
        order.append(cur)
        left[cur] = False
    return np.asarray(order, dtype=int)


def _samples_frame(samples, spec):
    if not isinstance(samples, pd.DataFrame):
        samples = pd.DataFrame(samples)
    if samples.shape[1] == 0 or len(samples) == 0:
        raise CaseError("samples", None, "a table with one column per parameter and at least one row")
    if len(samples) > MAX_GRID_POINTS:
        raise CaseError("samples", str(len(samples)), f"at most {MAX_GRID_POINTS} points in a sweep")
    for name in samples.columns:
        ps = _sweepable(spec, str(name), "samples", str(name))
        col = samples[name].to_numpy(float)
        if not np.all(np.isfinite(col)):
            raise CaseError("samples", str(name), "finite SI values")
        for x in col:
            _check_si(ps, float(x), "samples", str(name))
        if ps.integer:
            _integers(col, "samples", str(name))
    return samples.astype(float).reset_index(drop=True)


def _split_assignment(text, where, expectation):
    if not isinstance(text, str) or "=" not in text:
        raise CaseError(where, str(text), expectation)
    name, body = text.split("=", 1)
    name, body = name.strip(), body.strip()
    if len(body) >= 2 and body[0] == body[-1] and body[0] in "\"'":
        body = body[1:-1].strip()
    if not name or not body:
        raise CaseError(where, text, expectation)
    return name, body


def _sweepable(spec, name, where, text):
    ps = spec.parameter(name)
    if ps is None:
        if spec.option(name) is not None:
            raise CaseError(where, text, f"a numeric parameter; {name!r} is an option (run one sweep per choice, "
                            f"with --set {name}=...)")
        raise CaseError(where, text, f"a parameter of model '{spec.name}' (known: "
                        f"{', '.join(p.name for p in spec.parameters)})")
    return ps


def _check_si(ps, value, where, key):
    if ps.min is not None and (value < ps.min or (value == ps.min and not ps.min_inclusive)):
        raise CaseError(where, key, f"{ps.expectation()} in SI; got {value!r}")
    if ps.max is not None and (value > ps.max or (value == ps.max and not ps.max_inclusive)):
        raise CaseError(where, key, f"{ps.expectation()} in SI; got {value!r}")


def _integers(values, where, key):
    r = np.round(values)
    if np.any(np.abs(values - r) > 1e-12):
        raise CaseError(where, key, "whole numbers (the parameter is an integer)")
    return r.astype(float)


def _si_text(value, unit):
    return f"{float(value)!r} {unit}".strip()


__all__ = ["parse_grid", "split_range", "parse_range", "latin_hypercube", "grid_frame", "serpentine_order",
           "nearest_neighbour_order"]
