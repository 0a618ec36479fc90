"""Parameter sweeps: many equilibria of one case, each on a named branch, serial or parallel.

``sweep(case, grid={...})`` solves the case at every point of a grid (or of
a table of samples) and returns one row per point: the swept parameters
(SI), ``converged``, ``iterations``, ``residual_norm``, ``method``,
``reason`` (empty when converged), ``branch``, ``parent``, ``stable``,
``n_unstable``, ``stability_value`` and every output.

Branch identity. Every point is reached from the case's own equilibrium
along the grid (or between neighbouring samples) by branch-true steps
(:func:`samara_nlp.solve.follow.follow`: natural-parameter continuation
whose corrector must contract and which refuses to cross a fold or branch
point), in rounds (:mod:`.rounds`): a point is followed from its
neighbours reached in earlier rounds, nearest first. Every point so
reached is on branch ``"A"``, the case's branch (``"A@<structure>"`` for
another value of a structural parameter, anchored at that structure's own
solve of the case). A point the case's branch does not reach (beyond a
fold) is ``converged: false`` with the reason, never solved cold onto
another root. ``retry_failed`` solves those cold with the model's full
chain: such rows are labelled ``branch: "cold"`` (a root of the model, on
a sheet not connected to the case's equilibrium through the grid).
The rows do not depend on ``workers``, Dask or a resume: a point's parents
depend only on the grid and on earlier rounds' outcomes.

Results go to a journal ``OUT.parts/rows.jsonl`` next to ``out``: each row
is handed to the OS as soon as it is known and fsync'd at least every half
second, so an interrupted sweep (Ctrl-C, a killed process) keeps all it
computed and a lost machine all but the last half second, and ``resume=True``
computes only the attempts the journal lacks. The journal is removed once the
final parquet file is written.
"""
from __future__ import annotations

import dataclasses
import math
import os
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ...core.case import Case, CaseError, load_case
from ...core.progress import report
from ...solve.follow import follow
from .executors import INTERRUPT, CtrlC, Dask, Processes, Serial, check_interrupt, local_workers
from .grid import _samples_frame, _si_text, grid_frame, latin_hypercube, nearest_neighbour_order, parse_grid, \
    parse_range, serpentine_order, split_range
from .journal import JOURNAL_VERSION, Journal, case_hash, fsync_file, point_key
from .rounds import anchor_links, neighbour_graph, next_round

FIXED_COLUMNS = ["point", "key"]
STATUS_COLUMNS = ["converged", "iterations", "residual_norm", "method", "reason", "tolerance", "tried", "branch",
                  "parent", "stable", "n_unstable", "stability_value"]
CASE_BRANCH = "A"
_CACHE: dict = {}
# in a process: the Jacobian factors at each point it reached, for the steps that start there (small
# systems only; the numbers are those of factorising again, so the rows do not depend on where they ran)
_FACTORS: dict = {}
FACTORS_MAX_UNKNOWNS = 200
MAX_FACTORS_KEPT = 2500
_MISSING = {"tolerance": float("nan"), "tried": "", "branch": "", "parent": -1, "stable": None, "n_unstable": None,
            "stability_value": float("nan")}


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


