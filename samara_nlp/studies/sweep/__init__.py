"""Parameter sweeps: many equilibria of one case, warm-started, serial or parallel.

``sweep(case, grid={...})`` solves the case at every point of a grid (or of
a table of samples) and returns one row per point: the swept parameters
(SI), ``converged``, ``iterations``, ``residual_norm``, ``method``,
``reason`` (empty when converged) and every output.

How a point is solved. Points are visited in an order where each one is
close to the last (the reflected, "serpentine" order over a grid; nearest
neighbour over samples). From the nearest converged point (p_s, x_s):

1. Newton from the first-order prediction ``x_s - J^-1 Jp (p - p_s)``
   (one linear solve with the exact Jacobians), then from x_s itself;
2. failing that, continuation (:func:`samara_nlp.continuation.trace`) along
   the straight segment from p_s to p, and Newton at exactly p from the
   end of the branch;
3. only a point with no converged neighbour yet (the first of a chain, or
   one whose only start is the case's own equilibrium) gets the case's full
   solver from its cold start, as ``samara solve --set ...`` would.

The ``converged`` flag is always that of a Newton re-solve at the exact
target parameters (re-checked residual); a failed point carries the
solver's message with the worst residuals by name, and never stops the
sweep.

Parallel runs split the ordered points into contiguous chains, one per
worker; each chain is sent in small batches, each warm-started from the
chain's own converged points, so results stream back as they are computed.
Workers are processes (``ProcessPoolExecutor`` with the spawn context, or a
``dask.distributed`` cluster); each builds the system once per structure
and keeps it. They receive the case file and its overrides, never CasADi
objects.

Results go to a journal ``OUT.parts/rows.jsonl`` next to ``out``: each row
is handed to the OS as soon as it is known and fsync'd at least every half
second, so an interrupted sweep (Ctrl-C, a killed process) keeps all it
computed and a lost machine all but the last half second, and ``resume=True`` computes only
the points whose key (case hash, point index, parameter values) is missing.
The journal is removed once the final parquet file is written.
"""
from __future__ import annotations

import math
import os
import time
from collections import deque
from pathlib import Path

import numpy as np
import pandas as pd

from ...core.case import Case, CaseError, load_case
from ...core.progress import report
from ..neighbour import Neighbourhood, solve_near
from .executors import INTERRUPT, CtrlC, Dask, Processes, Serial, check_interrupt, local_workers
from .grid import _samples_frame, _si_text, grid_frame, latin_hypercube, nearest_neighbour_order, parse_grid, \
    parse_range, serpentine_order, split_range
from .journal import JOURNAL_VERSION, Journal, case_hash, fsync_file, point_key

FIXED_COLUMNS = ["point", "key"]
STATUS_COLUMNS = ["converged", "iterations", "residual_norm", "method", "reason", "tolerance", "tried"]
_CACHE: dict = {}
_MISSING = {"tolerance": float("nan"), "tried": ""}   # columns rows of older journals lack


def case_overrides(case: Case) -> dict:
    """Overrides that turn the case's file into ``case`` (SI values with units),
    so a worker can rebuild it from the file: nothing but text is shipped."""
    if case.path is None:
        raise ValueError("a parallel sweep needs a case loaded from a file (workers load it themselves)")
    base = load_case(case.path)
    out = {}
    for k, v in case.options.items():
        if base.options.get(k) != v:
            out[k] = v
    for name, prm in case.parameters.items():
        old = base.parameters.get(name)
        if old is None or old.value != prm.value:
            out[name] = _si_text(prm.value, prm.unit)
    if case_hash(base.with_overrides(out, origin="sweep") if out else base) != case_hash(case):
        raise ValueError(f"{case.path}: the case differs from its file in a way overrides cannot express "
                         "(edited on disk since it was loaded?)")
    return out


