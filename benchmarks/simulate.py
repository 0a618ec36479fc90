"""Side-by-side benchmark of the drop simulation: exact Jacobians against finite differences and SciPy.

Run:  python benchmarks/simulate.py [CASE] [--t-end 3]   (prints a markdown table)

The problem: ``cases/samara_drop/acer_palmatum.yaml`` (24 states: the blade's
four and 20 annulus inflows), dropped from rest and integrated to ``--t-end``
seconds, every method on the same scaled states ``x / x_scale`` with the same
``rtol = atol = 1e-8`` and 600 output points:

* samara_nlp: CasADi CVODES (BDF, Newton) with the exact Jacobian from the graph;
* CVODES, FD Jacobian: the same integrator, its Newton matrices from central
  finite differences of the right-hand side (CasADi ``enable_fd``);
* SciPy ``solve_ivp(method="BDF")`` given the exact Jacobian (the same
  compiled CasADi Functions for the right-hand side and the Jacobian);
* SciPy ``solve_ivp(method="BDF")`` with its own finite-difference Jacobian;
* SciPy ``solve_ivp(method="LSODA")`` (ODEPACK; its own FD Jacobian).

Each method runs in its own child process: peak memory is that child's
ru_maxrss and the tracemalloc peak of the run. Times are the best of 3 runs
after one warm-up (building the CasADi integrator is excluded; its build time
is shown apart); speeds are ratios to samara_nlp's in the same run (the
machine is shared). Accuracy: the largest scaled deviation from a reference
run (CVODES, exact Jacobian, rtol = atol = 1e-12) over the output points.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
import tracemalloc

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)

METHODS = [
    ("samara_nlp: CVODES, exact Jacobian", "cvodes_exact"),
    ("CVODES, finite-difference Jacobian", "cvodes_fd"),
    ("SciPy BDF, exact Jacobian (graph)", "scipy_bdf_exact"),
    ("SciPy BDF, finite-difference Jacobian", "scipy_bdf_fd"),
    ("SciPy LSODA, finite-difference Jacobian", "scipy_lsoda"),
]
RTOL = ATOL = 1e-8
N_OUT = 600


def _system(case_path):
    from samara_nlp import build, load_case
    return build(load_case(case_path)).dynamics


def _scaled_functions(ds):
    """f(u) = f(x_scale u) / x_scale and its dense Jacobian, as fast NumPy calls (for SciPy)."""
    import casadi as ca
    from samara_nlp.numerics.bridge import FastFunction

    g = ds.graph
    p = ds.p0
    xs, _ = ds.scales(p)
    u = ca.SX.sym("u", ds.nxd)
    f, _ = g.rhs(u * xs, ca.SX(0, 1), p)
    fu = f / xs
    F = FastFunction(ca.Function("f", [u], [fu]))
    J = FastFunction(ca.Function("J", [u], [ca.densify(ca.jacobian(fu, u))]))
    n = ds.nxd
    count = {"f": 0, "J": 0}

    def rhs(t, y):
        count["f"] += 1
        return F(y)[0]

    def jac(t, y):
        count["J"] += 1
        return J(y)[0].reshape(n, n, order="F")

    return rhs, jac, xs, count


def child(method, case_path, t_end):
    from samara_nlp.simulate import simulate

    ds = _system(case_path)
    t_grid = np.linspace(0, t_end, N_OUT + 1)
    build_s = float("nan")
    if method.startswith("cvodes"):
        jac = "exact" if method == "cvodes_exact" else "fd"
        t0 = time.perf_counter()
        ds.integrator(jacobian=jac, rtol=RTOL, atol=ATOL)
        build_s = time.perf_counter() - t0

        def run():
            tb = simulate(ds, t_end, n_out=N_OUT, rtol=RTOL, atol=ATOL, jacobian=jac)
            assert tb.attrs["status"] == "completed", tb.attrs["message"]
            st = tb.attrs["stats"]
            X = tb[[c for c in tb.columns[1:1 + ds.nxd]]].to_numpy() / ds.scales()[0]
            return X, st["steps"], st["rhs_evaluations"], st["jacobian_evaluations"]
    else:
        from scipy.integrate import solve_ivp

        rhs, jacf, xs, count = _scaled_functions(ds)
        kw = {"method": "BDF" if method.startswith("scipy_bdf") else "LSODA", "rtol": RTOL, "atol": ATOL,
              "t_eval": t_grid}
        if method == "scipy_bdf_exact":
            kw["jac"] = jacf

        def run():
            count["f"] = count["J"] = 0
            sol = solve_ivp(rhs, (0.0, t_end), ds.initial / xs, **kw)
            assert sol.status == 0, sol.message
            return sol.y.T, -1, sol.nfev, sol.njev       # solve_ivp does not report its step count
    run()                                           # warm-up (and the SciPy function compilation)
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        X, steps, nf, nj = run()
        times.append(time.perf_counter() - t0)
    tracemalloc.start()
    run()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    np.save(os.environ["BENCH_OUT"], X)
    return dict(time=min(times), build_s=build_s, steps=int(steps), nfev=int(nf), njev=int(nj),
                tracemalloc_kb=peak / 1024, rss_kb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def reference(case_path, t_end):
    from samara_nlp.simulate import simulate

    ds = _system(case_path)
    tb = simulate(ds, t_end, n_out=N_OUT, rtol=1e-12, atol=1e-12)
    return tb[[c for c in tb.columns[1:1 + ds.nxd]]].to_numpy() / ds.scales()[0]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case", nargs="?", default=os.path.join(ROOT, "cases", "samara_drop", "acer_palmatum.yaml"))
    ap.add_argument("--t-end", type=float, default=3.0)
    ap.add_argument("--child")
    a = ap.parse_args()
    if a.child:
        print(json.dumps(child(a.child, a.case, a.t_end)))
        return
    import tempfile

    ref = reference(a.case, a.t_end)
    rows, base = [], None
    for label, m in METHODS:
        out = os.path.join(tempfile.mkdtemp(), "x.npy")
        r = subprocess.run([sys.executable, __file__, a.case, "--t-end", str(a.t_end), "--child", m],
                           capture_output=True, text=True, env=dict(os.environ, BENCH_OUT=out), timeout=3600)
        lines = [ln for ln in r.stdout.splitlines() if ln.startswith("{")]
        if not lines:
            rows.append(f"| {label} | failed: {(r.stderr.strip().splitlines() or ['?'])[-1]} | | | | | | |")
            continue
        res = json.loads(lines[-1])
        X = np.load(out)
        err = float(np.max(np.abs(X - ref)))
        if base is None:
            base = res["time"]
        build = "" if res["build_s"] != res["build_s"] else f" (+{res['build_s']:.2f} s build)"
        steps = res["steps"] if res["steps"] >= 0 else "n/a"
        rows.append(f"| {label} | {res['time']:.3f}{build} | {res['time'] / base:.2f} | {steps} | {res['nfev']} | "
                    f"{res['njev']} | {err:.1e} | {res['rss_kb'] / 1024:.0f} / {res['tracemalloc_kb']:.0f} |")
    print(f"Drop of {os.path.relpath(a.case, ROOT)} from rest to t = {a.t_end:g} s, rtol = atol = {RTOL:g} "
          f"(scaled states), {N_OUT} output points\n")
    print("| method | wall time (s) | time / samara_nlp | steps | rhs evaluations | Jacobian evaluations | "
          "max scaled error vs reference | peak RSS (MB) / tracemalloc (kB) |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(r)


if __name__ == "__main__":
    main()