def run_steps(task: dict) -> list:
    """Follow the branch to each point of a batch from its parents, in order (what a worker runs).

    ``task``: case_path, overrides, names (swept, in p), structural (names) and their units, all_names,
    tol, evaluations, attempts ``[(index, key, values, structural values, parents, branch)]`` with
    ``parents`` ``[(node, swept values, x)]`` nearest first. Returns one row dict per attempt finished
    (``x`` included for reached points); a Ctrl-C stops before the point being solved, which gets no row."""
    rows = []
    names, snames, all_names = task["names"], task["structural"], task["all_names"]
    for index, key, values, svals, parents, branch in task["attempts"]:
        if INTERRUPT["flag"]:  # in process, Ctrl-C was pressed: return what is done
            break
        svals = tuple(svals)
        t0 = time.perf_counter()
        row = {"point": int(index), "key": key, "parents": [int(pp[0]) for pp in parents], "branch": "",
               "parent": -1, "values": dict(zip(all_names, map(float, _merge(all_names, names, values, snames,
                                                                             svals))))}
        tried, notes = [], []
        try:
            case, system = _system_for(task["case_path"], task["overrides"],
                                       {n: _si_text(v, u) for n, v, u in zip(snames, svals, task["structural_units"])})
            system.graph.prefer_cse(task.get("evaluations", 0))
            idx = [system.p_index(n) for n in names]
            p = system.p0.copy()
            p[idx] = np.asarray(values, float)
            tol = _tolerance(system, task["tol"])
            got = None
            for node, pvals, x in parents:
                ps = system.p0.copy()
                ps[idx] = np.asarray(pvals, float)
                x = np.asarray(x, float)
                kept = _FACTORS.get((task.get("sweep_id"), id(system), node))
                lu0 = kept[2] if kept is not None and np.array_equal(kept[0], x) and np.array_equal(kept[1], ps) \
                    else None
                res = follow(system, x, ps, p, tol=tol, start_lu=lu0)
                src = (("the case's equilibrium" if task.get("start") is None else "the given start") if node < 0
                       else f"point {node}")
                tried.append(f"from {src}: {'reached' if res.reached else 'not reached'} ({res.steps} steps)")
                if res.reached:
                    got = (node, res)
                    break
                stop = np.asarray(pvals, float) + res.t * (np.asarray(values, float) - np.asarray(pvals, float))
                at = ", ".join(f"{nm} = {v:.6g}" for nm, v in zip(names, stop))
                notes.append(f"from {src}: {res.reason} (at {at}, SI)" if res.t > 0 else f"from {src}: {res.reason}")
            if got is not None:
                node, res = got
                sol = res.solution
                if system.nx <= FACTORS_MAX_UNKNOWNS and res.lu is not None:
                    if len(_FACTORS) > 4 * MAX_FACTORS_KEPT:
                        _FACTORS.clear()
                    _FACTORS[(task.get("sweep_id"), id(system), int(index))] = (sol.x_vec.copy(), p.copy(), res.lu)
                row.update(converged=True, iterations=int(sol.iterations), residual_norm=float(sol.residual_norm),
                           method="branch", reason="", tolerance=float(sol.tolerance), branch=branch, parent=int(node),
                           stable=sol.stable, n_unstable=sol.n_unstable,
                           stability_value=_float(sol.stability_value),
                           outputs={k: float(val) for k, val in sol.outputs.items()},
                           x=[float(a) for a in sol.x_vec])
            else:
                row.update(converged=False, iterations=0, residual_norm=float("nan"), method="branch",
                           reason=f"not reached on {_whose(task)} branch: " + "; ".join(notes), tolerance=float(tol),
                           outputs={})
        except KeyboardInterrupt:  # the point being solved is not a failure: it gets no row
            break
        except Exception as exc:  # a point's failure never stops the sweep
            row.update(converged=False, iterations=0, residual_norm=float("nan"), method="error",
                       reason=f"{type(exc).__name__}: {exc}", outputs={}, tolerance=float("nan"))
        row["tried"] = "; ".join(tried)
        row["seconds"] = time.perf_counter() - t0
        rows.append(row)
    return rows


def _float(v):
    return float("nan") if v is None else float(v)


