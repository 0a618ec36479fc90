"""Samara dynamics of [samara-dyn] (seed 002): the rigid blade of its controls model.

* :mod:`.model` (``samara_controls``): the steady controls model, as the
  equilibria of the blade's equations of motion (states v0, phi_dot, theta,
  theta_dot; roll angle psi a parameter);
* :mod:`.drop` (``samara_drop``): the same blade coupled to the unsteady
  blade-element-momentum inflow of the slides' monocopter model, for the
  drop from rest to autorotation;
* :mod:`.blade`: the kinematics, loads and equations of motion both use.
"""
from .model import MODEL

__all__ = ["MODEL"]
