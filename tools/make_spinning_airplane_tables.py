"""Write the two assumed tables of the spinning-airplane model ([spin-airplane], seed 003).

The seed shows its fuselage cross-flow coefficients C_xc(phi), C_yc(phi) (Fig. 6c, from
Polhamus and from Model A's static data) and uses Hoerner's square-plate data for the fin
beyond stall, but prints neither as numbers. No digitised copy was found, so both tables are
*assumed*: shapes written down from the published trends named below, not digitised. Rerun
this script to regenerate them; every number it writes follows from the constants here.

    python tools/make_spinning_airplane_tables.py
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parents[1] / "models" / "data"

# Sharp-edged square cylinder in cross-flow at incidence phi (0: flow normal to a face),
# drag and the magnitude of the "galloping" lift (pointing against the lateral drag
# component for 0 < phi < 45 deg), as read from the shape of published square-cylinder
# curves (Norberg, J. Wind Eng. Ind. Aerodyn. 49, 1993; Parkinson & Smith, Q. J. Mech. Appl.
# Math. 17, 1964: lift slope about -2.7/rad against C_D about 2.1 at 0 deg, the Den Hartog
# galloping criterion). Recalled, not digitised.
SQUARE_PHI = np.array([0, 5, 10, 13, 15, 20, 25, 30, 35, 40, 45], float)
SQUARE_CD = np.array([2.10, 1.90, 1.55, 1.36, 1.38, 1.48, 1.57, 1.64, 1.69, 1.72, 1.73])
SQUARE_CL = np.array([0.00, 0.32, 0.58, 0.68, 0.60, 0.40, 0.24, 0.13, 0.06, 0.02, 0.00])
# [spin-airplane] "Input Data, Fuselage": C_xc from Polhamus's square with 8 % corner radius.
# Rounding the corners lowers the sub-critical drag (Delany & Sorensen, NACA TN 3038, 1953:
# about 2.0 at r/d = 0.02 and 1.2 at r/d = 0.17); linear in r/d gives about 0.8 x the sharp
# square at r/d = 0.08. The side force keeps the sharp square's value: the seed's C_yc comes
# from Model A's section with sharp bottom (windward) corners, which is prospin.
ROUNDED_NORMAL_SCALE = 0.8

# Square flat plate (aspect ratio 1) normal-force coefficient against incidence, the shape of
# Hoerner's curves (Fluid-Dynamic Lift, 1985, ch. 3 and 17; Fluid-Dynamic Drag, 1965, ch. 3:
# C_N = 1.17 at 90 deg, maximum about 1.2 near 40 deg, a mild drop past it). Recalled, not digitised.
PLATE_ALPHA = np.array([0, 5, 10, 15, 20, 25, 30, 35, 40, 42, 45, 50, 60, 70, 80, 90], float)
PLATE_CN = np.array([0.0, 0.16, 0.33, 0.52, 0.72, 0.92, 1.08, 1.18, 1.22, 1.22, 1.14, 1.09, 1.09,
                     1.12, 1.15, 1.17])


def square_section():
    """c_n(phi) = C_xc and c_y(phi) = C_yc sin^2(phi) on 0..90 deg (body axes, on the
    cross-flow dynamic pressure and the width b_h; c_y > 0 is the prospin, galloping sense)."""
    phi = np.concatenate([SQUARE_PHI, 90.0 - SQUARE_PHI[-2::-1]])
    cd = np.concatenate([SQUARE_CD, SQUARE_CD[-2::-1]])            # C_D(90 - phi) = C_D(phi)
    cl = np.concatenate([SQUARE_CL, -SQUARE_CL[-2::-1]])           # the lift turns with the flow
    r = np.radians(phi)
    cn = ROUNDED_NORMAL_SCALE * (cd * np.cos(r) + cl * np.sin(r))
    cy = -cd * np.sin(r) + cl * np.cos(r)
    return phi, cn, cy


def main():
    phi, cn, cy = square_section()
    head = [
        "# Fuselage cross-flow section of [spin-airplane] (seed 003), Model A's idealised constant section:",
        "# square with sharp bottom corners and rounded top (\"Input Data, Fuselage\", Fig. 6a).",
        "# ASSUMED, not digitised: written by tools/make_spinning_airplane_tables.py from the shape of a",
        "# sharp-edged square cylinder's C_D(phi) and galloping lift (Norberg 1993; Parkinson & Smith 1964,",
        "# as recalled), phi the cross-flow angle of eq. 26 (0: flow from below onto the bottom face).",
        "# c_n = C_xc of eqs. 21-23, 29 (normal force on the cross-flow dynamic pressure and width b_h),",
        f"#   x {ROUNDED_NORMAL_SCALE} for the 8 % corner radius of Polhamus's section (Delany & Sorensen trend).",
        "# c_y = C_yc sin^2(phi) of eqs. 24-25, 31 (side force on the cross-flow dynamic pressure; written",
        "#   so that the seed's C_yc, which is infinite at phi = 0 for any section with a side-force slope,",
        "#   never appears); c_y > 0 for small phi > 0 is the prospin (galloping) sense of sharp corners.",
        "# Even (c_n) and odd (c_y) in phi; the model mirrors the table. Scales fuselage.crossflow_*_scale.",
        "phi_deg,c_n,c_y",
    ]
    rows = [f"{p:g},{a:.4f},{b:.4f}" for p, a, b in zip(phi, cn, cy)]
    (DATA / "fuselage_crossflow_square_section.csv").write_text("\n".join(head + rows) + "\n")
    head = [
        "# Square flat plate (aspect ratio 1) normal-force coefficient against incidence, the law",
        "# [spin-airplane] uses for the vertical tail beyond its stall (\"Input Data, Vertical Tail\", Hoerner).",
        "# ASSUMED, not digitised: the shape of Hoerner's curves as recalled (Fluid-Dynamic Drag 1965 ch. 3:",
        "# C_N(90 deg) = 1.17; Fluid-Dynamic Lift 1985 ch. 17: maximum about 1.2 near 40 deg).",
        "# Written by tools/make_spinning_airplane_tables.py. Odd in the incidence; the model mirrors it.",
        "incidence_deg,c_n",
    ]
    rows = [f"{a:g},{c:.3f}" for a, c in zip(PLATE_ALPHA, PLATE_CN)]
    (DATA / "square_plate_normal_force.csv").write_text("\n".join(head + rows) + "\n")


if __name__ == "__main__":
    main()
