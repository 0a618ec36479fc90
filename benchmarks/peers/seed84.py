"""The 84-unknown flexible coupled seed (issue 30), traced in mass from 0.35 g toward 0.45 g by
one tool in this process; prints one JSON line. Modes:

  engine   samara_nlp.continuation.systems.continue_parameter with its default options
  scipy    a natural-parameter loop: scipy.optimize.root (hybr, exact Jacobian from the graph) at
           mass steps that halve on failure and grow by 1.5 after a success, from the last root
  export   writes the scaled residual and its Jacobian as CasADi files for run_bice_seed84.py
           (bice runs in its own virtual environment)

The unknowns and residuals are scaled as the engine scales them (x / x_scale, r / r_scale) and
the mass is t = (mass - 0.35 g) / 0.1 g, so every tool works on the same problem.
"""
import json
import os
import resource
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CASE = os.path.join(ROOT, "cases", "seed001", "acer_palmatum_printed_flexible_coupled.yaml")
M0, SPAN = 0.35e-3, 0.1e-3          # kg: the start and the way to 0.45 g


def problem():
    import casadi as ca
    import numpy as np

    import samara_nlp
    from samara_nlp.continuation.systems import parameter_function

    system = samara_nlp.build(samara_nlp.load_case(CASE))
    sol = samara_nlp.solve(system)
    assert sol.converged
    xs, rs = system.scales()
    F, _ = parameter_function(system, "mass", M0, SPAN)
    u, t = ca.MX.sym("u", system.nx), ca.MX.sym("t")
    r = F(ca.DM(xs) * u, t) / ca.DM(rs)
    G = ca.Function("G", [u, t], [r, ca.jacobian(r, u)]).expand()
    return system, G, np.asarray(sol.x_vec) / xs, xs


def engine():
    from samara_nlp import build, load_case
    from samara_nlp.continuation.systems import continue_parameter

    system = build(load_case(CASE))
    c0 = time.process_time()
    b, _ = continue_parameter(system, "mass", "0.45 g")
    cpu = time.process_time() - c0
    m = b.column("mass")
    its = b.column("corrector_iterations")[1:]
    fold = [sp.p for sp in b.special_points if sp.kind == "fold" and sp.located]
    return dict(points=len(b), cpu_s=cpu, iters=float(its.mean()), path_g=float(abs(m[1:] - m[:-1]).sum() * 1e3),
                reached_g=float(m.max() * 1e3), fold_g=fold[0] * 1e3 if fold else None, stop=b.stop_reason)


def scipy_loop():
    import numpy as np
    from scipy.optimize import root

    system, G, u0, xs = problem()

    def fun(u, t):
        r, J = G(u, t)
        return np.asarray(r, float).ravel(), np.asarray(J, float)

    c0 = time.process_time()
    t, h, u = 0.0, 0.1, u0.copy()
    ts, its = [0.0], []
    while t < 1.0 and h > 1e-6:
        tn = min(t + h, 1.0)
        res = root(fun, u, args=(tn,), jac=True, method="hybr", options={"xtol": 1e-12})
        ok = res.success and np.max(np.abs(res.fun)) <= 1e-10
        if ok:
            t, u = tn, res.x
            ts.append(t)
            its.append(res.njev)
            h *= 1.5
        else:
            h *= 0.5
    cpu = time.process_time() - c0
    m = M0 + SPAN * np.array(ts)
    return dict(points=len(ts), cpu_s=cpu, iters=float(np.mean(its)) if its else float("nan"),
                path_g=float((m[-1] - m[0]) * 1e3), reached_g=float(m[-1] * 1e3), fold_g=None,
                stop="reached 0.45 g" if t >= 1.0 else f"step below 1e-6 of the range at {m[-1] * 1e3:.5f} g")


def export(folder):
    import numpy as np

    system, G, u0, xs = problem()
    os.makedirs(folder, exist_ok=True)
    G.save(os.path.join(folder, "G.casadi"))
    np.save(os.path.join(folder, "u0.npy"), u0)
    return dict(n=int(system.nx))


def measured(fn, *args):
    """The tool's result with the process's peak resident memory (no tracemalloc: it would slow the
    CPU times it sits beside)."""
    out = fn(*args)
    out["rss_peak_kb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return out


if __name__ == "__main__":
    mode = sys.argv[1]
    if mode == "export":
        print(json.dumps(export(sys.argv[2])))
    else:
        print(json.dumps(measured(engine if mode == "engine" else scipy_loop)))
