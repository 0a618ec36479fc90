"""What a solve returns, and the error raised when asked to insist."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..numerics.errors import NotConvergedError

import numpy as np


class SolverError(NotConvergedError):
    """A solve did not converge; carries the :class:`Solution` that failed."""

    def __init__(self, solution: "Solution"):
        self.solution = solution
        super().__init__(solution.message)


@dataclass
class Solution:
    """The result of a solve. ``converged`` is set only by an independent
    re-check of the residual at ``x`` against the tolerance. For a system with
    dynamics (``system.dynamics``) a converged solution also carries its
    ``eigenvalues``, ``stable`` and ``n_unstable``."""

    converged: bool
    x: dict
    outputs: dict
    iterations: int
    residual_norm: float          # max |r_i / r_scale_i| at x (scaled infinity norm)
    method: str
    message: str
    x_vec: np.ndarray
    p_vec: np.ndarray
    residuals: dict = field(default_factory=dict)   # raw residuals by name
    worst: list = field(default_factory=list)       # [(name, raw, scaled)] largest first
    residual_evaluations: int = 0
    jacobian_evaluations: int = 0
    tolerance: float = 0.0
    history: list = field(default_factory=list)     # scaled residual norm per iteration
    # a converged equilibrium of a system with dynamics: the finite eigenvalues of J v = lambda M v
    # (sorted by decreasing real part), stable iff all have negative real parts
    eigenvalues: np.ndarray | None = None
    stable: bool | None = None
    n_unstable: int | None = None
    # the criterion behind ``stable`` (:mod:`samara_nlp.solve.stability`: "eigenvalues", "spin torque slope"
    # or "none") and its number (the rightmost eigenvalue's real part, or the reduced torque slope)
    stability_criterion: str | None = None
    stability_value: float | None = None

    def __bool__(self):
        return bool(self.converged)

    def set_stability(self, st) -> "Solution":
        """Record a :class:`~samara_nlp.solve.stability.Stability` on this solution."""
        self.stability_criterion, self.stability_value = st.criterion, st.value
        self.stable, self.n_unstable, self.eigenvalues = st.stable, st.n_unstable, st.eigenvalues
        return self

    def stability_text(self) -> str:
        from .stability import Stability

        return Stability(self.stability_criterion or "none", self.stable, self.n_unstable,
                         self.stability_value, self.eigenvalues).text()

    def summary(self, n: int = 3) -> str:
        worst = ", ".join(f"{name} = {raw:.3g} (scaled {s:.2g})" for name, raw, s in self.worst[:n])
        return worst


def worst_text(names, raw, scaled, n: int = 3) -> str:
    """The worst equations by their scaled residual, ``name = raw (scaled s)``; where the residual is not
    finite, which equations are (a ranking of NaNs named arbitrary equations "= nan (scaled nan)")."""
    raw, scaled = np.asarray(raw, float), np.asarray(scaled, float)
    bad = np.flatnonzero(~np.isfinite(raw) | ~np.isfinite(scaled))
    if bad.size:
        shown = ", ".join(str(names[i]) for i in bad[:n])
        more = f" and {bad.size - n} more" if bad.size > n else ""
        return f"the residual is not finite (outside the model's domain) in {shown}{more}"
    order = np.argsort(-np.abs(scaled))[:n]
    return ", ".join(f"{names[i]} = {raw[i]:.3g} (scaled {scaled[i]:.2g})" for i in order)
