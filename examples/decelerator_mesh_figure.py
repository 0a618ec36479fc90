"""The decelerator's mesh convergence as one figure: spin, sink and cone of tests 6 and 4 against the mesh, the
default tributary weights beside the seed's equal weights, the measured values (Table 3 of [decelerator-FE])
dotted. Reads the tables `decelerator_mesh_study.py --csv` writes:

    python examples/decelerator_mesh_study.py --csv default.csv
    python examples/decelerator_mesh_study.py --set fabric.weights=seed --set fabric.compressive_stiffness_ratio=0 \
        --csv seed.csv
    python examples/decelerator_mesh_figure.py default.csv seed.csv --out docs/figures/decelerator_mesh_convergence.png
"""
from __future__ import annotations

import argparse

import matplotlib
import pandas as pd

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MEASURED = {"test6": (10.8, 105.0, 30.0), "test4": (9.07, 95.4, 28.0)}     # [decelerator-FE] Table 3
COLUMNS = [("spin_hz", "spin rate [Hz]"), ("sink_ft_s", "sink rate [ft/s]"), ("cone_deg", "cone angle [deg]")]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("default_csv")
    ap.add_argument("seed_csv")
    ap.add_argument("--out", default="decelerator_mesh_convergence.png")
    args = ap.parse_args()
    tables = ((pd.read_csv(args.default_csv), "-o", "tributary weights (default)"),
              (pd.read_csv(args.seed_csv), "--s", "seed's equal weights"))
    colour = {"test6": "C0", "test4": "C1"}
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.4), constrained_layout=True)
    for k, (ax, (col, label)) in enumerate(zip(axes, COLUMNS)):
        meshes = []
        for df, style, name in tables:
            for test in MEASURED:
                g = df[(df["case"] == test) & df["converged"]]
                meshes += list(g["mesh"])
                ax.plot(g["mesh"].str.split("x").str[1].astype(int), g[col], style, color=colour[test], ms=4,
                        label=f"{test}, {name}")
        for test, values in MEASURED.items():
            ax.axhline(values[k], color=colour[test], lw=0.8, ls=":")
        ticks = sorted(set(meshes), key=lambda m: int(m.split("x")[1]))
        ax.set_xscale("log", base=2)
        ax.set_xticks([int(m.split("x")[1]) for m in ticks], [m.replace("x", "×") for m in ticks])
        ax.set_xlabel("mesh (strips × chord nodes)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Decelerator mesh convergence, tests 6 and 4 (dotted: measured, Table 3)", fontsize=10)
    fig.savefig(args.out, dpi=200)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
