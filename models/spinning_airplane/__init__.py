"""The steadily spinning airplane of [spin-airplane] (seed 003): strip-theory forces and
moments per component at zero spin radius, and the steady spin equilibrium they balance.

See :mod:`.components` for the formulas (with every misprint reading) and :mod:`.model` for
the equilibrium, the parameters and the options; docs/spinning_airplane.md for the results.
"""
from .model import COMPONENTS, MODEL, coefficients_function, template

__all__ = ["MODEL", "COMPONENTS", "coefficients_function", "template"]