def _tolerance(system, tol):
    from ...solve import case_tolerance

    return float(tol) if tol is not None else case_tolerance(system)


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
                       f"before: {old.get('reason', '')}", tolerance=float(sol.tolerance),
                       branch="cold" if sol.converged else "", parent=-1,
                       stable=sol.stable if sol.converged else None,
                       n_unstable=sol.n_unstable if sol.converged else None,
                       stability_value=_float(sol.stability_value) if sol.converged else float("nan"))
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
    """The case's own equilibrium at the structure ``task["anchor_structure"]`` (the case's own when
    empty): the start of every branch of the sweep. (swept values, x) or None."""
    from ...solve import solve

    svals = task.get("anchor_structure") or ()
    structural = {n: _si_text(v, u) for n, v, u in zip(task["structural"], svals, task["structural_units"])}
    case, system = _system_for(task["case_path"], task["overrides"], structural)
    start = task.get("start")
    if start is not None:
        # a chosen equilibrium of the case (a root of several): Newton from it must stay on it
        sol = solve(system, x0=np.asarray(start, float), method="newton", tol=task["tol"])
        xs = np.maximum(system.scales()[0], 1e-300)
        if not sol.converged or np.max(np.abs((sol.x_vec - np.asarray(start, float)) / xs)) > 1e-6:
            return None
    else:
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
@dataclass(frozen=True)
class SweepOptions:
    """How a sweep runs; its defaults in one place (``sweep(..., options=SweepOptions(workers=2))`` or the
    same names as keywords)."""

    workers: int = 1                  # local worker processes
    dask: object = None               # a scheduler address, "local:N" or a distributed.Client
    resume: bool = False              # keep the journal's rows, compute the rest
    method: str | None = None         # the anchors' solve method (default the case's)
    tol: float | None = None          # tolerance (default the case's numerics)
    batch: int | None = None          # points per task (default 1 in process, 4 with workers)
    with_x: bool = False              # a column x with each converged point's unknowns
    retry_failed: bool = False        # then solve the failed points cold (rows labelled branch "cold")
    partial: bool = False             # on an interrupt, return the rows done instead of raising
    start_workers: str = "auto"       # "auto": in process until the work outweighs starting workers; "always"
    start: tuple | None = None        # the unknowns of the case's equilibrium to follow (default: its solve)


