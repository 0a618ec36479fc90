"""Statistics across drops, [samara-dyn] "Statistical analysis": independent
two-group t-tests and one-way ANOVA of a response (transition time,
descent speed, rotation rate, ...) against geometric factors, with effect
sizes.

Groups from a factor: the factor's distinct values when it has at most
``max_levels`` of them (each level a group; the t-test then needs exactly
two, else it splits at the median); a continuous factor is split at its
median for the t-test (values <= median against values above) and into
``bins`` quantile groups for the ANOVA.

Tests: Welch's t-test (unequal variances; Student's with ``equal_var``) with
Cohen's d on the pooled standard deviation and Hedges' g = d (1 - 3 / (4
(n1 + n2) - 9)); one-way ANOVA with eta^2 = SS_between / SS_total and
omega^2 = (SS_b - (k - 1) MS_w) / (SS_t + MS_w). Sums of squares come from
the response less its median (centred); a response without spread (within
and between the groups, or within them), to rounding, gets no test.

Two kinds of input:

- a per-drop table (one row per drop): the tests run on the drops;
- a summary table (one row per configuration: ``<r>_mean_<unit>``,
  ``<r>_std_<unit>``, ``n_drops``, as the Rabault summary): the rows of a
  group are pooled exactly (the pooled mean, and the pooled variance
  sum((n_i - 1) s_i^2 + n_i (m_i - M)^2) / (N - 1)), so the t-test
  (scipy.stats.ttest_ind_from_stats) and the ANOVA (sums of squares from
  the group means, standard deviations and counts) equal those on the
  drops themselves. A population standard deviation (``std_kind="population"``,
  ddof 0, as the Rabault file states) is converted to the sample one by
  sqrt(n / (n - 1)) first.
"""
from __future__ import annotations

import logging

import math
import re
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from ..core.yamlread import listed, shown
from .io import DropDataError

_MEAN = re.compile(r"^(?P<r>.+)_mean(?P<unit>_.+)?$")


@dataclass
class Groups:
    labels: list
    n: np.ndarray
    mean: np.ndarray        # group means less ``centre``: sums of squares from centred data
    sd: np.ndarray          # sample standard deviation (ddof 1)
    how: str
    centre: float = 0.0
    scale: float = 1.0      # the largest |response| of the groups: what "below rounding" is relative to


# a standard deviation below this share of the response's size is rounding (a few units in the last place):
# 1e20 + 2e4 against 1e20 + 4e4 (one ulp apart) gave F = inf, p = 0
ROUNDING = 4 * np.finfo(float).eps


def _pool(n, m, s):
    n, m, s = map(lambda a: np.asarray(a, float), (n, m, s))
    N = n.sum()
    M = float((n * m).sum() / N)
    ss = float(((n - 1) * s ** 2).sum() + (n * (m - M) ** 2).sum())
    return int(N), M, math.sqrt(ss / (N - 1)) if N > 1 else float("nan")


MAX_COUNT = 1e9       # drops in one configuration of a summary


def _numbers(col, where, name, kind="value"):
    """A table column as floats, empty cells NaN (the row is left out and counted); text, infinities,
    magnitudes beyond 1e30, a negative standard deviation, a count that is not a whole number from 1 to 1e9
    are refused by row (text was left out silently; a negative std or 2.5 drops entered the tests)."""
    if col.dtype.kind == "b":       # a Parquet true/false column was read as 1 and 0
        raise DropDataError(where, f"{name} row 1", f"a finite number or an empty cell, not "
                            f"{str(col.iloc[0])!r} (a true/false column)")
    vals = pd.to_numeric(col, errors="coerce").to_numpy(float)
    text = col.astype(str).str.strip().str.lower()
    junk = col.notna().to_numpy() & ~np.isfinite(vals) & (text != "nan").to_numpy()
    fin = np.isfinite(vals)
    checks = [(junk, "a finite number or an empty cell"), (fin & (np.abs(vals) > 1e30), "a magnitude of at most 1e30")]
    if kind == "std":
        checks.append((fin & (vals < 0), "a standard deviation >= 0"))
    if kind == "count":
        checks.append((fin & ((vals < 1) | (vals > MAX_COUNT) | (vals != np.round(vals))),
                       f"a whole number of drops from 1 to {MAX_COUNT:g}"))
    for mask, what in checks:
        if mask.any():
            k = int(np.flatnonzero(mask)[0])
            raise DropDataError(where, f"{name} row {k + 1}", f"{what}, not {shown(str(col.iloc[k]))}")
    return vals


