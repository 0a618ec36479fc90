"""The woven membrane followed from the cord net's equilibrium, [decelerator-FE] test 6 (or 4).

At G = 0 the woven membrane (`fabric.membrane: woven`, tension-only yarns in
constant-strain triangles) has the cord net's stiffness and no shear. This
solves the default cord net by the mesh study's sequencing up to the finest
mesh asked for, solves the woven membrane at G = 0 from that state, and
continues in `fabric.shear_modulus_ratio` from 0 to `--to` (default the
cases' assumed 1e-4): it shows which equilibrium the woven fabric has on the
cord net's branch, mesh by mesh (docs/decelerator.md, "The fabric").

    python examples/decelerator_woven_branch.py [--test 6] [--meshes 10x5 20x10] [--to 1e-4] [--csv DIR]
"""
import argparse
import json
import sys
import time
from pathlib import Path

import samara_nlp
from samara_nlp.continuation.systems import continue_parameter
from samara_nlp.numerics.interrupt import deferred_interrupt

sys.path.insert(0, str(Path(__file__).resolve().parent))
from decelerator_mesh_study import _tag, record_path, study  # noqa: E402  (the same sequencing and cache)

ROOT = Path(__file__).resolve().parents[1]
SHOW = ["spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg"]


def mesh(text):
    """A mesh as strips x chord nodes, e.g. 20x10."""
    parts = text.split("x")
    if len(parts) != 2 or not all(p.isdigit() and int(p) >= 2 for p in parts):
        raise argparse.ArgumentTypeError(f"expected strips x chord nodes such as 20x10, got {text!r}")
    return text


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--test", default="6")
    ap.add_argument("--meshes", nargs="+", type=mesh, default=["10x5", "20x10"], help="the sequence; the last is continued")
    ap.add_argument("--to", type=float, default=1e-4, help="end value of fabric.shear_modulus_ratio (0 to 1)")
    ap.add_argument("--max-steps", type=int, default=4000)
    ap.add_argument("--ds-max", type=float, default=0.02, help="largest step, as a fraction of the way")
    ap.add_argument("--cache", default=str(ROOT / "out" / "mesh_study"))
    ap.add_argument("--csv", default=None, help="folder for the branch table")
    args = ap.parse_args()
    if not 0 < args.to <= 1:
        ap.error(f"--to: expected a shear modulus ratio in (0, 1], got {args.to:g}")
    if args.test not in {p.stem[4:] for p in (ROOT / "cases" / "decelerator").glob("test*.yaml")}:
        ap.error(f"--test: no case cases/decelerator/test{args.test}.yaml")
    case_path = ROOT / "cases" / "decelerator" / f"test{args.test}.yaml"
    df = study(str(case_path), args.meshes, cache=args.cache, log=lambda s: print(s, flush=True))
    last = args.meshes[-1]
    if not bool(df["converged"].iloc[-1]):
        print(f"the cord net did not converge at {last}: nothing to follow", file=sys.stderr)
        return 3
    Nc, Ns = map(int, last.split("x"))
    rec = record_path(args.cache, case_path, last, _tag(str(case_path), {}))
    x_cord = json.loads(rec.read_text())["x"]        # the sequenced solution, not a cold solve of the fine mesh
    woven = samara_nlp.build(samara_nlp.load_case(case_path, overrides={
        "mesh.strips": Nc, "mesh.chord_nodes": Ns, "fabric.membrane": "woven", "fabric.shear_modulus_ratio": 0.0}))
    start = samara_nlp.solve(woven, x0=x_cord)
    print(f"\ncord net {last}: " + ", ".join(f"{k} {df[k].iloc[-1]:.7g}" for k in ("spin_hz", "sink_ft_s", "cone_deg")))
    print(f"woven, G = 0, from it: {start.message}; " + ", ".join(f"{k} {start.outputs[k]:.7g}" for k in SHOW))
    if not start.converged:
        return 3
    t0 = time.perf_counter()
    branch, _ = continue_parameter(woven, "fabric.shear_modulus_ratio", args.to, start=start.x_vec, outputs=SHOW,
                                   max_steps=args.max_steps, ds_max=args.ds_max)
    pts = branch.points
    cols = ["fabric.shear_modulus_ratio", *SHOW, "label"]
    print(f"\nwoven {last}, continued in G / E_f from 0 to {args.to:g} ({len(pts)} points, "
          f"{time.perf_counter() - t0:.0f} s, stop: {branch.stop_reason}):\n")
    print(pts[cols].iloc[::max(1, len(pts) // 20)].to_string(index=False))
    print(pts[cols].tail(1).to_string(index=False, header=False))
    folds = pts[pts["label"] == "fold"]["fabric.shear_modulus_ratio"].tolist()
    if folds:
        print("\nfolds at G / E_f = " + ", ".join(f"{g:.4g}" for g in folds))
    if branch.stop_reason == "reached p_min":
        print(f"the branch turned back and returned to G = 0: the cord net's equilibrium has no woven "
              f"continuation to G = {args.to:g} at {last}")
    if args.csv:
        out = Path(args.csv) / f"woven_branch_test{args.test}_{last}.csv"
        out.parent.mkdir(parents=True, exist_ok=True)
        pts.to_csv(out, index=False)
        print(f"\nbranch written to {out}")
    if branch.stop_reason == "interrupted":
        print("interrupted: the points traced so far are above" + (" and in the table" if args.csv else ""),
              file=sys.stderr)
        return 130
    return 0 if branch.stop_reason in ("reached p_max", "reached p_min") else 3


if __name__ == "__main__":
    try:
        with deferred_interrupt():      # Ctrl-C stops between steps; the traced points and solved meshes are kept
            code = main()
    except KeyboardInterrupt:
        print("interrupted: the meshes solved so far are in the cache", file=sys.stderr)
        code = 130
    sys.exit(code)