def sweep(case, grid: dict | None = None, *, samples: pd.DataFrame | None = None, out=None,
          overrides: dict | None = None, progress=None, options: SweepOptions | None = None,
          **settings) -> pd.DataFrame:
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
    the same rows as an uninterrupted one: a point's parents depend only on
    the grid and on earlier rounds' outcomes (:mod:`.rounds`), and a journal
    row is reused only where its parents are this run's.
    ``retry_failed``: like ``resume``, then every failed point solved again
    cold with the full fallback chain (rows ``branch: cold``; column ``tried``
    says what was tried).
    ``method``, ``tol``: for the anchors' and cold solves and the tolerance (default: the
    case's numerics). ``batch``: points per task (default 1 in process, 4
    with workers). ``with_x``: add a column ``x`` with each converged point's
    unknowns (an array; None for failures and for rows read back from a
    finished file). ``progress``: a callback ``(stage, done, total, note)``
    (:mod:`samara_nlp.core.progress`); the sweep itself prints nothing.
    ``start_workers``: ``"auto"`` runs in process until the measured work of the remaining points
    outweighs starting the ``workers`` (:data:`WORKER_START_S` each), ``"always"`` starts them at once
    (the rows are the same either way). ``start``: the unknowns of the equilibrium whose branch the
    points are reached on (a chosen root of several, :func:`samara_nlp.studies.sensitivity.chosen_root`;
    default the case's solve); Newton from it must stay on it. ``partial``: on an interrupt, return the points done so far (the
    summary's ``interrupted`` set; the journal, if any, is kept for a
    resume) instead of raising ``KeyboardInterrupt``. The frame's
    ``attrs["summary"]`` holds points, converged, failed, computed, reused,
    retried, recovered, wall time, points per second, workers, tolerance
    and interrupted.
    """
    from ...core.limits import check_tolerance
    from ...solve import case_tolerance, check_method

    try:
        opts = dataclasses.replace(options or SweepOptions(), **settings)
    except TypeError as exc:
        raise CaseError("sweep", None, f"options among {', '.join(f.name for f in dataclasses.fields(SweepOptions))} "
                        f"({exc})") from None
    workers, dask, resume, method, tol, batch = (opts.workers, opts.dask, opts.resume, opts.method, opts.tol,
                                                 opts.batch)
    with_x, retry_failed, partial, start_workers = opts.with_x, opts.retry_failed, opts.partial, opts.start_workers
    start = None if opts.start is None else [float(v) for v in np.asarray(opts.start, float).reshape(-1)]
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
    for n in names:      # a name the system does not take with these options (held_cone_angle with coning: free,
        if n not in base.p_names:          # an initial state release.*) was a KeyError traceback
            raise CaseError("grid", n, f"a parameter the equilibrium takes with these options (known: "
                            f"{', '.join(base.p_names)})")
    # a long sweep pays for merged common subexpressions in its derivative Functions (about 10
    # Jacobians a point); each worker decides for its own share
    evaluations = 10 * len(table)    # the same in every process, whatever the workers: identical rows
    base.graph.prefer_cse(evaluations)
    if method is not None:
        check_method(base, method, "method")
    chash = case_hash(case)
    # rows met at another tolerance are not this run's (a resume at 1e-13 kept rows met to 1e-4)
    import hashlib
    chash = hashlib.sha1(f"{chash}|tol={float(tol if tol is not None else case_tolerance(case))!r}".encode()
                         ).hexdigest()[:16]
    if start is not None:
        if structural:
            raise CaseError("start", None, "a sweep of non-structural parameters only (a chosen equilibrium is "
                            "one structure's)")
        if len(start) != base.nx:
            raise CaseError("start", None, f"{base.nx} unknowns ({', '.join(base.x_names)}), not {len(start)}")
        # another start is another branch: its rows are not this one's (journal keys)
        chash = hashlib.sha1((chash + repr(start)).encode()).hexdigest()[:16]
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
    execu, n_workers, rows_new, rows_retry, latest = None, 1, [], [], {}
    interrupted = False
    bar = None
    done = {}
    guard = CtrlC().__enter__()
    try:
        wanted = set(keys)
        done = {k: v for k, v in (journal.rows if journal else {}).items() if k in wanted}
        if case.path is not None:
            case_path, over_text = str(case.path), case_overrides(case)
        else:
            case_path, over_text = f"<memory:{chash}>", {}
        task_base = {"case_path": case_path, "overrides": over_text, "names": names, "structural": structural,
                     "structural_units": [spec.parameter(n).unit for n in structural], "all_names": all_names,
                     "span": span.tolist(), "method": method, "tol": tol, "evaluations": evaluations,
                     "case_tol": float(tol if tol is not None else case_tolerance(case)), "start": start,
                     "sweep_id": f"{os.getpid()}:{time.monotonic_ns()}"}
        _FACTORS.clear()
        # the caller's own case and system serve the in-process solves (no rebuild, even if not on disk)
        _CACHE[(case_path, tuple(sorted((k, str(v)) for k, v in over_text.items())), ())] = (case, base)
        bar = _Progress(npts, 0, progress)
        if start_workers not in ("auto", "always"):
            raise CaseError("start_workers", str(start_workers), "'auto' or 'always'")
        execu = _Executors(workers, dask, batch, start_workers == "always")
        # the case's own structure (a structural parameter the case leaves to its default matches no grid value)
        base_struct = tuple(float(case[n]) if n in case.parameters else float("nan") for n in structural)
        _run_rounds(execu, vals, keys, shape, pidx, sidx, span, names, structural, task_base, journal, done, bar,
                    rows_new, base_struct, latest)
        n_workers = execu.used
        if retry_failed:
            current = dict(done)
            current.update(latest)
            failed = [(i, current[keys[i]]) for i in range(npts) if keys[i] in current and
                      not current[keys[i]].get("converged")]
            bar.total += len(failed)
            if failed:
                runner, _ = execu.for_round(len(failed))
                _run_retries(runner, failed, int(batch) if batch else 1, vals, keys, task_base, journal, bar,
                             rows_retry)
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
    allrows.update(latest)               # a point's latest attempt is its row
    for r in rows_retry:
        allrows[r["key"]] = r
    fresh = {r["key"] for r in rows_new + rows_retry}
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
                           "computed": len(rows_new), "reused": len(set(allrows) - fresh), "wall_s": wall,
                           "retried": len(rows_retry), "recovered": sum(bool(r.get("converged")) for r in rows_retry),
                           "points_per_s": (len(rows_new) / wall) if wall > 0 else float("nan"),
                           "workers": n_workers, "tolerance": float(tol if tol is not None else case_tolerance(case)),
                           "interrupted": interrupted, "branches": branch_summary(df)}
    from ...solve.stability import EIGENVALUES, SPIN_SLOPE, criterion

    kind = criterion(base)      # what stability_value is, for this model (its unit differs by criterion)
    df.attrs["stability_value"] = {
        EIGENVALUES: ("the rightmost eigenvalue's real part", "1/s"),
        SPIN_SLOPE: ("the reduced spin-torque slope dQ/dOmega, other balances held (the spin residual's unit per "
                     "the spin unknown's)", None)}.get(kind, ("none: the model has no stability criterion", None))
    return df


def branch_summary(df) -> list:
    """Per branch label: its points, and how many are stable, unstable and of unknown stability."""
    out = []
    for label, part in df[df["converged"]].groupby("branch", sort=True):
        st = part["stable"]
        out.append({"branch": str(label), "points": int(len(part)), "n_stable": int((st == True).sum()),  # noqa: E712
                    "n_unstable": int((st == False).sum()), "n_unknown": int(st.isna().sum())})  # noqa: E712
    return out


class _Executors:
    """Where a round runs: in process until the work is known to outweigh starting the workers (a
    worker's spawn, imports and graph build, :data:`WORKER_START_S`), then in the local processes;
    on Dask when asked. The rows are the same wherever they run."""

    def __init__(self, workers, dask, batch, always=False):
        self.serial, self.pool, self.workers, self.dask, self.batch = Serial(), None, int(workers), dask, batch
        self.seconds, self.used, self.always = [], 1, always

    def for_round(self, remaining: int):
        if self.pool is None:
            if self.dask is not None:
                self.pool = Dask(self.dask)
            elif self.workers > 1 and (self.always or self.seconds and remaining >= 2 * self.workers and
                                       float(np.mean(self.seconds)) * remaining > WORKER_START_S * self.workers):
                self.pool = Processes(self.workers)
        if self.pool is not None:
            self.used = self.pool.workers
            return self.pool, int(self.batch) if self.batch else 4
        return self.serial, int(self.batch) if self.batch else 1


    def close(self, cancel=False):
        if self.pool is not None:
            self.pool.close(cancel=cancel)
            self.pool = None


WORKER_START_S = 2.0   # a spawned worker's start: imports and the first graph build (benchmarks/sweep.py)


def _run_rounds(execu, vals, keys, shape, pidx, sidx, span, names, structural, task_base, journal, done, bar,
                out, base_struct, latest):
    """Reach the points round by round from the anchors (:mod:`.rounds`); rows to ``out`` and the journal.
    ``done``: rows read back from the journal (reused where their parents are those of this run);
    ``latest``: filled with key -> the row of the point's latest attempt, computed or read back (kept
    as far as it got when interrupted)."""
    n = len(vals)
    nbrs = neighbour_graph(vals, shape, pidx, sidx, span)
    groups = sorted({tuple(float(a) for a in vals[i, sidx]) for i in range(n)},
                    key=lambda g: (g != base_struct, g))
    reached, labels, anchors = {}, {}, {}
    adjacent = set()            # unreached points next to a reached one (the only ones a round can try)
    for gi, g in enumerate(groups):
        node = -1 - gi
        anchor = _solve_anchor(dict(task_base, anchor_structure=list(g),
                                    start=task_base.get("start") if g == base_struct else None))   # in process
        label = CASE_BRANCH if g == base_struct else CASE_BRANCH + "@" + ",".join(
            f"{nm}={v:g}" for nm, v in zip(structural, g))
        anchors[node] = (g, anchor)
        if anchor is None:
            continue
        reached[node] = (list(anchor[0]), list(anchor[1]))
        labels[node] = label
        for i in anchor_links(vals, pidx, sidx, span, anchor[0], g, shape):
            nbrs[i] = sorted(set(nbrs[i]) | {node})
            adjacent.add(i)

    def point_values(node):
        return reached[node][0] if node < 0 else [float(a) for a in vals[node, pidx]]

    def dist(i, j):
        a = np.asarray(point_values(j), float) if j < 0 else vals[j, pidx]
        return float(_distances(np.asarray(a, float).reshape(1, -1), vals[i, pidx], span)[0])

    tried, retries = {}, {}
    unreached = set(range(n))
    last_sync = time.perf_counter()
    while True:
        check_interrupt()
        attempts = next_round(unreached, reached, nbrs, tried, dist, among=adjacent)
        if not attempts:
            break
        snapshot = dict(reached)
        todo = []
        for i, parents in attempts:
            tried.setdefault(i, set()).update(parents)
            old = done.get(keys[i])
            if old is not None and ("parents" not in old or list(old["parents"]) == list(parents)):
                # journalled with these parents, or a finished run's row (its file holds final rows only)
                _record(old, i, reached, unreached, labels, vals[i, pidx])   # this attempt's row is journalled
                latest[keys[i]] = old
                continue
            usable = [(j, snapshot[j][0], snapshot[j][1]) for j in parents if snapshot[j][1] is not None]
            # the branch a point joins: its nearest reached parent's (every parent of a round is on one
            # sheet per structure here, the case's)
            todo.append((i, keys[i], [float(a) for a in vals[i, pidx]], [float(a) for a in vals[i, sidx]],
                         usable, labels[parents[0]]))
        inflight = {}
        runner, bsize = execu.for_round(len(unreached)) if todo else (None, 1)
        queue = deque(todo[k:k + bsize] for k in range(0, len(todo), bsize))

        def submit_next():
            if queue:
                chunk = queue.popleft()
                inflight[runner.submit(run_steps, dict(task_base, attempts=chunk))] = chunk

        for _ in range(max(1, runner.workers if runner is not None else 1)):
            submit_next()
        while inflight:
            finished, _ = runner.wait(list(inflight))
            for f in finished:
                if f not in inflight:      # resubmitted after a pool restart
                    continue
                chunk = inflight.pop(f)
                try:
                    rows = f.result()
                except Exception as exc:
                    n = retries.get(chunk[0][0], 0)
                    if n < 2:
                        retries[chunk[0][0]] = n + 1
                        if (type(exc).__name__ == "BrokenProcessPool" and hasattr(runner, "restart")
                                and getattr(f, "generation", None) == getattr(runner, "generation", None)):
                            # a worker process died: the pool and all its tasks are gone; start them again
                            # (a future of an older pool, already replaced, is only this chunk's to resubmit)
                            lost = [chunk] + list(inflight.values())
                            inflight.clear()
                            runner.restart()
                            for c in lost:
                                inflight[runner.submit(run_steps, dict(task_base, attempts=c))] = c
                        else:
                            inflight[runner.submit(run_steps, dict(task_base, attempts=chunk))] = chunk
                        continue
                    rows = [{"point": int(i), "key": k, "parents": [int(pp[0]) for pp in par],
                             "values": dict(zip(task_base["all_names"], map(float, vals[i]))), "converged": False,
                             "iterations": 0, "residual_norm": float("nan"), "method": "error",
                             "reason": f"the worker failed three times: {type(exc).__name__}: {exc}", "outputs": {},
                             "tried": "",
                             "tolerance": float("nan"), "branch": "", "parent": -1}
                            for i, k, _, _, par, _ in chunk]
                for r in rows:
                    _record(r, int(r["point"]), reached, unreached, labels, vals[int(r["point"]), pidx])
                    execu.seconds.append(float(r.get("seconds", 0.0)))
                    latest[r["key"]] = r
                if journal:
                    journal.write(rows, replace=True)
                    if time.perf_counter() - last_sync > 0.5:
                        journal.sync()
                        last_sync = time.perf_counter()
                out.extend(rows)
                bar.update(rows)
                if len(rows) < len(chunk):      # the worker stopped for a Ctrl-C
                    check_interrupt()
                    raise KeyboardInterrupt
                check_interrupt()
                submit_next()
        for j in set(reached) - set(snapshot):           # reached in this round: their neighbours are next
            if j >= 0:
                adjacent.update(nbrs[j])
        adjacent &= unreached
    missing = []
    for i in sorted(unreached):
        if i not in tried:     # no neighbour ever reached: say why
            g = tuple(float(a) for a in vals[i, sidx])
            node = -1 - groups.index(g)
            why = (("the case's own equilibrium did not converge" if task_base.get("start") is None else
                    "the given start is not an equilibrium of the case") if anchors[node][1] is None else
                   f"no neighbour of this point was reached on {_whose(task_base)} branch")
            missing.append({"point": int(i), "key": keys[i], "parents": [],
                            "values": dict(zip(task_base["all_names"], map(float, vals[i]))), "converged": False,
                            "iterations": 0, "residual_norm": float("nan"), "method": "branch",
                            "reason": f"not reached on {_whose(task_base)} branch: {why}", "outputs": {}, "tried": "",
                            "tolerance": task_base["case_tol"], "branch": "", "parent": -1})
    if missing:
        if journal:
            journal.write(missing, replace=True)
        out.extend(missing)
        bar.update(missing)
        latest.update((r["key"], r) for r in missing)
    return latest


def _whose(task) -> str:
    """Whose branch a sweep follows, for its messages: the case's, or that of the start it was given (a chosen root)."""
    return "the case's" if task.get("start") is None else "the start's"