def _system_for(case_path, overrides: dict, structural: dict):
    """(case, system) for the case file with overrides and structural values
    (``{name: text with unit}``); built once per worker process and kept."""
    base_key = (str(case_path), tuple(sorted((k, str(v)) for k, v in overrides.items())))
    key = base_key + (tuple(sorted(structural.items())),)
    hit = _CACHE.get(key)
    if hit is None:
        from ... import build

        base = _CACHE.get(base_key + ((),))
        if base is not None:
            case = base[0].with_overrides(structural, origin="sweep") if structural else base[0]
        else:
            ov = dict(overrides)
            ov.update(structural)
            case = load_case(case_path, overrides=ov or None, origin="sweep")
        hit = (case, build(case))
        _CACHE[key] = hit
    return hit


def run_batch(task: dict) -> list:
    """Solve a batch of points in order (what a worker process runs).

    ``task``: case_path, overrides, names (swept, in p), structural (names),
    span, points [(index, key, values, structural values, rank, start)],
    method, tol. ``start`` is the point's nearest converged state of its chain
    when the batch was sent, ``(structural values, swept values, x,
    is_anchor, rank)``, or None. A point starts from the nearest, by
    (distance, anchor last, lower rank), of its ``start`` and the points
    converged earlier in this batch: the same start it would get if every
    batch held one point, so the result does not depend on how the chain
    was cut into batches, nor on where an interrupted run was resumed.
    Returns one row dict per point (``x`` included for converged points)."""
    rows = []
    names, snames, span = task["names"], task["structural"], np.asarray(task["span"], float)
    all_names = task["all_names"]
    local = []   # converged in this batch: (structural values, swept values, x, False, rank)
    for index, key, values, svals, rank, start in task["points"]:
        if INTERRUPT["flag"]:  # in process, Ctrl-C was pressed: return what is done
            break
        svals = tuple(svals)
        t0 = time.perf_counter()
        row = {"point": int(index), "key": key, "values": dict(zip(all_names, map(float, _merge(all_names, names, values, snames, svals))))}
        tried = []
        try:
            case, system = _system_for(task["case_path"], task["overrides"],
                                       {n: _si_text(v, u) for n, v, u in zip(snames, svals, task["structural_units"])})
            system.graph.prefer_cse(task.get("evaluations", 0))
            idx = [system.p_index(n) for n in names]
            ctx = Neighbourhood(case, system, names, idx, span)
            v = np.asarray(values, float)
            cands = ([(tuple(start[0]), np.asarray(start[1], float), np.asarray(start[2], float), bool(start[3]),
                       int(start[4]))] if start is not None else []) + [st for st in local if st[0] == svals]
            starts = []
            if cands:
                d = _distances(np.array([c[1] for c in cands], float).reshape(len(cands), -1), v, span)
                j = min(range(len(cands)), key=lambda k: (d[k], cands[k][3], cands[k][4]))
                ps = system.p0.copy()
                ps[idx] = cands[j][1]
                starts.append((ps, cands[j][2], cands[j][3]))
            sol, how, note = solve_near(ctx, v, starts, task["method"], task["tol"], tried=tried)
            row.update(converged=bool(sol.converged), iterations=int(sol.iterations),
                       residual_norm=float(sol.residual_norm), method=how,
                       reason="" if sol.converged else (sol.message + (f"; {note}" if note else "")),
                       tolerance=float(sol.tolerance))
            if sol.converged:
                row["outputs"] = {k: float(val) for k, val in sol.outputs.items()}
                row["x"] = [float(a) for a in sol.x_vec]
                local.append((svals, v, sol.x_vec.copy(), False, int(rank)))
            else:
                row["outputs"] = {}
        except Exception as exc:  # a point's failure never stops the sweep
            row.update(converged=False, iterations=0, residual_norm=float("nan"), method="error",
                       reason=f"{type(exc).__name__}: {exc}", outputs={}, tolerance=float("nan"))
        row["tried"] = ", ".join(tried)
        row["seconds"] = time.perf_counter() - t0
        rows.append(row)
    return rows


