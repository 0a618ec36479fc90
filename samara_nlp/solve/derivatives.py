"""The derivative of a solution with respect to parameters, by the implicit function theorem.

At a regular solution of r(x, p) = 0,

    dx/dp = -(dr/dx)^-1 dr/dp,

with one LU factorisation of the exact sparse dr/dx (the engine's LU
policy) shared by all parameter columns. Sensitivities, the reduced-space
optimiser, fits and the warm-start predictor of sweeps all use this one
function, so all of them reach the meshes the sparse Jacobian reaches.
"""
from __future__ import annotations

from ..numerics.errors import NotConvergedError

import numpy as np

from ..numerics.bridge import csc, dense
from ..numerics.linalg import lu as factor


class SingularJacobianError(NotConvergedError):
    """dr/dx is singular at the solution (a fold or a branch point)."""


def solution_derivative(system, x, p, columns=None, *, direction=None):
    """``dx/dp`` at the solution ``(x, p)``: an ``nx x k`` array for the parameter indices ``columns``
    (default all), or ``dx/dp @ direction`` (a vector) when ``direction`` (a change of p) is given.

    Raises :class:`SingularJacobianError` where dr/dx is singular."""
    x, p = np.asarray(x, float), np.asarray(p, float)
    f = factor(csc(system.jacobian(x, p)))
    if f.singular:
        raise SingularJacobianError(f"{system.name}: dr/dx is singular at the solution; the equilibrium is not a "
                                    "differentiable function of the parameters there (a fold or a branch point)")
    Jp = system.jacobian_p(x, p)
    if direction is not None:
        rhs = np.asarray(Jp @ np.asarray(direction, float), float).reshape(-1)
    else:
        rhs = dense(Jp)
        if columns is not None:
            rhs = rhs[:, list(columns)]
    if rhs.size == 0:
        return np.zeros((system.nx,) if direction is not None else (system.nx, 0))
    out = -f.solve(rhs)
    if not np.all(np.isfinite(out)):
        raise SingularJacobianError(f"{system.name}: dr/dx is numerically singular at the solution")
    return out


__all__ = ["solution_derivative", "SingularJacobianError"]
