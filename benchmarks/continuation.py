"""Side-by-side benchmark of samara_nlp.continuation against AUTO-07p and bice.

Run:  python benchmarks/continuation.py [--only seed84] [--bice-python PATH]   (prints markdown tables)

The second table is issue 30's 84-unknown case (the flexible coupled seed, traced in mass from
0.35 g toward 0.45 g; benchmarks/peers/seed84.py): this engine with its default options, bice on
the same scaled residual with its exact Jacobian (with the engine's ds/ds_max, and with ds_max =
10), and a natural-parameter loop of scipy.optimize.root. bice is no dependency of samara_nlp: give
``--bice-python`` (or BICE_PYTHON) a Python that has bice and casadi, e.g. a virtual environment
made with ``python -m venv /tmp/bice && /tmp/bice/bin/pip install bice casadi``.

Each tool runs every problem in its own child process (benchmarks/peers/),
so peak memory is per run: ru_maxrss of the child (for AUTO, of its Fortran
executable, via /usr/bin/time) and, for the Python tools, the tracemalloc
peak of the run. Speeds are ratios to this engine's points per second on the
same problem (the machine is shared, so absolute times mean little); "warm"
excludes one-off set-up (building CasADi Functions; AUTO's compile is always
excluded: its own "Total Time" is used). Errors are against exact values
(CSTR: closed form; pitchfork: 0; Bratu N=100: the discrete fold from an
independent 40-digit shooting computation). AUTO prints 11 significant
digits, which bounds its visible error near 1e-12 relative.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "peers"))

from problems import LAMBDA_STAR, PROBLEMS, exact  # noqa: E402

PEERS = [
    ("samara_nlp (exact derivatives)", ["run_engine.py"]),
    ("AUTO-07p JAC=0 (FD), demo tolerances", ["run_auto.py", "0", "1e-7", "1e-5"]),
    ("AUTO-07p JAC=1, EPSL=EPSU=EPSS=1e-10", ["run_auto.py", "1", "1e-10", "1e-10"]),
    ("bice (FD Jacobian)", ["run_bice.py"]),
    ("bice (exact Jacobian)", ["run_bice.py", "exact"]),
]


def child(script_args, problem):
    cmd = [sys.executable, os.path.join(HERE, "peers", script_args[0]), problem] + script_args[1:]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return dict(error=(out.stderr.strip().splitlines() or ["no output"])[-1])
    return json.loads(lines[-1])


def special_error(found, ref):
    if not found:
        return None, 0
    errs = [min(abs(f - r) for f in found) for r in ref]
    return max(errs), sum(min(abs(f - r) for f in found) < 1e-3 * max(1.0, abs(r)) for r in ref)


def fmt(v, spec):
    return "n/a" if v is None or v != v else format(v, spec)


def seed84(bice_python=None):
    """Issue 30's 84-unknown case: one child process per tool; ratios to the engine."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([os.path.dirname(HERE)] +
                                                        [p for p in [os.environ.get("PYTHONPATH")] if p]))

    def run(cmd):
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=1800, env=env)
        lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
        if not lines:
            return dict(error=(out.stderr.strip().splitlines() or ["no output"])[-1])
        return json.loads(lines[-1])

    peer = os.path.join(HERE, "peers")
    res = [("samara_nlp, default options", run([sys.executable, os.path.join(peer, "seed84.py"), "engine"]))]
    if bice_python:
        folder = tempfile.mkdtemp(prefix="seed84_")
        run([sys.executable, os.path.join(peer, "seed84.py"), "export", folder])
        for dsm in ("0.1", "10"):
            res.append((f"bice (exact Jacobian), ds = 0.02, ds_max = {dsm}",
                        run([bice_python, os.path.join(peer, "run_bice_seed84.py"), folder, dsm])))
    else:
        res.append(("bice", dict(error="not run: no --bice-python (bice is not installed with samara_nlp)")))
    res.append(("scipy.optimize.root, natural parameter", run([sys.executable, os.path.join(peer, "seed84.py"),
                                                               "scipy"])))
    base = res[0][1]
    rate0 = base["path_g"] / base["cpu_s"] if "error" not in base else float("nan")
    print("| tool | points | corrector its/point | mass traced (g) | mass per CPU second vs engine | "
          "CPU s vs engine | fold located (g) | how it stopped | peak RSS (MB) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, r in res:
        if "error" in r:
            print(f"| {label} | {r['error']} |  |  |  |  |  |  |  |")
            continue
        fold = "none" if r.get("fold_g") is None else f"{r['fold_g']:.7f}"
        print(f"| {label} | {r['points']} | {r['iters']:.2f} | {r['path_g']:.4f} (to {r['reached_g']:.5f}) | "
              f"{r['path_g'] / r['cpu_s'] / rate0:.2f} | {r['cpu_s'] / base['cpu_s']:.2f} | {fold} | {r['stop']} | "
              f"{r['rss_peak_kb'] / 1024:.0f} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", choices=["textbook", "seed84"], help="one of the two tables")
    ap.add_argument("--bice-python", default=os.environ.get("BICE_PYTHON"),
                    help="a Python with bice and casadi, for the 84-unknown case")
    a = ap.parse_args()
    if a.only != "seed84":
        textbook()
    if a.only != "textbook":
        print()
        seed84(a.bice_python)


def textbook():
    rows = []
    notes = []
    for name, cfg in PROBLEMS.items():
        ref = exact(name)
        base = None
        for label, args in PEERS:
            res = child(args, name)
            if "error" in res:
                rows.append(f"| {cfg['title']} | {label} | failed: {res['error']} |  |  |  |  |  |  |")
                continue
            pps_w = res["points"] / res["time_warm"] if res["time_warm"] > 0 else float("nan")
            pps_c = res["points"] / res["time_cold"] if res["time_cold"] > 0 else float("nan")
            if base is None:
                base = (pps_w, pps_c)
            err, hit = special_error(res["special"], ref)
            err_s = "missed" if err is None or hit < len(ref) else f"{err:.1e}"
            rows.append(
                f"| {cfg['title']} | {label} | {res['points']} | {pps_w / base[0]:.2f} | {pps_c / base[1]:.2f} | "
                f"{res['iters']:.2f} | {hit}/{len(ref)}, max err {err_s} | {res['rss_peak_kb'] / 1024:.1f} | "
                f"{fmt(res.get('tracemalloc_peak_kb'), '.0f')} |")
        if name == "bratu100":
            notes.append(f"Bratu N=100 discrete fold (reference) = {ref[0]:.15f}; the continuous fold "
                         f"{LAMBDA_STAR} differs by {LAMBDA_STAR - ref[0]:.3e} (the O(h^2) discretisation error, "
                         f"identical for every tool).")
    print("| problem | tool | points | speed vs engine (warm) | speed vs engine (cold) | corrector its/point | "
          "special points found, error | peak RSS (MB) | tracemalloc peak (kB) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(r)
    print()
    for n in notes:
        print(n)


if __name__ == "__main__":
    main()
