"""Rigid bodies in steady rotation: rotations, steady Euler equations."""
import casadi as ca


def rot_x(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))


def rot_y(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))


def rot_z(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def steady_euler_residual(inertia, omega, moment):
    """Euler's equations with constant body-axis rates: the applied moment
    plus the gyroscopic term, ``M + h x omega`` with ``h = I omega``
    ([decelerator-FE] eqs. 1-3 with dh/dt = 0)."""
    h = ca.mtimes(inertia, omega)
    return moment + ca.cross(h, omega)


def centripetal_acceleration(point, axis_point, axis, rate):
    """Acceleration of ``point`` turning at ``rate`` about the line through
    ``axis_point`` along the unit vector ``axis``: -rate^2 (radial offset)."""
    d = point - axis_point
    radial = d - ca.dot(d, axis) * axis
    return -rate ** 2 * radial


def body_rates_321(yaw_rate, pitch, pitch_rate, roll, roll_rate=0):
    """Body-axis angular velocity of a yaw-pitch-roll (3-2-1) Euler sequence:

        w_x = roll_rate - yaw_rate sin(pitch)
        w_y = pitch_rate cos(roll) + yaw_rate cos(pitch) sin(roll)
        w_z = -pitch_rate sin(roll) + yaw_rate cos(pitch) cos(roll)
    """
    return ca.vertcat(roll_rate - yaw_rate * ca.sin(pitch),
                      pitch_rate * ca.cos(roll) + yaw_rate * ca.cos(pitch) * ca.sin(roll),
                      -pitch_rate * ca.sin(roll) + yaw_rate * ca.cos(pitch) * ca.cos(roll))


def held_roll_accelerations(I_x, I_y, I_z, yaw_rate, pitch, pitch_rate, roll, M_y, M_z):
    """Pitch and yaw accelerations of a body on principal axes whose roll angle is held.

    The y and z Euler equations ``I_y dw_y/dt + (I_x - I_z) w_z w_x = M_y``,
    ``I_z dw_z/dt + (I_y - I_x) w_x w_y = M_z`` with the 3-2-1 rates of
    :func:`body_rates_321` at zero roll rate are linear in the two
    accelerations, with determinant ``I_y I_z cos(pitch)``; solved:

        pitch'' = R_y cos(roll) / I_y - R_z sin(roll) / I_z
        yaw''   = (R_y sin(roll) / I_y + R_z cos(roll) / I_z) / cos(pitch)

    where ``R_y = M_y - (I_x - I_z) w_z w_x + I_y yaw' pitch' sin(pitch) sin(roll)`` and
    ``R_z = M_z - (I_y - I_x) w_x w_y + I_z yaw' pitch' sin(pitch) cos(roll)``. The roll
    equation is not used: the roll angle is held (its moment is the constraint's).
    For a thin rod (I_x = 0, I_y = I_z = I) this is
    ``pitch'' = (M_y cos(roll) - M_z sin(roll)) / I - yaw'^2 sin(pitch) cos(pitch)``,
    ``yaw'' cos(pitch) = (M_y sin(roll) + M_z cos(roll)) / I + 2 yaw' pitch' sin(pitch)``.
    """
    w = body_rates_321(yaw_rate, pitch, pitch_rate, roll)
    sp, cp = ca.sin(roll), ca.cos(roll)
    coupling = yaw_rate * pitch_rate * ca.sin(pitch)
    R_y = M_y - (I_x - I_z) * w[2] * w[0] + I_y * coupling * sp
    R_z = M_z - (I_y - I_x) * w[0] * w[1] + I_z * coupling * cp
    pitch_acc = R_y * cp / I_y - R_z * sp / I_z
    yaw_acc = (R_y * sp / I_y + R_z * cp / I_z) / ca.cos(pitch)
    return pitch_acc, yaw_acc


def rod_inertia(mass, length, radius, axial_variance=1.0 / 12.0):
    """Principal inertia ``diag(I_axis, I_t, I_t)`` of a solid circular rod along its x axis about its c.g.:
    ``I_axis = m a^2 / 2``, ``I_t = m (k L^2 + a^2 / 4)`` with ``k L^2`` the axial variance of the mass about
    the c.g. (``k = 1/12``: uniform density, the solid cylinder ``m (L^2/12 + a^2/4)``)."""
    I_t = mass * (axial_variance * length ** 2 + radius ** 2 / 4)
    return ca.diag(ca.vertcat(mass * radius ** 2 / 2, I_t, I_t))
