"""The bottom layer: what a model is and what a case is.

:class:`EquilibriumSystem` (the residual graph every method works on),
:class:`DynamicSystem` (a model's dynamics, from which its equilibrium
system and integrator are derived),
:class:`ModelSpec` and its typed :class:`SolveHints`, :class:`Case` (a YAML
case file in SI with provenance) and the unit registry. Models import only
this layer and ``aero``/``mechanics``. Names are loaded on first use.
"""
from __future__ import annotations

import importlib

_WHERE = {
    "Case": "case", "Param": "case", "Reference": "case", "load_case": "case", "parse_assignments": "case",
    "read_value": "case", "CaseError": "errors", "EquilibriumSystem": "system", "DynamicSystem": "dynamics",
    **{n: "spec" for n in ("METHODS", "InnerProblem", "ModelSpec", "OptionSpec", "ParamSpec", "Refinement", "Scan",
                           "Scan2D", "SolveHints", "SpinBalance", "Stage", "StartStep", "UnknownSpec")},
}


def __getattr__(name):
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module 'samara_nlp.core' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{mod}"), name)
    globals()[name] = value
    return value


__all__ = list(_WHERE)