def retry_batch(task: dict) -> list:
    """Solve failed points again, each cold (no neighbour) with the full fallback chain:
    the model's automatic chain, then each of the global homotopy and IPOPT it left out.
    Returns one row per point, marked ``retry`` (it replaces the failed row)."""
    from ...solve import solve

    rows = []
    for index, key, values, svals, old in task["points"]:
        if INTERRUPT["flag"]:
            break
        t0 = time.perf_counter()
        row = dict(old, retry=1)
        tried = [old.get("tried") or old.get("method") or "?"]
        try:
            case, _ = _system_for(task["case_path"], task["overrides"], {})
            over = {n: _si_text(v, case.spec.parameter(n).unit) for n, v in zip(task["all_names"], values)}
            case_t = case.with_overrides(over, origin="sweep")
            system = case_t.spec.build(case_t)
            sol = None
            for m in ("auto",) + tuple(m for m in ("homotopy", "ipopt") if m not in system.hints.chain):
                new = solve(system, method=m, tol=task["tol"])
                tried.append(f"retry cold {m}: {'converged' if new.converged else 'failed'}")
                if sol is None or new.converged or (not sol.converged and _finite(new.residual_norm) <
                                                   _finite(sol.residual_norm)):
                    sol = new
                if new.converged:
                    break
            row.update(converged=bool(sol.converged), iterations=int(sol.iterations),
                       residual_norm=float(sol.residual_norm), method=f"retry: cold: {sol.method}",
                       reason="" if sol.converged else f"retried cold with the full chain: {sol.message}; "
                       f"before: {old.get('reason', '')}", tolerance=float(sol.tolerance))
            row["outputs"] = {k: float(v) for k, v in sol.outputs.items()} if sol.converged else {}
            row["x"] = [float(a) for a in sol.x_vec] if sol.converged else None
        except Exception as exc:  # a point's failure never stops the sweep
            tried.append(f"retry: {type(exc).__name__}")
            row.update(reason=f"retry failed: {type(exc).__name__}: {exc}; before: {old.get('reason', '')}")
        row["tried"] = "; ".join(tried)
        row["seconds"] = time.perf_counter() - t0
        rows.append(row)
    return rows


def _finite(v):
    return v if (v is not None and math.isfinite(v)) else math.inf


def _distances(V, v, span):
    """Squared scaled distances of the rows of ``V`` to ``v`` (one function for every
    comparison, so that ties are decided the same way in the parent and in a worker)."""
    V = np.asarray(V, float)
    if V.shape[1] == 0:
        return np.zeros(len(V))
    return np.sum(((V - v) / span) ** 2, axis=1)


def _merge(all_names, names, values, snames, svals):
    d = dict(zip(names, values))
    d.update(zip(snames, svals))
    return [d[n] for n in all_names]


def _solve_anchor(task: dict):
    """The case's own equilibrium: the start of each chain's first point."""
    from ...solve import solve

    case, system = _system_for(task["case_path"], task["overrides"], {})
    sol = solve(system, method=task["method"], tol=task["tol"])
    if not sol.converged:
        return None
    return [float(system.p0[system.p_index(n)]) for n in task["names"]], [float(a) for a in sol.x_vec]


# ============================================================================ the journal
class _Progress:
    """The sweep's reports to a progress callback (:mod:`samara_nlp.core.progress`):
    points done of the total, with the failures so far."""

    def __init__(self, total, done, progress):
        self.total, self.done, self.failed = total, done, 0
        self.progress = progress if callable(progress) else None   # True/False: the old flag, now silent
        self.show()

    def update(self, rows):
        self.done += len(rows)
        self.failed += sum(not r["converged"] for r in rows)
        self.show()

    def show(self):
        report(self.progress, "sweep", self.done, self.total, f"{self.failed} failed" if self.failed else "")

    def close(self):
        pass


