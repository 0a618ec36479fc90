"""Run one benchmark problem with samara_nlp.continuation; print one JSON line."""
import json
import os
import resource
import sys
import time
import tracemalloc

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))

from problems import PROBLEMS, casadi_function  # noqa: E402
from samara_nlp.continuation import trace  # noqa: E402
from samara_nlp.numerics.arclength import problems as cache  # noqa: E402


def run(name, repeats=5):
    cfg = PROBLEMS[name]
    F = casadi_function(name)
    kw = dict(ds=cfg["ds"], ds_min=cfg["ds_min"], ds_max=cfg["ds_max"], max_steps=cfg["max_steps"])
    if cfg["kind"] == "hopf":         # Hopf points need the spectrum at every point
        kw["stability"] = "eigenvalues"
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    b = trace(F, cfg["x0"], cfg["p0"], cfg["p_min"], cfg["p_max"], **kw)  # cold: includes building the graph
    cold = time.perf_counter() - t0
    warm = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        trace(F, cfg["x0"], cfg["p0"], cfg["p_min"], cfg["p_max"], **kw)
        warm.append(time.perf_counter() - t0)
    cache._d.clear()
    tracemalloc.start()
    trace(casadi_function(name), cfg["x0"], cfg["p0"], cfg["p_min"], cfg["p_max"], **kw)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    pts = b.points
    cont = pts[pts["label"].isin(["", "bound"])]
    special = [s.p for s in b.special_points if s.kind == cfg["kind"]]
    return dict(points=int(b.stats["steps"]), time_cold=cold, time_warm=min(warm),
                iters=float(cont["corrector_iterations"].mean()), special=special,
                located=[bool(s.located) for s in b.special_points],
                rss_peak_kb=rss1, rss_delta_kb=rss1 - rss0, tracemalloc_peak_kb=peak / 1024.0,
                stop=b.stop_reason, rejected=int(b.stats["rejected_steps"]))


if __name__ == "__main__":
    print(json.dumps(run(sys.argv[1])))
