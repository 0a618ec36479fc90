"""Time integration of models with dynamics (CasADi integrators with exact Jacobians).

:func:`simulate` integrates a :class:`~samara_nlp.core.dynamics.DynamicSystem`
(a model's ``system.dynamics``) and returns its trajectory table.
"""
from .integrate import CHUNKS, SimulationError, simulate, trajectory_table

__all__ = ["simulate", "trajectory_table", "SimulationError", "CHUNKS"]
