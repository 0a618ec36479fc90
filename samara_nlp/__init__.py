"""samara_nlp: equilibria and dynamics of bodies that fall spinning.

Every model is one CasADi graph of its equilibrium residuals ``r(x, p)``;
solving, continuation, sweeps, optimisation, sensitivities and simulation
all use it::

    import samara_nlp
    case = samara_nlp.load_case("cases/seed001/acer_palmatum_printed.yaml")
    system = samara_nlp.build(case)
    sol = samara_nlp.solve(system)
    sol.converged, sol.x, sol.outputs["sink_rate_m_s"]

The layers, bottom up (imports point only down): ``core`` (system, model
spec and hints, case, units), ``numerics`` (bridge, LU, Newton, path
following), ``aero``/``mechanics`` (building blocks), ``solve``,
``continuation``, ``simulate``, ``studies`` (sweep, optimise, sensitivity,
uncertainty, fit) and ``interface`` (the ``samara`` command). Models, in
``samara_nlp.models``, import only ``core``, ``aero`` and ``mechanics``.
Names here are loaded on first use, so ``import samara_nlp`` is cheap.
"""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
from pathlib import Path

__version__ = "0.2.0"

_API = {
    "load_case": "samara_nlp.core.case", "Case": "samara_nlp.core.case", "CaseError": "samara_nlp.core.case",
    "EquilibriumSystem": "samara_nlp.core.system",
    "Solution": "samara_nlp.solve", "SolverError": "samara_nlp.solve",
    "continue_parameter": "samara_nlp.continuation.systems", "roots": "samara_nlp.continuation.systems",
    "spin_curve": "samara_nlp.continuation.systems",
    "sweep": "samara_nlp.studies.sweep", "optimize": "samara_nlp.studies.optimize",
    "sensitivity": "samara_nlp.studies.sensitivity", "uncertainty": "samara_nlp.studies.uncertainty",
}


class _OwnModels(importlib.abc.MetaPathFinder):
    """``samara_nlp.models`` from the tree this package stands in: ``models/`` sits at the top level
    beside ``samara_nlp/`` (an installed wheel has it at ``samara_nlp/models``). First on the meta
    path, so another checkout's editable install never serves its models to this source tree."""

    def __init__(self, folder: Path):
        self.folder = folder

    def find_spec(self, name, path=None, target=None):
        if name != __name__ + ".models":
            return None
        return importlib.util.spec_from_file_location(name, self.folder / "__init__.py",
                                                      submodule_search_locations=[str(self.folder)])


def _register_own_models():
    here = Path(__file__).resolve().parent
    if (here / "models" / "__init__.py").is_file():          # installed layout: found as a subpackage
        return
    folder = here.parent / "models"
    if (folder / "__init__.py").is_file() and not any(isinstance(f, _OwnModels) for f in sys.meta_path):
        sys.meta_path.insert(0, _OwnModels(folder))


_register_own_models()


def build(case):
    """The case's equilibrium system (its graph is built once per structure)."""
    return case.spec.build(case)


def __getattr__(name):
    mod = _API.get(name)
    if mod is None:
        raise AttributeError(f"module 'samara_nlp' has no attribute {name!r}")
    value = getattr(importlib.import_module(mod), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(list(globals()) + list(_API) + ["solve"])


class _Package(types.ModuleType):
    """``samara_nlp.solve`` is the function, although ``samara_nlp.solve`` is also the solver
    package: importing that package would otherwise rebind the name to the module."""

    @property
    def solve(self):
        from .solve import solve

        return solve

    @solve.setter
    def solve(self, module):   # the package stays reachable as sys.modules["samara_nlp.solve"]
        pass


sys.modules[__name__].__class__ = _Package

__all__ = ["build", "solve", *_API]