# ============================================================================ executors
def sweep(case, grid: dict | None = None, *, samples: pd.DataFrame | None = None, workers: int = 1, dask=None,
          out=None, resume: bool = False, progress=None, method: str | None = None, tol: float | None = None,
          batch: int | None = None, overrides: dict | None = None, with_x: bool = False,
          retry_failed: bool = False, partial: bool = False) -> pd.DataFrame:
    """Solve ``case`` at every point of ``grid`` or ``samples``; one row per point.

    The columns: ``point``, ``key``, each swept parameter in SI with its unit
    in the name (``mass_kg``, :func:`parameter_columns`), ``converged``,
    ``iterations``, ``residual_norm``, ``method``, ``reason`` (empty when
    converged) and every output; the parquet file ``out`` holds the same.

    ``case``: a :class:`Case` or a case file path (with ``overrides``).
    ``grid``: ``{name: SI values | "START:STOP:N" | "V1,V2,..."}`` (strings
    with units); ``samples``: a table, one column per parameter (SI).
    ``workers > 1``: local worker processes; ``dask``: a scheduler address,
    ``"local:N"`` (a LocalCluster of N processes on loopback TLS) or a
    ``distributed.Client``. ``out``: the parquet file (journal beside it,
    and a lock: a second run on the same ``out`` is refused); ``resume``:
    keep the journal's rows and compute only the rest. A resumed sweep gives
    the same rows as an uninterrupted one: every point starts from the
    nearest converged point before it in its chain (or the case's own
    equilibrium), and the chains are those the journal recorded.
    ``retry_failed``: like ``resume``, then every failed point solved again
    cold with the full fallback chain (column ``tried`` says what was tried).
    ``method``, ``tol``: for the cold solves and the tolerance (default: the
    case's numerics). ``batch``: points per task (default 1 in process, 4
    with workers). ``with_x``: add a column ``x`` with each converged point's
    unknowns (an array; None for failures and for rows read back from a
    finished file). ``progress``: a callback ``(stage, done, total, note)``
    (:mod:`samara_nlp.core.progress`); the sweep itself prints nothing.
    ``partial``: on an interrupt, return the points done so far (the
    summary's ``interrupted`` set; the journal, if any, is kept for a
    resume) instead of raising ``KeyboardInterrupt``. The frame's
    ``attrs["summary"]`` holds points, converged, failed, computed, reused,
    retried, recovered, wall time, points per second, workers, tolerance
    and interrupted.
    """
    from ...core.limits import check_tolerance
    from ...solve import case_tolerance, check_method

    t_start = time.perf_counter()
    if tol is not None:
        tol = check_tolerance(tol, "tol")
    if not isinstance(case, Case):
        case = load_case(case, overrides=overrides, origin="overrides")
    elif overrides:
        case = case.with_overrides(overrides, origin="overrides")
    spec = case.spec
    if (grid is None) == (samples is None):
        raise CaseError("sweep", None, "either a grid or a table of samples")
    if grid is not None:
        table, shape = grid_frame(grid, spec)
    else:
        table, shape = _samples_frame(samples, spec), None
    all_names = [str(c) for c in table.columns]
    structural = [n for n in all_names if spec.parameter(n).structural]
    names = [n for n in all_names if n not in structural]
    from ... import build

    base = build(case)
    for n in names:
        base.p_index(n)  # a swept name the system does not take raises here
    # a long sweep pays for merged common subexpressions in its derivative Functions (about 10
    # Jacobians a point); each worker decides for its own share
    n_workers_guess = max(1, int(workers)) if dask is None else 2
    evaluations = 10 * len(table) // n_workers_guess
    base.graph.prefer_cse(evaluations)
    if method is not None:
        check_method(base, method, "method")
    chash = case_hash(case)
    vals = table.to_numpy(float)
    keys = [point_key(chash, i, row) for i, row in enumerate(vals)]
    npts = len(keys)
    sidx = [all_names.index(n) for n in structural]
    pidx = [all_names.index(n) for n in names]
    if names:
        lo, hi = vals[:, pidx].min(axis=0), vals[:, pidx].max(axis=0)
        span = np.where(hi > lo, hi - lo, np.maximum(np.abs(hi), 1e-300))
    else:
        span = np.ones(0)
    order = _order(vals, shape, sidx, pidx, span, base, names)
    rank = np.empty(npts, int)
    rank[order] = np.arange(npts)

    if (resume or retry_failed) and out is None:
        raise CaseError("resume", None, "an output file whose journal to resume")
    meta = {"version": JOURNAL_VERSION, "case_hash": chash, "names": all_names, "n_points": npts,
            "columns": parameter_columns(spec, all_names),
            "outputs": list(base.y_names), "case": str(case.path) if case.path else case.name}
    parallel = dask is not None or int(workers) > 1
    if parallel and case.path is None:
        raise CaseError("sweep", None, "a case loaded from a file for a parallel sweep (workers load it themselves)")
    if dask is not None and not hasattr(dask, "submit"):
        local_workers(dask)            # a bad local:N is refused before anything is written
    journal = Journal(out, meta, resume or retry_failed) if out is not None else None
    execu, n_workers, rows_new, rows_retry = None, 1, [], []
    interrupted = False
    bar = None
    done, todo = {}, list(order)
    guard = CtrlC().__enter__()
    try:
        wanted = set(keys)
        done = {k: v for k, v in (journal.rows if journal else {}).items() if k in wanted}
        todo = [int(i) for i in order if keys[i] not in done]
        if case.path is not None:
            case_path, over_text = str(case.path), case_overrides(case)
        else:
            case_path, over_text = f"<memory:{chash}>", {}
        task_base = {"case_path": case_path, "overrides": over_text, "names": names, "structural": structural,
                     "structural_units": [spec.parameter(n).unit for n in structural], "all_names": all_names,
                     "span": span.tolist(), "method": method, "tol": tol, "evaluations": evaluations}
        # the caller's own case and system serve the in-process solves (no rebuild, even if not on disk)
        _CACHE[(case_path, tuple(sorted((k, str(v)) for k, v in over_text.items())), ())] = (case, base)
        bar = _Progress(npts, npts - len(todo), progress)
        if todo or retry_failed:
            execu = Dask(dask) if dask is not None else (Processes(workers) if int(workers) > 1 else Serial())
            n_workers = execu.workers
        if todo:
            n_chains = int((journal.meta.get("chains") if journal else None) or max(1, min(n_workers, npts)))
            if journal is not None and "chains" not in journal.meta:
                journal.set_meta(chains=n_chains)
            index = {}
            for ci, c in enumerate(np.array_split(order, n_chains)):
                for i in c:
                    index[int(i)] = ci
            states = [[] for _ in range(n_chains)]  # per chain: (structural values, swept values, x, anchor, rank)
            for row in done.values():
                if row.get("converged") and row.get("x") is not None:
                    i = int(row["point"])
                    states[index[i]].append((tuple(row["values"][n] for n in structural),
                                             [row["values"][n] for n in names], row["x"], False, int(rank[i])))
            # the case's own equilibrium starts every chain, resumed or not
            base_struct = tuple(float(case[n]) for n in structural)
            anchor = execu.submit(_solve_anchor, task_base).result()
            if anchor is not None:
                for st in states:
                    st.append((base_struct, anchor[0], anchor[1], True, -1))
            bsize = int(batch) if batch else (1 if isinstance(execu, Serial) else 4)
            pending = [[] for _ in range(n_chains)]
            for i in todo:
                pending[index[i]].append(i)
            chains = [(pending[ci], states[ci]) for ci in range(n_chains) if pending[ci]]
            _run_chains(execu, chains, bsize, vals, keys, pidx, sidx, span, task_base, journal, bar, rank, rows_new)
        if retry_failed:
            current = dict(done)
            for r in rows_new:
                current.setdefault(r["key"], r)
            failed = [(i, current[keys[i]]) for i in order if keys[i] in current and
                      not current[keys[i]].get("converged")]
            bar.total += len(failed)
            bsize = int(batch) if batch else 1
            _run_retries(execu, failed, bsize, vals, keys, task_base, journal, bar, rows_retry)
    except BaseException as exc:
        if execu is not None:
            execu.close(cancel=True)
            execu = None
        if journal:
            if journal.rows or resume or retry_failed:
                journal.release()     # its rows stay for a resume
            else:
                journal.remove()      # nothing computed: nothing left behind
        if bar is not None:
            bar.close()
        if not (partial and isinstance(exc, KeyboardInterrupt)):
            raise
        interrupted = True
    finally:
        guard.__exit__(None, None, None)
    if execu is not None:
        execu.close()
    if bar is not None:
        bar.close()
    allrows = dict(done)
    for r in rows_new:
        allrows.setdefault(r["key"], r)
    for r in rows_retry:
        allrows[r["key"]] = r
    final = [allrows[k] for k in keys if k in allrows]
    df = _frame(final, all_names, list(base.y_names), spec)
    if journal is not None and not interrupted:
        try:
            journal.close()
            _write_parquet(df, Path(out))
            journal.remove()
        finally:
            journal.release()
    wall = time.perf_counter() - t_start
    nconv = int(df["converged"].sum()) if len(df) else 0
    if with_x:
        df["x"] = [np.asarray(r["x"], float) if r.get("converged") and r.get("x") is not None else None
                   for r in sorted(final, key=lambda r: r["point"])]
    df.attrs["summary"] = {"points": npts, "converged": nconv, "failed": len(df) - nconv,
                           "computed": len(rows_new), "reused": npts - len(todo), "wall_s": wall,
                           "retried": len(rows_retry), "recovered": sum(bool(r.get("converged")) for r in rows_retry),
                           "points_per_s": (len(rows_new) / wall) if wall > 0 else float("nan"),
                           "workers": n_workers, "tolerance": float(tol if tol is not None else case_tolerance(case)),
                           "interrupted": interrupted}
    return df


