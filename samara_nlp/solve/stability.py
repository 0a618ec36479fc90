"""Whether an equilibrium is stable, by the criterion its model supports.

* A model with dynamics (``system.dynamics``): the eigenvalues of ``J v = lambda M v`` with the exact
  Jacobian; stable iff every finite eigenvalue has a negative real part. ``value`` is the real part of
  the rightmost (least damped) eigenvalue [1/s].
* A steady model that names its spin balance (``hints.spin``, or ``hints.stability``: the spin-rate unknown and the torque
  residual): spin stability with every other balance held, the sign of the reduced slope

      dQ/dOmega |_(other balances) = 1 / (J^-1)[Omega, Q]

  (the Schur complement of the rest of J, so one solve with J's factors). The torque residual has the
  sense of ``I dOmega/dt`` (driving torque positive, ``SpinBalance.sign`` flips a model written the
  other way), so a slope below zero restores the spin after a disturbance: stable. ``value`` is the
  slope in the residual's units per unit of the spin unknown.
* Any other model: no criterion (``stable`` None), said so.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

EIGENVALUES = "eigenvalues"
SPIN_SLOPE = "spin torque slope"
NONE = "none"


@dataclass(frozen=True)
class Stability:
    criterion: str                 # EIGENVALUES, SPIN_SLOPE or NONE
    stable: bool | None
    n_unstable: int | None
    value: float | None            # rightmost eigenvalue's real part, or the reduced torque slope
    eigenvalues: np.ndarray | None = None

    def text(self) -> str:
        if self.criterion == NONE or self.stable is None:
            return "stability: not assessed (the model has no dynamics and names no spin balance)" \
                if self.criterion == NONE else f"stability: undetermined ({self.criterion} singular)"
        word = "stable" if self.stable else "UNSTABLE"
        if self.criterion == SPIN_SLOPE:
            return f"{word} in spin (reduced torque slope dQ/dOmega = {self.value:.4g}, other balances held)"
        return f"{word} ({self.n_unstable} eigenvalue(s) with positive real part; rightmost Re = {self.value:.4g} 1/s)"


def criterion(system) -> str:
    if getattr(system, "dynamics", None) is not None:
        return EIGENVALUES
    spin = system.hints.spin_stability
    if spin is not None and spin.unknown in system.x_names and spin.residual in system.r_names:
        return SPIN_SLOPE
    return NONE


def assess(system, x, p=None, *, lu=None) -> Stability:
    """The stability of the converged equilibrium ``(x, p)`` of ``system``; ``lu``: a factorisation of
    dr/dx at ``x`` already at hand (the spin slope then costs one solve)."""
    p = system.p0 if p is None else np.asarray(p, float)
    kind = criterion(system)
    if kind == EIGENVALUES:
        ev, st, nu = spectrum(system, x, p)
        if ev is None:
            return Stability(kind, None, None, None)
        return Stability(kind, st, nu, float(ev[0].real) if ev.size else None, ev)
    if kind == SPIN_SLOPE:
        slope = spin_slope(system, x, p, lu=lu)
        if slope is None or not np.isfinite(slope):
            return Stability(kind, None, None, None)
        return Stability(kind, bool(slope < 0.0), int(slope > 0.0), float(slope))
    return Stability(NONE, None, None, None)


def spectrum(system, x, p=None):
    """(eigenvalues sorted by decreasing real part, stable, n_unstable) of an equilibrium of a
    system with dynamics: ``J v = lambda M v`` with the exact J and the dynamics' mass matrix."""
    from ..numerics.bridge import csc
    from ..numerics.spectrum import EIG_DENSE_MAX, eigenvalues, stability

    p = system.p0 if p is None else np.asarray(p, float)
    J = system.jacobian(x, p)
    J = csc(J) if system.nx > EIG_DENSE_MAX else np.asarray(J.full(), float)
    try:
        ev = eigenvalues(J, system.dynamics.mass)
    except ValueError:            # singular algebraic block: no finite spectrum to report
        return None, None, None
    ev = ev[np.argsort(-ev.real, kind="stable")]
    st, nu = stability(ev)
    return ev, st, nu


def spin_slope(system, x, p, *, lu=None) -> float | None:
    """dQ/dOmega with the other balances held, in the sense of ``I dOmega/dt`` (None where dr/dx is singular)."""
    spin = system.hints.spin_stability
    i, k = system.x_index(spin.unknown), system.r_index(spin.residual)
    if lu is None:
        lu = _jacobian_lu(system, x, p)
    if lu.singular:
        return None
    e = np.zeros(system.nx)
    e[k] = 1.0
    try:
        z = np.asarray(lu.solve(e), float).reshape(-1)
    except np.linalg.LinAlgError:
        return None
    if not np.isfinite(z[i]) or z[i] == 0.0:
        return None
    return float(getattr(spin, "sign", 1.0)) / float(z[i])


def _jacobian_lu(system, x, p):
    """dr/dx at ``x`` factorised the way Newton factorises it: the (r, J) Function's buffers and the
    graph's fill-reducing order (computed once per structure), not a Jacobian Function of its own."""
    from .newton import SystemNewton

    newton = SystemNewton(system, p, r_scale=np.ones(system.nx))
    _, nz = newton.fast(np.asarray(x, float), newton.p)
    return newton.jacobian_lu(nz)


__all__ = ["Stability", "assess", "criterion", "spectrum", "spin_slope", "EIGENVALUES", "SPIN_SLOPE", "NONE"]
