"""The tabulated inputs of the spinning-airplane model as smooth (C2) splines.

* Section lift and drag, NACA 0012 through 180 deg (Sheldahl & Klimas 1981, the shared
  table), mirrored to [-180, 180] deg (c_l odd, c_d even): [spin-airplane] eqs. 2-5 need
  C_L, C_D of the wing and tail sections at the strips' local angles alpha +- theta.
* Section centre of pressure x_cp/c from the leading edge: NACA 0012 from Critzos, Heyson &
  Boswinkle (NACA TN 3361, 1955), the shared reversed-flow table turned round
  (x_cp(alpha) = 1 - x_cp,reversed(180 deg - alpha) for 15..165 deg), 0.25 below 15 deg and
  0.75 above 165 deg (thin-aerofoil quarter chord where attached), even in alpha.
* Fuselage cross-flow section c_n(phi) = C_xc, c_y(phi) = C_yc sin^2(phi) (assumed table,
  ``fuselage_crossflow_square_section.csv``), mirrored to [-90, 90] deg.
* Square flat plate normal force (assumed table, ``square_plate_normal_force.csv``), odd.
* Jorgensen's eta(l/d) (NASA TR R-474): AeroSandbox's fit of the shared digitised table
  (quoted in its header; smooth where the digitised points scatter by about 0.003).

Splines are zero outside their grids: every argument is clamped first.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from samara_nlp.aero import read_table, symmetric_interpolant

from .. import DATA

SECTION_TABLE = DATA / "naca0012_sheldahl_klimas.csv"
CP_TABLE = DATA / "cp_naca0012_tn3361.csv"
FUSELAGE_TABLE = DATA / "fuselage_crossflow_square_section.csv"
PLATE_TABLE = DATA / "square_plate_normal_force.csv"
ETA_TABLE = DATA / "jorgensen_eta_vs_fineness.csv"
DEG = np.pi / 180


@lru_cache(maxsize=None)
def section():
    """One spline ``[c_l, c_d, x_cp](alpha)`` of the local angle [rad] on [-pi, pi] (one call
    per strip and side: the three share the section table's grid; x_cp is carried onto it by
    its own cubic spline)."""
    df = read_table(SECTION_TABLE)
    a = np.asarray(df["alpha_deg"], float)
    xcp = np.asarray(_cp()(np.radians(a)), float).ravel()
    grid = np.concatenate([-a[:0:-1], a]) * DEG
    cl = np.asarray(df["cl"], float)
    cd = np.asarray(df["cd"], float)
    vals = np.column_stack([np.concatenate([-cl[:0:-1], cl]), np.concatenate([cd[:0:-1], cd]),
                            np.concatenate([xcp[:0:-1], xcp])])
    return ca.interpolant("section", "bspline", [grid], vals.ravel())


def _cp():
    df = read_table(CP_TABLE)
    aw = np.asarray(df["alpha_deg"], float)           # reversed-section incidence, 15..165 deg
    xr = np.asarray(df["x_cp"], float)
    a = 180.0 - aw[::-1]                          # forward-flow incidence, 15..165 deg
    x = 1.0 - xr[::-1]
    grid = np.concatenate([[0.0, 5.0, 10.0], a, [170.0, 175.0, 180.0]])
    vals = np.concatenate([[0.25, 0.25, 0.25], x, [0.75, 0.75, 0.75]])
    return symmetric_interpolant("section_xcp", grid, vals, "even", DEG)


def section_stall_angle() -> float:
    """Angle of the section's maximum lift [rad] in the table (13 deg for the shared NACA 0012)."""
    df = read_table(SECTION_TABLE)
    a, cl = np.asarray(df["alpha_deg"], float), np.asarray(df["cl"], float)
    low = a <= 30
    return float(a[low][int(np.argmax(cl[low]))]) * DEG


@lru_cache(maxsize=None)
def fuselage_section():
    """One spline ``[c_n, c_y](phi)`` of the fuselage cross-flow section, phi [rad] on [-pi/2, pi/2]
    (c_n even, c_y odd)."""
    df = read_table(FUSELAGE_TABLE)
    phi = np.asarray(df["phi_deg"], float)
    cn, cy = np.asarray(df["c_n"], float), np.asarray(df["c_y"], float)
    grid = np.concatenate([-phi[:0:-1], phi]) * DEG
    vals = np.column_stack([np.concatenate([cn[:0:-1], cn]), np.concatenate([-cy[:0:-1], cy])])
    return ca.interpolant("fuselage_section", "bspline", [grid], vals.ravel())


@lru_cache(maxsize=None)
def fuselage_side_force_reversal() -> float:
    """The cross-flow angle [rad] where the side-force table first turns antispin (c_y from
    + to -; linear between the table's points)."""
    df = read_table(FUSELAGE_TABLE)
    phi, cy = np.asarray(df["phi_deg"], float), np.asarray(df["c_y"], float)
    k = int(np.nonzero((cy[:-1] > 0) & (cy[1:] <= 0))[0][0])
    return float(phi[k] + cy[k] * (phi[k + 1] - phi[k]) / (cy[k] - cy[k + 1])) * DEG


@lru_cache(maxsize=None)
def square_plate():
    """Normal-force coefficient of a square plate against incidence [rad] on [-pi/2, pi/2]."""
    df = read_table(PLATE_TABLE)
    return symmetric_interpolant("square_plate_cn", np.asarray(df["incidence_deg"], float),
                                 np.asarray(df["c_n"], float), "odd", DEG)


def jorgensen_eta(fineness):
    """Jorgensen's eta at the fineness ratio l/d, AeroSandbox's fit of the shared table
    (``jorgensen_eta_vs_fineness.csv`` header): 1 - 23.00906/(x + 122.769) - (13.00645/(x + 24.36756))^2."""
    x = fineness
    return 1 - 23.00906 / (x + 122.76900) - (13.00645 / (x + 24.36756)) ** 2


def jorgensen_table():
    df = read_table(ETA_TABLE)
    return np.asarray(df["fineness_ratio"], float), np.asarray(df["eta"], float)


def clamp(v, lo, hi):
    return ca.fmin(ca.fmax(v, lo), hi)
