"""Tabulated section and body coefficients as smooth CasADi interpolants.

Tables are CSV files with ``#`` comment lines naming their source; the
interpolant is a cubic B-spline through the points (C2, so Newton and the
exact Hessians in IPOPT see smooth functions), built once per file.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np


def read_table(path) -> dict:
    """The columns of a CSV table with a header row and ``#`` comment lines: ``{name: float array}``.

    NumPy's reader: the model layer does not need pandas (whose import alone
    costs a one-shot solve about a second)."""
    with open(Path(path), encoding="utf-8") as fh:
        lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    names = [c.strip() for c in lines[0].split(",")]
    data = np.loadtxt(lines[1:], delimiter=",", dtype=float, ndmin=2)
    return {n: data[:, j].copy() for j, n in enumerate(names)}


@lru_cache(maxsize=None)
def interpolant(path: str, x: str, y: str, scale_x: float = 1.0) -> ca.Function:
    """``y(x)`` from two columns of a CSV table (``x`` multiplied by ``scale_x``)."""
    df = read_table(path)
    grid = df[x] * scale_x
    return ca.interpolant(f"{Path(path).stem}_{y}", "bspline", [grid], df[y])


@lru_cache(maxsize=None)
def reversed_section(path: str):
    """Lift and drag of a symmetric section turned round so that its trailing
    edge leads, as functions of incidence in radians over [-pi, pi].

    The table gives c_l, c_d of the section for alpha in [0, 180] deg. With
    the data shifted by 180 deg ([decelerator-FE], "Force and Moment
    Evaluations"), the incidence of the turned section is alpha_w =
    alpha - 180 deg, so by the section's symmetry (c_l odd, c_d even)
    c_l,w(alpha_w) = -c_l(180 deg - alpha_w) and c_d,w(alpha_w) = c_d(180 deg - alpha_w),
    extended to negative incidence as odd and even functions. Note the sign
    of c_l flips as well as the angle.
    """
    df = read_table(path)
    a = df["alpha_deg"]
    if a.min() != 0 or a.max() != 180:
        raise ValueError(f"{path}: a 0-180 deg section table is needed")
    aw = 180.0 - a[::-1]                       # 0 .. 180 wing incidence
    clw = -df["cl"][::-1]
    cdw = df["cd"][::-1]
    grid = np.concatenate([-aw[:0:-1], aw])
    cl = np.concatenate([-clw[:0:-1], clw])
    cd = np.concatenate([cdw[:0:-1], cdw])
    rad = np.radians(grid)
    return (ca.interpolant("cl_reversed", "bspline", [rad], cl),
            ca.interpolant("cd_reversed", "bspline", [rad], cd))


def symmetric_interpolant(name: str, x, y, parity: str, scale_x: float = 1.0) -> ca.Function:
    """A cubic B-spline of a half table ``y(x)``, x >= 0 from 0, extended to
    negative ``x`` as an odd (``parity="odd"``, y(-x) = -y(x)) or even
    (``"even"``) function, ``x`` multiplied by ``scale_x``. Outside the table
    the spline is zero: callers keep the argument inside."""
    x = np.asarray(x, float) * scale_x
    y = np.asarray(y, float)
    if x[0] != 0 or np.any(np.diff(x) <= 0):
        raise ValueError(f"{name}: a half table starting at 0 with increasing abscissae is needed")
    if parity not in ("odd", "even"):
        raise ValueError(f"{name}: parity 'odd' or 'even', not {parity!r}")
    sign = -1.0 if parity == "odd" else 1.0
    grid = np.concatenate([-x[:0:-1], x])
    vals = np.concatenate([sign * y[:0:-1], y])
    return ca.interpolant(name, "bspline", [grid], vals)