class Data:
    """A response against factors, from per-drop rows or configuration summaries."""

    def __init__(self, df: pd.DataFrame, response: str, *, where="table", std_kind="population"):
        self.where = where
        self.df = df
        cols = list(df.columns)
        self.summary = False
        if response in cols and not _MEAN.match(response):
            self.response = response
            self.y = _numbers(df[response], where, response)
            self.n = np.ones(len(df))
            self.s = np.zeros(len(df))
        else:
            mean_col = response if response in cols else next(
                (c for c in cols if (m := _MEAN.match(c)) and m.group("r") == response), None)
            if mean_col is None:
                names = sorted(set(c for c in cols if not _MEAN.match(c) and "_std" not in c) |
                               {m.group("r") for c in cols if (m := _MEAN.match(c))})
                raise DropDataError(where, response, f"a response column; known: {listed(names)}")
            std_col = mean_col.replace("_mean", "_std", 1)
            n_col = next((c for c in ("n_drops", "n", "count") if c in cols), None)
            if std_col not in cols or n_col is None:
                raise DropDataError(where, mean_col, f"a summary needs {std_col} and a count column (n_drops)")
            self.summary = True
            self.response = mean_col
            self.y = _numbers(df[mean_col], where, mean_col)
            self.n = _numbers(df[n_col], where, n_col, kind="count")
            s = _numbers(df[std_col], where, std_col, kind="std")
            # a mean of several drops without its std (an empty cell, a row cut short) made every test NaN, exit 0
            gap = np.isfinite(self.y) & np.isfinite(self.n) & (self.n > 1) & ~np.isfinite(s)
            if gap.any():
                k = int(np.flatnonzero(gap)[0])
                raise DropDataError(where, f"{std_col} row {k + 1}", f"the standard deviation of the row's "
                                    f"{self.n[k]:g} drops (its mean is given, its std is empty)")
            s = np.where(self.n == 1, np.nan_to_num(s), s)     # one drop has no spread
            if std_kind == "population":
                s = s * np.sqrt(self.n / np.maximum(self.n - 1, 1))
            self.s = s
        keep = np.isfinite(self.y) & np.isfinite(self.n) & (self.n > 0)
        self.dropped = int((~keep).sum())
        self.keep = keep
        # the tests see y less its median (exact for close values), so the means of 1e20 + 1e5 m
        # keep their differences (naive sums lost them: t = 0 beside F = inf)
        self.centre = float(np.median(self.y[keep])) if keep.any() else 0.0

    def factor(self, name):
        if name not in self.df.columns:
            raise DropDataError(self.where, name, f"a factor column; columns: {listed(self.df.columns)}")
        # a factor's text cell ('heavy' among masses) was left out of the tests silently, like its row
        return _numbers(self.df[name], self.where, name)

    def groups(self, factor: str, mode: str, *, max_levels=12, bins=3) -> Groups:
        x = self.factor(factor)
        ok = self.keep & np.isfinite(x)
        x, y, n, s = x[ok], self.y[ok] - self.centre, self.n[ok], self.s[ok]
        scale = float(np.max(np.abs(self.y[ok]))) if ok.any() else 0.0
        levels = np.unique(x)
        if levels.size < 2:
            raise DropDataError(self.where, factor, "at least two different values to form groups")
        if mode == "two":
            if levels.size == 2:
                keys = [x == levels[0], x == levels[1]]
                labels = [f"{factor}={levels[0]:g}", f"{factor}={levels[1]:g}"]
                how = "levels"
            else:
                w = np.repeat(x, n.astype(int))
                med = float(np.median(w))
                if np.all(x <= med):
                    med = float(np.max(levels[levels < levels.max()]))
                keys = [x <= med, x > med]
                labels = [f"{factor}<={med:g}", f"{factor}>{med:g}"]
                how = f"median split at {med:g}"
        else:
            if levels.size <= max_levels:
                keys = [x == v for v in levels]
                labels = [f"{factor}={v:g}" for v in levels]
                how = f"{levels.size} levels"
            else:
                edges, keys = _bins(x, n, bins)
                empty = sum(1 for key in keys if not n[key].sum())
                if empty:       # was "ANOVA needs at least two non-empty groups"
                    fits = next((b for b in range(bins - 1, 1, -1) if _usable(n, _bins(x, n, b)[1])), None)
                    raise ValueError(f"{empty} of the {len(keys)} quantile bins of {factor} are empty: too many bins "
                                     f"for its {int(n.sum())} drops" + (f" (--bins {fits} leaves none empty)"
                                                                      if fits else ""))
                labels = [f"{edges[k]:g}<={factor}<{'=' if k == edges.size - 2 else ''}{edges[k + 1]:g}"
                          for k in range(edges.size - 1)]
                how = f"{len(keys)} quantile bins"
        gn, gm, gs = [], [], []
        u = _size(scale)
        for key in keys:
            if self.summary:
                N, M, S = _pool(n[key], y[key] / u, s[key] / u)
            else:
                vals = y[key] / u
                N, M, S = vals.size, float(vals.mean()) if vals.size else float("nan"), \
                    float(vals.std(ddof=1)) if vals.size > 1 else float("nan")
            gn.append(N)
            gm.append(M * u)
            gs.append(S * u)
        return Groups(labels, np.array(gn), np.array(gm), np.array(gs), how, self.centre, scale)


