"""Continuation of steady equilibria r(x, p) = 0 given as a CasADi Function.

Exact derivatives only (from the CasADi graph):

* :func:`trace`: pseudo-arclength continuation (Keller 1977) with fold and
  branch-point detection and Newton location on extended systems;
* :func:`switch_branch`: the other branch at a simple branch point from the
  algebraic bifurcation equation;
* :func:`deflate`, :func:`deflated_continuation`: several solutions at fixed
  p, and disconnected branches (Farrell et al. 2015, 2016);
* :func:`trace_fold`: two-parameter continuation of a fold with cusp
  detection and location.
"""
from ..numerics.arclength import PathError as ContinuationError
from .branch import Branch, SpecialPoint
from .deflation import Solutions, deflate, deflated_continuation
from .fold_curve import trace_fold
from .switching import branch_directions, switch_branch
from .trace import ContinuationOptions, trace

__all__ = ["trace", "ContinuationOptions", "switch_branch", "branch_directions", "deflate", "deflated_continuation", "trace_fold",
           "Branch", "SpecialPoint", "Solutions", "ContinuationError"]
