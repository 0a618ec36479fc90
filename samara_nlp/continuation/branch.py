"""Result objects: a traced :class:`Branch` and its :class:`SpecialPoint` s."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

STATE_COLUMNS_MAX = 50  # above this many unknowns the table holds only the recorded indicators


@dataclass
class SpecialPoint:
    """A fold, a simple branch point, a Hopf point or a cusp found on a branch.

    ``located`` is True when the point was converged by Newton on its extended
    system (then ``x``, ``p`` satisfy r = 0 and the singularity condition to
    ``tol``); otherwise ``x``, ``p`` are those of the converged branch point
    nearest to the sign change and ``p_error_estimate`` is the bracket width.
    ``tangent`` is the branch tangent (x-part, p), ``null_vector`` the right
    null vector of dF/dx (fold), ``left_null_vector`` the left one of [J, Jp]
    (branch point) or of J (fold, cusp), ``null_vectors`` an orthonormal basis
    (2 rows) of the null space of [J, Jp] at a branch point, ``test_values``
    the test function on both sides of the sign change. A Hopf point carries
    ``extra["omega"]`` (the angular frequency of the critical pair ``+-i omega``
    [rad per unit of time]), ``extra["period"]`` and ``extra["eigenvector"]``
    (the complex critical eigenvector, user coordinates, unit norm).
    """

    kind: str
    p: float
    x: np.ndarray
    located: bool
    p_error_estimate: float
    index: int = -1
    q: float | None = None
    tangent: np.ndarray | None = None
    null_vector: np.ndarray | None = None
    left_null_vector: np.ndarray | None = None
    null_vectors: np.ndarray | None = None
    test_values: tuple = ()
    residual_norm: float = float("nan")
    iterations: int = 0
    extra: dict = field(default_factory=dict)

    def __repr__(self):
        q = "" if self.q is None else f", q={self.q:.12g}"
        return (f"SpecialPoint({self.kind!r}, p={self.p:.12g}{q}, located={self.located}, "
                f"p_error_estimate={self.p_error_estimate:.2g})")


class Branch:
    """A traced solution branch.

    ``points`` is one row per point (``p``, state columns for small systems,
    recorded indicators, ``stable``/``n_unstable`` when asked, ``step``,
    ``ds``, ``corrector_iterations``, ``label``); ``x`` the states (one row per
    point), ``tangents`` the unit tangents (x-part, p; scaled arclength),
    ``special_points`` the folds/branch points/cusps in order along the branch,
    ``stop_reason`` why tracing ended, ``stats`` counters and timings.
    """

    def __init__(self, points: pd.DataFrame, x: np.ndarray, tangents: np.ndarray | None,
                 special_points: list, stop_reason: str, stats: dict | None = None,
                 params: tuple = ("p",), meta: dict | None = None):
        self.points = points
        self.x = np.asarray(x, float)
        self.tangents = tangents
        self.special_points = list(special_points)
        self.stop_reason = stop_reason
        self.stats = dict(stats or {})
        self.params = params
        self.meta = dict(meta or {})

    @property
    def p(self) -> np.ndarray:
        return self.points["p"].to_numpy(float)

    def __len__(self):
        return len(self.points)

    @property
    def folds(self):
        return [s for s in self.special_points if s.kind == "fold"]

    @property
    def branch_points(self):
        return [s for s in self.special_points if s.kind == "branch_point"]

    @property
    def hopf_points(self):
        return [s for s in self.special_points if s.kind == "hopf"]

    @property
    def cusps(self):
        return [s for s in self.special_points if s.kind == "cusp"]

    def __repr__(self):
        kinds = ", ".join(f"{s.kind}@{s.p:.6g}" for s in self.special_points) or "none"
        return f"Branch({len(self)} points, special points: {kinds}, stop: {self.stop_reason})"


def state_columns(n: int, x_names=None):
    if x_names is not None:
        names = list(x_names)
        if len(names) != n:
            raise ValueError(f"x_names has {len(names)} names for {n} unknowns")
        return names
    if n <= STATE_COLUMNS_MAX:
        return [f"x{i}" for i in range(n)]
    return []


def make_table(rows: list[dict], x: np.ndarray, names: list[str], lead=("p",)) -> pd.DataFrame:
    """The points table: parameters, states (if any), then the rest in first-seen order."""
    df = pd.DataFrame(rows)
    if names:
        states = pd.DataFrame(np.asarray(x, float).reshape(len(rows), -1), columns=names, index=df.index)
        rest = [c for c in df.columns if c not in lead]
        df = pd.concat([df[list(lead)], states, df[rest]], axis=1)
    if "label" in df.columns:
        df["label"] = df["label"].fillna("").astype(str)
    return df
