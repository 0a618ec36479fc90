"""numerics.time_limit: the automatic chain starts no further method once the case's time budget is spent."""
from types import SimpleNamespace

import casadi as ca
import numpy as np

from samara_nlp.core import EquilibriumSystem, SolveHints
from samara_nlp.solve import solve


def _no_root(limit):
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    s = EquilibriumSystem("no_root", x, p, x * x + 1 + p, x_names=["x"], p_names=["p"], r_names=["r"],
                          x0=[0.5], p0=[0.0], hints=SolveHints(chain=("newton", "homotopy", "ipopt")))
    s.case = SimpleNamespace(numerics={"time_limit": limit})
    return s


def test_time_limit_stops_the_chain():
    sol = solve(_no_root(1e-9))
    assert not sol.converged and "time limit" in sol.message and "numerics.time_limit" in sol.message
    assert sol.method == "newton"                       # only the first method ran


def test_no_time_limit_runs_the_whole_chain():
    sol = solve(_no_root(1e6))
    assert not sol.converged and "time limit" not in sol.message
    assert np.isfinite(sol.residual_norm)
