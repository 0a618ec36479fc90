"""Run the bad-input corpus (tests/bad_inputs.py) against a checkout and count the outcomes.

Each entry runs as its own ``samara`` process (``main`` of the checkout's
CLI), in an empty folder, with a timeout and a 3 GB address-space limit, and
is counted as one of:

- ``clean``: exit 2, one line on stderr (argparse's usage lines aside), no
  traceback, nothing written in its folder;
- ``traceback``: a Python traceback on stderr (MemoryError included);
- ``hang``: still running at the entry's timeout (killed);
- ``misread``: exit 0 on an input an old parser read as a wrong value;
- ``other``: anything else (another exit code, several lines, files left).

    python tools/bad_input_corpus.py                  # this checkout
    python tools/bad_input_corpus.py --root ../main   # another checkout (its samara_nlp on PYTHONPATH)
    python tools/bad_input_corpus.py --jobs 2 --show other,traceback

The corpus itself always comes from this checkout's tests/bad_inputs.py.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(HERE / "tests"))
from bad_inputs import CORPUS, clean_refusal, listing, prepare  # noqa: E402

BOOT = """
import os, sys
fault = os.environ.get("CORPUS_FAULT")
if fault:
    sys.path.insert(0, os.environ["CORPUS_TESTS"])
    import bad_inputs
    bad_inputs.install_fault(fault, setattr)
from samara_nlp.interface.cli import main
sys.exit(main(sys.argv[1:]))
"""
MEMORY_LIMIT = 3 * 1024 ** 3


def _limits():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def run_entry(entry, root: Path | None):
    with tempfile.TemporaryDirectory(prefix="corpus-") as d:
        work = Path(d)
        argv = prepare(entry, work)
        before = listing(work)
        env = dict(os.environ, PYTHONWARNINGS="ignore", OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1",
                   CORPUS_TESTS=str(HERE / "tests"))
        if root is not None:
            env["PYTHONPATH"] = str(root)
        if entry.fault:
            env["CORPUS_FAULT"] = entry.fault
        t0 = time.perf_counter()
        try:
            proc = subprocess.Popen([sys.executable, "-c", BOOT, *argv], cwd=work, env=env,
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
                                    text=True, errors="replace", start_new_session=True, preexec_fn=_limits)
        except OSError as exc:       # e.g. an argument longer than the OS takes
            return {"id": entry.id, "kind": "not run", "code": None, "seconds": 0.0, "left": [],
                    "fragment_found": False, "stderr_last": f"not started: {exc}"}
        try:
            out, err = proc.communicate(timeout=entry.timeout)
            code = proc.returncode
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate()
            code = None
        seconds = time.perf_counter() - t0
        left = sorted(listing(work) - before)
        if entry.setup == "unreadable":
            os.chmod(work / "locked.yaml", 0o600)
    if code is None:
        kind = "hang"
    elif "Traceback (most recent call last)" in err:
        kind = "traceback"
    elif code == 0 and entry.misread:
        kind = "misread"
    elif clean_refusal(code, err) and not left:
        kind = "clean"
    else:
        kind = "other"
    last = [ln for ln in err.strip().splitlines() if ln.strip()][-1:] or [""]
    return {"id": entry.id, "kind": kind, "code": code, "seconds": round(seconds, 2), "left": left,
            "fragment_found": entry.fragment.lower() in err.lower(), "stderr_last": last[0][:300]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", help="checkout whose samara_nlp to run (default: the installed one)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", help="comma-separated entry ids")
    ap.add_argument("--show", default="traceback,hang,misread,other,not run", help="kinds to list one by one")
    ap.add_argument("--json", metavar="FILE", help="write every entry's outcome")
    a = ap.parse_args()
    entries = [e for e in CORPUS if not a.only or e.id in a.only.split(",")]
    root = Path(a.root).resolve() if a.root else None
    t0 = time.perf_counter()
    with ThreadPoolExecutor(a.jobs) as pool:
        results = list(pool.map(lambda e: run_entry(e, root), entries))
    counts = {k: sum(r["kind"] == k for r in results)
              for k in ("clean", "traceback", "hang", "misread", "other", "not run")}
    show = set(a.show.split(","))
    for r in results:
        if r["kind"] in show:
            print(f"{r['kind']:9s} {r['id']:40s} exit {r['code']}  {r['stderr_last'][:140]}"
                  + (f"  left: {', '.join(r['left'][:3])}" if r["left"] else ""))
    print()
    print(f"checkout: {root or 'installed samara_nlp'}   ({time.perf_counter() - t0:.0f} s)")
    print("| tried | clean exit 2 | tracebacks | hangs | silent misreads | other |")
    print("|---:|---:|---:|---:|---:|---:|")
    print(f"| {len(results) - counts['not run']} | {counts['clean']} | {counts['traceback']} | {counts['hang']} "
          f"| {counts['misread']} | {counts['other']} |")
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
