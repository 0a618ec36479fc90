"""The decelerator's structure: mesh, options and the maps from mesh points to unknowns and residuals.

One frozen object per structure (mesh and options; parameter values are
symbols), shared by the components (:mod:`.components`), which write the
physics of one element each.

Unknowns and residuals follow the seed's order ([decelerator-FE] eq. 13):
the tip c.g. and attitude (6), the fabric nodes (3 each, strip by strip),
delta_X, delta_Y, V_s and the three outer unknowns (the centerbody's rates,
or spin, cone and roll). The residuals mirror them: the tip's force and
moments, the nodes' forces, the centerbody's force and moments.

The fabric grid has ``Nc + 2`` rows of ``Ns`` points: row 0 the root
attachments (fixed on the centerbody: no unknowns; their reactions act on
the centerbody), rows 1..Nc the chord lines (the nodes), row ``Nc + 1`` the
tip attachments (on the tip rod: positions from the tip's six unknowns,
reactions on the tip).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from samara_nlp.mechanics import centripetal_acceleration

NODE, ROOT, TIP = "node", "root", "tip"
POINT_DOFS = {NODE: 3, ROOT: 0, TIP: 6}
POINT_ROWS = {NODE: 3, ROOT: 6, TIP: 6}          # a node's force; the body's force and moment for the attachments


@dataclass(frozen=True)
class Structure:
    Nc: int
    Ns: int
    cp_law: str = "tn3361"
    outer: str = "omega_components"
    section: str = "tn3361"
    weights: str = "tributary"
    membrane: str = "tension_field"
    rod: str = "linear_density"
    p_names: tuple = ()                     # the parameter vector's names (the symbols every kernel takes)

    @property
    def nf(self) -> int:
        return self.Nc * self.Ns

    @property
    def nx(self) -> int:
        return 3 * self.nf + 12

    @cached_property
    def xi(self) -> np.ndarray:
        """Chord fractions of a chord line's nodes."""
        return np.array([k / (self.Ns - 1) for k in range(self.Ns)])

    @cached_property
    def chord_weights(self) -> np.ndarray:
        return chord_weights(self.Ns, self.weights)

    @property
    def edge(self) -> np.ndarray:
        """1 at the hemmed edges (leading and trailing), 0 inside."""
        return np.array([1.0 if k in (0, self.Ns - 1) else 0.0 for k in range(self.Ns)])

    def span_fraction(self, row: int) -> float:
        """Reference spanwise position of a grid row over the span (root 0, chord lines mid-strip, tip 1)."""
        return 0.0 if row == 0 else 1.0 if row == self.Nc + 1 else (row - 0.5) / self.Nc

    # -- index maps ----------------------------------------------------------
    @property
    def tip_dofs(self) -> list:
        return list(range(6))

    @property
    def rigid_dofs(self) -> list:
        """delta_X, delta_Y, V_s and the outer unknowns: every element's frame."""
        return list(range(3 * self.nf + 6, 3 * self.nf + 12))

    def node_dofs(self, j: int, k: int) -> list:
        """Unknowns (and force residual rows) of node (strip j, chord node k), both from 0."""
        i = 6 + 3 * (j * self.Ns + k)
        return [i, i + 1, i + 2]

    def point(self, row: int, k: int):
        return (ROOT, k) if row == 0 else (TIP, k) if row == self.Nc + 1 else (NODE, (row - 1, k))

    def dofs_of(self, pt) -> list:
        kind, where = pt
        return self.node_dofs(*where) if kind == NODE else self.tip_dofs if kind == TIP else []

    def rows_of(self, pt) -> list:
        kind, where = pt
        if kind == NODE:
            return self.node_dofs(*where)
        if kind == TIP:
            return list(range(6))                                   # tip force X, Y, Z; moments x2, y2, z2
        return list(range(3 * self.nf + 6, 3 * self.nf + 12))       # centerbody force X, Y, Z; moments x1..z1

    def name(self) -> str:
        return (f"decelerator[{self.Nc}x{self.Ns},{self.cp_law},{self.outer},{self.section},{self.weights},"
                f"{self.membrane},{self.rod}]")


def chord_weights(Ns: int, rule: str) -> np.ndarray:
    """Share of a chord line's stiffness, mass and load carried by each of its ``Ns`` nodes (sums to 1).

    ``tributary``: the trapezoidal (consistent) weights of nodes spaced c/(Ns-1): half a spacing at the
    edges, one inside; ``seed``: [decelerator-FE]'s equal weights 1/Ns (its hemmed edges)."""
    if rule == "seed":
        return np.full(Ns, 1.0 / Ns)
    w = np.full(Ns, 1.0 / (Ns - 1))
    w[0] = w[-1] = 0.5 / (Ns - 1)
    return w


class Frame:
    """The steady lunar rotation ([decelerator-FE] "Method of Solution") from delta_X, delta_Y, V_s and the
    outer unknowns: the centerbody's attitude (eqs. 10-12), the vertical ``k_up`` in body axes, the spin
    rate ``Om``, a point ``centre`` of the rotation axis, and the velocity and acceleration of a point."""

    def __init__(self, g, outer):
        dX, dY, Vs = g[0], g[1], g[2]
        if outer == "omega_components":
            w = g[3:6]
            Om = ca.sqrt(ca.dot(w, w))
            wxy = ca.sqrt(w[0] ** 2 + w[1] ** 2)
            sth, cth = wxy / Om, w[2] / Om
            sph, cph = w[0] / wxy, w[1] / wxy
        else:
            # the same rotation written with spin rate, cone angle theta1 and roll angle phi1 (eqs. 10-12 solved)
            Om, th1, ph1 = g[3], g[4], g[5]
            sth, cth, sph, cph = ca.sin(th1), ca.cos(th1), ca.sin(ph1), ca.cos(ph1)
            w = Om * ca.vertcat(sth * sph, sth * cph, cth)
            wxy = Om * sth
        self.dX, self.dY, self.Vs, self.w, self.Om, self.wxy = dX, dY, Vs, w, Om, wxy
        self.k_up = w / Om
        Rz = ca.vertcat(ca.horzcat(cph, -sph, 0), ca.horzcat(sph, cph, 0), ca.horzcat(0, 0, 1))
        Rx = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, cth, -sth), ca.horzcat(0, sth, cth))
        self.R1 = ca.mtimes(Rx, Rz)                                       # body -> inertial (psi1 = 0)
        self.centre = ca.mtimes(self.R1.T, ca.vertcat(dX, dY, 0))        # a point of the rotation axis, body axes

    def velocity(self, pt):
        return self.Om * ca.cross(self.k_up, pt - self.centre) - self.Vs * self.k_up

    def accel(self, pt):
        return centripetal_acceleration(pt, self.centre, self.k_up, self.Om)
