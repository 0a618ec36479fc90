"""Structural building blocks: beams, tension-only cords, wrinkling membranes, rigid bodies."""
from .beams import cantilever_deflection, report_superposition_deflection
from .cords import cord_force, smooth_ramp
from .membranes import plane_stress_energy, tension_field_energy, triangle_forces_function
from .rigid import (body_rates_321, centripetal_acceleration, held_roll_accelerations, rod_inertia, rot_x, rot_y,
                    rot_z, steady_euler_residual)

__all__ = ["cantilever_deflection", "report_superposition_deflection", "cord_force", "smooth_ramp",
           "plane_stress_energy", "tension_field_energy", "triangle_forces_function",
           "centripetal_acceleration", "rot_x", "rot_y", "rot_z", "steady_euler_residual", "body_rates_321",
           "held_roll_accelerations", "rod_inertia"]
