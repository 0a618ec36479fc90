"""Mesh refinement of the decelerator, [decelerator-FE] tests 6 and 4.

Each mesh of a halving sequence (10 x 5, 20 x 10, 40 x 20, 80 x 40 by
default) is started from the solution one level coarser, interpolated (the
model's refined start: the tension-only switch widened, then narrowed), the
coarsest from the case alone. The table gives spin, sink, cone and tip
twist, the change from the previous mesh, and how much of the chordwise
fabric is slack and by how much the chord lines contract (wrinkles). Below
it, for the last three meshes of the sequence, the observed order of
convergence p = log2(|f1 - f2| / |f2 - f3|) and the Richardson estimate
f3 + (f3 - f2) / (2^p - 1) of the mesh-independent value.

Every solved mesh is cached (``--cache DIR``: the unknowns and the outputs,
one file per case, configuration and mesh), so an interrupted run loses
nothing and a rerun only prints. Large meshes take minutes: run with nice.

    python examples/decelerator_mesh_study.py [--case FILE ...] [--meshes 10x5 20x10 40x20 80x40]
        [--set NAME=VALUE ...] [--label NAME] [--cache DIR] [--csv out.csv] [--markdown]

``--set fabric.weights=seed --set fabric.compressive_stiffness_ratio=0`` gives the seed's own
equal-weight discretisation (the seed-weights table).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

import samara_nlp
from samara_nlp.core.case import parse_assignments
from samara_nlp.interface.tables import table
from samara_nlp.models.decelerator.start import refined

ROOT = Path(__file__).resolve().parents[1]
CASES = [ROOT / "cases" / "decelerator" / "test6.yaml", ROOT / "cases" / "decelerator" / "test4.yaml"]
MESHES = ["10x5", "20x10", "40x20", "80x40"]
KEYS = {"spin_hz": "spin_rate_hz", "sink_ft_s": "sink_rate_ft_s", "cone_deg": "cone_angle_deg",
        "tip_twist_deg": "tip_twist_angle_deg"}


def slack_fraction(system, sol):
    """Share of the chordwise segments shorter than their rest length."""
    Nc, Ns = system.info["Nc"], system.info["Ns"]
    nodes = system.table("nodes", sol.x_vec, sol.p_vec).to_numpy(float)[:, 2:5].reshape(Nc, Ns, 3)
    rest = system.case["wing.chord"] / (Ns - 1)
    return float(np.mean(np.linalg.norm(np.diff(nodes, axis=1), axis=2) < rest))


def _tag(case_path, overrides):
    """The cache key: every value (SI) and option of the case with the overrides, not its wording."""
    case = samara_nlp.load_case(case_path, overrides=overrides)
    values = {n: p.value for n, p in case.parameters.items() if not n.startswith("mesh.")}
    text = json.dumps({"values": values, "options": case.options}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def record_path(cache, case_path, mesh, tag):
    """The cached record of one mesh of a study (``tag``: ``_tag`` of the case and its overrides)."""
    return Path(cache) / f"{Path(case_path).stem}_{tag}_{mesh}.json"


def study(case_path, meshes, overrides=None, cache=None, log=print):
    """One row per mesh (cached in ``cache``)."""
    overrides = dict(overrides or {})
    tag = _tag(case_path, overrides)
    rows, prev = [], None
    for m in meshes:
        Nc, Ns = map(int, m.split("x"))
        f = record_path(cache, case_path, m, tag) if cache else None
        case = samara_nlp.load_case(case_path, overrides={**overrides, "mesh.strips": Nc, "mesh.chord_nodes": Ns})
        system = samara_nlp.build(case)
        rec = json.loads(f.read_text()) if f is not None and f.exists() else None
        if rec is None:
            t0 = time.perf_counter()
            if prev is not None and prev[1] is not None:
                fine = refined(prev[0], prev[1], system)
                sol = samara_nlp.solve(fine)
                if not sol.converged:      # the model's own mesh sequencing from the case alone
                    sol = samara_nlp.solve(system)
            else:
                sol = samara_nlp.solve(system)
            rec = {"mesh": m, "unknowns": system.nx, "converged": bool(sol.converged),
                   "solve_s": time.perf_counter() - t0, "message": sol.message}
            if sol.converged:
                o = sol.outputs
                rec.update({k: o[v] for k, v in KEYS.items()})
                rec.update(slack_chordwise=slack_fraction(system, sol), chord_contraction=-o["min_chordwise_strain"],
                           x=list(map(float, sol.x_vec)))
            if f is not None:
                f.parent.mkdir(parents=True, exist_ok=True)
                tmp = f.with_suffix(".tmp")
                tmp.write_text(json.dumps(rec))
                tmp.replace(f)
            log(f"{Path(case_path).stem} {m}: {'converged' if sol.converged else 'NOT converged'} "
                f"in {rec['solve_s']:.0f} s" + ("" if sol.converged else f": {sol.message[:200]}"))
        x = np.array(rec["x"]) if rec.get("converged") else None
        prev = (system, x)
        rows.append({k: v for k, v in rec.items() if k != "x"})
    df = pd.DataFrame(rows)
    for k in ("spin_hz", "sink_ft_s"):
        if k in df:
            df[f"{k}_change_pct"] = 100 * (df[k] / df[k].shift(1) - 1)
    for k in ("cone_deg", "tip_twist_deg"):
        if k in df:
            df[f"{k}_change"] = df[k] - df[k].shift(1)
    return df


def richardson(df):
    """Observed order and Richardson estimate from the last three meshes (a halving sequence)."""
    out = {}
    ok = df[df["converged"]] if "converged" in df else df
    if len(ok) < 3:
        return out
    for k in KEYS:
        f1, f2, f3 = ok[k].iloc[-3:]
        d1, d2 = f1 - f2, f2 - f3
        if d2 == 0 or d1 == 0 or np.sign(d1) != np.sign(d2):
            out[k] = {"order": float("nan"), "estimate": float("nan"), "last_change": f3 - f2}
            continue
        p = math.log2(abs(d1 / d2))
        out[k] = {"order": p, "estimate": f3 + (f3 - f2) / (2 ** p - 1) if p > 0 else float("nan"),
                  "last_change": f3 - f2}
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", nargs="+", default=[str(c) for c in CASES])
    ap.add_argument("--meshes", nargs="+", default=MESHES)
    ap.add_argument("--set", action="append", metavar="NAME=VALUE", help="override in every case")
    ap.add_argument("--label", default="", help="a title for the tables")
    ap.add_argument("--cache", default=str(ROOT / "out" / "mesh_study"))
    ap.add_argument("--csv")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    over = parse_assignments(args.set)
    frames = []
    for c in args.case:
        df = study(c, args.meshes, over, args.cache)
        df.insert(0, "case", Path(c).stem)
        frames.append(df)
        cols = ["mesh", "unknowns", "converged", "spin_hz", "sink_ft_s", "cone_deg", "tip_twist_deg",
                "spin_hz_change_pct", "sink_ft_s_change_pct", "cone_deg_change", "slack_chordwise",
                "chord_contraction", "solve_s"]
        head = ["mesh", "unknowns", "converged", "spin [Hz]", "sink [ft/s]", "cone [deg]", "tip twist [deg]",
                "spin change [%]", "sink change [%]", "cone change [deg]", "chordwise slack", "max chord contraction",
                "solve s"]
        rows = [[None if isinstance(r.get(k), float) and math.isnan(r.get(k)) else r.get(k) for k in cols]
                for r in df.to_dict("records")]
        print(f"\n{Path(c).stem}{' (' + args.label + ')' if args.label else ''}"
              f"{': ' + ', '.join(f'{k}={v}' for k, v in over.items()) if over else ''}")
        print(table(head, [[round(v, 4) if isinstance(v, float) else v for v in r] for r in rows],
                    markdown=args.markdown))
        rich = richardson(df)
        if rich:
            print(f"\nlast three meshes ({', '.join(df['mesh'].iloc[-3:])}): observed order and Richardson estimate")
            print(table(["output", "last change", "observed order", "Richardson estimate"],
                        [[k, round(v["last_change"], 4), round(v["order"], 2), round(v["estimate"], 4)]
                         for k, v in rich.items()], markdown=args.markdown))
    if args.csv:
        pd.concat(frames).to_csv(args.csv, index=False)


if __name__ == "__main__":
    main()
