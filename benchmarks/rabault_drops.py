"""`samara kinematics` on every drop of the Rabault study against the study's
own per-drop ``u mean`` and ``f mean``.

The study's data (repository jerabaul29/EffectFoldAngleAutorotatingSeeds,
MIT licence, file ``model/all_results_experiments.pkl``) is not shipped:
point ``SAMARA_RABAULT_DIR`` (or the first argument) at a folder holding
``all_results_experiments.pkl`` (directly or under ``model/``). The pickle
is read with an unpickler that admits only numpy's array reconstruction, so
reading it runs no code from the file.

Each drop becomes a trajectory table in the project's convention (the same
columns as cases/seed002/rabault_double_wing_seed_drop_example_trajectory.csv:
30 frames/s, vertical in calibrated mm, horizontal in image pixels, two
tips labelled by image position).

    python benchmarks/rabault_drops.py [FOLDER] [--out results.csv] [--csv-dir DIR] [--figure F.png]

Beside ours, each row holds the rule before issue 28 (the strongest line of
the tips' own offsets, halved when the tracks never cross) and the study's
resolution (half its periodogram bin, 30 / N / 2 Hz in rotation).
"""
from __future__ import annotations

import argparse
import os
import pickle
import sys
from pathlib import Path

import numpy as np
import pandas as pd

FPS = 30.0          # the source's code_experiments scripts: sampling_frequency = 30
_ALLOWED = {("numpy", "dtype"), ("numpy", "ndarray"), ("numpy.core.multiarray", "scalar"),
            ("numpy.core.multiarray", "_reconstruct")}


class _ArraysOnly(pickle.Unpickler):
    def find_class(self, module, name):
        if (module, name) not in _ALLOWED:
            raise pickle.UnpicklingError(f"refusing {module}.{name}: only numpy arrays are expected")
        if module == "numpy.core.multiarray":        # written by numpy 1 (numpy 2 moved it to numpy._core)
            import importlib
            try:
                return getattr(importlib.import_module("numpy._core.multiarray"), name)
            except ImportError:
                return getattr(importlib.import_module("numpy.core.multiarray"), name)
        return getattr(np, name)


def study_file(folder) -> Path:
    folder = Path(folder)
    for p in (folder / "all_results_experiments.pkl", folder / "model" / "all_results_experiments.pkl", folder):
        if p.is_file():
            return p
    raise FileNotFoundError(f"{folder}: no all_results_experiments.pkl (directly or under model/)")


def load_study(folder) -> list[dict]:
    """Every drop: psi_deg, radius_curvature_mm, mass_g, key, u_mean_m_s, f_mean_hz and its table.

    ``folder``: the study's pickle (directly or under ``model/``), or a
    folder of trajectory tables with the ``meta.csv`` that ``write_csvs``
    writes (a copy of some or all drops)."""
    meta = Path(folder) / "meta.csv"
    if meta.is_file():
        m = pd.read_csv(meta)
        return [{**{k: r[k] for k in ("psi_deg", "radius_curvature_mm", "mass_g", "key", "u_mean_m_s",
                                      "f_mean_hz", "name")},
                 "table": pd.read_csv(Path(folder) / r["file"], comment="#")} for _, r in m.iterrows()]
    with open(study_file(folder), "rb") as fh:
        d = _ArraysOnly(fh, encoding="latin1").load()
    drops = []
    for psi in sorted(d):
        for curv in sorted(d[psi]):
            for mass in sorted(d[psi][curv]):
                for key in sorted(d[psi][curv][mass]):
                    e = d[psi][curv][mass][key]
                    n = len(e["y pos seed"])
                    tab = pd.DataFrame({
                        "t_s": np.arange(n) / FPS,
                        "x_seed_px": np.asarray(e["x pos seed"], float),
                        "y_seed_mm": np.asarray(e["y pos seed"], float),
                        "x_tip1_px": np.asarray(e["x pos wings"][0], float),
                        "y_tip1_mm": np.asarray(e["y pos wings"][0], float),
                        "x_tip2_px": np.asarray(e["x pos wings"][1], float),
                        "y_tip2_mm": np.asarray(e["y pos wings"][1], float)})
                    drops.append({"psi_deg": psi, "radius_curvature_mm": curv, "mass_g": float(mass), "key": key,
                                  "u_mean_m_s": float(e["u mean"]), "f_mean_hz": float(e["f mean"]),
                                  "name": f"psi{psi}_R{curv}_m{mass}_k{key}", "table": tab})
    return drops


def write_csvs(drops, out) -> Path:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for dr in drops:
        dr["table"].to_csv(out / f"{dr['name']}.csv", index=False, float_format="%.6f")
    pd.DataFrame([{k: v for k, v in dr.items() if k != "table"} | {"file": f"{dr['name']}.csv"} for dr in drops]) \
        .to_csv(out / "meta.csv", index=False)
    return out


