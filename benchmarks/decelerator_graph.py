"""The decelerator's graph per mesh: build time, evaluation times and memory (issue 30).

For each mesh, in its own process: the case's system built (the model's
graph of that structure) with its Newton Function (residual and exact
Jacobian), then (r, J) and the residual alone evaluated 20 times each
(medians of CPU time), the colours of the Jacobian's pattern (coloured
forward differences cost colours + 1 residuals) and the peak RSS. Run it on
two trees to compare them (docs/benchmarks.md, "The decelerator's graph").

    python benchmarks/decelerator_graph.py [--meshes 10x5 20x10 40x20 80x40 160x80] [--markdown]
"""
from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "decelerator" / "test6.yaml"


def one(mesh):
    import numpy as np

    import samara_nlp

    Nc, Ns = map(int, mesh.split("x"))
    case = samara_nlp.load_case(CASE, overrides={"mesh.strips": Nc, "mesh.chord_nodes": Ns})
    t0 = time.process_time()
    system = samara_nlp.build(case)
    newton = system.graph.fast_newton
    build = time.process_time() - t0
    residual = system.graph.fast_residual
    x, p = system.x0, system.p0

    def median_ms(f, n=20):
        f()
        ts = []
        for _ in range(n):
            t = time.process_time()
            f()
            ts.append(time.process_time() - t)
        return float(np.median(ts)) * 1e3

    return {"mesh": mesh, "n": system.nx, "build_s": build, "rJ_ms": median_ms(lambda: newton(x, p)),
            "r_ms": median_ms(lambda: residual(x, p)),
            "colours": int(system.jacobian.sparsity_out(0).uni_coloring().size2()),
            "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--meshes", nargs="+", default=["10x5", "20x10", "40x20", "80x40"])
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.one)))
        return
    sys.path.insert(0, str(ROOT))
    from samara_nlp.interface.tables import table

    rows = []
    for m in args.meshes:
        res = subprocess.run([sys.executable, __file__, "--one", m], capture_output=True, text=True)
        if res.returncode != 0:
            print(f"{m}: failed: {res.stderr.strip().splitlines()[-1:]}", file=sys.stderr)
            continue
        rows.append(json.loads(res.stdout.strip().splitlines()[-1]))
    print(table(["mesh", "unknowns", "build + Newton Function s", "(r, J) ms", "residual ms", "colours",
                 "(colours + 1) x residual / (r, J)", "peak RSS MiB"],
                [[r["mesh"], r["n"], f"{r['build_s']:.2f}", f"{r['rJ_ms']:.2f}", f"{r['r_ms']:.3f}", r["colours"],
                  f"{(r['colours'] + 1) * r['r_ms'] / r['rJ_ms']:.1f}", f"{r['peak_rss_mib']:.0f}"] for r in rows],
                markdown=args.markdown))


if __name__ == "__main__":
    main()
