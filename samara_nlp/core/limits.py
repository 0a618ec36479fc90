"""The documented limits of what the engine accepts (docs/limits.md lists them all).

Each limit turns an input that would run away (a tolerance that accepts
any point, a grid of 10^9 points, a mesh of 10^5 strips) into one line
naming the argument and the limit. Errors name the argument (``where``:
"tol", "grid", "max_steps", ...); the command line passes its option's
name instead.
"""
from __future__ import annotations

import math

from .errors import CaseError

# The largest tolerance on the scaled residual max |r_i / r_scale_i| (r_scale is the
# size of the terms in each equation, e.g. the weight for a force balance). Above it a
# point with 0.1 % of the weight unbalanced would count as an equilibrium; a tolerance of
# 0.5 once passed the decelerator test 6 with 67 N left on tip.force_Y.
MAX_TOLERANCE = 1e-3
# ... and the smallest: a scaled residual is a difference of terms of size one, which double precision
# resolves to a few 1e-16; --tol 1e-320 (a denormal) could only end "not converged"
MIN_TOLERANCE = 1e-15
MAX_ITERATIONS = 10_000          # Newton iterations of one solve
MAX_GRID_POINTS = 1_000_000      # points of one sweep (grid product or samples)
MAX_STEPS = 100_000              # continuation steps
MAX_ROOTS = 100                  # equilibria `roots` looks for
MAX_MULTISTART = 10_000          # start designs of one optimisation (each is an equilibrium solve)
MAX_EXPRESSION_CHARS = 2_000     # an objective or constraint expression
MAX_EXPRESSION_TERMS = 200       # names and numbers in one expression
# The integrator's relative and absolute tolerances (atol in units of each state's scale), as the
# solver's is bounded: --rtol 10 --atol 10 once wrote a drop sinking at 0.52 m/s at 1 s (1.75 with
# the default 1e-8) with exit 0, --rtol 1e3 one at 5e24 m/s; at 1e-3 the A. palmatum drop is within
# 0.1 % of the default's (measured: sink 1.7501 against 1.7485 m/s at 1 s). Below 1e-14 the
# integrator is asked for more than double precision holds.
MIN_INTEGRATOR_TOLERANCE, MAX_INTEGRATOR_TOLERANCE = 1e-14, 1e-3
# An optimum's distance from the nearest fold, as a fraction of the design box: the branch-true step that
# measures it (solve/follow.py) stops resolving a parameter's relative change below 1e-6, so a smaller
# margin (1e-320 was accepted) asks for nothing it can tell from no margin
MIN_FOLD_MARGIN = 1e-6


def check_fold_margin(value, where: str = "fold_margin") -> float:
    """A fold margin: a fraction of the box, MIN_FOLD_MARGIN <= F < 1."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not MIN_FOLD_MARGIN <= value < 1:
        raise CaseError(where, str(value), f"a fraction of the box from {MIN_FOLD_MARGIN:g} (what the branch-true "
                        "step resolves) to below 1")
    return float(value)


_PLAIN_DECIMAL = None


def plain_float(value) -> float:
    """An int or float, or the float of a plain decimal text ("1e-8", ".5", "-3"); NaN for any other text
    ("1_0e-9", which Python's float() reads as 1e-8, "0x1p-3", "infinity", fullwidth digits), so that the
    caller's range refuses it. Numbers in case files and expressions are plain decimals too (docs/limits.md)."""
    import re

    global _PLAIN_DECIMAL
    if _PLAIN_DECIMAL is None:
        _PLAIN_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?", re.ASCII)   # \d: 0-9 only
    if isinstance(value, bool):
        return float("nan")
    if isinstance(value, (int, float)):
        try:
            return float(value)
        except OverflowError:
            return float("nan")
    if isinstance(value, str) and _PLAIN_DECIMAL.fullmatch(value.strip()):
        return float(value)
    return float("nan")


def check_tolerance(value, where: str = "tol", key: str | None = None) -> float:
    """A tolerance: a finite number with 0 < value <= MAX_TOLERANCE."""
    tol = plain_float(value)                 # "1_0e-9" was read as 1e-8
    if isinstance(value, bool) or not (math.isfinite(tol) and 0 < tol <= MAX_TOLERANCE):
        raise CaseError(where, key if key is not None else str(value),
                        f"a tolerance on the scaled residual, a plain decimal with 0 < tol <= {MAX_TOLERANCE:g} "
                        f"(larger would accept points that are not equilibria), not {value!r}")
    if tol < MIN_TOLERANCE:
        raise CaseError(where, key if key is not None else str(value),
                        f"a tolerance on the scaled residual of at least {MIN_TOLERANCE:g} (double precision "
                        f"resolves no smaller residual), not {value!r}")
    return tol


def check_integrator_tolerance(value, where: str = "rtol") -> float:
    """An integrator tolerance: a finite number in [MIN_INTEGRATOR_TOLERANCE, MAX_INTEGRATOR_TOLERANCE]."""
    tol = plain_float(value)
    lo, hi = MIN_INTEGRATOR_TOLERANCE, MAX_INTEGRATOR_TOLERANCE
    if isinstance(value, bool) or not (math.isfinite(tol) and lo <= tol <= hi):
        raise CaseError(where, str(value), f"an integrator tolerance with {lo:g} <= tolerance <= {hi:g} "
                        f"(larger writes a trajectory that is not the model's), not {value!r}")
    return tol


def whole_number(value, where: str, low: int = 1, high: int | None = None, key: str | None = None) -> int:
    """A whole number low <= n <= high, from an int or its text ("12"; not "12.5", not True)."""
    n = None
    if isinstance(value, int) and not isinstance(value, bool):
        n = value
    elif isinstance(value, float) and value.is_integer():
        n = int(value)
    elif isinstance(value, str):
        text = value.strip()
        if text.isascii() and text.lstrip("+-").isdigit() and len(text) <= 12:   # not "１２" (U+FF11)
            n = int(text)
    bounds = f"{low} <= N" + (f" <= {high}" if high is not None else "")
    if n is None or n < low or (high is not None and n > high):
        raise CaseError(where, key if key is not None else str(value), f"a whole number {bounds}, not {value!r}")
    return n


def distinct(a: float, b: float) -> bool:
    """Two SI values that differ by more than rounding: "350 mg" is 3.5000000000000005e-4 kg and "0.35 g"
    3.5e-4, one value (a grid of START = STOP, a continuation to its own start, a box of no width)."""
    return abs(a - b) > 1e-12 * max(abs(a), abs(b))