def measure(drops, **kw) -> pd.DataFrame:
    """analyse() on every drop; relative errors against the study's values."""
    import tempfile

    from samara_nlp.drops import analyse, read_trajectory

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for dr in drops:
            p = Path(tmp) / f"{dr['name']}.csv"
            dr["table"].to_csv(p, index=False, float_format="%.6f")
            k = analyse(read_trajectory(p), dr["mass_g"] * 1e-3, **kw).values
            f = k["rotation_rate_hz"]
            old = _old_rule(dr["table"])
            rows.append({**{c: dr[c] for c in ("name", "psi_deg", "radius_curvature_mm", "mass_g", "key",
                                               "u_mean_m_s", "f_mean_hz")},
                         "frames": k["frames"], "descent_speed_m_s": k["descent_speed_m_s"],
                         "rotation_rate_hz": f, "rotation_harmonic": k["rotation_harmonic"],
                         "rotation_source": k["rotation_source"], "rotation_line": k.get("rotation_line"), "rotation_evidence": k.get("rotation_evidence"),
                         "u_err": k["descent_speed_m_s"] / dr["u_mean_m_s"] - 1,
                         "f_err": (abs(f) / dr["f_mean_hz"] - 1) if f is not None else np.nan,
                         "rotation_old_rule_hz": old,
                         "f_err_old_rule": (old / dr["f_mean_hz"] - 1) if old is not None else np.nan,
                         "study_bin_hz": FPS / len(dr["table"]) / 2})
    return pd.DataFrame(rows)


def _old_rule(tab):
    """Before issue 28: the strongest line of the two tips' offsets from the seed, halved."""
    from samara_nlp.drops.kinematics import spectral_peak

    t = tab["t_s"].to_numpy()
    pk = spectral_peak(t, [(tab[f"x_tip{j}_px"] - tab["x_seed_px"]).to_numpy(float) for j in (1, 2)])
    return None if pk is None else pk.frequency_hz / 2


def figure(res: pd.DataFrame, path):
    """Cumulative distributions of the descent and rotation errors, by fold angle."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    colours = {0: "tab:blue", 35: "tab:orange"}
    for psi, g in res.groupby("psi_deg"):
        n = len(g)
        for ax, col, style, label in ((axes[0], "u_err", "-", "ours"), (axes[1], "f_err", "-", "ours"),
                                      (axes[1], "f_err_old_rule", ":", "before (halved strongest line)")):
            e = np.sort(100 * g[col].abs().to_numpy())
            e = np.where(np.isfinite(e), e, np.inf)        # a drop without a rate: a miss
            ax.step(np.maximum(e, 1e-3), np.arange(1, n + 1) / n, style, where="post", color=colours.get(psi),
                    label=f"psi = {psi} deg ({n} drops), {label}")
    for ax, title in zip(axes, ("descent speed vs the study's u_mean", "rotation rate vs the study's f_mean")):
        ax.set_xscale("log")
        ax.set_xlim(0.01, 100)
        ax.axvline(2, color="grey", lw=0.8, ls="--")
        ax.axvline(10, color="grey", lw=0.8)
        ax.set_xlabel("|relative error| [%] (lines at 2 % and 10 %)")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    axes[0].set_ylabel("fraction of drops with a smaller error")
    fig.suptitle(f"samara kinematics on the {len(res)} drops of the Rabault study (30 frames/s)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def summary(res: pd.DataFrame) -> dict:
    u, f = res["u_err"].abs(), res["f_err"].abs()
    return {"drops": len(res), "u_median_pct": 100 * u.median(), "u_p90_pct": 100 * u.quantile(0.9),
            "u_within_10pct": float((u < 0.10).mean()), "f_median_pct": 100 * f.median(),
            "f_p90_pct": 100 * f.quantile(0.9), "f_within_10pct": float((f < 0.10).mean()),
            "f_missing": int(res["rotation_rate_hz"].isna().sum())}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", nargs="?", default=os.environ.get("SAMARA_RABAULT_DIR"))
    ap.add_argument("--out", help="per-drop results (CSV)")
    ap.add_argument("--csv-dir", help="also write each drop as a trajectory table here, with meta.csv")
    ap.add_argument("--figure", help="cumulative error distributions (PNG)")
    args = ap.parse_args(argv)
    if not args.folder:
        ap.error("name the folder holding all_results_experiments.pkl (or set SAMARA_RABAULT_DIR)")
    drops = load_study(args.folder)
    if args.csv_dir:
        write_csvs(drops, args.csv_dir)
    res = measure(drops)
    if args.out:
        res.to_csv(args.out, index=False)
    if args.figure:
        figure(res, args.figure)
    old = (res["f_err_old_rule"].abs() < 0.10).mean()
    within_bin = ((res["rotation_rate_hz"] - res["f_mean_hz"]).abs() < res["study_bin_hz"] / 2).mean()
    print(f"rule before issue 28: rotation within 10 % for {old:.4g} of the drops; ours within half the study's "
          f"periodogram bin of its f_mean for {within_bin:.4g}")
    s = summary(res)
    print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in s.items()))
    for psi, g in res.groupby("psi_deg"):
        gs = summary(g)
        print(f"  psi={psi}: " + " ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in gs.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
