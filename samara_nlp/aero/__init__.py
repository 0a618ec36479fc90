"""Aerodynamic building blocks written once for CasADi expressions."""
from .inflow import momentum_thrust_windmill, prandtl_tip_loss, windmill_brake_inflow
from .normal_force import lift_slope_3d, normal_force_coefficients
from .tables import interpolant, read_table, reversed_section, symmetric_interpolant

__all__ = ["lift_slope_3d", "normal_force_coefficients", "momentum_thrust_windmill", "prandtl_tip_loss",
           "windmill_brake_inflow", "interpolant", "read_table", "reversed_section", "symmetric_interpolant"]
