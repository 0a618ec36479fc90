"""Solution branches of the samara-seed model ([samara-flex], seed 001) in
mass and pitch angle.

For the printed and the consistent formulation: continuation in mass from
the case's value up to 0.6 g and down to 0.2 g (folds located by Newton on
the extended system), every equilibrium at the case point (spin-rate scan
and deflation), and the fold curve in (mass, pitch angle) traced from the
printed formulation's fold, with its cusps. Prints tables; --plot DIR
writes the bifurcation diagrams.

    python examples/seed001_branches.py [--plot out/]
"""
import argparse
from pathlib import Path

import numpy as np
import pandas as pd

import samara_nlp
from samara_nlp.continuation import trace_fold
from samara_nlp.continuation.systems import continue_parameter, roots, spin_slope, two_parameter_function
from samara_nlp.interface.tables import table

CASES = Path(__file__).resolve().parents[1] / "cases" / "seed001"


def mass_branches(system):
    out = []
    for to in (0.6e-3, 0.2e-3):
        b, _ = continue_parameter(system, "mass", to, outputs=["sink_rate_m_s", "spin_rate_hz", "cone_angle_deg"],
                                  max_steps=600)
        out.append(b)
    return out


def fold_curve(system, fold):
    F2 = two_parameter_function(system, "mass", "pitch_angle")
    xs, rs = system.scales()
    q0 = float(system.p0[system.p_index("pitch_angle")])
    curves = [trace_fold(F2, fold, q0, np.radians(-20), np.radians(0), direction=d, ds=0.01, ds_max=0.05,
                         x_scale=xs, r_scale=rs, tol=1e-10, max_steps=300) for d in (+1, -1)]
    return curves


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--plot")
    args = ap.parse_args()
    for name in ("acer_palmatum_printed", "acer_palmatum"):
        case = samara_nlp.load_case(CASES / f"{name}.yaml")
        system = samara_nlp.build(case)
        print(f"\n== {name} ({case.options['formulation']}): continuation in mass")
        branches = mass_branches(system)
        folds = [sp for b in branches for sp in b.special_points if sp.kind == "fold"]
        for b in branches:
            pts = b.points
            print(f"  towards {pts['mass'].iloc[-1] * 1e3:.3f} g: {len(pts)} points, stop: {b.stop_reason}")
        for sp in folds:
            print(f"  fold at mass = {sp.p * 1e3:.9f} g (located: {sp.located})")
        found = roots(system)
        print(table(["root", "V_d [m/s]", "spin [Hz]", "cone [deg]", "dQ/domega", "spin stable"],
                    [[k + 1, s.outputs["sink_rate_m_s"], s.outputs["spin_rate_hz"], s.outputs["cone_angle_deg"],
                      spin_slope(system, s.x_vec), spin_slope(system, s.x_vec) < 0]
                     for k, s in enumerate(found)]))
        if args.plot:
            from samara_nlp.interface.plots import plot_branches
            df = pd.concat([b.points.assign(branch=i) for i, b in enumerate(branches)])
            Path(args.plot).mkdir(parents=True, exist_ok=True)
            plot_branches(df, "mass", "sink_rate_m_s", Path(args.plot) / f"{name}_mass.png", title=name)
        if folds and case.options["formulation"] == "printed":
            print("  fold curve in (mass, pitch angle):")
            curves = fold_curve(system, folds[0])
            rows = []
            for c in curves:
                pts = c.points
                for _, r in pts.iloc[:: max(1, len(pts) // 8)].iterrows():
                    rows.append([np.degrees(r["q"]), r["p"] * 1e3, r["label"]])
                for sp in c.special_points:
                    print(f"  cusp at pitch = {np.degrees(sp.q):.6f} deg, mass = {sp.p * 1e3:.6f} g")
            rows.sort()
            print(table(["pitch [deg]", "fold mass [g]", "label"], rows))


if __name__ == "__main__":
    main()