def _order(vals, shape, sidx, pidx, span, base, names):
    n = len(vals)
    if n == 0:
        return np.zeros(0, int)
    if shape is not None:
        # grid: structural axes slowest, then the rest in the user's order
        axes = list(sidx) + list(pidx)
        perm_shape = [shape[a] for a in axes]
        out = []
        for flat in serpentine_order(perm_shape):
            sub = np.unravel_index(flat, perm_shape)
            full = [0] * len(shape)
            for a, i in zip(axes, sub):
                full[a] = int(i)
            out.append(np.ravel_multi_index(full, shape))
        return np.asarray(out, int)
    # samples: grouped by structure; nearest neighbour within a group, from the case's own point
    groups = {}
    for i in range(n):
        groups.setdefault(tuple(vals[i, sidx]), []).append(i)
    start = np.array([base.p0[base.p_index(nm)] for nm in names]) / span if names else None
    out = []
    for g in sorted(groups):
        ii = np.asarray(groups[g])
        u = vals[np.ix_(ii, pidx)] / span if pidx else np.zeros((len(ii), 0))
        out.extend(ii[nearest_neighbour_order(u, start)])
    return np.asarray(out, int)


class _History:
    """Converged states of a chain, searched for the nearest one in O(n) numpy.

    Each state has a rank: its point's position in the sweep's order (-1
    for the anchor, the case's own equilibrium). A point looks only at
    states of lower rank, nearest first, the anchor last and the lower
    rank first on ties: so its start is the same whatever was computed
    before an interruption and whatever was read back from the journal."""

    def __init__(self, states, span):
        self.span = np.asarray(span, float)
        self.v = np.empty((max(16, len(states)), self.span.size))
        self.sid, self.anchor, self.rank, self.items, self._ids = [], [], [], [], {}
        for st in states:
            self.add(*st)

    def add(self, s, v, x, anchor, rank):
        n = len(self.items)
        if n == len(self.v):
            self.v = np.concatenate([self.v, np.empty_like(self.v)])
        self.v[n] = v
        self.sid.append(self._ids.setdefault(tuple(s), len(self._ids)))
        self.anchor.append(bool(anchor))
        self.rank.append(int(rank))
        self.items.append((tuple(s), list(v), x, bool(anchor), int(rank)))

    def nearest(self, s, v, rank):
        """Index of the nearest state with structure ``s`` and rank below ``rank``."""
        n = len(self.items)
        sid = self._ids.get(tuple(s))
        if n == 0 or sid is None:
            return None
        d = _distances(self.v[:n], v, self.span)
        d[(np.asarray(self.sid) != sid) | (np.asarray(self.rank) >= rank)] = np.inf
        m = float(d.min())
        if not math.isfinite(m):
            return None
        ties = np.flatnonzero(d == m)
        return int(min(ties, key=lambda j: (self.anchor[j], self.rank[j])))


