"""Aerodynamic building blocks written once for CasADi expressions."""
from .inflow import (annulus_apparent_mass, momentum_thrust_annulus, momentum_thrust_windmill, prandtl_tip_loss,
                     prandtl_tip_loss_sin, turbulent_wake_thrust_annulus, windmill_brake_inflow)
from .thin_airfoil import angle_of_attack, lift_coefficient, section_loads
from .normal_force import lift_slope_3d, normal_force_coefficients
from .tables import interpolant, read_table, reversed_section, symmetric_interpolant

__all__ = ["lift_slope_3d", "normal_force_coefficients", "momentum_thrust_windmill", "prandtl_tip_loss",
           "windmill_brake_inflow", "turbulent_wake_thrust_annulus", "interpolant", "read_table", "reversed_section", "symmetric_interpolant",
           "momentum_thrust_annulus", "annulus_apparent_mass", "prandtl_tip_loss_sin", "section_loads",
           "angle_of_attack", "lift_coefficient"]
