"""Lowest descent velocity of the samara seed at fixed wing loading.

The consistent formulation of [samara-flex] (cases/seed001/acer_palmatum.yaml):
minimise sink_rate_m_s over span and mass with mass/span^2 held at the
case's value (0.35 g over 36.8 mm: 0.2584 kg/m^2), the root chord fixed.
One full-space IPOPT NLP in (span, mass, the 4 unknowns); checked against
a dense sweep along the constraint curve. Prints markdown.

    python examples/optimize_seed001_wing_loading.py [--box "30 mm:45 mm" "0.25 g:0.45 g"] [--json]
"""
import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

import samara_nlp
from samara_nlp.studies.optimize import optimize
from samara_nlp.interface.tables import table
from samara_nlp.studies.sweep import sweep
from samara_nlp.core.units import to_si

CASE = Path(__file__).resolve().parents[1] / "cases" / "seed001" / "acer_palmatum.yaml"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--span", default="30 mm:45 mm")
    ap.add_argument("--mass", default="0.25 g:0.45 g")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    case = samara_nlp.load_case(CASE)
    w = case["mass"] / case["span"] ** 2
    res = optimize(case, {"span": args.span, "mass": args.mass}, objective="sink_rate_m_s",
                   constraints=[f"mass/span^2 == {w!r} kg/m^2"], multistart=4)
    if args.json:
        print(json.dumps(res.to_dict(), indent=2))
        return
    # the user's alternative: sweep the span along the constraint and pick the best
    lo, hi = (to_si(v.strip(), "m")[0] for v in args.span.split(":"))
    mlo, mhi = (to_si(v.strip(), "kg")[0] for v in args.mass.split(":"))
    span = np.linspace(lo, hi, 301)
    keep = (w * span ** 2 >= mlo) & (w * span ** 2 <= mhi)
    curve = sweep(case, samples=pd.DataFrame({"span": span[keep], "mass": w * span[keep] ** 2}), progress=False)
    best = curve.loc[curve[curve["converged"]]["sink_rate_m_s"].idxmin()]

    print(f"## Samara seed, consistent formulation: lowest descent velocity at wing loading {w * 1e3:.2f} g/m^2\n")
    print(f"{'converged' if res.converged else 'NOT CONVERGED'}: {res.message}\n")
    rows = [["span [mm]", case["span"] * 1e3, res.design["span"] * 1e3, best["span_m"] * 1e3],
            ["mass [g]", case["mass"] * 1e3, res.design["mass"] * 1e3, best["mass_kg"] * 1e3],
            ["sink rate [m/s]", res.start_objective, res.objective, best["sink_rate_m_s"]],
            ["spin rate [Hz]", None, res.outputs["spin_rate_hz"], best["spin_rate_hz"]],
            ["cone angle [deg]", None, res.outputs["cone_angle_deg"], best["cone_angle_deg"]]]
    print(table(["", "case", "optimum (IPOPT)", f"best of {int(curve['converged'].sum())} swept"], rows,
                markdown=True))
    print()
    rows = [[e["name"], e["kind"], e["d_objective_d_bound"], e["units"]] for e in res.active_constraints]
    print(table(["active constraint", "kind", "d sink rate / d bound", "units"], rows, markdown=True))


if __name__ == "__main__":
    main()
