"""Tests 1a and 3b of [decelerator-FE] Table 3: the seed moved the tip c.g. forward (35.0 -> 27.2 % and
38.4 -> 28.2 % chord) until its calculation matched the measured spin. Where are this model's equilibria there?

For each pair: the Table 2 article is solved; its branch is continued in the tip c.g. to the shifted value
(folds located on the way); at the shifted c.g. every equilibrium deflation and the spin-rate scan find is
listed with its distance from the measured state; if a fold stops the branch, the fold is traced in the tip
c.g. and the pitch-inertia error over that input's range (a fold curve), to show whether any plausible value
moves it past the shifted c.g.

    python examples/decelerator_shifted_cg.py [--mesh 10x5] [--pairs 1:1a 3:3b] [--out DIR]
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import casadi as ca
import numpy as np

import samara_nlp
from samara_nlp.continuation import deflate, trace_fold
from samara_nlp.continuation.systems import continue_parameter, two_parameter_function
from samara_nlp.core.serialize import jsonable
from samara_nlp.interface.tables import table
from samara_nlp.solve.scan import scan_roots

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("spin_rate_hz", "sink_rate_ft_s", "cone_angle_deg")
CG = "tip_mass.cg_chord_fraction"


def distance(o, meas):
    """RMS relative distance of (spin, sink, cone) from the measured state."""
    return float(np.sqrt(np.mean([((o[k] - meas[k]) / meas[k]) ** 2 for k in KEYS])))


def roots_at(system, starts, tol):
    """Every equilibrium found at the system's parameters: the chain from each start, the spin scan,
    then deflation from all of them."""
    found = []

    def add(sol, how):
        if sol is not None and sol.converged and not any(np.allclose(sol.x_vec, f[0].x_vec, rtol=1e-6, atol=1e-9)
                                                         for f in found):
            found.append((sol, how))

    for name, x0 in starts:
        add(samara_nlp.solve(system, x0=x0), name)
    try:
        rs, _ = scan_roots(system, system.hints.scan, system.x0, system.p0, tol=tol)
        for s in rs:
            add(s, "spin-rate scan")
    except Exception as exc:            # noqa: BLE001 (the scan's failure is reported, not fatal)
        print(f"  scan failed: {exc}")
    X, T = ca.MX.sym("x", system.nx), ca.MX.sym("t")
    F = ca.Function("F", [X, T], [system.residual(X, ca.DM(system.p0))])
    xs, rs_ = system.scales()
    sols = deflate(F, system.x0, 0.0, max_solutions=6, starts=[x for _, x in starts] + [system.x0],
                   known=[f[0].x_vec for f in found], tol=tol, x_scale=xs, r_scale=rs_)
    for x in sols:
        add(samara_nlp.solve(system, x0=np.asarray(x, float), method="newton"), "deflation")
    return found


def fold_curve(system, fold, lo, hi):
    """The fold of the c.g. branch traced in (c.g., pitch-inertia error) over the error's range."""
    F2 = two_parameter_function(system, CG, "centerbody.pitch_inertia_error")
    xs, rs = system.scales()
    q0 = float(system.p0[system.p_index("centerbody.pitch_inertia_error")])
    out = []
    for d in (+1, -1):
        try:
            b = trace_fold(F2, fold, q0, lo, hi, direction=d, ds=0.02, ds_max=0.1, x_scale=xs, r_scale=rs, tol=1e-9,
                           max_steps=200)
            out += [(float(r["q"]), float(r["p"])) for _, r in b.points.iterrows()]
        except Exception as exc:     # noqa: BLE001
            print(f"  fold curve ({'+' if d > 0 else '-'}): {exc}")
    return sorted(out)


