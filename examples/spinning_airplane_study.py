"""The study behind docs/spinning_airplane.md ([spin-airplane], seed 003), start to end.

    nice .venv/bin/python examples/spinning_airplane_study.py [--out docs]

1. Rotary-balance coefficients of both tails at the four quoted mode angles (35, 50, 77,
   80 deg), in the seed's Figs. 7-10 style (docs/figures/spinning_airplane_*.png).
2. Every steady spin mode in alpha in [20, 90] deg, w in (0, 1.2] for both tails
   (`samara roots`), against the free-spin modes the seed quotes.
3. The same search with one assumption changed at a time: the experiments that test the
   causes named for the deviations.
4. Continuation of every mode in the mass distribution (mass moved along the fuselage:
   (Iz - Ix)/(m b^2) at fixed Iz - Iy) and in the c.g. position, with the folds.
5. Sensitivities of alpha and w to the assumed inputs: elasticities and the linearised
   change over each plausible range.

Writes ``<out>/figures/*.png`` and ``<out>/spinning_airplane_results.json``; prints the tables.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

import samara_nlp
from samara_nlp.continuation.systems import continue_parameter, roots, spin_slope
from samara_nlp.interface.commands.coefficients import table as coefficient_table
from samara_nlp.interface.plots import plot_rotary_coefficients
from samara_nlp.studies.sensitivity import sensitivity

ROOT = Path(__file__).resolve().parents[1]
CASES = {3: ROOT / "cases/spinning_airplane/model_a_tail3.yaml", 4: ROOT / "cases/spinning_airplane/model_a_tail4.yaml"}
QUOTED = pd.read_csv(ROOT / "models/data/model_a_free_spin_modes.csv", comment="#") \
    if (ROOT / "models/data/model_a_free_spin_modes.csv").exists() else None
ANGLES = (35, 50, 77, 80)
SEED_FIGS = {3: (50, 80), 4: (35, 77)}           # [spin-airplane] Figs. 7, 8 (tail 3) and 9, 10 (tail 4)
VARIANTS = [
    ("as the cases", {}),
    ("Iz = Ix + Iy (planar body)", {"inertia.Iz": "1819.49 kg*m^2"}),
    ("2-D section beyond stall (ratio 1)", {"section.post_stall_normal_force_ratio": "1.0"}),
    ("tail increments as printed (eqs. 39-40)", {"htail_rotational": "printed"}),
    ("fin kinematics with roll rate", {"fin_kinematics": "rigid_body"}),
    ("fuselage normal term on cross-flow q", {"fuselage_dynamic_pressure": "crossflow"}),
    ("rho at sea level (mu 16 % lower)", {"air_density": "1.225 kg/m^3"}),
    ("fuselage side force prospin to phi = 30 deg (table experiment)", "prospin30"),
]


def fuselage_prospin_to(phi_reversal_deg):
    """An experiment, not a case: the assumed fuselage table with its side force's change of
    sign moved from about 18 deg to ``phi_reversal_deg`` (the phi axis stretched below it,
    the rest mapped linearly onto 18..90 deg), to test whether the fast flat modes fail on it."""
    import casadi as ca
    from samara_nlp.models.spinning_airplane import tables

    df = tables.read_table(tables.FUSELAGE_TABLE)
    phi0, cn0, cy0 = (np.asarray(df[c], float) for c in ("phi_deg", "c_n", "c_y"))
    rev = 18.0
    phi = np.linspace(0, 90, 91)
    g = np.where(phi <= phi_reversal_deg, phi * rev / phi_reversal_deg,
                 rev + (phi - phi_reversal_deg) * (90 - rev) / (90 - phi_reversal_deg))
    cy = np.interp(g, phi0, cy0)
    cn = np.interp(phi, phi0, cn0)
    grid = np.concatenate([-phi[:0:-1], phi]) * DEG
    vals = np.column_stack([np.concatenate([cn[:0:-1], cn]), np.concatenate([-cy[:0:-1], cy])])
    return ca.interpolant("fuselage_section_experiment", "bspline", [grid], vals.ravel())


class table_experiment:
    """Swap the model's fuselage table for the duration (graphs rebuilt, then restored)."""

    def __init__(self, fun):
        from samara_nlp.models.spinning_airplane import model, tables
        self.model, self.tables, self.fun = model, tables, fun

    def _clear(self):
        self.model.template.cache_clear()
        self.model.coefficients_function.cache_clear()

    def __enter__(self):
        self.saved = self.tables.fuselage_section
        self.tables.fuselage_section = lambda: self.fun
        self._clear()

    def __exit__(self, *exc):
        self.tables.fuselage_section = self.saved
        self._clear()
DEG = np.pi / 180


