"""Blade-element loads of a thin flat blade with the polar of [samara-dyn].

Polar ([samara-dyn] "Lift and drag"): ``C_L = 2 pi sin(alpha)``,
``C_D = C_L sin(alpha) + C_D0``. Section loads per unit span in the blade's
chord (y) and normal (z) axes ([samara-dyn] appendix, "Stability model
details")::

    dF_y = 1/2 rho w |U|^2 (sin(alpha) C_L - cos(alpha) C_D)
    dF_z = 1/2 rho w |U|^2 (cos(alpha) C_L + sin(alpha) C_D)

with ``|U| cos(alpha) = v_y`` and ``|U| sin(alpha) = -v_z`` (``v`` the
section's velocity relative to the air, body axes), so that the products are
written without dividing by |U| where it cancels::

    |U|^2 sin(a) C_L = 2 pi v_z^2            |U|^2 cos(a) C_L = -2 pi v_y v_z
    |U|^2 cos(a) C_D = 2 pi v_z^2 v_y / |U| + C_D0 |U| v_y
    |U|^2 sin(a) C_D = -2 pi v_z^3 / |U|   - C_D0 |U| v_z

``|U| = sqrt(v_y^2 + v_z^2 + eps^2)``: smooth at rest (all loads -> 0 there),
where the angle of attack is undefined.
"""
import casadi as ca


def section_loads(v_y, v_z, chord, rho, cd0, eps=1e-6):
    """(dF_y, dF_z) per unit span [N/m] and |U| [m/s] (see the module docstring)."""
    U = ca.sqrt(v_y ** 2 + v_z ** 2 + eps ** 2)
    q = 0.5 * rho * chord
    two_pi = 2 * ca.pi
    dFy = q * (two_pi * v_z ** 2 - two_pi * v_z ** 2 * v_y / U - cd0 * U * v_y)
    dFz = q * (-two_pi * v_y * v_z - two_pi * v_z ** 3 / U - cd0 * U * v_z)
    return dFy, dFz, U


def angle_of_attack(v_y, v_z):
    """alpha = atan2(-v_z, v_y) [rad] (the convention of the loads above)."""
    return ca.atan2(-v_z, v_y)


def lift_coefficient(alpha):
    return 2 * ca.pi * ca.sin(alpha)
