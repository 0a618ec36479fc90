"""Issue 30's goal, measured: test 6's 80 x 40 solve, whole process, against its 10 x 5 solve (issue 30).

Each round runs, as fresh processes one after the other, ``samara solve cases/decelerator/test6.yaml``
at 10 x 5 and with ``--set mesh.strips=80 --set mesh.chord_nodes=40``, in this checkout and (with
``--baseline DIR``) in another, alternating, with the compiled-function cache off (an empty folder).
CPU = user + system of the child (``os.wait4``), peak = its maxrss. The ratio is taken within a round
(the same minutes of a shared machine); the medians over the rounds are printed last. The answer
(spin, sink, cone) is printed to show every run lands on the same root. The children write and read
Python's bytecode caches, as on a user's machine (PYTHONDONTWRITEBYTECODE is dropped from their
environment, and each tree's 10 x 5 runs once before the rounds): without them every process compiles
the package's sources again, about 0.15 s that a 10 x 5 solve of about 0.8 s would carry (measured), and
the ratio would read 10-15 % low.

    python benchmarks/decelerator_mesh_process.py [--repeats 5] [--baseline DIR] [--fine 80x40] [--markdown]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "decelerator" / "test6.yaml"


def run(tree, mesh, cache):
    Nc, Ns = mesh.split("x")
    args = [sys.executable, "-m", "samara_nlp", "solve", str(CASE), "--no-progress", "-q", "--json"]
    if mesh != "10x5":
        args += ["--set", f"mesh.strips={Nc}", "--set", f"mesh.chord_nodes={Ns}"]
    env = dict(os.environ, PYTHONPATH=str(tree), SAMARA_NLP_CACHE=cache)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    with tempfile.TemporaryFile() as out:
        p = subprocess.Popen(args, cwd=str(tree), env=env, stdout=out, stderr=subprocess.DEVNULL)
        _, status, ru = os.wait4(p.pid, 0)
        out.seek(0)
        text = out.read().decode()
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{tree}: {mesh} solve exited {os.waitstatus_to_exitcode(status)}")
    o = json.loads(text)["outputs"]
    return {"cpu": ru.ru_utime + ru.ru_stime, "mb": ru.ru_maxrss / 1024,
            "answer": (round(o["spin_rate_hz"], 5), round(o["sink_rate_ft_s"], 3), round(o["cone_angle_deg"], 4))}


def _positive(text):
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"a whole number of rounds >= 1; got {text!r}")
    return int(text)


def _mesh(text):
    parts = text.split("x")
    if len(parts) != 2 or not all(p.isdigit() and int(p) >= 1 for p in parts):
        raise argparse.ArgumentTypeError(f"strips x chord nodes, e.g. 80x40; got {text!r}")
    return text


def median(v):
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=_positive, default=5)
    ap.add_argument("--fine", type=_mesh, default="80x40", help="the fine mesh, strips x chord nodes")
    ap.add_argument("--baseline", help="another checkout's folder, run alternately in the same rounds")
    ap.add_argument("--markdown", action="store_true")
    a = ap.parse_args()
    trees = {"this": ROOT}
    if a.baseline:
        trees["baseline"] = Path(a.baseline).resolve()
        if not (trees["baseline"] / "samara_nlp" / "__init__.py").is_file():
            ap.error(f"--baseline: {a.baseline}: not a samara_nlp checkout (no samara_nlp/__init__.py)")
    rows = {k: [] for k in trees}
    with tempfile.TemporaryDirectory() as cache:
        for tree in trees.values():
            run(tree, "10x5", cache)        # writes the bytecode caches
        for i in range(a.repeats):
            for name, tree in trees.items():
                c, f = run(tree, "10x5", cache), run(tree, a.fine, cache)
                rows[name].append((c, f))
                print(f"round {i + 1} {name:8s} 10x5 {c['cpu']:6.2f} s  {a.fine} {f['cpu']:6.2f} s  "
                      f"ratio {f['cpu'] / c['cpu']:5.1f}  peak {f['mb']:5.0f} MB  {f['answer']}", flush=True)
    bar = "|" if a.markdown else " "
    print(f"\n{bar} tree {bar} 10x5 CPU s (median) {bar} {a.fine} CPU s (median) {bar} ratio, per round {bar} "
          f"ratio (median) {bar} peak MB {bar}")
    if a.markdown:
        print("|---|---:|---:|---|---:|---:|")
    for name, rs in rows.items():
        ratios = [f["cpu"] / c["cpu"] for c, f in rs]
        print(f"{bar} {name} {bar} {median([c['cpu'] for c, _ in rs]):.2f} {bar} {median([f['cpu'] for _, f in rs]):.2f} "
              f"{bar} {', '.join(f'{r:.1f}' for r in ratios)} {bar} {median(ratios):.1f} {bar} "
              f"{max(f['mb'] for _, f in rs):.0f} {bar}")


if __name__ == "__main__":
    main()