def study(base, shifted, mesh, out):
    Nc, Ns = map(int, mesh.split("x"))
    over = {"mesh.strips": Nc, "mesh.chord_nodes": Ns, "outer_unknowns": "spin_cone_roll"}
    case = samara_nlp.load_case(ROOT / "cases" / "decelerator" / f"test{base}.yaml", overrides=over)
    target = samara_nlp.load_case(ROOT / "cases" / "decelerator" / f"test{shifted}.yaml", overrides=over)
    meas = target.reference["measured"].values
    calc = target.reference["calculated"].values
    system = samara_nlp.build(case)
    sol = samara_nlp.solve(system)
    rec = {"base": base, "shifted": shifted, "mesh": mesh, "measured": meas, "seed_calculated": calc}
    print(f"\n== test {base} -> {shifted} ({mesh}): tip c.g. {case[CG]:.3f} -> {target[CG]:.3f}")
    if not sol.converged:
        print(f"  test {base} does not converge: {sol.message[:200]}")
        rec["base_solution"] = None
        return rec
    rec["base_solution"] = {k: sol.outputs[k] for k in KEYS}
    print(f"  test {base}: " + ", ".join(f"{k} {sol.outputs[k]:.3f}" for k in KEYS))
    br, _ = continue_parameter(system, CG, target[CG], start=sol.x_vec, max_steps=400, outputs=list(KEYS))
    pts = br.points
    folds = [sp for sp in br.special_points if sp.kind == "fold"]
    reached = bool(abs(pts[CG].iloc[-1] - target[CG]) < 1e-6)
    rec["branch"] = {"stop": br.stop_reason, "reached": reached, "points": pts[[CG] + list(KEYS)].to_dict("list")}
    for sp in folds:
        o = system.eval_outputs(sp.x, system.with_parameters({CG: sp.p}).p0)
        sp.extra["outputs"] = {k: o[k] for k in KEYS}
        print(f"  fold at c.g. {100 * sp.p:.3f} % chord: " + ", ".join(f"{k} {o[k]:.3f}" for k in KEYS))
    rec["branch"]["folds"] = [{"cg": float(sp.p), **sp.extra.get("outputs", {})} for sp in folds]
    print(f"  branch: {len(pts)} points, stop: {br.stop_reason}; reached {target[CG]:.3f}: {reached}")
    # every equilibrium found at the shifted c.g.
    tsys = samara_nlp.build(target)
    starts = [("estimate", None)]
    if reached:
        starts.append(("continued branch", br.x[-1]))
    # the points of the branch nearest the target c.g. (either side of a fold) as further starts
    d = np.abs(pts[CG].to_numpy() - target[CG])
    for i in np.argsort(d)[:2]:
        starts.append((f"branch point at c.g. {pts[CG].iloc[i]:.4f}", br.x[i]))
    found = roots_at(tsys, starts, 1e-9)
    rows = []
    for s, how in found:
        o = s.outputs
        rows.append({"how": how, **{k: o[k] for k in KEYS}, "distance": distance(o, meas)})
    rows.sort(key=lambda r: r["distance"])
    rec["roots"] = rows
    print(table(["found by", "spin [Hz]", "sink [ft/s]", "cone [deg]", "RMS rel. distance from measured"],
                [[r["how"], round(r["spin_rate_hz"], 3), round(r["sink_rate_ft_s"], 2), round(r["cone_angle_deg"], 2),
                  round(r["distance"], 3)] for r in rows]))
    print(f"  measured: {meas}; the seed's calculation: {calc}")
    if folds and not reached:
        lo_, hi_ = target.parameters["centerbody.pitch_inertia_error"].range
        curve = fold_curve(system, folds[-1], lo_, hi_)
        rec["fold_curve"] = curve
        if curve:
            print("  fold curve (pitch-inertia error, c.g. of the fold): " +
                  ", ".join(f"({e:+.4f}, {100 * c:.2f} %)" for e, c in curve[:: max(1, len(curve) // 8)]))
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / f"shifted_{base}_{shifted}_{mesh}.json").write_text(json.dumps(jsonable(rec)))
    return rec


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mesh", default="10x5")
    ap.add_argument("--pairs", nargs="+", default=["1:1a", "3:3b"])
    ap.add_argument("--out", default=str(ROOT / "out" / "shifted_cg"))
    args = ap.parse_args()
    for pair in args.pairs:
        base, shifted = pair.split(":")
        study(base, shifted, args.mesh, args.out)


if __name__ == "__main__":
    main()
