"""Exact-Jacobian Newton against the finite-difference way, on the same residual.

Problems: the samara-seed model of [samara-flex] (seed 001): the printed
rigid case (4 unknowns, from the report's own start), the consistent rigid
case and the printed coupled-flexible case (84 unknowns), the last two from
the rigid solution perturbed by 10 % (a start all three methods can use).

Methods, all on the one CasADi residual:
  exact-newton  this package: damped Newton, exact sparse Jacobian from the graph
  fd-newton     the seeds' way: the same damped Newton, but a central
                finite-difference Jacobian (2 n residual calls per Jacobian)
  scipy-fsolve  MINPACK hybrd (scipy.optimize.fsolve), forward-difference
                Jacobian and Broyden updates
  rootfinder-newton, rootfinder-kinsol, scipy-root-hybr
                the strongest peers with exact derivatives: casadi.rootfinder
                (CasADi's own Newton without line search, and KINSOL) and
                MINPACK hybrj with the exact Jacobian (benchmarks/peers/roots.py),
                each built once; the build is reported apart

Each (problem, method) runs in its own process, so the peak resident memory
(ru_maxrss) beside the times is that run's. Wall time is the median of
repeats; the ratio column is time / exact-newton time in the same run.

    python benchmarks/solve_seed001.py [--repeats 7] [--markdown]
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
CASES = ROOT / "cases" / "seed001"
PROBLEMS = {
    "printed rigid (n=4)": (CASES / "acer_palmatum_printed.yaml", {}, "case"),
    "consistent rigid (n=4)": (CASES / "acer_palmatum.yaml", {}, "perturbed"),
    "printed coupled flexible (n=84)": (CASES / "acer_palmatum_printed.yaml",
                                        {"flexibility": "coupled", "youngs_modulus": "1 GPa"}, "perturbed"),
}
METHODS = ["exact-newton", "fd-newton", "scipy-fsolve", "rootfinder-newton", "rootfinder-kinsol", "scipy-root-hybr"]


def fd_newton(system, x0, p, tol=1e-10, max_iter=50):
    """The same damped Newton as samara_nlp.solve.newton, with a central-difference Jacobian."""
    xs, rs = system.scales(p)
    calls = 0

    def res(x):
        nonlocal calls
        calls += 1
        return np.asarray(system.residual(x, p), float).reshape(-1)

    x = np.array(x0, float)
    r = res(x)
    jac_time = 0.0
    for it in range(max_iter + 1):
        s = r / rs
        if np.max(np.abs(s)) <= tol:
            return x, it, calls, jac_time, True
        t0 = time.perf_counter()
        J = np.empty((x.size, x.size))
        for j in range(x.size):
            h = 1e-6 * max(abs(x[j]), xs[j])
            e = np.zeros_like(x)
            e[j] = h
            J[:, j] = (res(x + e) - res(x - e)) / (2 * h)
        jac_time += time.perf_counter() - t0
        dx = -np.linalg.solve(J, r)
        m0, t = 0.5 * s @ s, 1.0
        while t > 1e-10:
            rt = res(x + t * dx)
            st = rt / rs
            if np.all(np.isfinite(st)) and 0.5 * st @ st <= (1 - 2e-4 * t) * m0:
                break
            t *= 0.5
        x, r = x + t * dx, rt
    return x, max_iter, calls, jac_time, False


def run_one(problem, method, repeats):
    import samara_nlp
    from samara_nlp.solve import newton

    path, overrides, start = PROBLEMS[problem]
    system = samara_nlp.build(samara_nlp.load_case(path, overrides=overrides or None))
    ref = samara_nlp.solve(system)
    assert ref.converged, ref.message
    x0 = system.x0 if start == "case" else ref.x_vec * (1 + 0.1 * np.cos(np.arange(system.nx)))
    if start != "case" and system.nx > 4:
        x0[4:] = 0.5 * ref.x_vec[4:]  # deflections at half their value
    p = system.p0
    _, rs = system.scales(p)
    system.graph.newton_data(x0, p)  # compile-time work (graph, Jacobian) outside the timing
    times, out = [], {}
    peer = None
    if method.startswith(("rootfinder", "scipy-root")):
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from peers.roots import build as build_peer
        peer, out["build_s"] = build_peer(system, p, method)
    for _ in range(repeats):
        t0 = time.perf_counter()
        if method == "exact-newton":
            sol = newton(system, x0, p)
            x, it, calls, jcalls = sol.x_vec, sol.iterations, sol.residual_evaluations, sol.jacobian_evaluations
            ok = sol.converged
        elif method == "fd-newton":
            x, it, calls, _, ok = fd_newton(system, x0, p)
            jcalls = it
        elif peer is not None:
            x, it, calls = peer(x0)
            jcalls = it
            ok = bool(np.all(np.isfinite(x)) and np.max(np.abs(system.eval_residual(x, p) / rs)) <= 1e-10)
        else:
            from scipy.optimize import fsolve
            x, info, ier, _ = fsolve(lambda v: np.asarray(system.residual(v, p), float).reshape(-1) / rs, x0,
                                     full_output=True, xtol=1e-13, maxfev=20000)
            it, calls, jcalls = int(info["nfev"]), int(info["nfev"]), None  # hybrd forms its FD Jacobians internally
            ok = bool(np.max(np.abs(system.eval_residual(x, p) / rs)) <= 1e-10)
        times.append(time.perf_counter() - t0)
    # time of one Jacobian at the start point
    t0 = time.perf_counter()
    n_j = 20
    for _ in range(n_j):
        if method != "fd-newton" and method != "scipy-fsolve":
            system.graph.fast_newton(x0, p)
        else:
            for j in range(system.nx):
                e = np.zeros(system.nx)
                e[j] = 1e-6
                system.residual(x0 + e, p)
                if method == "fd-newton":
                    system.residual(x0 - e, p)
    jac_ms = (time.perf_counter() - t0) / n_j * 1e3
    err = float(np.max(np.abs(x - ref.x_vec) / system.scales(p)[0])) if np.all(np.isfinite(x)) else np.inf
    out.update(problem=problem, method=method, converged=bool(ok) and err < 1e-6,
               iterations=int(it) if method != "scipy-fsolve" else None, residual_evals=int(calls),
               jacobian_evals=None if jcalls is None else int(jcalls), jacobian_ms=jac_ms, time_ms=float(np.median(times)) * 1e3,
               peak_rss_mib=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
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
                                 capture_output=True, text=True, check=True)
            rows.append(json.loads(res.stdout.strip().splitlines()[-1]))
    sys.path.insert(0, str(ROOT))
    from samara_nlp.interface.tables import table

    base = {r["problem"]: r["time_ms"] for r in rows if r["method"] == "exact-newton"}
    basej = {r["problem"]: r["jacobian_ms"] for r in rows if r["method"] == "exact-newton"}
    head = ["problem", "method", "converged", "Newton it.", "residual evals", "Jacobians", "Jacobian ms",
            "Jacobian / exact", "peer build s", "solve ms (median)", "time / exact", "peak RSS MiB"]
    body = [[r["problem"], r["method"], r["converged"], "-" if r["iterations"] is None else r["iterations"],
             r["residual_evals"], "-" if r["jacobian_evals"] is None else r["jacobian_evals"], f"{r['jacobian_ms']:.3f}",
             f"{r['jacobian_ms'] / basej[r['problem']]:.1f}", f"{r['build_s']:.2f}" if "build_s" in r else "",
             f"{r['time_ms']:.2f}", f"{r['time_ms'] / base[r['problem']]:.1f}", f"{r['peak_rss_mib']:.0f}"]
            for r in rows]
    print(table(head, body, markdown=args.markdown))
    print("\nscipy-fsolve: its residual evals include the forward differences of its Jacobians; its "
          "'Jacobian ms' is n residual calls. Ratios are within this run.")


if __name__ == "__main__":
    main()
