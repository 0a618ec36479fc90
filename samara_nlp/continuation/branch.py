"""Result objects: a traced :class:`Branch` and its :class:`SpecialPoint` s."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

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

    def __init__(self, points, x: np.ndarray, tangents: np.ndarray | None,
                 special_points: list, stop_reason: str, stats: dict | None = None,
                 params: tuple = ("p",), meta: dict | None = None):
        self._points = points          # a DataFrame, or a Table that becomes one when first asked for
        self.x = np.asarray(x, float)
        self.tangents = tangents
        self.special_points = list(special_points)
        self.stop_reason = stop_reason
        self.stats = dict(stats or {})
        self.params = params
        self.meta = dict(meta or {})

    @property
    def points(self):
        """The points as a pandas DataFrame (pandas is imported on first use: a command that only
        writes CSV or JSON never needs it)."""
        if isinstance(self._points, Table):
            self._points = self._points.frame()
        return self._points

    @points.setter
    def points(self, df):
        self._points = df

    def columns(self) -> list:
        """The column names of :attr:`points`, in order."""
        return self._points.names() if isinstance(self._points, Table) else list(self._points.columns)

    def column(self, name) -> np.ndarray:
        """One column of :attr:`points` as an array (without building the DataFrame)."""
        if isinstance(self._points, Table):
            return self._points.column(name)
        return self._points[name].to_numpy()

    @property
    def p(self) -> np.ndarray:
        return np.asarray(self.column("p"), float)

    def __len__(self):
        return len(self._points)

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


class Table:
    """The points table before it is a DataFrame: rows (dicts) and the states, with the
    columns in the order :func:`make_table` gives them."""

    def __init__(self, rows: list[dict], x: np.ndarray, names: list[str], lead=("p",)):
        self.rows, self.names_x, self.lead = rows, list(names), tuple(lead)
        self.x = np.asarray(x, float).reshape(len(rows), -1) if rows else np.zeros((0, len(names)))

    def __len__(self):
        return len(self.rows)

    def names(self) -> list:
        seen = {}
        for r in self.rows:
            for k in r:
                seen.setdefault(k, None)
        rest = [c for c in seen if c not in self.lead]
        if not self.names_x:
            return list(seen)
        return [c for c in self.lead if c in seen] + self.names_x + rest

    def column(self, name) -> np.ndarray:
        if name in self.names_x:
            return self.x[:, self.names_x.index(name)].copy()
        if name == "label":
            return np.array([str(r.get("label") or "") for r in self.rows], dtype=object)
        if not any(name in r for r in self.rows):
            raise KeyError(name)
        vals = [r.get(name, np.nan) for r in self.rows]
        return np.asarray(vals, dtype=object if any(isinstance(v, (bool, np.bool_)) for v in vals) else float)

    def frame(self):
        import pandas as pd

        df = pd.DataFrame(self.rows)
        if self.names_x:
            states = pd.DataFrame(self.x, columns=self.names_x, index=df.index)
            rest = [c for c in df.columns if c not in self.lead]
            df = pd.concat([df[list(self.lead)], states, df[rest]], axis=1)
        if "label" in df.columns:
            df["label"] = df["label"].fillna("").astype(str)
        return df


def make_table(rows: list[dict], x: np.ndarray, names: list[str], lead=("p",)) -> Table:
    """The points table: parameters, states (if any), then the rest in first-seen order
    (a :class:`Table`; ``Branch.points`` makes it a DataFrame)."""
    return Table(rows, x, names, lead)
