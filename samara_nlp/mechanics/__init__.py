"""Structural building blocks: beams, tension-only cords, rigid bodies."""
from .beams import cantilever_deflection, report_superposition_deflection
from .cords import cord_force, smooth_ramp
from .rigid import (body_rates_321, centripetal_acceleration, held_roll_accelerations, rot_x, rot_y, rot_z,
                    steady_euler_residual)

__all__ = ["cantilever_deflection", "report_superposition_deflection", "cord_force", "smooth_ramp",
           "centripetal_acceleration", "rot_x", "rot_y", "rot_z", "steady_euler_residual", "body_rates_321",
           "held_roll_accelerations"]
