"""Whole-process time of one-shot commands, beside what their dependencies cost alone.

Rows: `samara --help`, one row for every command (a small case each: the printed
seed-001 case, a samara drop, the spinning airplane, the seed-002 tables, a drop
rendered for `track` in a folder of this benchmark's own), and `samara solve` of the
decelerator's test 6 (10 x 5) on CasADi's virtual machine (SAMARA_NLP_CACHE=off) and
after `samara compile` (its residual and Jacobian compiled to C once, in a cache of
this benchmark's own; the compile is timed and printed). `--only WORD` keeps the rows
whose label holds WORD. Columns, each a fresh process, run in turn in the same minutes
(medians of --repeats; the machine is shared and noisy):

  samara           this checkout
  pint-only        the same with SAMARA_NLP_UNIT_TABLE=off: every unit through pint, as before
                   the unit table (core/unit_table.json) was kept; the reason the table exists
  import floor     a Python that only imports what the command cannot do without: numpy + casadi
                   (up to 200 unknowns the engine's LU is NumPy's, so neither needs scipy)

  baseline         with --baseline DIR: the same command in another checkout (e.g. `git worktree
                   add /tmp/base 3a6c5f5`), for before/after ratios taken side by side

The ratio is samara / import floor: how much of the command is not its dependencies'
import. Peak resident memory (ru_maxrss of the child) beside each time. Byte-compiled
files are written first (PYTHONDONTWRITEBYTECODE unset), as on a user's machine.

    python benchmarks/startup.py [--repeats 5] [--markdown] [--only continue] [--baseline DIR] [--taskset 0]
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
SEED = "cases/seed001/acer_palmatum_printed.yaml"
FLOOR = "import numpy, casadi"
ROWS = {
    "samara --help": (["--help"], "import argparse"),
    "show seed 001 printed": (["show", SEED], "import yaml"),
    "solve seed 001 printed (n=4)": (["solve", SEED], FLOOR),
    "plot seed 001 printed": (["plot", SEED, "--out", "{tmp}/seed.png"], FLOOR + ", matplotlib.pyplot"),
    "validate seed 001 printed": (["validate", SEED], FLOOR),
    "continue seed 001 printed in mass (README)": (["continue", SEED, "--param", "mass", "--to", "0.45 g", "--out",
                                                    "{tmp}/mass.csv"], FLOOR),
    "roots seed 001 printed": (["roots", SEED], FLOOR),
    "spin seed 001 printed, 20:45 rad/s": (["spin", SEED, "--range", "20:45 rad/s"], FLOOR),
    "sweep seed 001 printed, 3 masses": (["sweep", SEED, "--grid", "mass=0.3 g:0.35 g:3", "--out",
                                          "{tmp}/sweep.parquet"], FLOOR + ", pandas, pyarrow"),
    "optimize seed 001 printed, span": (["optimize", SEED, "--design", "span=30 mm:45 mm", "--minimize",
                                         "sink_rate_m_s"], FLOOR),
    "sensitivity seed 001 printed": (["sensitivity", SEED], FLOOR),
    "uncertainty seed 001 printed, 8 samples": (["uncertainty", SEED, "--samples", "8", "--range",
                                                 "mass=0.33 g:0.37 g"], FLOOR + ", scipy.stats"),
    "fit seed 001 printed to 3 drops": (["fit", SEED, "--data", "{tmp}/drops.csv", "--free", "lift_slope_2d"], FLOOR),
    "solve samara controls A41": (["solve", "cases/samara_controls/A41.yaml"], FLOOR),
    "simulate samara drop, 1 s": (["simulate", "cases/samara_drop/acer_palmatum.yaml", "--t-end", "1 s", "--out",
                                   "{tmp}/sim.parquet"], FLOOR),
    "coefficients spinning airplane, one point": (["coefficients", "cases/spinning_airplane/model_a_tail3.yaml",
                                                   "--alpha", "60 deg", "--omega", "0.3"], FLOOR),
    "track a rendered drop (60 frames)": (["track", "--front", "{tmp}/front", "--bottom", "{tmp}/bottom", "--fps",
                                           "300", "--scale", "0.5 mm", "--out", "{tmp}/traj.csv"], "import numpy, cv2"),
    "kinematics seed 002 trajectory": (["kinematics", "cases/seed002/rabault_double_wing_seed_drop_example_trajectory"
                                        ".csv"], "import numpy, scipy.signal"),
    "stats seed 002 drops": (["stats", "cases/seed002/rabault_double_wing_seed_drops_summary.csv", "--response", "u",
                              "--by", "mass_g"], "import pandas, scipy.stats"),
    "solve decelerator test 6 (10x5)": (["solve", "cases/decelerator/test6.yaml"], FLOOR),
    "the same, compiled (samara compile once)": (["solve", "cases/decelerator/test6.yaml"], FLOOR),
}


def prepare(tmp):
    """The inputs some rows need, in this benchmark's own folder: measured drops for `fit`, and a
    drop rendered in two views for `track` (samara_nlp.drops.render, as tests/test_drops.py does)."""
    import math

    Path(tmp, "drops.csv").write_text("sink_rate_m_s,spin_rate_hz\n1.38,4.7\n1.42,4.9\n1.40,4.8\n")
    from samara_nlp.drops import render as R

    motion = R.Helix(descent_speed=0.02, spin_rate=4.0, cone=math.radians(20), coning_amplitude=math.radians(4),
                     coning_rate=3.0)
    F, B, _ = R.render(R.Samara(), motion, fps=300, frames=60, scale=5e-4, z_top=0.024)
    R.write_frames(F, Path(tmp, "front"), kind="folder")
    R.write_frames(B, Path(tmp, "bottom"), kind="folder")


COMPILED = "the same, compiled (samara compile once)"


def tree(env):
    """The checkout a child runs in (its working directory: ``python -c`` puts it first on sys.path)."""
    root = Path(env.get("PYTHONPATH", str(ROOT)).split(os.pathsep)[0])
    return root if root.is_dir() else ROOT


def run(cmd, env):
    """Wall seconds of one child process (its peak memory is measured apart, in a fresh parent)."""
    t = time.perf_counter()
    p = subprocess.run(cmd, cwd=tree(env), env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    dt = time.perf_counter() - t
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr[-2000:]}")
    return dt


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--only", help="only the rows whose label holds this text")
    ap.add_argument("--baseline", help="another checkout's folder: a column of the same commands run there")
    ap.add_argument("--taskset", help="pin every child to these CPUs (taskset -c), e.g. 0")
    a = ap.parse_args()
    base = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    cache = tempfile.mkdtemp(prefix="samara_bench_cache_")
    tmp = tempfile.mkdtemp(prefix="samara_bench_rows_")
    sys.path.insert(0, str(ROOT))
    prepare(tmp)
    pin = ["taskset", "-c", a.taskset] if a.taskset else []
    rows = []
    compile_s = None
    for label, (args, floor) in ROWS.items():
        if a.only and a.only not in label:
            continue
        args = [x.replace("{tmp}", tmp) for x in args]
        env = dict(base, SAMARA_NLP_CACHE=cache if label == COMPILED else "off", PYTHONPATH=str(ROOT))
        pint_env = dict(env, SAMARA_NLP_UNIT_TABLE="off")
        if label == COMPILED:
            compile_s = run(SAMARA + ["compile", *args[1:]], env)
        cols = {"samara": (pin + SAMARA + args, env), "pint-only": (pin + SAMARA + args, pint_env),
                "import floor": (pin + [sys.executable, "-c", floor], env)}
        if a.baseline:
            cols["baseline"] = (pin + SAMARA + args, dict(env, PYTHONPATH=str(Path(a.baseline).resolve())))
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
                                 cwd=tree(e), env=e, capture_output=True, text=True)
            peaks[k] = int(out.stdout.strip() or 0) / 1024
        med = {k: statistics.median(v) for k, v in times.items()}
        rng = {k: (min(v), max(v)) for k, v in times.items()}
        rows.append((label, med, rng, peaks))
    head = ["command", "samara s", "pint-only s", "import floor s", "samara / floor", "pint-only / samara",
            "peak MB (samara, pint-only, floor)"]
    if a.baseline:
        head[1:1] = ["baseline s", "samara / baseline"]
    lines = []
    for label, med, rng, peaks in rows:
        line = [label,
                f"{med['samara']:.3f} ({rng['samara'][0]:.2f}-{rng['samara'][1]:.2f})",
                f"{med['pint-only']:.3f} ({rng['pint-only'][0]:.2f}-{rng['pint-only'][1]:.2f})",
                f"{med['import floor']:.3f} ({rng['import floor'][0]:.2f}-{rng['import floor'][1]:.2f})",
                f"{med['samara'] / med['import floor']:.2f}", f"{med['pint-only'] / med['samara']:.2f}",
                f"{peaks['samara']:.0f}, {peaks['pint-only']:.0f}, {peaks['import floor']:.0f}"]
        if a.baseline:
            line[1:1] = [f"{med['baseline']:.3f} ({rng['baseline'][0]:.2f}-{rng['baseline'][1]:.2f})",
                         f"{med['samara'] / med['baseline']:.2f}"]
            line[-1] += f" (baseline {peaks['baseline']:.0f})"
        lines.append(line)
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
    labels = [r[0] for r in rows]
    if compile_s is not None and "solve decelerator test 6 (10x5)" in labels:
        vm, cc = rows[labels.index("solve decelerator test 6 (10x5)")][1]["samara"], rows[-1][1]["samara"]
        print(f"(`samara compile cases/decelerator/test6.yaml` took {compile_s:.1f} s once, as a whole process; "
              f"the compiled solve is {vm / cc:.2f} x the virtual machine's)")
    shutil.rmtree(cache, ignore_errors=True)
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
