"""Calibration of the decelerator's unpublished inputs on the seven Table 2 drop tests, scored honestly.

The inputs [decelerator-FE] does not give and the cases therefore mark
``assumed:`` with a ``range:`` are fitted jointly to the measured spin,
sink and cone of tests 1, 3, 4, 5, 6, 8 and 9, the same values for all
tests (the same fabric, the same way of attaching the wing):

    wing.attachment_radius       offset (the same shift from each article's rim)
    wing.attachment_height       offset (the same shift from each article's upper face)
    centerbody.pitch_inertia_error  value (the same relative error of Table 1's pitch inertia)
    fabric.hem_width             value

as ONE reduced-space IPOPT problem over all seven equilibria with exact
gradients (samara_nlp.studies.calibrate). Then each test is predicted with the
inputs fitted on the other six (leave-one-out): that score, not the
in-sample fit, is what the calibration is worth.

Every solved equilibrium and every fit is cached in ``--cache``; an
interrupted run loses nothing.

    python examples/decelerator_calibration.py [--mesh 40x20] [--cache DIR] [--start-from 20x10] [--markdown]

``--start-from MESH`` starts every fit from the same fit at a coarser mesh in the
same cache (mesh sequencing: far fewer IPOPT iterations on the fine mesh); each
leave-one-out fit from the coarser fit on the same six cases, so no fit starts
from anything that saw its left-out case.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

import samara_nlp
from samara_nlp.core.serialize import jsonable
from samara_nlp.interface.tables import table
from samara_nlp.studies.calibrate import calibrate, leave_one_out

ROOT = Path(__file__).resolve().parents[1]
TESTS = ["test1", "test3", "test4", "test5", "test6", "test8", "test9"]
SHARED = {"wing.attachment_radius": "offset", "wing.attachment_height": "offset",
          "centerbody.pitch_inertia_error": "value", "fabric.hem_width": "value"}
OUTPUTS = ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg")


def score(rows):
    df = pd.DataFrame(rows)
    out = {}
    for o in OUTPUTS:
        e = df[df["output"] == o]["relative_error"].abs().dropna()
        out[o] = (100 * e.mean(), 100 * e.max(), len(e)) if len(e) else (np.nan, np.nan, 0)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mesh", default="40x20")
    ap.add_argument("--cache", default=str(ROOT / "out" / "calibration"))
    ap.add_argument("--start-from", metavar="MESH", help="start each fit from the same fit at this coarser mesh")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    Nc, Ns = map(int, args.mesh.split("x"))
    over = {"mesh.strips": Nc, "mesh.chord_nodes": Ns}
    cache = Path(args.cache) / args.mesh
    cache.mkdir(parents=True, exist_ok=True)
    cases = [samara_nlp.load_case(ROOT / "cases" / "decelerator" / f"{t}.yaml", overrides=over) for t in TESTS]

    # the equilibria as the case files give them (the start of every fit), cached
    sols, rows0 = {}, []
    for c in cases:
        f = cache / f"{c.name}.npy"
        s = samara_nlp.build(c)
        sol = samara_nlp.solve(s, x0=np.load(f), method="newton") if f.exists() else None
        if sol is None or not sol.converged:
            sol = samara_nlp.solve(s)
            if sol.converged:
                np.save(f, sol.x_vec)
        print(f"{c.name} {args.mesh}: {'converged' if sol.converged else 'NOT converged'}", flush=True)
        if sol.converged:
            sols[c.name] = sol.x_vec
        meas = c.reference["measured"].values
        for o in OUTPUTS:
            comp = sol.outputs[o] if sol.converged else None
            rows0.append({"case": c.name, "output": o, "computed": comp, "measured": meas[o],
                          "relative_error": None if comp is None else (comp - meas[o]) / meas[o]})
    missing = [c.name for c in cases if c.name not in sols]
    if missing:
        raise SystemExit(f"no equilibrium to start from for {', '.join(missing)}")

    start_all, starts = None, None
    if args.start_from:
        coarse = Path(args.cache) / args.start_from
        try:
            start_all = json.loads((coarse / "fit_all.json").read_text())["theta"]
            starts = {t: json.loads((coarse / f"loo_{t}.json").read_text())["theta"] for t in TESTS}
        except (OSError, ValueError, KeyError) as exc:
            raise SystemExit(f"--start-from {args.start_from}: no complete calibration in {coarse} ({exc})")

    # the joint fit on all seven
    fall = cache / "fit_all.json"
    if fall.exists():
        res = json.loads(fall.read_text())
    else:
        r = calibrate(cases, SHARED, OUTPUTS, solutions=sols, start=start_all)
        res = r.to_dict()
        fall.write_text(json.dumps(jsonable(res)))
    print(f"joint fit: {res['message']}", flush=True)

    # leave one out (each case predicted with the inputs fitted on the other six)
    loo, _ = leave_one_out(cases, SHARED, OUTPUTS, journal=cache, solutions=sols, starts=starts,
                           progress=lambda name, rec: print(f"left out {name}: fit converged "
                                                            f"{rec['fit_converged']}", flush=True))

    print(f"\nfitted inputs (mesh {args.mesh}; box: where every case stays inside its range)")
    body = []
    for n in SHARED:
        lo, hi = res["box"][n]
        loo_vals = loo.groupby("case")[f"theta.{n}"].first()
        body.append([n, SHARED[n], f"{res['theta'][n]:.6g}", f"[{lo:.4g}, {hi:.4g}]",
                     f"{loo_vals.min():.4g} .. {loo_vals.max():.4g}"])
    print(table(["input", "how", "fitted (SI)", "box (SI)", "leave-one-out fits"], body, markdown=args.markdown))
    cols = {"as the case files give them": score(rows0), "fitted on all seven (in-sample)": score(res["table"]),
            "leave-one-out (each predicted from the other six)": score(loo.to_dict("records"))}
    print(f"\n|computed - measured| / measured over the seven Table 2 tests, mean / worst [%] (cases), mesh {args.mesh}")
    print(table(["column"] + list(OUTPUTS),
                [[k] + [f"{v[o][0]:.1f} / {v[o][1]:.1f} ({v[o][2]})" for o in OUTPUTS] for k, v in cols.items()],
                markdown=args.markdown))
    print("\nleave-one-out predictions")
    print(table(["case", "output", "predicted", "measured", "error [%]"],
                [[r["case"], r["output"], None if r["computed"] is None else round(r["computed"], 3), r["measured"],
                  None if r["relative_error"] is None else round(100 * r["relative_error"], 1)]
                 for r in loo.to_dict("records")], markdown=args.markdown))


if __name__ == "__main__":
    main()
