"""The samara_drop model of a Rabault double-winged seed in water against the study's real drops.

cases/samara_drop/rabault_flat_psi35.yaml (flat wings, psi = 35 deg from the vertical) is solved at
every mass of the study's flat-wing drops (cases/seed002/rabault_double_wing_seed_drops_summary.csv),
each solve warm-started from the previous mass (one branch), and compared with the drops' u_mean and
f_mean. Nothing is fitted. The fold angle psi is then moved at the case's mass (held_cone_angle =
90 deg - psi) to show the model's trend; the study's psi = 0 seeds all have curved wings, which this
straight-blade model cannot represent, so they appear only as data.

    python examples/rabault_drops.py [--out docs/figures]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from samara_nlp import build, load_case, solve  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "samara_drop" / "rabault_flat_psi35.yaml"
DATA = ROOT / "cases" / "seed002" / "rabault_double_wing_seed_drops_summary.csv"


def along(system, name, values, x0):
    """Equilibria at each value of one parameter, each solve started from the previous one."""
    rows, x = [], x0
    for v in values:
        sol = solve(system.with_parameters({name: v}), x0=x)
        if not sol.converged:
            raise SystemExit(f"not converged at {name} = {v}: {sol.message}")
        x = sol.x_vec
        y = sol.outputs
        rows.append({name: v, "sink_m_s": y["sink_rate_m_s"], "spin_hz": y["spin_rate_hz"], "stable": sol.stable})
    return pd.DataFrame(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures"))
    a = ap.parse_args()
    data = pd.read_csv(DATA, comment="#")
    flat = data[(data["psi_deg"] == 35) & (data["radius_curvature_mm"] == 10000)].sort_values("mass_g")
    s = build(load_case(CASE))
    base = solve(s)
    assert base.converged
    masses = flat["mass_g"].to_numpy() * 1e-3
    k0 = int(np.argmin(np.abs(masses - s.parameters()["mass"])))
    up = along(s, "mass", masses[k0:], base.x_vec)
    down = along(s, "mass", masses[:k0 + 1][::-1], base.x_vec)
    model = pd.concat([down.iloc[::-1], up.iloc[1:]], ignore_index=True)
    t = flat.reset_index(drop=True).join(model)
    t["sink_dev_pct"] = 100 * (t["sink_m_s"] / t["u_mean_m_s"] - 1)
    t["spin_dev_pct"] = 100 * (t["spin_hz"] / t["f_mean_Hz"] - 1)
    print("| mass [g] | drops u_mean [m/s] | model sink [m/s] | dev. | drops f_mean [Hz] | model spin [Hz] | dev. | stable |")
    print("|---|---|---|---|---|---|---|---|")
    for _, r in t.iterrows():
        print(f"| {r['mass_g']:.2f} | {r['u_mean_m_s']:.4f} +- {r['u_std_m_s']:.4f} | {r['sink_m_s']:.4f} | "
              f"{r['sink_dev_pct']:+.0f} % | {r['f_mean_Hz']:.3f} +- {r['f_std_Hz']:.3f} | {r['spin_hz']:.3f} | "
              f"{r['spin_dev_pct']:+.0f} % | {r['stable']} |")
    lm = np.log(t["mass_g"])
    for col, lab in (("u_mean_m_s", "drops u"), ("sink_m_s", "model sink"), ("f_mean_Hz", "drops f"),
                     ("spin_hz", "model spin")):
        print(f"exponent of mass, {lab}: {np.polyfit(lm, np.log(t[col]), 1)[0]:.3f}")
    # the fold angle at the case's mass (model only: the data's other fold angle has curved wings)
    psis = np.radians(np.arange(35, 4, -5))
    fold = along(s, "held_cone_angle", np.pi / 2 - psis, base.x_vec)
    fold["psi_deg"] = np.degrees(psis)
    print("\nfold angle at the case's mass (model):")
    print(fold[["psi_deg", "sink_m_s", "spin_hz", "stable"]].to_string(index=False))

    fig, ax = plt.subplots(1, 3, figsize=(13, 4))
    for k, (d, m, lab) in enumerate((("u_mean_m_s", "sink_m_s", "descent speed [m/s]"),
                                     ("f_mean_Hz", "spin_hz", "rotation rate [Hz]"))):
        sd = "u_std_m_s" if k == 0 else "f_std_Hz"
        ax[k].errorbar(t["mass_g"], t[d], yerr=t[sd], fmt="o", label="drops, psi = 35 deg, flat wings (mean +- sd)")
        ax[k].plot(t["mass_g"], t[m], "s-", label="samara_drop model (case, no fit)")
        for kap, g in data[data["psi_deg"] == 0].groupby("radius_curvature_mm"):
            ax[k].plot(g["mass_g"], g[d], "x:", alpha=0.6, label=f"drops, psi = 0, curved {kap:g} mm (not modelled)")
        ax[k].set_xlabel("seed mass (net loading) [g]")
        ax[k].set_ylabel(lab)
        ax[k].grid(alpha=0.3)
    ax[0].legend(fontsize=6.5)
    ax[2].plot(fold["psi_deg"], fold["sink_m_s"], "s-", label="model sink [m/s]")
    ax[2].plot(fold["psi_deg"], fold["spin_hz"] / 10, "o-", label="model spin / 10 [Hz]")
    r0 = flat[flat["mass_g"] == 1.08].iloc[0]
    ax[2].plot([35], [r0["u_mean_m_s"]], "k*", ms=10, label="drop u, 1.08 g, flat")
    ax[2].plot([35], [r0["f_mean_Hz"] / 10], "kP", ms=9, label="drop f / 10, 1.08 g, flat")
    ax[2].set_xlabel("fold angle psi from the vertical [deg]")
    ax[2].set_ylabel("[m/s] or [Hz / 10]")
    ax[2].set_yscale("log")
    ax[2].set_title("fold angle, 1.08 g (model)", fontsize=9)
    ax[2].legend(fontsize=7)
    ax[2].grid(alpha=0.3)
    fig.suptitle("Rabault double-winged seeds in water: samara_drop model (held cone, 2 blades) vs the study's drops",
                 fontsize=10)
    fig.tight_layout()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "rabault_model_vs_drops.png", dpi=150)


if __name__ == "__main__":
    main()
