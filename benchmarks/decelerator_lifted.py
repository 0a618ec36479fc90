"""Lifted cords in the decelerator's refined start, counted (issue 30, twelfth pass).

Runs one mesh-sequencing level (as ``decelerator_level.py``: the finer mesh from the cached coarser
root) with the model's refined start steps, choosing which of them run on the lifted system
(:mod:`samara_nlp.models.decelerator.lifted`: every cord's taut elongation an unknown with its
complementarity equation) and which complementarity function it uses:

* ``--lifted 1,2,3`` (default: the model's own choice, steps 1-3 of 0-3): the steps lifted; ``none``
  runs the refined start on the model alone (the eleventh pass's path);
* ``--form ipm|fb|ramp``: tau (tau - e) = w^2/4 (the model's), the smoothed Fischer-Burmeister
  function 2 tau - e - sqrt(tau^2 + (tau - e)^2 + w^2/2) or tau - ramp(e): one zero set, different
  Newton iterates;
* ``--no-bound``: tau is not kept positive (the fraction-to-the-boundary rule off).

Prints each step's sparse LUs (the engine's count: deterministic), the level's CPU seconds (the
load's) and the root.

    python benchmarks/decelerator_lifted.py --coarse 40x20 --fine 80x40 [--lifted none] [--form fb]
"""
from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

import samara_nlp
from samara_nlp.models.decelerator import lifted as L
from samara_nlp.models.decelerator import start as S

from decelerator_level import build, counting, root, sparse

SS = importlib.import_module("samara_nlp.solve.start")


def _complementarity(form):
    def physics_of(st):
        def physics(pts, fr, d, P, tau):
            L0, _ = L.cord_constants(st, d, P)
            e = ca.norm_2(pts[1] - pts[0]) - L0
            w = P["fabric.slack_strain_width"] * L0
            if form == "fb":
                phi = 2 * tau - e - ca.sqrt(tau * tau + (tau - e) ** 2 + w * w / 2)
            else:
                phi = tau - 0.5 * (e + ca.sqrt(e * e + w * w))
            return [phi / (L0 * L.TAU_SCALE)]
        return physics
    return physics_of


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--coarse", default="40x20")
    ap.add_argument("--fine", default="80x40")
    ap.add_argument("--lifted", default="model", help="steps lifted (0-3, comma-separated), 'none' or 'model'")
    ap.add_argument("--form", choices=["ipm", "fb", "ramp"], default="ipm")
    ap.add_argument("--no-bound", action="store_true")
    ap.add_argument("--cache", default=str(Path(tempfile.gettempdir()) / "samara_nlp_bench"))
    a = ap.parse_args()
    if a.form != "ipm":
        L._complementarity_physics = _complementarity(a.form)
    if a.no_bound:
        lift0 = L.lift

        def lift(system):
            out, up, down = lift0(system)
            out.x_lb[system.nx:] = -np.inf
            return out, up, down
        L.lift = lift
    steps = list(S.REFINED_START)
    if a.lifted != "model":
        on = set() if a.lifted == "none" else {int(k) for k in a.lifted.split(",")}
        steps = [dataclasses.replace(s, lift=S._lift if k in on else None) for k, s in enumerate(steps)]
    coarse, xc = root(a.coarse, a.cache)
    fine = build(a.fine)
    x0 = S.interpolate_start(coarse, xc, fine)
    counts = counting(SS)
    t = time.process_time()
    x, done = SS.run_start(fine, fine.p0, tuple(steps), x0)
    n0 = sparse()
    sol = samara_nlp.solve(fine, x0=x, method="newton")
    counts.append(("final newton", sparse() - n0))
    o = sol.outputs
    print(json.dumps({"lifted": a.lifted, "form": a.form, "bound": not a.no_bound, "sparse LUs": counts,
                      "total": sum(c for _, c in counts), "start steps done": done,
                      "cpu s": round(time.process_time() - t, 2), "converged": bool(sol.converged),
                      **({"spin Hz": round(o["spin_rate_hz"], 5), "sink ft/s": round(o["sink_rate_ft_s"], 3),
                          "cone deg": round(o["cone_angle_deg"], 4)} if sol.converged else {})}))


if __name__ == "__main__":
    main()
