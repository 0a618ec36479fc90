"""``samara sweep``: a case solved over a grid or Latin-hypercube samples.

    samara sweep CASE --grid "mass=0.30 g:0.38 g:9" [--grid NAME=V1,V2,...] --out FILE.parquet
    samara sweep CASE --lhs "span=30 mm:45 mm" --lhs "mass=0.3 g:0.4 g" --samples 200 --seed 1 --out FILE.parquet
        [--workers N | --dask ADDRESS | --dask local:N] [--resume] [--set NAME=VALUE]...

Exit 0 when every point converged, 3 when some did not (the file is still
written, failures with their reasons), 2 on bad input.
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from ...core.errors import CaseError
from ...core.methods import METHODS
from ..common import add_case_arguments


def register(subparsers):
    p = subparsers.add_parser("sweep", help="solve a case over a parameter grid or Latin-hypercube samples",
                              description=__doc__.split("\n\n")[0].split(": ", 1)[1])
    add_case_arguments(p)
    p.add_argument("--grid", action="append", metavar="NAME=START:STOP:N",
                   help='a grid axis with units, e.g. --grid "mass=0.30 g:0.38 g:9", or NAME=V1,V2,... (repeatable)')
    p.add_argument("--lhs", action="append", metavar="NAME=LOW:HIGH",
                   help='a Latin-hypercube range with units, e.g. --lhs "span=30 mm:45 mm" (repeatable)')
    p.add_argument("--samples", metavar="N", help="number of Latin-hypercube samples (with --lhs)")
    p.add_argument("--seed", metavar="S", help="seed of the Latin-hypercube samples (default 0)")
    p.add_argument("--out", metavar="FILE.parquet|FILE.csv", required=True,
                   help="results: one row per point (journal FILE.parquet.parts/ while running)")
    p.add_argument("--workers", metavar="N", default="1", help="local worker processes (default 1: in process)")
    p.add_argument("--dask", metavar="ADDRESS", help="a dask scheduler address, or local:N for a local cluster")
    p.add_argument("--dask-dashboard", metavar="HOST:PORT", nargs="?", const="127.0.0.1:8787",
                   help="with --dask local:N: serve Dask's dashboard (default off; plain HTTP without "
                   "authentication, readable by every user of the machine; default address 127.0.0.1:8787)")
    p.add_argument("--resume", action="store_true", help="keep the points already in the journal; compute the rest")
    p.add_argument("--retry-failed", action="store_true",
                   help="like --resume, then solve every failed point of OUT again, cold, with the full fallback "
                   "chain (journalled; column 'tried' says what was tried)")
    p.add_argument("--method", choices=METHODS,
                   help="solver for cold starts (default: the case's)")
    p.add_argument("--tol", help="tolerance on the scaled residual (default: the case's)")
    p.add_argument("--batch", metavar="N", help="points per task (default 1 in process, 4 with workers)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (it shows on a terminal only)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def _whole(text, flag, low=1, high=None):
    from ...core.limits import whole_number

    return whole_number(str(text), flag, low, high)


def run(args) -> int:
    from ..common import load_from_args
    from ...studies.sweep import latin_hypercube, parse_grid, parse_range, sweep

    from ...core.limits import MAX_GRID_POINTS, check_tolerance
    from ..outputs import check_writable

    workers = _whole(args.workers, "--workers", 1, max(64, 4 * (os.cpu_count() or 1)))
    batch = _whole(args.batch, "--batch", 1, 10_000) if args.batch is not None else None
    tol = check_tolerance(args.tol, "--tol") if args.tol is not None else None
    from ..outputs import TABLE_SUFFIXES

    check_writable(args.out, "--out", TABLE_SUFFIXES)
    if args.dask is not None:
        from ...studies.sweep.executors import local_workers

        local_workers(args.dask, "--dask")
    if args.dask_dashboard is not None:
        if not str(args.dask or "").startswith("local:"):
            raise CaseError("--dask-dashboard", args.dask_dashboard, "--dask local:N (a cluster of your own "
                            "serves its dashboard as configured in Dask)")
        host, _, port = str(args.dask_dashboard).rpartition(":")
        if host not in ("127.0.0.1", "localhost", "::1", "[::1]") or not port.isascii() or not port.isdigit() \
                or not 0 < int(port) < 65536:
            raise CaseError("--dask-dashboard", args.dask_dashboard, "a loopback address HOST:PORT "
                            "(127.0.0.1:8787; the dashboard has no authentication)")
    if args.dask is not None and workers > 1:
        raise CaseError("--workers", str(workers), "not together with --dask (the cluster's workers are used)")
    if args.grid and args.lhs:
        raise CaseError("--lhs", args.lhs[0], "either --grid axes or --lhs ranges, not both")
    if not args.grid and not args.lhs:
        raise CaseError("--grid", None, "at least one --grid NAME=START:STOP:N (or --lhs NAME=LOW:HIGH with --samples N)")
    if args.lhs and args.samples is None:
        raise CaseError("--samples", None, "the number of Latin-hypercube samples (with --lhs)")
    if args.samples is not None and not args.lhs:
        raise CaseError("--samples", str(args.samples), "--lhs ranges to sample")
    seed = _whole(args.seed, "--seed", 0, 2**32 - 1) if args.seed is not None else 0
    if args.seed is not None and not args.lhs:           # a grid has nothing to seed: not silently ignored
        raise CaseError("--seed", str(args.seed), "--lhs ranges to sample (a --grid takes no seed)")
    case = load_from_args(args)
    grid = samples = None
    if args.grid:
        grid = {}
        for text in args.grid:
            name, values = parse_grid(text, case.spec, where="--grid")
            if name in grid:
                raise CaseError("--grid", text, f"one axis per parameter ({name} is given twice)")
            grid[name] = values
        total = 1
        for v in grid.values():
            total *= len(v)
        if total > MAX_GRID_POINTS:
            raise CaseError("--grid", " x ".join(str(len(v)) for v in grid.values()),
                            f"at most {MAX_GRID_POINTS} points in a sweep (these axes give {total})")
    else:
        ranges = {}
        for text in args.lhs:
            name, rng = parse_range(text, case.spec, where="--lhs")
            if name in ranges:
                raise CaseError("--lhs", text, f"one range per parameter ({name} is given twice)")
            ranges[name] = rng
        samples = latin_hypercube(ranges, _whole(args.samples, "--samples", 1, MAX_GRID_POINTS),
                                  seed)
    if grid is not None:
        _check_points(case, grid, None, "--grid")
    else:
        _check_points(case, {c: samples[c].to_numpy() for c in samples.columns}, len(samples), "--lhs")
    if args.method:
        from ... import build
        from ...solve import check_method

        check_method(build(case), args.method, "--method")
    from contextlib import nullcontext

    dashboard = nullcontext()
    if args.dask_dashboard is not None:
        import dask

        dashboard = dask.config.set({"samara.dashboard": args.dask_dashboard})
        print(f"samara sweep: warning: the Dask dashboard at http://{args.dask_dashboard} is plain HTTP without "
              "authentication: every user of this machine can read it", file=sys.stderr)
    try:
        with dashboard:
            df = sweep(case, grid=grid, samples=samples, workers=workers, dask=args.dask, out=args.out,
                       resume=args.resume, progress=args.progress, method=args.method, tol=tol, batch=batch,
                       retry_failed=args.retry_failed, partial=True)
    except KeyboardInterrupt:         # before any point was computed (the start-up)
        df = None
    if df is None or df.attrs.get("summary", {}).get("interrupted"):
        if hasattr(args.progress, "close"):
            args.progress.close()       # the message below is not printed over the bar
        journal = f"{args.out}.parts/rows.jsonl"
        done = 0 if df is None else len(df)
        partial = None
        if df is not None and done:
            from ..outputs import write_table

            partial = str(args.out) + ".partial" + Path(str(args.out)).suffix
            write_table(df, partial, case=case)
        if not Path(journal).exists() and not partial:     # stopped during the start-up: no journal to name
            print("samara: interrupted before the first point; nothing written", file=sys.stderr)
            return 130
        where = (f"; the rows so far are in {partial}" if partial else "")
        kept = f"{done} points kept in {journal}" if Path(journal).exists() else "nothing computed yet"
        print(f"samara: interrupted; {kept}{where}: run the same command with --resume to compute the rest",
              file=sys.stderr)
        return 130
    from ..common import grid_units
    from ..outputs import annotate_table

    typed = grid_units(case, args.grid or args.lhs)
    what, unit = df.attrs.get("stability_value", (None, None))
    annotate_table(args.out, case=case, display_units=typed,
                   notes=[f"stability_value: {what}" + (f" [{unit}]" if unit else "")] if what else (),
                   units={"stability_value": unit} if unit else None)
    stale = Path(str(args.out) + ".partial" + Path(str(args.out)).suffix)   # an interrupted run's rows, now in OUT
    for f in (stale, Path(f"{stale}.json")):                                 # (a resumed run left them)
        if f.is_file() and not f.is_symlink():
            f.unlink()
    s = df.attrs["summary"]
    failed = df[~df["converged"]]
    if args.json:
        from ...core.names import SCHEMA_VERSION
        print(json.dumps({"schema_version": SCHEMA_VERSION, "out": args.out, **s,
                          "failures": [{"point": int(r.point), "reason": r.reason} for r in failed.itertuples()]},
                         indent=2))
    else:
        print(f"{case.model}: {case.name}  sweep over "
              f"{', '.join(_axis_text(df[c], c, typed.get(c)) for c in df.columns[2:2 + _n_swept(df)])}")
        print(f"points: {s['points']}  converged: {s['converged']}  failed: {s['failed']}  "
              f"wall time: {s['wall_s']:.2f} s  {s['points_per_s']:.1f} points/s  "
              f"({s['computed']} computed, {s['reused']} from the journal; {s['workers']} worker"
              f"{'s' if s['workers'] != 1 else ''}; tolerance {s['tolerance']:g})")
        for b in s["branches"]:
            label = b["branch"]
            what = {"A": "the case's branch", "cold": "solved cold, not connected to the case's equilibrium"}.get(
                label, "the case's branch at another structure" if label.startswith("A@") else "")
            print(f"branch {label} ({what}): {b['points']} points, {b['n_stable']} stable, {b['n_unstable']} "
                  "unstable" + (f", {b['n_unknown']} of unknown stability" if b["n_unknown"] else ""))
        if s["failed"]:
            print(f"not converged: {s['failed']} points (beyond a fold of the case's branch, or failed: column "
                  "'reason')")
        if s.get("retried"):
            print(f"retried cold with the full chain: {s['retried']} failed points, {s['recovered']} now converged")
        print(f"results: {args.out}")
        for r in failed.head(5).itertuples():
            print(f"  failed point {r.point}: {r.reason}", file=sys.stdout)
        if len(failed) > 5:
            print(f"  ... and {len(failed) - 5} more (column 'reason')")
    if s["failed"]:          # the reason on stderr too (it was only on stdout)
        print(f"samara sweep: {s['failed']} points did not converge (column 'reason' of {args.out}); the others "
              "are written", file=sys.stderr)
        return 3
    return 0


# points checked one by one up to this many (30 us each for the airplane: 3 s); a larger sweep has the
# corners of its box checked (each axis at its least and greatest value), which hold every point between
# them for limits monotone in each parameter, as the models' are
MAX_CHECKED_POINTS = 100_000


def _check_points(case, axes, n_samples, flag):
    """The model's checks across parameters (ModelSpec.check) at the sweep's points, before any is solved:
    the sweep sets values without building again (an aileron inboard end past the outboard one was solved,
    exit 0). ``axes``: {name: values}, a grid's axes (``n_samples`` None) or the columns of samples."""
    import itertools

    import numpy as np

    from ...core.case import check_at, check_corners

    if case.spec.check is None:
        return
    names = list(axes)
    total = n_samples if n_samples is not None else int(np.prod([len(v) for v in axes.values()]))
    if total > MAX_CHECKED_POINTS:
        check_corners(case, {n: (float(np.min(v)), float(np.max(v))) for n, v in axes.items()}, flag)
        return
    points = zip(*axes.values()) if n_samples is not None else itertools.product(*axes.values())
    for point in points:
        check_at(case, dict(zip(names, point)), flag)


def _axis_text(values, column, unit):
    """``mass 0.0007 lb to 0.0009 lb (5 values)``: a swept column in the unit the user typed."""
    from ...core.names import split, unit_of
    from ...core.units import Quantity

    name = split(column)[0]
    lo, hi, n = float(values.min()), float(values.max()), int(values.nunique())
    si = unit_of(column) or ""
    if unit and si:
        try:
            f = float(Quantity(1.0, {"N·m": "N*m"}.get(si, si)).to(unit).magnitude)
            lo, hi, si = lo * f, hi * f, unit
        except Exception:        # a unit pint cannot convert to: the SI values
            pass
    return f"{name} {lo:.6g} {si} to {hi:.6g} {si} ({n} values)".replace("  ", " ")


def _n_swept(df):
    return list(df.columns).index("converged") - 2
