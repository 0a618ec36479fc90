"""The slides' "+-70 % mass changes correspond to +-15 % changes in descent velocity" ([samara-dyn],
"Morphological perturbation") against the drop model: the mass changed at fixed geometry, and the
mass changed with the seed scaled isometrically (every length ~ m^(1/3), so the area ~ m^(2/3)).
Each equilibrium is reached from the case's by steps in the scale factor (one branch).

    python examples/samara_mass_scaling.py [case.yaml ...]
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from samara_nlp import build, load_case, solve

ROOT = Path(__file__).resolve().parents[1]
LENGTHS = ("span", "root_chord")            # the lengths a case may carry
AREAS = ("area",)
INERTIAS = ("pitch_inertia", "roll_inertia", "normal_inertia", "spin_inertia")   # ~ m L^2 = m^(5/3)


def scaled(p, k, isometric):
    out = {"mass": p["mass"] * k}
    if isometric:
        L = k ** (1 / 3)
        out.update({n: p[n] * L for n in LENGTHS if n in p})
        out.update({n: p[n] * L ** 2 for n in AREAS if n in p})
        out.update({n: p[n] * k * L ** 2 for n in INERTIAS if n in p})
    return out


def follow(s, k_to, isometric, steps=12):
    p = s.parameters()
    sol = solve(s)
    x = sol.x_vec
    for k in np.geomspace(1.0, k_to, steps)[1:]:
        sol = solve(s.with_parameters(scaled(p, k, isometric)), x0=x)
        if not sol.converged:
            raise SystemExit(f"not converged at mass x {k:.3f}: {sol.message}")
        x = sol.x_vec
    return sol


def main():
    paths = sys.argv[1:] or [ROOT / "cases" / "samara_drop" / n for n in
                             ("acer_palmatum.yaml", "A41.yaml", "rabault_flat_psi35.yaml")]
    print("| case | mass change | geometry | sink change | spin change | cone [deg] |")
    print("|---|---|---|---|---|---|")
    for path in paths:
        s = build(load_case(path))
        base = solve(s)
        v0, w0 = base.outputs["sink_rate_m_s"], base.outputs["spin_rate_rad_s"]
        for k in (0.3, 1.7):
            for iso in (False, True):
                sol = follow(s, k, iso)
                y = sol.outputs
                print(f"| {Path(path).stem} | {100 * (k - 1):+.0f} % | {'isometric' if iso else 'fixed'} | "
                      f"{100 * (y['sink_rate_m_s'] / v0 - 1):+.1f} % | {100 * (y['spin_rate_rad_s'] / w0 - 1):+.1f} % | "
                      f"{y['cone_angle_deg']:.1f} (from {base.outputs['cone_angle_deg']:.1f}) |", flush=True)


if __name__ == "__main__":
    main()
