"""The drop from rest, term by term: how each physics term of issue 28 moves the settling.

For each drop case and each configuration (the slides' model; the annuli on the coned radius; the spin
axis through the mass centre; both; ...) this prints the equilibrium (`samara solve`), its slowest
eigenvalue, the 2 % settling time of the drop from rest (models/samara_controls/drop.py
``flight_stages``), the fall height by then, the peak coning of the transient, and the distance from
the equilibrium 1 s after release. One term changes per row.

    python examples/samara_drop_settling.py [--cases acer_palmatum A41 ...] [--t-end 8]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from samara_nlp import build, load_case, solve
from samara_nlp.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
SLIDES = {"annulus_radius": "span", "mass_centre": "axis", "wake": "momentum"}
CONFIGS = {
    "slides (span annuli, pivot = root, momentum wake)": SLIDES,
    "+ annuli on the coned radius": dict(SLIDES, annulus_radius="coned"),
    "+ axis through the mass centre": dict(SLIDES, mass_centre="offset"),
    "+ turbulent-wake thrust (Buhl)": dict(SLIDES, wake="turbulent"),
    "coned + mass centre": dict(SLIDES, annulus_radius="coned", mass_centre="offset"),
    "all three (the model now)": {"annulus_radius": "coned", "mass_centre": "offset", "wake": "turbulent"},
}


def run(path, overrides, t_end):
    s = build(load_case(path, overrides))
    sol = solve(s)
    if not sol.converged:
        return None
    y = sol.outputs
    tb = simulate(s.dynamics, t_end, n_out=int(200 * t_end))
    _, summ = s.case.spec.trajectory(tb, s.dynamics, y)
    t = tb["t_s"].to_numpy()
    t_set = summ["transition_time_s"]
    fall = float(np.trapezoid(tb["sink_rate_m_s"][t <= t_set], t[t <= t_set])) if np.isfinite(t_set) else np.nan
    k1 = int(np.argmin(np.abs(t - 1.0)))
    err1 = {k: abs(tb[k].iloc[k1] / y[k] - 1) for k in ("sink_rate_m_s", "spin_rate_rad_s")}
    return dict(wake=y["wake_ratio"], sink=y["sink_rate_m_s"], spin=y["spin_rate_rad_s"], cone=y["cone_angle_deg"],
                slow=float(np.max(sol.eigenvalues.real)), stable=sol.stable, t_set=t_set, fall=fall,
                cone_max=float(tb["cone_angle_deg"].max()), sink1=err1["sink_rate_m_s"], spin1=err1["spin_rate_rad_s"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="*", default=["acer_palmatum", "A41", "B41", "C41", "D41"])
    ap.add_argument("--t-end", type=float, default=8.0)
    a = ap.parse_args()
    print("| case | configuration | sink [m/s] | spin [rad/s] | cone [deg] | slowest eigenvalue [1/s] | stable | "
          "2 % settling [s] | fall by then [m] | peak cone [deg] | sink / spin off at 1 s [%] | wake ratio v_i/V |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in a.cases:
        path = ROOT / "cases" / "samara_drop" / f"{name}.yaml"
        for label, over in CONFIGS.items():
            r = run(path, over, a.t_end)
            if r is None:
                print(f"| {name} | {label} | not converged | | | | | | | | | |")
                continue
            print(f"| {name} | {label} | {r['sink']:.3f} | {r['spin']:.1f} | {r['cone']:.1f} | {r['slow']:.3f} | "
                  f"{r['stable']} | {r['t_set']:.2f} | {r['fall']:.2f} | {r['cone_max']:.1f} | "
                  f"{100 * r['sink1']:.1f} / {100 * r['spin1']:.1f} | {r['wake']:.2f} |", flush=True)


if __name__ == "__main__":
    main()