def modes(system):
    found = roots(system)
    rows = []
    for r in found:
        o = r.outputs
        if not (20 <= o["alpha_deg"] <= 90 and 0 < o["reduced_spin_rate"] <= 1.2 and abs(o["sideslip_deg"]) < 45):
            continue
        rows.append({"alpha_deg": o["alpha_deg"], "reduced_spin_rate": o["reduced_spin_rate"],
                     "sideslip_deg": o["sideslip_deg"], "descent_speed_m_s": o["descent_speed_m_s"],
                     "spin_rate_deg_s": o["spin_rate_deg_s"], "spin_radius_m": o["spin_radius_m"],
                     "helix_angle_deg": o["helix_angle_deg"], "yaw_slope": spin_slope(system, r.x_vec),
                     "x": r.x_vec.tolist()})
    rows.sort(key=lambda m: m["alpha_deg"])
    return rows, found.search


def continuation(system, start, name, lo, hi):
    parts = []
    for to in (hi, lo):
        try:
            br, _ = continue_parameter(system, name, to, start=np.asarray(start), max_steps=400)
        except RuntimeError as exc:
            print(f"  continuation in {name} to {to}: {exc}")
            continue
        pts = br.points.copy()
        pts["direction"] = "up" if to == hi else "down"
        parts.append((pts, [(sp.kind, float(sp.p)) for sp in br.special_points]))
    return parts