def _record(row, i, reached, unreached, labels, pv):
    """A row that reached its point on a branch from the anchors makes the point a parent for later rounds."""
    if row.get("converged") and str(row.get("branch", "")).startswith(CASE_BRANCH):
        reached[i] = (list(pv), row.get("x"))
        labels[i] = row["branch"]
        unreached.discard(i)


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
    df["branch"] = df["branch"].fillna("").astype(str)
    df["parent"] = df["parent"].fillna(-1).astype(int)
    df["stable"] = pd.array([None if v is None or (isinstance(v, float) and math.isnan(v)) else bool(v)
                             for v in df["stable"]], dtype="boolean")
    df["n_unstable"] = pd.array(df["n_unstable"].where(df["n_unstable"].notna(), None), dtype="Int64")
    df["stability_value"] = df["stability_value"].astype(float)
    return df


def _write_parquet(df, out: Path):
    """The results, ``.parquet`` or ``.csv`` by the suffix of ``out``."""
    from ...core.serialize import write_table_file

    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f"{out.name}.tmp{out.suffix}")       # the suffix says the format
    write_table_file(df, tmp)
    fsync_file(tmp)
    os.replace(tmp, out)


__all__ = ["sweep", "SweepOptions", "parameter_columns", "run_steps", "retry_batch", "case_hash", "case_overrides", "point_key", "parse_grid", "parse_range", "split_range",
           "latin_hypercube", "grid_frame", "serpentine_order", "nearest_neighbour_order", "FIXED_COLUMNS",
           "STATUS_COLUMNS", "JOURNAL_VERSION"]
