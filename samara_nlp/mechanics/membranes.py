"""Membranes that wrinkle: constant-strain triangles with a tension-field energy.

A thin sheet cannot carry compression: it wrinkles. Tension-field theory
replaces the strain energy by its relaxation, which is, for an isotropic
linear sheet of stiffness ``Y = E t`` (force per length) and Poisson ratio
``nu`` in terms of the principal Green strains ``e1 >= e2``
(Pipkin 1986, "The relaxed energy density for isotropic elastic
membranes", IMA J. Appl. Math. 36; Steigmann 1990, "Tension-field theory",
Proc. R. Soc. Lond. A 429; the mixed wrinkling criterion of Zhang &
Kiendl 2025, "A variationally consistent membrane wrinkling model based on
spectral decomposition of the strain and stress tensors", J. Mech. Phys.
Solids 205, 106331):

    taut      e2 > -nu e1:        W = Y/(2(1-nu^2)) (e1^2 + 2 nu e1 e2 + e2^2)
    wrinkled  e1 > 0 >= e2+nu e1: W = Y e1^2 / 2        (uniaxial tension along e1)
    slack     e1 <= 0:            W = 0

which is one formula, ``W_taut(u, v)`` with ``u = max(e1, 0)`` and
``v = max(e2, -nu u)``. Following Zhang & Kiendl (2024, CMAME 432, 117386)
a small residual compressive stiffness is kept, ``W = W_rel + eta (W_lin -
W_rel)``, so that a slack region still has a (small) stiffness. The two
``max`` and the principal-strain square root are smoothed over a strain
``width`` (``max(a, 0) -> (a + sqrt(a^2 + width^2))/2``), so Newton sees a
smooth energy; the forces and their Jacobian are the exact derivatives of
that energy (the law is variationally consistent by construction).
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca

from .cords import smooth_ramp


def plane_stress_energy(E11, E22, E12, Y, nu):
    """Linear isotropic plane-stress energy per unit reference area (Green strains; E12 is the tensor
    shear component, half the engineering shear)."""
    tr = E11 + E22
    det = E11 * E22 - E12 * E12
    return Y / (2 * (1 - nu * nu)) * (tr * tr - 2 * (1 - nu) * det)


def principal_strains(E11, E22, E12, width):
    """(e1, e2), e1 >= e2, of the 2-D strain tensor; the square root smoothed over ``width``."""
    m = 0.5 * (E11 + E22)
    d = 0.5 * (E11 - E22)
    r = ca.sqrt(d * d + E12 * E12 + width * width)
    return m + r, m - r


def tension_field_energy(E11, E22, E12, Y, nu, width, residual):
    """Relaxed (wrinkling) energy per unit area with residual compressive stiffness ``residual``
    (see the module docstring)."""
    e1, e2 = principal_strains(E11, E22, E12, width)
    u = smooth_ramp(e1, width)
    v = -nu * u + smooth_ramp(e2 + nu * u, width)
    w_rel = Y / (2 * (1 - nu * nu)) * (u * u + 2 * nu * u * v + v * v)
    return w_rel + residual * (plane_stress_energy(E11, E22, E12, Y, nu) - w_rel)


@lru_cache(maxsize=None)
def _stress_function(law: str) -> ca.Function:
    """Second Piola-Kirchhoff stress resultants (S11, S22, S12) = dW/dE of a law, from the strains."""
    e = ca.SX.sym("E", 3)
    q = ca.SX.sym("q", 6)
    Y, nu, width, residual, blend, shear = q[0], q[1], q[2], q[3], q[4], q[5]
    E11, E22, E12 = e[0], e[1], e[2]
    if law == "woven":
        lin = woven_energy(E11, E22, E12, Y, shear, None, 1.0)
        W = (1 - blend) * lin + blend * woven_energy(E11, E22, E12, Y, shear, width, residual)
    else:
        lin = plane_stress_energy(E11, E22, E12, Y, nu)
        W = (1 - blend) * lin + blend * tension_field_energy(E11, E22, E12, Y, nu, width, residual)
    dW = ca.gradient(W, e)
    return ca.Function(f"stress_{law}", [e, q], [ca.vertcat(dW[0], dW[1], 0.5 * dW[2])])


def woven_energy(E11, E22, E12, Y, shear, width, residual):
    """A woven fabric (``fabric.membrane: woven``): two families of yarns along the reference axes, each
    carrying tension only (the relaxed energy of an elastic net, Steigmann & Pipkin 1991, "Equilibrium
    of elastic nets", Phil. Trans. R. Soc. Lond. A 335), with a residual compressive stiffness
    ``residual`` and an in-plane (trellis) shear stiffness ``shear`` x Y. ``width=None`` is the linear
    two-way net (yarns that also carry compression)."""
    def fibre(e):
        t = e if width is None else smooth_ramp(e, width)
        return t * t + residual * (e - t) * (e - t)
    return 0.5 * Y * (fibre(E11) + fibre(E22)) + 2 * shear * Y * E12 * E12


@lru_cache(maxsize=None)
def triangle_forces_function(law: str = "tension_field") -> ca.Function:
    """``f = triangle(x, X, q)``: nodal forces (9) on a constant-strain triangle, ``f_a = -A0 F S G_a``, the
    exact gradient ``-dU/dx`` of its energy ``U = A0 W(E)`` (``law``: ``tension_field`` or ``woven``).

    ``x``: current corner positions (x0, x1, x2, 3-D, 9); ``X``: reference corner positions in the flat
    sheet (2-D, 6, counter-clockwise); ``q = (Y, nu, width, residual, blend, shear)``: ``blend`` in
    [0, 1] from the linear (two-way) sheet to the wrinkling one, for homotopies. Called with SX
    arguments it is inlined (one graph per model, no call overhead).
    """
    x = ca.SX.sym("x", 9)
    X = ca.SX.sym("X", 6)
    q = ca.SX.sym("q", 6)
    Dm = ca.horzcat(X[2:4] - X[0:2], X[4:6] - X[0:2])              # 2 x 2
    det = Dm[0, 0] * Dm[1, 1] - Dm[0, 1] * Dm[1, 0]
    Dinv = ca.vertcat(ca.horzcat(Dm[1, 1], -Dm[0, 1]), ca.horzcat(-Dm[1, 0], Dm[0, 0])) / det
    # shape-function gradients G_a (rows of [-1 -1; 1 0; 0 1] Dinv)
    G = [-(Dinv[0, :] + Dinv[1, :]).T, Dinv[0, :].T, Dinv[1, :].T]
    xa = [x[0:3], x[3:6], x[6:9]]
    F = sum((ca.mtimes(xa[a], G[a].T) for a in range(3)), ca.SX.zeros(3, 2))   # deformation gradient, 3 x 2
    # Green strain from the edge vectors (x1 - x0, x2 - x0): C = Dinv^T (Ds^T Ds) Dinv
    Ds = ca.horzcat(xa[1] - xa[0], xa[2] - xa[0])
    C = ca.mtimes([Dinv.T, ca.mtimes(Ds.T, Ds), Dinv])
    E = ca.vertcat(0.5 * (C[0, 0] - 1), 0.5 * (C[1, 1] - 1), 0.5 * C[0, 1])
    S = _stress_function(law)(E, q)
    Smat = ca.vertcat(ca.horzcat(S[0], S[2]), ca.horzcat(S[2], S[1]))
    FS = ca.mtimes(F, Smat)
    A0 = 0.5 * det
    f = ca.vertcat(*[-A0 * ca.mtimes(FS, G[a]) for a in range(3)])
    return ca.Function(f"triangle_forces_{law}", [x, X, q], [f])