def plot_continuation(results, name, xcol, xlabel, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.3))
    ycols = [("alpha_deg", "angle of attack alpha [deg]"), ("reduced_spin_rate", r"reduced spin rate $\hat\omega$"),
             ("sideslip_deg", "sideslip beta [deg]")]
    for tail, branches in results.items():
        for k, (pts, specials) in enumerate(branches):
            for ax, (yc, _) in zip(axes, ycols):
                x, y = pts[xcol].to_numpy(), pts[yc].to_numpy()
                st = pts["stable"].to_numpy() if "stable" in pts else np.ones(len(pts), bool)
                color = "C0" if tail == 3 else "C3"
                for i in range(len(x) - 1):
                    ax.plot(x[i:i + 2], y[i:i + 2], "-" if st[i] and st[i + 1] else "--", color=color, lw=1.6)
                folds = pts["label"] == "fold"
                ax.plot(x[folds], y[folds], "o", mfc="w", mec="k", ms=6)
                start = pts["label"] == "start"
                ax.plot(x[start], y[start], "s", color=color, ms=5)
    for ax, (_, lab) in zip(axes, ycols):
        ax.set_xlabel(xlabel)
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], color="C0", lw=1.6, label="tail 3"), Line2D([], [], color="C3", lw=1.6, label="tail 4"),
               Line2D([], [], color="k", ls="-", label="yaw-stable (d yaw residual / d w < 0)"),
               Line2D([], [], color="k", ls="--", label="yaw-unstable"),
               Line2D([], [], ls="", marker="o", mfc="w", mec="k", label="fold"),
               Line2D([], [], ls="", marker="s", color="0.4", label="the case's mode")]
    fig.legend(handles=handles, loc="lower center", ncol=6, frameon=False, fontsize=9)
    fig.suptitle(f"Steady spin modes of the Model A stand-in continued in {name}", fontsize=11)
    fig.tight_layout(rect=(0, 0.07, 1, 0.95))
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "docs"))
    args = ap.parse_args()
    out = Path(args.out)
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    res = {"coefficient_figures": [], "modes": {}, "variants": {}, "continuation": {}, "sensitivity": {}}
    t0 = time.time()

    # 1. coefficients
    w = np.linspace(-0.9, 0.9, 73)
    for tail, path in CASES.items():
        case = samara_nlp.load_case(path)
        df = coefficient_table(case, np.array(ANGLES) * DEG, w)
        f = figs / f"spinning_airplane_tail{tail}_four_angles.png"
        plot_rotary_coefficients(df, f, title=f"Model A stand-in, tail {tail}: ")
        res["coefficient_figures"].append(str(f.relative_to(out)))
        for a in SEED_FIGS[tail]:
            f = figs / f"spinning_airplane_tail{tail}_alpha{a}.png"
            plot_rotary_coefficients(df[np.isclose(df["alpha_deg"], a)], f,
                                     title=f"Model A stand-in, tail {tail} (as [spin-airplane] Fig. "
                                           f"{7 + 2 * (tail - 3) + SEED_FIGS[tail].index(a)}): ")
            res["coefficient_figures"].append(str(f.relative_to(out)))
    print(f"coefficients: {time.time() - t0:.0f} s")

    # 2.-3. modes, with one assumption changed at a time
    import contextlib
    for label, change in VARIANTS:
        res["variants"][label] = {}
        for tail, path in CASES.items():
            if change == "prospin30":
                ctx, change_ = table_experiment(fuselage_prospin_to(30.0)), {}
            else:
                ctx, change_ = contextlib.nullcontext(), change
            case = samara_nlp.load_case(path, overrides=change_ or None)
            with ctx:
                rows, search = modes(samara_nlp.build(case))
            res["variants"][label][tail] = [{k: v for k, v in r.items() if k != "x"} for r in rows]
            if not change:
                res["modes"][tail] = {"modes": rows, "search": search.summary(),
                                      "statement": search.statement({u.name: u.unit for u in case.spec.unknowns})}
        print(f"modes, {label}: " + "; ".join(
            f"tail {t}: " + ", ".join(f"({m['alpha_deg']:.1f} deg, {m['reduced_spin_rate']:.3f})" for m in v)
            for t, v in res["variants"][label].items()) + f"  [{time.time() - t0:.0f} s]")

    # 4. continuation
    for name, lo, hi, xcol, xlabel in (
            ("inertia.fuselage_ballast", -1200.0, 1200.0, "inertia_iz_minus_ix",
             r"$(I_z - I_x)/(m b^2)$ (mass moved along the fuselage, $I_z - I_y$ fixed)"),
            ("cg.chord_fraction", 0.05, 0.45, "cg.chord_fraction", r"c.g. position $\bar x_{cg}$ (fraction of the chord)")):
        results, summary = {}, {}
        for tail, path in CASES.items():
            system = samara_nlp.build(samara_nlp.load_case(path))
            results[tail] = []
            summary[tail] = []
            for m in res["modes"][tail]["modes"]:
                parts = continuation(system, m["x"], name, lo, hi)
                results[tail] += parts
                for pts, specials in parts:
                    folds = pts[pts["label"] == "fold"]
                    summary[tail].append({
                        "from_alpha_deg": m["alpha_deg"], "direction": pts["direction"].iloc[0],
                        "end": {"parameter": float(pts[name].iloc[-1]), "alpha_deg": float(pts["alpha_deg"].iloc[-1]),
                                "reduced_spin_rate": float(pts["reduced_spin_rate"].iloc[-1]),
                                "sideslip_deg": float(pts["sideslip_deg"].iloc[-1]), "label": str(pts["label"].iloc[-1])},
                        "folds": [{"parameter": float(r[name]), xcol: float(r[xcol]), "alpha_deg": float(r["alpha_deg"]),
                                   "reduced_spin_rate": float(r["reduced_spin_rate"]),
                                   "sideslip_deg": float(r["sideslip_deg"])} for _, r in folds.iterrows()]})
        f = figs / f"spinning_airplane_continuation_{name.split('.')[-1]}.png"
        plot_continuation(results, name, xcol, xlabel, f)
        res["continuation"][name] = {"figure": str(f.relative_to(out)), "branches": summary}
        print(f"continuation in {name}: [{time.time() - t0:.0f} s]")
        for tail, s in summary.items():
            for b in s:
                print(f"  tail {tail} from {b['from_alpha_deg']:.1f} deg {b['direction']}: end {b['end']}; folds "
                      + ", ".join(f"{name} {fo['parameter']:.4g} ({xcol} {fo[xcol]:.4g}, alpha {fo['alpha_deg']:.1f}, "
                                  f"w {fo['reduced_spin_rate']:.3f}, beta {fo['sideslip_deg']:.1f})" for fo in b["folds"]))

    # 5. sensitivities at each mode
    for tail, path in CASES.items():
        case = samara_nlp.load_case(path)
        system = samara_nlp.build(case)
        res["sensitivity"][tail] = []
        for m in res["modes"][tail]["modes"]:
            sol = samara_nlp.solve(system, x0=np.array(m["x"]), method="newton")
            tab = sensitivity(system, sol, outputs=["alpha_deg", "reduced_spin_rate"])
            tab = tab[tab["assumed"]].copy()
            rng = {k: case.parameters[k].range for k in tab["parameter"]}
            tab["change_over_range"] = [d * (rng[p][1] - rng[p][0]) for d, p in zip(tab["derivative"], tab["parameter"])]
            entry = {"mode": {"alpha_deg": m["alpha_deg"], "reduced_spin_rate": m["reduced_spin_rate"]}}
            for o in ("alpha_deg", "reduced_spin_rate"):
                t = tab[tab["output"] == o].copy()
                t["abs_change"] = t["change_over_range"].abs()
                t = t.sort_values("abs_change", ascending=False)
                entry[o] = [{"parameter": r.parameter, "elasticity": float(r.elasticity), "derivative": float(r.derivative),
                             "change_over_range": float(r.change_over_range),
                             "range": [float(v) for v in rng[r.parameter]], "unit": r.unit}
                            for r in t.itertuples()]
            res["sensitivity"][tail].append(entry)
            print(f"sensitivity tail {tail} at {m['alpha_deg']:.1f} deg:")
            for o in ("alpha_deg", "reduced_spin_rate"):
                print(f"  {o}: " + ", ".join(f"{e['parameter']} {e['change_over_range']:+.3g}" for e in entry[o][:8]))
    for tail in res["modes"]:
        for m in res["modes"][tail]["modes"]:
            m.pop("x")
    (out / "spinning_airplane_results.json").write_text(json.dumps(res, indent=1, default=float))
    print(f"done in {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
