"""Whole-process time of one-shot commands, beside what their dependencies cost alone.

Rows: `samara --help`, `samara solve` of the printed seed-001 case, and of the
decelerator's test 6 (10 x 5) on CasADi's virtual machine (SAMARA_NLP_CACHE=off) and
after `samara compile` (its residual and Jacobian compiled to C once, in a cache of
this benchmark's own; the compile is timed and printed). Columns, each a fresh
process, run in turn in the same minutes (medians of --repeats; the machine is shared
and noisy):

  samara           this checkout
  pint-only        the same with SAMARA_NLP_UNIT_TABLE=off: every unit through pint, as before
                   the unit table (core/unit_table.json) was kept; the reason the table exists
  import floor     a Python that only imports what the command cannot do without: numpy + casadi
                   (up to 200 unknowns the engine's LU is NumPy's, so neither needs scipy)

The ratio is samara / import floor: how much of the command is not its dependencies'
import. Peak resident memory (ru_maxrss of the child) beside each time. Byte-compiled
files are written first (PYTHONDONTWRITEBYTECODE unset), as on a user's machine.

    python benchmarks/startup.py [--repeats 5] [--markdown]
"""
from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SAMARA = [sys.executable, "-c", "import sys; from samara_nlp.interface.cli import main; sys.exit(main())"]
ROWS = {
    "samara --help": (["--help"], "import argparse"),
    "solve seed 001 printed (n=4)": (["solve", "cases/seed001/acer_palmatum_printed.yaml"], "import numpy, casadi"),
    "solve decelerator test 6 (10x5)": (["solve", "cases/decelerator/test6.yaml"], "import numpy, casadi"),
    "the same, compiled (samara compile once)": (["solve", "cases/decelerator/test6.yaml"], "import numpy, casadi"),
}
COMPILED = "the same, compiled (samara compile once)"


def run(cmd, env):
    """Wall seconds of one child process (its peak memory is measured apart, in a fresh parent)."""
    t = time.perf_counter()
    p = subprocess.run(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    dt = time.perf_counter() - t
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr[-2000:]}")
    return dt


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--markdown", action="store_true")
    a = ap.parse_args()
    base = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    cache = tempfile.mkdtemp(prefix="samara_bench_cache_")
    rows = []
    compile_s = None
    for label, (args, floor) in ROWS.items():
        env = dict(base, SAMARA_NLP_CACHE=cache if label == COMPILED else "off")
        pint_env = dict(env, SAMARA_NLP_UNIT_TABLE="off")
        if label == COMPILED:
            compile_s = run(SAMARA + ["compile", *args[1:]], env)
        cols = {"samara": (SAMARA + args, env), "pint-only": (SAMARA + args, pint_env),
                "import floor": ([sys.executable, "-c", floor], env)}
        for cmd, e in cols.values():   # warm: byte-compile, page cache
            run(cmd, e)
        times = {k: [] for k in cols}
        peaks = {k: 0.0 for k in cols}
        for _ in range(a.repeats):
            for k, (cmd, e) in cols.items():   # interleaved, so drift hits all columns alike
                times[k].append(run(cmd, e))
        for k, (cmd, e) in cols.items():    # peak memory of one more run each, in a fresh child
            out = subprocess.run([sys.executable, "-c",
                                  "import resource, subprocess, sys; subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL);"
                                  "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)", *cmd],
                                 cwd=ROOT, env=e, capture_output=True, text=True)
            peaks[k] = int(out.stdout.strip() or 0) / 1024
        med = {k: statistics.median(v) for k, v in times.items()}
        rng = {k: (min(v), max(v)) for k, v in times.items()}
        rows.append((label, med, rng, peaks))
    head = ["command", "samara s", "pint-only s", "import floor s", "samara / floor", "pint-only / samara",
            "peak MB (samara, pint-only, floor)"]
    lines = []
    for label, med, rng, peaks in rows:
        lines.append([label,
                      f"{med['samara']:.3f} ({rng['samara'][0]:.2f}-{rng['samara'][1]:.2f})",
                      f"{med['pint-only']:.3f} ({rng['pint-only'][0]:.2f}-{rng['pint-only'][1]:.2f})",
                      f"{med['import floor']:.3f} ({rng['import floor'][0]:.2f}-{rng['import floor'][1]:.2f})",
                      f"{med['samara'] / med['import floor']:.2f}", f"{med['pint-only'] / med['samara']:.2f}",
                      f"{peaks['samara']:.0f}, {peaks['pint-only']:.0f}, {peaks['import floor']:.0f}"])
    if a.markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for r in lines:
            print("| " + " | ".join(r) + " |")
    else:
        w = [max(len(h), *(len(r[i]) for r in lines)) for i, h in enumerate(head)]
        print("  ".join(h.ljust(w[i]) for i, h in enumerate(head)))
        for r in lines:
            print("  ".join(c.ljust(w[i]) for i, c in enumerate(r)))
    print(f"(medians of {a.repeats} interleaved runs, range in brackets; Python {sys.version.split()[0]}, "
          f"{os.cpu_count()} cores)")
    vm, cc = rows[-2][1]["samara"], rows[-1][1]["samara"]
    print(f"(`samara compile cases/decelerator/test6.yaml` took {compile_s:.1f} s once, as a whole process; "
          f"the compiled solve is {vm / cc:.2f} x the virtual machine's)")
    shutil.rmtree(cache, ignore_errors=True)


if __name__ == "__main__":
    main()
