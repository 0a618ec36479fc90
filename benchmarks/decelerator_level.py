"""One mesh-sequencing level of decelerator test 6, counted (issue 30, fourth pass).

The finer mesh is started from the coarser mesh's root (solved once from the case and cached
as .npy in --cache), interpolated by the model; then the model's refined start steps run and
Newton finishes. Prints the sparse LUs of each step, the level's CPU seconds and the answer.
Experiments (each changes one thing):

* ``--extrapolate rigid|all``: the start moved by ``--factor`` x (interpolated coarse root -
  interpolated root of the mesh halved again), Richardson's correction for an O(h^2) mesh
  error (factor 1/3), only for the tip and rigid-body unknowns (``rigid``: the first and last
  six) or for all;
* ``--narrowing-steps N`` / ``--narrowing-iterations K``: the narrowing's geometric steps and
  trial-step cap;
* ``--groups``: instead, the interpolated start's scaled residual by equation group at three
  switch widths.

    python benchmarks/decelerator_level.py --coarse 40x20 --fine 80x40 [-v]
"""
from __future__ import annotations

import argparse
import collections
import dataclasses
import importlib
import json
import logging
import re
import tempfile
import time
from pathlib import Path

import numpy as np

import samara_nlp
from samara_nlp.models.decelerator import start as S
from samara_nlp.numerics import linalg

CASE = Path(__file__).resolve().parents[1] / "cases" / "decelerator" / "test6.yaml"
SS = importlib.import_module("samara_nlp.solve.start")    # the module (samara_nlp.solve is also a function)


def build(mesh):
    Nc, Ns = map(int, mesh.split("x"))
    return samara_nlp.build(samara_nlp.load_case(CASE, overrides={"mesh.strips": Nc, "mesh.chord_nodes": Ns}))


def root(mesh, cache):
    s = build(mesh)
    f = Path(cache) / f"test6_root_{mesh}.npy"
    if f.exists():
        return s, np.load(f)
    sol = samara_nlp.solve(s)
    if not sol.converged:
        raise SystemExit(f"{mesh}: no root to start from: {sol.message}")
    f.parent.mkdir(parents=True, exist_ok=True)
    np.save(f, sol.x_vec)
    return s, sol.x_vec


def sparse():
    return linalg.factorizations().get("sparse", 0)


def counting(SS):
    """The start module's solvers wrapped to count each start step's sparse LUs: the list they fill with
    (solver, LUs) in the order the steps run."""
    counts = []
    for name in ("newton", "inner_outer", "homotopy"):
        def counted(*args, _f=getattr(SS, name), _n=name, **kw):
            n0 = sparse()
            out = _f(*args, **kw)
            counts.append((_n, sparse() - n0))
            return out
        setattr(SS, name, counted)
    return counts


def groups(fine, x0):
    for w in (1e-7, 3e-5, 1e-4):
        p = fine.p0.copy()
        p[fine.p_index("fabric.slack_strain_width")] = w
        _, rs = fine.scales(p)
        r = np.abs(fine.eval_residual(x0, p)) / rs
        g = collections.defaultdict(list)
        for n, v in zip(fine.r_names, r):
            g[re.sub(r"\[\d+,\d+\]", "[*]", n)].append(v)
        print(f"switch width {w:g}: max scaled residual {r.max():.3g}")
        for k, v in sorted(g.items(), key=lambda kv: -max(kv[1]))[:8]:
            print(f"   {k:32s} n = {len(v):5d}  max {max(v):.3g}  median {np.median(v):.3g}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--coarse", default="40x20")
    ap.add_argument("--fine", default="80x40")
    ap.add_argument("--extrapolate", choices=["none", "rigid", "all"], default="none")
    ap.add_argument("--factor", type=float, default=1 / 3)
    ap.add_argument("--narrowing-steps", type=int)
    ap.add_argument("--narrowing-iterations", type=int)
    ap.add_argument("--groups", action="store_true")
    ap.add_argument("--cache", default=str(Path(tempfile.gettempdir()) / "samara_nlp_bench"))
    ap.add_argument("-v", action="store_true", help="log the steps (outer iterations, narrowing points)")
    a = ap.parse_args()
    coarse, xc = root(a.coarse, a.cache)
    fine = build(a.fine)
    x0 = S.interpolate_start(coarse, xc, fine)
    if a.extrapolate != "none":
        Nc, Ns = coarse.info["Nc"], coarse.info["Ns"]
        coarser, xcc = root(f"{-(-Nc // 2)}x{-(-Ns // 2)}", a.cache)
        d = (x0 - S.interpolate_start(coarser, xcc, fine)) * a.factor
        if a.extrapolate == "rigid":
            d[6:-6] = 0.0
        x0 = x0 + d
    if a.groups:
        groups(fine, x0)
        return
    if a.v:
        logging.basicConfig(level=logging.DEBUG, format="%(name)s %(message)s")
        for n in ("samara_nlp.numerics", "samara_nlp.core"):
            logging.getLogger(n).setLevel(logging.INFO)
    steps = S.REFINED_START
    if a.narrowing_steps or a.narrowing_iterations:
        nar = steps[3]
        st = dataclasses.replace(nar.stages[0], steps=a.narrowing_steps or nar.stages[0].steps)
        steps = steps[:3] + (dataclasses.replace(nar, stages=(st,), max_iter=a.narrowing_iterations or nar.max_iter),)
    counts = counting(SS)
    t = time.process_time()
    x, done = SS.run_start(fine, fine.p0, steps, x0)
    n0 = sparse()
    sol = samara_nlp.solve(fine, x0=x, method="newton")
    counts.append(("final newton", sparse() - n0))
    o = sol.outputs
    print(json.dumps({"sparse LUs": counts, "total": sum(c for _, c in counts), "start steps done": done,
                      "cpu s": round(time.process_time() - t, 2), "converged": bool(sol.converged),
                      "spin Hz": round(o["spin_rate_hz"], 5), "sink ft/s": round(o["sink_rate_ft_s"], 3),
                      "cone deg": round(o["cone_angle_deg"], 4)}))


if __name__ == "__main__":
    main()