def _run_chains(execu, chains, bsize, vals, keys, pidx, sidx, span, task_base, journal, bar, rank, out):
    """Keep one batch per chain in flight; write rows as batches return; a
    chain's next batch starts from that chain's converged points.

    ``chains``: per chain, (its points still to compute, in order; the
    states it starts with: the anchor and its points read back from the
    journal)."""
    hist = [_History(st, span) for _, st in chains]
    queues = [deque(int(i) for i in c) for c, _ in chains]
    inflight, retries, seen = {}, {}, set()

    def make_task(ci, pts):
        plist = []
        for i in pts:
            v, s = vals[i, pidx], tuple(float(a) for a in vals[i, sidx])
            best = hist[ci].nearest(s, v, rank[i])
            start = None
            if best is not None:
                st = hist[ci].items[best]
                start = (list(st[0]), [float(a) for a in st[1]], [float(a) for a in st[2]], st[3], st[4])
            plist.append((i, keys[i], [float(a) for a in v], list(s), int(rank[i]), start))
        return dict(task_base, points=plist)

    def submit_next(ci):
        q = queues[ci]
        if q:
            pts = [q.popleft() for _ in range(min(bsize, len(q)))]
            submit(ci, pts, make_task(ci, pts))

    def submit(ci, pts, task):
        inflight[execu.submit(run_batch, task)] = (ci, pts, task)

    for ci in range(len(chains)):
        submit_next(ci)
    last_sync = time.perf_counter()
    while inflight:
        done, _ = execu.wait(list(inflight))
        for f in done:
            if f not in inflight:  # resubmitted after a pool restart
                continue
            ci, pts, task = inflight.pop(f)
            try:
                rows = f.result()
            except Exception as exc:
                n = retries.get((ci, pts[0]), 0)
                if n < 2:
                    retries[(ci, pts[0])] = n + 1
                    if type(exc).__name__ == "BrokenProcessPool" and hasattr(execu, "restart"):
                        # a worker process died: the pool and all its tasks are gone; start them again
                        lost = [(ci, pts, task)] + list(inflight.values())
                        inflight.clear()
                        execu.restart()
                        for item in lost:
                            submit(*item)
                    else:
                        submit(ci, pts, task)
                    continue
                rows = [{"point": int(i), "key": keys[i], "values": dict(zip(task["all_names"], map(float, vals[i]))),
                         "converged": False, "iterations": 0, "residual_norm": float("nan"), "method": "error",
                         "reason": f"the worker failed three times: {type(exc).__name__}: {exc}", "outputs": {},
                         "tried": "", "tolerance": float("nan")} for i in pts]
            rows = [r for r in rows if r["key"] not in seen]
            seen.update(r["key"] for r in rows)
            for r in rows:
                if r.get("converged") and r.get("x") is not None:
                    hist[ci].add(tuple(float(r["values"][n]) for n in task["structural"]),
                                 [r["values"][n] for n in task["names"]], r["x"], False, rank[int(r["point"])])
            if journal:
                journal.write(rows)
                if time.perf_counter() - last_sync > 0.5:
                    journal.sync()
                    last_sync = time.perf_counter()
            out.extend(rows)
            bar.update(rows)
            check_interrupt()
            submit_next(ci)
    return out


