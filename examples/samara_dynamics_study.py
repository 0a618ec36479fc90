"""The [samara-dyn] study behind docs/samara_dynamics.md: the A41-D41 families of the controls
model, the C_D0 claim at zero roll, the A. palmatum drop, and the search for Hopf points.

Run:  python examples/samara_dynamics_study.py [--out docs/figures]   (prints markdown tables)

Every number comes from the models through the engine (continuation with
eigenvalue stability and Hopf detection, simulation); nothing is fitted.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from samara_nlp import build, load_case, solve  # noqa: E402
from samara_nlp.continuation.systems import continue_parameter  # noqa: E402
from samara_nlp.simulate import simulate  # noqa: E402
from samara_nlp.solve.stability import spectrum  # noqa: E402

NAMES = ["A41", "B41", "C41", "D41"]
PLANFORMS = ["samara_flex", "rectangular"]
PSI_MAX = 1.3          # rad: the roll-angle family is traced over [-1.3, 1.3] (|psi| < pi/2)
OUTS = ["sink_rate_m_s", "spin_rate_rad_s", "cone_angle_deg", "tip_speed_ratio", "cd0_bound", "cd0_bound_violated",
        "implied_cl", "cl_75", "intrinsic_number"]


def family_in_roll(system, start):
    """The branch of steady autorotations through ``start`` in the roll angle, both ways."""
    parts = []
    for to in (PSI_MAX, -PSI_MAX):
        br, _ = continue_parameter(system, "roll_angle", to, start=start, max_steps=600, outputs=OUTS)
        parts.append(br)
    return parts


def margins(system, br, par, every=1):
    """Along a branch: the largest real part of the spectrum and the smallest damping ratio
    -Re/|lambda| of its oscillatory modes (the coning, "wing-pitch", mode)."""
    re, zeta = [], []
    for i in range(0, len(br.points), every):
        ev, _, _ = spectrum(system.with_parameters({par: br.points[par].iloc[i]}), br.x[i])
        c = ev[np.abs(ev.imag) > 1e-9]
        re.append(ev.real.max())
        zeta.append((-c.real / np.abs(c)).min() if c.size else np.nan)
    return np.array(re), np.array(zeta)


def controls_families(out):
    rows, specials, fams = [], [], {}
    for name in NAMES:
        for pf in PLANFORMS:
            for inertia in ("rod", "lamina"):
                case = load_case(ROOT / "cases" / "samara_controls" / f"{name}.yaml",
                                 {"planform": pf, "inertia": inertia})
                s = build(case)
                sol = solve(s)
                if not sol.converged:
                    rows.append(f"| {name} | {pf} | {inertia} | no equilibrium at the case values: {sol.message} |")
                    continue
                up, dn = family_in_roll(s, sol.x_vec)
                fams[(name, pf, inertia)] = (up, dn, sol)
                for br in (up, dn):
                    for sp in br.special_points:
                        specials.append((name, pf, inertia, sp.kind, sp.p, sp.extra.get("omega")))
                pts = np.concatenate([dn.points["roll_angle"].to_numpy()[::-1], up.points["roll_angle"].to_numpy()])
                viol = int(sum(b.points["cd0_bound_violated"].sum() for b in (up, dn)))
                ratio = min(float((b.points["cd0_bound"] / case["profile_drag"]).min()) for b in (up, dn))
                zeta = np.nanmin(np.concatenate([margins(s, b, "roll_angle", 4)[1] for b in (up, dn)]))
                unstable = int(sum((~b.points["stable"].astype(bool)).sum() for b in (up, dn)))
                y = sol.outputs
                rows.append(f"| {name} | {pf} | {inertia} | {np.degrees(pts.min()):.1f} .. {np.degrees(pts.max()):.1f} "
                            f"({dn.stop_reason}; {up.stop_reason}) | {y['sink_rate_m_s']:.3f} | {y['spin_rate_rad_s']:.2f} | "
                            f"{y['cone_angle_deg']:.2f} | {y['tip_speed_ratio']:.3f} | {y['cd0_bound']:.3f} | "
                            f"{y['implied_cl']:.3f} | {y['cl_75']:.3f} | "
                            f"{sum(len(b.folds) for b in (up, dn))} | {sum(len(b.hopf_points) for b in (up, dn))} | "
                            f"{viol} (min bound / C_D0 = {ratio:.2f}) | {unstable} | {zeta:.3f} |")
    print("### Controls model: the roll-angle family through each case's psi = 0 solution\n")
    print("| samara | planform | inertia | psi traced [deg] (stop reasons) | sink at psi=0 [m/s] | spin [rad/s] | "
          "cone [deg] | lambda_e | C_D0 bound | implied C_L | C_L(0.75R) | folds | Hopf | bound violated (points) | "
          "unstable points | least damping ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(r)
    print()
    for s_ in specials:
        print(f"special point: {s_[0]} {s_[1]} {s_[2]}: {s_[3]} at psi = {np.degrees(s_[4]):.8f} deg"
              + (f", omega = {s_[5]:.6g} rad/s" if s_[5] else ""))
    # figure: the families of the four samaras (rod, both planforms)
    fig, ax = plt.subplots(1, 3, figsize=(13, 4.2))
    colors = dict(zip(NAMES, ["C0", "C1", "C2", "C3"]))
    for (name, pf, inertia), (up, dn, sol) in fams.items():
        if inertia != "rod":
            continue
        ls = "-" if pf == "samara_flex" else "--"
        for k, (col, lab) in enumerate([("sink_rate_m_s", "sink rate [m/s]"), ("spin_rate_rad_s", "spin rate [rad/s]"),
                                        ("cone_angle_deg", "coning angle [deg]")]):
            for j, br in enumerate((dn, up)):
                p = br.points
                ax[k].plot(np.degrees(p["roll_angle"]), p[col], ls, color=colors[name],
                           label=f"{name}, {pf}" if (j == 0 and k == 0) else None)
            ax[k].set_xlabel("roll angle psi [deg] (leading edge down > 0)")
            ax[k].set_ylabel(lab)
            ax[k].axvline(0.0, color="0.7", lw=0.8)
    ax[0].set_yscale("log")
    ax[1].set_yscale("log")
    ax[0].legend(fontsize=7, ncol=2)
    fig.suptitle("[samara-dyn] controls model, mechanical samaras A41-D41: steady autorotation against roll angle "
                 "(C_D0 = 0.027; solid: samara planform, dashed: rectangular)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "samara_controls_roll_family.png", dpi=150)
    plt.close(fig)
    return fams


def cd0_at_zero_roll(out):
    print("\n### Controls model: the family in C_D0 at psi = 0 (A41-D41, samara planform, rod)\n")
    print("| samara | C_D0 | sink [m/s] | spin [rad/s] | cone [deg] | lambda_e | C_D0 bound | violated |")
    print("|---|---|---|---|---|---|---|---|")
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for name, col in zip(NAMES, ["C0", "C1", "C2", "C3"]):
        s = build(load_case(ROOT / "cases" / "samara_controls" / f"{name}.yaml"))
        sol = solve(s)
        dn, _ = continue_parameter(s, "profile_drag", 1e-6, start=sol.x_vec, max_steps=400, outputs=OUTS)
        up, _ = continue_parameter(s, "profile_drag", 3.0, start=sol.x_vec, max_steps=600, outputs=OUTS)
        for br in (dn, up):
            p = br.points
            ax[0].loglog(p["profile_drag"], p["spin_rate_rad_s"], color=col, label=name if br is dn else None)
            ax[0].loglog(p["profile_drag"], p["sink_rate_m_s"], ":", color=col)
            ax[1].loglog(p["profile_drag"], p["cd0_bound"], color=col, label=name if br is dn else None)
        for br in (dn, up):
            last = br.points.iloc[-1]
            print(f"| {name} | {last['profile_drag']:.3g} | {last['sink_rate_m_s']:.4g} | {last['spin_rate_rad_s']:.4g} | "
                  f"{last['cone_angle_deg']:.3g} | {last['tip_speed_ratio']:.3g} | {last['cd0_bound']:.3g} | "
                  f"{int(br.points['cd0_bound_violated'].sum())} of {len(br.points)} |")
    c = np.geomspace(1e-6, 3, 50)
    ax[1].loglog(c, c, "k--", label="C_D0 (the bound holds above this line)")
    ax[0].set_xlabel("profile drag coefficient C_D0")
    ax[0].set_ylabel("spin rate [rad/s] (solid), sink rate [m/s] (dotted)")
    ax[1].set_xlabel("profile drag coefficient C_D0")
    ax[1].set_ylabel("the slides' C_D0 bound at the equilibrium")
    ax[1].set_title("the four samaras coincide: at psi = 0, C_D0 alone sets lambda_e", fontsize=8)
    ax[0].legend(fontsize=8)
    ax[1].legend(fontsize=8)
    fig.suptitle("psi = 0: as C_D0 -> 0 the tip-speed ratio goes to 0 (sink -> 0, spin grows); "
                 "at C_D0 = 0 there is no equilibrium", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "samara_controls_cd0_family.png", dpi=150)
    plt.close(fig)


def pitch_mode(out):
    """The slides' "critical failure mode: wing-pitch oscillations": the least-damped oscillatory mode as
    the pitch inertia grows 1000-fold either way (continuation with Hopf detection)."""
    print("\n### The coning (wing-pitch) mode against the pitch inertia\n")
    print("| case | model | I / I_case traced | Hopf points | unstable points | least damping ratio (at I / I_case) |")
    print("|---|---|---|---|---|---|")
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for path, lab in ((ROOT / "cases" / "samara_controls" / "A41.yaml", "A41, controls model"),
                      (ROOT / "cases" / "samara_drop" / "A41.yaml", "A41, drop model (dynamic inflow)"),
                      (ROOT / "cases" / "samara_controls" / "D41.yaml", "D41, controls model")):
        s = build(load_case(path))
        sol = solve(s)
        I0 = s.parameters()["pitch_inertia"]
        xs, zs, hopf, unst = [], [], 0, 0
        for fac in (1e3, 1e-3):
            br, _ = continue_parameter(s, "pitch_inertia", I0 * fac, start=sol.x_vec, max_steps=600,
                                       outputs=["spin_rate_rad_s"])
            _, z = margins(s, br, "pitch_inertia", 2)
            xs.append(br.points["pitch_inertia"].to_numpy()[::2] / I0)
            zs.append(z)
            hopf += len(br.hopf_points)
            unst += int((~br.points["stable"].astype(bool)).sum())
        x, z = np.concatenate(xs), np.concatenate(zs)
        o = np.argsort(x)
        ax.loglog(x[o], z[o], label=lab)
        k = int(np.nanargmin(z))
        print(f"| {path.stem} | {path.parent.name} | {x.min():.3g} .. {x.max():.3g} | {hopf} | {unst} | "
              f"{z[k]:.4f} (at {x[k]:.3g}) |")
    ax.set_xlabel("pitch inertia / Table 2's I11")
    ax.set_ylabel("least damping ratio of the oscillatory modes")
    ax.legend(fontsize=8)
    ax.set_title("No Hopf point: the coning mode is damped at every pitch inertia (psi = 0)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "samara_pitch_mode_damping.png", dpi=150)
    plt.close(fig)


def drop(out, t_end=6.0):
    print("\n### The drop from rest (unsteady BEM)\n")
    cases = [ROOT / "cases" / "samara_drop" / "acer_palmatum.yaml"] + \
            [ROOT / "cases" / "samara_drop" / f"{n}.yaml" for n in NAMES]
    print("| case | free fall ends [s] | autorotation from [s] | sink end / eq. / ref [m/s] | "
          "spin end / eq. / ref [rad/s] | cone end / eq. / ref [deg] | wake ratio | stable | slowest eigenvalue [1/s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    hist = {}
    for path in cases:
        if not path.exists():
            continue
        case = load_case(path)
        s = build(case)
        sol = solve(s)
        t0 = time.perf_counter()
        tb = simulate(s.dynamics, t_end, n_out=600)
        wall = time.perf_counter() - t0
        tb, summ = case.spec.trajectory(tb, s.dynamics, sol.outputs if sol.converged else None)
        hist[path.stem] = (tb, summ, sol)
        ref = next(iter(case.reference.values())).values if case.reference else {}
        last = tb.iloc[-1]

        def trio(c):
            e = sol.outputs[c] if sol.converged else float("nan")
            r = ref.get(c)
            return f"{last[c]:.4g} / {e:.4g} / " + (f"{r:.4g}" if r is not None else "-")
        print(f"| {path.stem} | {summ['free_fall_end_s']:.3f} | {summ['transition_time_s']:.3f} | {trio('sink_rate_m_s')} | "
              f"{trio('spin_rate_rad_s')} | {trio('cone_angle_deg')} | {last['wake_ratio']:.3f} | {sol.stable} | "
              f"{sol.eigenvalues.real.max():.4g} |  <!-- {wall:.2f} s wall -->")
    if "acer_palmatum" in hist:
        tb, summ, sol = hist["acer_palmatum"]
        fig, ax = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
        spec = [("sink_rate_m_s", "sink rate [m/s]", 1.2), ("spin_rate_rad_s", "spin rate [rad/s]", 130.9),
                ("cone_angle_deg", "coning angle [deg]", 22.0), ("wake_ratio", "|v_i / v_d| (thrust-weighted)", None)]
        for a, (c, lab, ref) in zip(ax.ravel(), spec):
            a.plot(tb["t_s"], tb[c], "C0", label="simulation")
            if c in sol.outputs:
                a.axhline(sol.outputs[c], color="C1", ls="--", label="equilibrium (samara solve)")
            if ref is not None:
                a.axhline(ref, color="C2", ls=":", label="free flight, Lee, Lee & Sohn 2014")
            for t, txt in ((summ["free_fall_end_s"], "free fall ends"), (summ["transition_time_s"], "autorotation")):
                if np.isfinite(t):
                    a.axvline(t, color="0.5", lw=0.8)
            a.set_ylabel(lab)
        ax[1, 1].axhline(1.0, color="k", lw=0.8, ls="--", label="windmill brake below, vortex ring above")
        for a in ax[1]:
            a.set_xlabel("time [s]")
        ax[0, 0].legend(fontsize=7)
        ax[1, 1].legend(fontsize=7)
        fig.suptitle(f"A. palmatum dropped from rest ([samara-dyn] unsteady BEM): free fall until "
                     f"{summ['free_fall_end_s']:.2f} s, autorotation from {summ['transition_time_s']:.2f} s "
                     "(grey lines)", fontsize=9)
        fig.tight_layout()
        fig.savefig(out / "samara_drop_acer_palmatum.png", dpi=150)
        plt.close(fig)
        # inflow per annulus
        fig, ax = plt.subplots(figsize=(6.5, 4))
        cols = [c for c in tb.columns if c.startswith("inflow_") and c.endswith("_m_s") and c != "inflow_mean_m_s"]
        for k in (0, 4, 9, 14, 19):
            if k < len(cols):
                ax.plot(tb["t_s"], tb[cols[k]], label=f"annulus {k + 1} of {len(cols)}")
        ax.plot(tb["t_s"], tb["sink_rate_m_s"], "k--", label="sink rate v_d")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("induced velocity v_i [m/s]")
        ax.legend(fontsize=7)
        ax.set_title("A. palmatum drop: dynamic inflow per annulus (root = 1, tip = 20)", fontsize=9)
        fig.tight_layout()
        fig.savefig(out / "samara_drop_inflow.png", dpi=150)
        plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures"))
    ap.add_argument("--only", choices=["family", "cd0", "pitch", "drop"])
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if a.only in (None, "family"):
        controls_families(out)
    if a.only in (None, "cd0"):
        cd0_at_zero_roll(out)
    if a.only in (None, "pitch"):
        pitch_mode(out)
    if a.only in (None, "drop"):
        drop(out)


if __name__ == "__main__":
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    main()
