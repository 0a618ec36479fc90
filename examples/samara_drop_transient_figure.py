"""Figure: simulated drops from rest beside a real drop's descent record.

Left: the A. palmatum and A41 drops from rest (samara_drop), sink and spin rate over their
equilibria, with the slides' model (span annuli, pivot at the root) and the model now (coned annuli,
axis through the mass centre); the 2 % settling times are marked. Right: the shipped real drop
(cases/seed002/rabault_double_wing_seed_drop_example_trajectory.csv: a Rabault double-winged seed in
water, 2.16 g, psi = 0, curved wings; 30 frames/s, tracked from mid-fall) as height and descent speed,
beside the Rabault case's simulated drop from rest at the same mass (flat wings at psi = 35 deg: the
curved seed is not in the model). The record's start after release is not known; it is placed at t = 0.

    python examples/samara_drop_transient_figure.py [--out docs/figures]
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
from samara_nlp.simulate import simulate  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DROP = ROOT / "cases" / "samara_drop"
REAL = ROOT / "cases" / "seed002" / "rabault_double_wing_seed_drop_example_trajectory.csv"
CONFIGS = {"slides' model (span annuli, pivot at root)": {"annulus_radius": "span", "mass_centre": "axis"},
           "now (coned annuli, axis at mass centre)": {}}


def drop(path, over, t_end):
    s = build(load_case(path, over or None))
    sol = solve(s)
    tb = simulate(s.dynamics, t_end, n_out=int(200 * t_end))
    _, summ = s.case.spec.trajectory(tb, s.dynamics, sol.outputs)
    return tb, sol.outputs, summ["transition_time_s"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures"))
    a = ap.parse_args()
    fig, ax = plt.subplots(2, 3, figsize=(14, 7))
    for j, name in enumerate(("acer_palmatum", "A41")):
        for (lab, over), ls in zip(CONFIGS.items(), ("--", "-")):
            tb, y, t_set = drop(DROP / f"{name}.yaml", over, 5.0)
            for i, (col, unit) in enumerate((("sink_rate_m_s", "sink"), ("spin_rate_rad_s", "spin"))):
                line, = ax[i, j].plot(tb["t_s"], tb[col] / y[col], ls, label=f"{lab}: 2 % at {t_set:.2f} s")
                ax[i, j].axvline(t_set, color=line.get_color(), ls=":", lw=1)
        for i, what in enumerate(("sink rate / equilibrium", "spin rate / equilibrium")):
            ax[i, j].axhspan(0.98, 1.02, color="0.85", zorder=0)
            ax[i, j].set_ylabel(what)
            ax[i, j].set_xlabel("time after release [s]")
            ax[i, j].grid(alpha=0.3)
        ax[0, j].set_title(f"{name}: drop from rest (samara_drop)", fontsize=9)
        ax[0, j].legend(fontsize=7)
    real = pd.read_csv(REAL, comment="#")
    t, z = real["t_s"].to_numpy(), -real["y_seed_mm"].to_numpy() / 1e3          # m, down positive
    z = z - z[0]
    v = np.gradient(z, t)
    tb, y, t_set = drop(DROP / "rabault_flat_psi35.yaml", {"mass": "2.16 g"}, 3.0)
    zs = np.concatenate([[0.0], np.cumsum(0.5 * (tb["sink_rate_m_s"].to_numpy()[1:] + tb["sink_rate_m_s"].to_numpy()[:-1])
                                          * np.diff(tb["t_s"].to_numpy()))])
    ax[0, 2].plot(t, z * 1e3, "o", ms=3, label="real drop (Rabault, 2.16 g, psi 0, curved), from mid-fall")
    ax[0, 2].plot(tb["t_s"], zs * 1e3, "-", label=f"model drop from rest (flat, psi 35, 2.16 g); 2 % at {t_set:.2f} s")
    ax[0, 2].set_ylabel("fall [mm]")
    ax[0, 2].set_title("in water: a real record and the Rabault case", fontsize=9)
    ax[0, 2].legend(fontsize=7)
    ax[1, 2].plot(t, v, "o", ms=3, label="real drop: d(height)/dt (30 fps, unsmoothed)")
    ax[1, 2].axhline(0.159334, color="C0", ls=":", label="real drop: study's u_mean 0.159 m/s")
    ax[1, 2].plot(tb["t_s"], tb["sink_rate_m_s"], "-", label="model: sink rate")
    ax[1, 2].set_ylabel("descent speed [m/s]")
    for k in (0, 1):
        ax[k, 2].set_xlabel("time [s] (real: from its first frame)")
        ax[k, 2].grid(alpha=0.3)
        ax[k, 2].set_xlim(0, 3)
    ax[1, 2].legend(fontsize=7)
    fig.tight_layout()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "samara_drop_transients.png", dpi=140)


if __name__ == "__main__":
    main()