def _bins(x, n, bins):
    w = np.repeat(x, n.astype(int))
    edges = np.unique(np.quantile(w, np.linspace(0, 1, bins + 1)))
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, edges.size - 2)
    return edges, [idx == k for k in range(edges.size - 1)]


def _usable(n, keys):
    """No bin empty, and fewer bins than drops (the ANOVA's within-group degrees of freedom)."""
    return all(n[k].sum() for k in keys) and len(keys) < n.sum()


def _size(scale) -> float:
    """The unit sums of squares are taken in: the response's size (squares of 8e-301 underflowed to 0, and a
    5 % spread read as constant), 1 for an all-zero response."""
    return float(scale) if np.isfinite(scale) and scale > 0 else 1.0


def _in_size(g: Groups):
    """(size, counts, means / size, sds / size) of the groups."""
    u = _size(g.scale)
    return u, g.n.astype(float), np.asarray(g.mean, float) / u, np.asarray(g.sd, float) / u


def _testable(g: Groups):
    """ValueError for a response without spread: within and between the groups (constant), or within them only
    (no error to test against). Both gave F = inf, p = 0, and the t-test NaN with numpy's warnings."""
    _, n, m, s = _in_size(g)
    N = n.sum()
    M = (n * m).sum() / N
    ss_b = float((n * (m - M) ** 2).sum())
    ss_w = float(np.nansum((n - 1) * s ** 2))
    tiny = ROUNDING ** 2
    if ss_b + ss_w <= tiny * (N - 1):
        raise ValueError(f"constant response ({g.centre + M:.6g} in all {int(N)} drops, to rounding): "
                         "nothing to test")
    if ss_w <= tiny * (N - n.size):
        raise ValueError("no spread within the groups (each holds one value): no error to test the difference against")


def t_test(g: Groups, *, equal_var=False) -> dict:
    u, (n1, n2), (m1, m2), (s1, s2) = _in_size(g)
    if min(n1, n2) < 2:
        raise ValueError("each group needs at least two drops")
    _testable(g)
    t, p = stats.ttest_ind_from_stats(m1, s1, n1, m2, s2, n2, equal_var=equal_var)
    sp = math.sqrt(((n1 - 1) * s1 ** 2 + (n2 - 1) * s2 ** 2) / (n1 + n2 - 2))
    d = (m1 - m2) / sp
    J = 1 - 3 / (4 * (n1 + n2) - 9)
    if equal_var:
        df = n1 + n2 - 2
    else:
        v1, v2 = s1 ** 2 / n1, s2 ** 2 / n2
        df = (v1 + v2) ** 2 / (v1 ** 2 / (n1 - 1) + v2 ** 2 / (n2 - 1))
    return {"test": "welch_t" if not equal_var else "student_t", "groups": g.labels, "grouping": g.how,
            "n": [int(n1), int(n2)], "mean": [float(g.centre + m1 * u), float(g.centre + m2 * u)],
            "sd": [float(s1 * u), float(s2 * u)],
            "statistic": float(t), "df": float(df), "p_value": float(p),
            "cohens_d": float(d), "hedges_g": float(d * J)}


