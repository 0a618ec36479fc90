"""The full sensitivity table: implicit function theorem against re-solving.

For every case parameter and every output, dy/dp at the solution:

  exact        samara_nlp.studies.sensitivity.sensitivity: dr/dx, dr/dp, dy/dx, dy/dp
               from the graph, one sparse LU of dr/dx, the ranked table
  fd-resolve   the finite-difference way: per parameter, two Newton solves
               at p_j (1 +/- 1e-5), each warm-started from the solution
               (CasADi's own Newton loop first on small systems; the case's
               full solver where Newton fails), then central differences
               (2 solves per parameter)

Each (problem, method) runs in its own process, so the peak resident memory
(ru_maxrss) is that run's; "RSS growth" is how much the peak rose from the
first call on (the imports and the solve before it excluded). Times are medians of
repeats, after one untimed call that builds the CasADi Jacobian Functions
("first call" includes it). The ratio is to exact in the same run; "max rel.
diff." compares each method's dy/dp with exact's for spin rate, sink rate and
cone angle, relative to the largest |dy/dp_j p_j| of that output.

    python benchmarks/sensitivity.py [--repeats 5] [--markdown]
"""
from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = {
    "seed001 printed rigid (n=4)": (ROOT / "cases/seed001/acer_palmatum_printed.yaml", {}),
    "seed001 printed coupled (n=84)": (ROOT / "cases/seed001/acer_palmatum_printed.yaml",
                                       {"flexibility": "coupled", "youngs_modulus": "1 GPa"}),
    "decelerator test 6 (n=162)": (ROOT / "cases/decelerator/test6.yaml", {}),
}
METHODS = ["exact", "fd-resolve"]
KEY = {"spin": ("spin_rate_hz", "spin_rate_rad_s"), "sink": ("sink_rate_m_s",), "cone": ("cone_angle_deg",)}
REL_STEP = 1e-5


def _rss_mib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def fd_resolve(system, sol, names):
    """dy/dp by central differences of re-solved equilibria: warm-started
    Newton, and where that fails the case's full solver (as a user would)."""
    import samara_nlp

    out = np.empty((len(system.y_names), len(names)))
    solves = iters = fallbacks = failed = 0
    for k, n in enumerate(names):
        j = system.p_index(n)
        h = REL_STEP * abs(sol.p_vec[j]) if sol.p_vec[j] else REL_STEP
        ys = []
        for sgn in (1, -1):
            p = sol.p_vec.copy()
            p[j] += sgn * h
            s = samara_nlp.solve(system, x0=sol.x_vec, p=p, method="newton", warm=True)
            solves += 1
            iters += s.iterations
            if not s.converged:
                fallbacks += 1
                s = samara_nlp.solve(system, x0=sol.x_vec, p=p)
                iters += s.iterations
            failed += not s.converged
            ys.append(np.asarray(system.outputs(s.x_vec, p), float).reshape(-1) if s.converged
                      else np.full(len(system.y_names), np.nan))
        out[:, k] = (ys[0] - ys[1]) / (2 * h)
    return out, {"solves": solves, "newton_iterations": iters, "fallbacks": fallbacks, "failed": failed}


def run_one(problem, method, repeats):
    import samara_nlp
    from samara_nlp.studies.sensitivity import derivatives, reported_parameters, sensitivity

    path, overrides = PROBLEMS[problem]
    case = samara_nlp.load_case(path, overrides=overrides or None)
    system = samara_nlp.build(case)
    sol = samara_nlp.solve(system)
    assert sol.converged, sol.message
    names = reported_parameters(system)
    cols = [system.p_index(n) for n in names]
    rss0 = _rss_mib()
    t0 = time.perf_counter()
    if method == "exact":
        sensitivity(system, sol)
    else:
        fd_resolve(system, sol, names[:1])
    first = time.perf_counter() - t0
    times, extra = [], {}
    for _ in range(repeats):
        t0 = time.perf_counter()
        if method == "exact":
            sensitivity(system, sol)
        else:
            dy, extra = fd_resolve(system, sol, names)
        times.append(time.perf_counter() - t0)
    _, exact = derivatives(system, sol)
    dy = exact[:, cols] if method == "exact" else dy
    ref = np.max(np.abs(exact[:, cols] * sol.p_vec[cols]), axis=1)
    diff = 0.0
    for alts in KEY.values():
        i = next(system.y_names.index(a) for a in alts if a in system.y_names)
        diff = max(diff, float(np.nanmax(np.abs(dy[i] - exact[i, cols]) * np.abs(sol.p_vec[cols])) / ref[i]))
    return {"problem": problem, "method": method, "parameters": len(names), "outputs": len(system.y_names),
            "time_ms": float(np.median(times)) * 1e3, "first_ms": first * 1e3, "max_rel_diff": diff,
            "peak_rss_mib": _rss_mib(), "rss_growth_mib": _rss_mib() - rss0, **extra}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--one", nargs=2, metavar=("PROBLEM", "METHOD"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(run_one(args.one[0], args.one[1], args.repeats)))
        return
    rows = []
    for prob in PROBLEMS:
        for m in METHODS:
            res = subprocess.run([sys.executable, __file__, "--one", prob, m, "--repeats", str(args.repeats)],
                                 capture_output=True, text=True)
            if res.returncode != 0:
                print(f"{prob} / {m} failed:\n{res.stderr[-2000:]}", file=sys.stderr)
                continue
            rows.append(json.loads(res.stdout.strip().splitlines()[-1]))
    sys.path.insert(0, str(ROOT))
    from samara_nlp.interface.tables import table

    base = {r["problem"]: r["time_ms"] for r in rows if r["method"] == "exact"}
    first = {r["problem"]: r["first_ms"] for r in rows if r["method"] == "exact"}
    head = ["problem", "method", "parameters x outputs", "solves", "fallbacks / failed", "time ms (median)",
            "time / exact", "first call ms", "one shot: time / exact's first call", "max rel. diff.",
            "peak RSS MiB", "RSS growth MiB"]
    body = [[r["problem"], r["method"], f"{r['parameters']} x {r['outputs']}", r.get("solves", "-"),
             f"{r['fallbacks']} / {r['failed']}" if "failed" in r else "-", f"{r['time_ms']:.2f}",
             f"{r['time_ms'] / base[r['problem']]:.1f}" if r["problem"] in base else "-",
             f"{r['first_ms']:.1f}",
             (f"{(r['first_ms'] if r['method'] == 'exact' else r['time_ms']) / first[r['problem']]:.2f}"
              if r["problem"] in first else "-"),
             f"{r['max_rel_diff']:.1e}", f"{r['peak_rss_mib']:.0f}", f"{r['rss_growth_mib']:.1f}"] for r in rows]
    print(table(head, body, markdown=args.markdown))
    print(f"\nfd-resolve: central differences, relative step {REL_STEP:g}, each solve warm-started from the "
          "solution; 'fallbacks': solves where Newton failed and the case's full solver was used, 'failed': "
          "not converged even so (that parameter's column left out of 'max rel. diff.'). Ratios are within this "
          "run; 'first call' of exact includes building the Jacobian Functions (dr/dp, dy/dx, dy/dp), which a "
          "one-shot table pays: the 'one shot' column compares re-solving with that first call.")


if __name__ == "__main__":
    main()
