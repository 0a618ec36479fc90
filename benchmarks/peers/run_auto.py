"""Run one benchmark problem with AUTO-07p (Debian's auto-07p + gfortran); print one JSON line.

The problem's Fortran file and constants file are generated in a temporary
directory and run through ``auto-07p run.auto``; the executable's peak memory
comes from /usr/bin/time via AUTO_COMMAND_PREFIX. Timing is AUTO's own
"Total Time" (the continuation run, without compiling). Iterations per point
are read from fort.9 (IID=2), special points from fort.7 (TY 1 = BP, 2 = LP, 3 = HB).
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from problems import PROBLEMS, fortran_source  # noqa: E402

PARNAME = {"cstr_ab": "D", "bratu100": "lam", "pitchfork2d": "mu", "cstr_hopf": "D", "brusselator": "B"}
TYPE = {"fold": 2, "branch_point": 1, "hopf": 3}     # fort.7 TY: 1 BP, 2 LP, 3 HB


def constants(name, jac, epsl, epss):
    cfg = PROBLEMS[name]
    par = PARNAME[name]
    stop = f"{{'{par}': {cfg['p_max']}}}"
    return (f"parnames = {{1:'{par}'}}\n"
            f"NDIM= {cfg['n']}, IPS = 1, IRS = 0, ILP = 1\n"
            f"ICP = ['{par}']\n"
            f"NTST= 15, NCOL= 4, IAD = 3, ISP = 1, ISW = 1, IPLT= 0, NBC= 0, NINT= 0\n"
            f"NMX= {cfg['max_steps'] + 1}, NPR= 1000, MXBF= 10, IID = 2, ITMX= 8, ITNW= 7, NWTN= 3, JAC= {jac}\n"
            f"EPSL= {epsl}, EPSU = {epsl}, EPSS = {epss}\n"
            f"DS = {cfg['ds']}, DSMIN= {cfg['ds_min']}, DSMAX= {cfg['ds_max']}, IADS= 1\n"
            f"THL = {{}}, THU = {{}}\n"
            f"UZSTOP = {stop}\n")


def run(name, jac=0, epsl=1e-7, epss=1e-5):
    if shutil.which("auto-07p") is None or shutil.which("gfortran") is None:
        return dict(error="auto-07p/gfortran not installed (apt-get install -y auto-07p gfortran)")
    cfg = PROBLEMS[name]
    d = tempfile.mkdtemp(prefix="auto_")
    try:
        with open(os.path.join(d, "prob.f90"), "w") as f:
            f.write(fortran_source(name))
        with open(os.path.join(d, "c.prob"), "w") as f:
            f.write(constants(name, jac, epsl, epss))
        with open(os.path.join(d, "run.auto"), "w") as f:
            f.write("r = run(e='prob', c='prob')\n")
        # compile once (not timed), then the measured run
        subprocess.run(["auto-07p", "run.auto"], cwd=d, capture_output=True, text=True, timeout=300)
        env = dict(os.environ, AUTO_COMMAND_PREFIX=f"/usr/bin/time -f %M -o {os.path.join(d, 'rss.txt')}")
        out = subprocess.run(["auto-07p", "run.auto"], cwd=d, capture_output=True, text=True, timeout=300, env=env)
        text = out.stdout + out.stderr
        m = re.search(r"Total Time\s+([0-9.E+-]+)", text)
        total = float(m.group(1)) if m else float("nan")
        rss_file = os.path.join(d, "rss.txt")
        rss = float(open(rss_file).read().split()[-1]) if os.path.exists(rss_file) else float("nan")
        pts, special = 0, []
        for line in open(os.path.join(d, "fort.7")):
            tok = line.split()
            if len(tok) < 5 or tok[0] == "0":
                continue
            pt, ty = int(tok[1]), int(tok[2])
            pts = max(pts, abs(pt))
            if ty == TYPE[cfg["kind"]]:
                special.append(float(tok[4].replace("D", "E")))
        its = [int(v) for v in re.findall(r"Iterations\s*:\s*(\d+)", open(os.path.join(d, "fort.9")).read())]
        return dict(points=pts - 1, time_cold=total, time_warm=total, iters=sum(its) / max(len(its), 1),
                    special=special, rss_peak_kb=rss, rss_delta_kb=rss, tracemalloc_peak_kb=None)
    finally:
        shutil.rmtree(d, ignore_errors=True)


if __name__ == "__main__":
    name = sys.argv[1]
    jac = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    epsl = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-7
    epss = float(sys.argv[4]) if len(sys.argv) > 4 else 1e-5
    print(json.dumps(run(name, jac, epsl, epss)))