def _run_retries(execu, failed, bsize, vals, keys, task_base, journal, bar, out):
    """Failed points solved again cold with the full chain; rows replace the failed ones."""
    todo = deque(failed)
    inflight = {}

    def submit_next():
        if todo:
            pts = [todo.popleft() for _ in range(min(bsize, len(todo)))]
            task = dict(task_base, points=[(i, keys[i], [float(a) for a in vals[i]], [], row) for i, row in pts])
            inflight[execu.submit(retry_batch, task)] = pts

    for _ in range(max(1, execu.workers)):
        submit_next()
    while inflight:
        done, _ = execu.wait(list(inflight))
        for f in done:
            pts = inflight.pop(f)
            try:
                rows = f.result()
            except Exception as exc:
                rows = [dict(row, retry=1, reason=f"retry failed: {type(exc).__name__}: {exc}; before: "
                             f"{row.get('reason', '')}") for _, row in pts]
            if journal:
                journal.write(rows, replace=True)
                journal.sync()
            out.extend(rows)
            bar.update(rows)
            check_interrupt()
            submit_next()
    return out


def parameter_columns(spec, names) -> dict:
    """Each swept parameter's column: its name with its SI unit (``mass`` -> ``mass_kg``),
    the naming rule of every table the project writes (:mod:`samara_nlp.core.names`)."""
    from ...core.names import column

    return {n: column(n, spec.parameter(n).unit) for n in names}


