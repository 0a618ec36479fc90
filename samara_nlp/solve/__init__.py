"""Solvers for ``r(x, p) = 0``, and the automatic chain that reads a model's hints.

This layer never imports ``continuation``: path following comes from the
numerics core.
"""
from __future__ import annotations

from ..core.spec import METHODS, Stage
from .chain import DEFAULTS, DISPATCH, case_tolerance, check_method, solve
from .homotopy import global_homotopy
from .inner_outer import inner_outer
from .ipopt import ipopt
from .newton import newton
from .result import Solution, SolverError
from .scan import scan, scan_roots
from .scan2d import scan2d, scan2d_roots
from .stages import homotopy
from .start import initial_point, run_start

__all__ = ["solve", "check_method", "case_tolerance", "newton", "ipopt", "scan", "scan_roots", "scan2d",
           "scan2d_roots", "inner_outer", "global_homotopy", "homotopy", "Stage", "initial_point", "run_start",
           "Solution", "SolverError", "DEFAULTS", "DISPATCH", "METHODS"]
