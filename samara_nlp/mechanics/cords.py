"""Elastic cords that carry tension only (fabric elements)."""
import casadi as ca


def smooth_ramp(e, width):
    """max(e, 0) smoothed over ``width``: (e + sqrt(e^2 + width^2)) / 2."""
    return 0.5 * (e + ca.sqrt(e * e + width * width))


def cord_force(p_from, p_to, rest_length, stiffness, slack_width, tension_only=1.0, residual=0.0):
    """Force on the end ``p_from`` of a cord to ``p_to`` (vectors).

    Tension = k (L - L0) when taut and ``residual`` x k (L - L0) when slack
    (a yarn that buckles keeps a small compressive stiffness: the relaxed
    energy of an elastic net, Steigmann & Pipkin 1991, with the residual
    stiffness of Zhang & Kiendl 2024); the switch is smoothed over an
    elongation of ``slack_width`` x L0. ``tension_only`` in [0, 1] blends
    from an ordinary two-way spring (0) to the tension-only cord (1), for
    homotopies. Returns (force vector, tension, length).
    """
    d = p_to - p_from
    L = ca.sqrt(ca.dot(d, d))
    e = L - rest_length
    taut = smooth_ramp(e, slack_width * rest_length)
    stretch = (1 - tension_only) * e + tension_only * (taut + residual * (e - taut))
    T = stiffness * stretch
    return T * d / L, T, L