def _frame(rows, names, outputs, spec=None) -> pd.DataFrame:
    recs = []
    cname = parameter_columns(spec, names) if spec is not None else {n: n for n in names}
    for r in rows:
        rec = {"point": r["point"], "key": r["key"]}
        rec.update({cname[n]: r["values"][n] for n in names})
        rec.update({k: r.get(k, _MISSING.get(k)) for k in STATUS_COLUMNS})
        o = r.get("outputs") or {}
        rec.update({k: o.get(k, float("nan")) for k in outputs})
        recs.append(rec)
    cols = FIXED_COLUMNS + [cname[n] for n in names] + STATUS_COLUMNS + list(outputs)
    df = pd.DataFrame(recs, columns=cols)
    df = df.sort_values("point", kind="stable").reset_index(drop=True)
    df["converged"] = df["converged"].astype(bool)
    df["iterations"] = df["iterations"].astype(int)
    df["reason"] = df["reason"].fillna("").astype(str)
    df["method"] = df["method"].fillna("").astype(str)
    df["tried"] = df["tried"].fillna("").astype(str)
    df["tolerance"] = df["tolerance"].astype(float)
    return df


def _write_parquet(df, out: Path):
    """The results, ``.parquet`` or ``.csv`` by the suffix of ``out``."""
    from ...core.serialize import write_table_file

    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f"{out.name}.tmp{out.suffix}")       # the suffix says the format
    write_table_file(df, tmp)
    fsync_file(tmp)
    os.replace(tmp, out)


__all__ = ["sweep", "parameter_columns", "run_batch", "retry_batch", "case_hash", "case_overrides", "point_key", "parse_grid", "parse_range", "split_range",
           "latin_hypercube", "grid_frame", "serpentine_order", "nearest_neighbour_order", "FIXED_COLUMNS",
           "STATUS_COLUMNS", "JOURNAL_VERSION"]