def anova(g: Groups) -> dict:
    u, n, m, s = _in_size(g)
    if np.any(n < 1) or n.size < 2:
        raise ValueError("ANOVA needs at least two non-empty groups")
    N, k = n.sum(), n.size
    M = (n * m).sum() / N
    ss_b = float((n * (m - M) ** 2).sum())
    ss_w = float(np.nansum((n - 1) * s ** 2))
    df_b, df_w = k - 1, N - k
    if df_w <= 0:
        raise ValueError("ANOVA needs more drops than groups")
    _testable(g)
    ms_w = ss_w / df_w
    F = (ss_b / df_b) / ms_w
    p = float(stats.f.sf(F, df_b, df_w))
    ss_t = ss_b + ss_w
    return {"test": "one_way_anova", "groups": g.labels, "grouping": g.how, "n": [int(v) for v in n],
            "mean": [float(g.centre + v * u) for v in m], "sd": [float(v * u) for v in s],
            "statistic": float(F), "df": [int(df_b), int(df_w)], "p_value": p,
            "eta_squared": ss_b / ss_t, "omega_squared": float((ss_b - df_b * ms_w) / (ss_t + ms_w))}


def filter_rows(df: pd.DataFrame, where: dict, *, source="table") -> pd.DataFrame:
    if df.empty:            # a header only was "rows matching the filter; none do", with no filter
        raise DropDataError(source, None, "a table with rows; it has its header only")
    out = df
    for k, v in where.items():
        if k not in df.columns:
            raise DropDataError(source, k, f"a column to filter on; columns: {listed(df.columns)}")
        col = pd.to_numeric(df[k], errors="coerce")
        out = out[np.isclose(col.loc[out.index], v)]
    if out.empty:
        raise DropDataError(source, ",".join(f"{k}={v:g}" for k, v in where.items()), "rows matching the filter; none do")
    return out


def compare(df: pd.DataFrame, response: str, factors, *, where="table", std_kind="population",
            max_levels=12, bins=3, equal_var=False) -> list[dict]:
    """t-test and ANOVA of ``response`` against each factor in turn."""
    data = Data(df, response, where=where, std_kind=std_kind)
    for f in factors:
        data.factor(f)                      # a missing column is bad input, not a failed test
    if not data.keep.any():                 # was "mass_g: at least two different values to form groups", exit 3
        raise DropDataError(where, data.response, f"a response with values; it is empty in all {len(df)} rows")
    if data.dropped:                        # rows without a response (or a count) were left out without a word
        logging.getLogger(__name__).warning("%s: %s: %d row(s) without a value%s are left out of every test", where,
                                            data.response, data.dropped, " or a count" if data.summary else "")
    rows = []
    for f in factors:
        # rows with a response but an empty factor cell are left out of that factor's tests: counted and said
        # (they were left out without a word)
        blank = int((data.keep & ~np.isfinite(data.factor(f))).sum())
        if blank:
            logging.getLogger(__name__).warning("%s: %s: %d row(s) with an empty cell are left out of its tests",
                                                where, f, blank)
        base = {"response": data.response, "factor": f, "summary_input": data.summary,
                "rows_without_response": data.dropped, "rows_without_factor": blank}
        try:
            rows.append({**base, **t_test(data.groups(f, "two", max_levels=max_levels), equal_var=equal_var)})
        except ValueError as exc:
            rows.append({**base, "test": "welch_t", "error": str(exc)})
        try:
            rows.append({**base, **anova(data.groups(f, "several", max_levels=max_levels, bins=bins))})
        except ValueError as exc:
            rows.append({**base, "test": "one_way_anova", "error": str(exc)})
    return rows
