"""One sweep, four ways: in process, 2 local worker processes, a 2-worker Dask cluster, and the peer a
user writes by hand: a plain loop of ``scipy.optimize.fsolve`` started at every point from the case's
nominal solution (finite-difference Jacobians; it lands on whichever root is nearest, so its rows are not
branch-true: the table counts how many of its converged points are on the case's branch).

Default problem: the decelerator test-6 article (cases/decelerator/test6.yaml,
162 unknowns), a grid in tip-mass c.g. x tip-mass weight around test 6;
``--model seed001`` uses the printed samara seed (4 unknowns) on a mass x span
grid instead. Each configuration runs in its own process (its own
imports, graph builds and anchor solve, all inside the timed wall time).
Peak memory is the largest total resident set of that process and all its
children (worker processes included), sampled from /proc every 50 ms.
Every run has one BLAS thread per process. The results of every
configuration are compared with the serial one point by point.

    python benchmarks/sweep.py [--model decelerator|seed001] [--n 15] [--markdown]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = {
    "decelerator": (ROOT / "cases" / "decelerator" / "test6.yaml",
                    lambda n: {"tip_mass.cg_chord_fraction": f"33 percent:38 percent:{n}",
                               "tip_mass.weight": f"0.25 lb:0.32 lb:{n}"}),
    "seed001": (ROOT / "cases" / "seed001" / "acer_palmatum_printed.yaml",
                lambda n: {"mass": f"0.30 g:0.40 g:{n}", "span": f"34 mm:40 mm:{n}"}),
}
CONFIGS = {"serial": {"workers": 1}, "2 local processes": {"workers": 2, "start_workers": "always"},
           "--workers 2 (auto: in process below the workers' start-up)": {"workers": 2},
           "dask LocalCluster, 2 workers": {"dask": "local:2"}, "peer: scipy fsolve loop from the nominal": None}


def _fsolve_loop(path, grid):
    """The peer: every grid point from the nominal solution by fsolve (MINPACK hybrd, FD Jacobian)."""
    import pandas as pd
    import scipy.optimize as so

    import samara_nlp
    from samara_nlp.studies.sweep import grid_frame

    case = samara_nlp.load_case(path)
    system = samara_nlp.build(case)
    nominal = samara_nlp.solve(system)
    table, _ = grid_frame(grid, case.spec)
    rows = []
    for _, point in table.iterrows():
        p = system.p0.copy()
        for name, v in point.items():
            p[system.p_index(name)] = v
        x = so.fsolve(lambda x: system.eval_residual(x, p), nominal.x_vec)
        r = system.eval_residual(x, p) / system.scales(p)[1]
        ok = bool(np.all(np.isfinite(r)) and np.max(np.abs(r)) <= 1e-10)
        y = system.eval_outputs(x, p) if ok else {}
        rows.append({"converged": ok, "branch": "", **{k: y.get(k, np.nan) for k in ("sink_rate_m_s", "spin_rate_hz")}})
    df = pd.DataFrame(rows)
    df.attrs["summary"] = {"points": len(df), "converged": int(df["converged"].sum()), "workers": 1}
    return df


def _tree_rss_kib(root: int) -> int:
    """Total VmRSS of ``root`` and its descendants (Linux /proc)."""
    children = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as fh:
                    ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
                children.setdefault(ppid, []).append(int(d))
            except (OSError, ValueError, IndexError):
                pass
    total, todo = 0, [root]
    while todo:
        pid = todo.pop()
        try:
            with open(f"/proc/{pid}/status") as fh:
                for line in fh:
                    if line.startswith("VmRSS:"):
                        total += int(line.split()[1])
                        break
        except OSError:
            pass
        todo.extend(children.get(pid, []))
    return total


def one(model, config, n, out):
    peak = [0]
    stop = threading.Event()

    def sample():
        while not stop.is_set():
            peak[0] = max(peak[0], _tree_rss_kib(os.getpid()))
            stop.wait(0.05)

    th = threading.Thread(target=sample, daemon=True)
    th.start()
    t0, c0 = time.perf_counter(), time.process_time()
    from samara_nlp.studies.sweep import sweep

    path, grid = PROBLEMS[model]
    if CONFIGS[config] is None:
        df = _fsolve_loop(path, grid(n))
    else:
        df = sweep(path, grid=grid(n), progress=False, **CONFIGS[config])
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    stop.set()
    th.join()
    df.drop(columns=[c for c in df.columns if c == "x"]).to_parquet(out)
    s = df.attrs["summary"]
    return {"config": config, "wall_s": wall, "cpu_s": cpu, "points": s["points"], "converged": s["converged"],
            "workers": s["workers"], "peak_rss_mib": peak[0] / 1024,
            "methods": df["method"].value_counts().to_dict() if "method" in df else {}}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", choices=list(PROBLEMS), default="decelerator")
    ap.add_argument("--n", type=int, default=15, help="points per grid axis (n x n points)")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.model, args.one, args.n, args.out)))
        return
    import pandas as pd

    tmp = Path(os.environ.get("TMPDIR", "/tmp")) / f"samara_bench_sweep_{os.getpid()}"
    tmp.mkdir(parents=True, exist_ok=True)
    # one BLAS thread everywhere (dask and the local pool do this for their workers): the serial run
    # then measures the same per-point work, and a busy machine does not swamp it with idle threads
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    rows, frames = [], {}
    for config in CONFIGS:
        out = tmp / f"{len(rows)}.parquet"
        res = subprocess.run([sys.executable, __file__, "--model", args.model, "--n", str(args.n), "--one", config,
                              "--out", str(out)], capture_output=True, text=True, cwd=ROOT, env=env)
        if res.returncode != 0:
            sys.exit(f"{config} failed:\n{res.stderr[-2000:]}")
        rows.append(json.loads(res.stdout.strip().splitlines()[-1]))
        frames[config] = pd.read_parquet(out)
        print(f"  {config}: {rows[-1]['wall_s']:.1f} s", file=sys.stderr)
    ref = frames["serial"]
    base = rows[0]["points"] / rows[0]["wall_s"]
    head = ["configuration", "workers", "points", "converged", "on the case's branch", "points/s", "speed-up",
            "CPU s (this process)", "CPU / serial", "peak RSS MiB (all processes)", "max rel. diff. to serial"]
    lines = []
    for r in rows:
        df = frames[r["config"]]
        ok = ref["converged"].to_numpy() & df["converged"].to_numpy()
        same = bool((ref["converged"] == df["converged"]).all())
        diff = max(float(np.max(np.abs(df[o].to_numpy()[ok] - ref[o].to_numpy()[ok]) /
                                np.maximum(np.abs(ref[o].to_numpy()[ok]), 1e-300), initial=0.0))
                   for o in ("sink_rate_m_s", "spin_rate_hz"))
        if CONFIGS[r["config"]] is None:
            same, diff = True, float("nan")     # the peer lands on other roots: no point-by-point comparison
        rate = r["points"] / r["wall_s"]
        # a peer's converged point is on the case's branch where the serial branch-true sweep has the same root
        on = ok & np.isclose(df["sink_rate_m_s"].to_numpy(), ref["sink_rate_m_s"].to_numpy(), rtol=1e-6, atol=0)
        lines.append([r["config"], str(r["workers"]), str(r["points"]), str(r["converged"]), str(int(on.sum())),
                      f"{rate:.2f}", f"{rate / base:.2f}", f"{r['cpu_s']:.2f}", f"{r['cpu_s'] / rows[0]['cpu_s']:.2f}",
                      f"{r['peak_rss_mib']:.0f}",
                      f"{diff:.1e}" + ("" if same else " (converged flags differ)")])
    path, grid = PROBLEMS[args.model]
    print(f"sweep of {path.relative_to(ROOT)} over {', '.join(grid(args.n))} ({args.n} x {args.n} points); "
          f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} at the end")
    if args.markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "|".join("---" if i == 0 else "---:" for i in range(len(head))) + "|")
        for l in lines:
            print("| " + " | ".join(l) + " |")
    else:
        from samara_nlp.interface.tables import table

        print(table(head, lines))
    print("\nhow the points were solved (serial): " + ", ".join(f"{k} {v}" for k, v in rows[0]["methods"].items()))
    print("CPU s: the coordinating process only (workers' CPU not included); wall and peak memory include them")


if __name__ == "__main__":
    main()
