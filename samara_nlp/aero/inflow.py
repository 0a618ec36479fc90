"""Momentum inflow and tip loss."""
import casadi as ca


def momentum_thrust_windmill(rho, disc_area, descent_velocity, induced_velocity):
    """Rotor thrust from momentum theory in descent, ``T = 2 rho A (V - v) v``
    ([samara-flex] eq. 6, after Leishman): the windmill-brake branch."""
    return 2.0 * rho * disc_area * (descent_velocity - induced_velocity) * induced_velocity


def prandtl_tip_loss(r_over_R, inflow_angle, n_blades=1, pi=ca.pi, exp=ca.exp):
    """Prandtl tip-loss factor, [samara-flex] eq. 14:

        eta = (2/pi) acos(exp(-f)),  f = (N_b/2) (1 - r/R) / ((r/R) phi).

    ``exp`` may be replaced (the report's code writes ``e = 2.71828``).
    At the tip (r = R) eta is exactly 0; callers should set that station
    explicitly, since d acos/du is infinite at u = 1.
    """
    f = 0.5 * n_blades * (1 - r_over_R) / (r_over_R * inflow_angle)
    return (2.0 / pi) * ca.acos(exp(-f))


def windmill_brake_inflow(sink_rate, thrust, rho, radius, floor=1e-6):
    """Wake-induced inflow of a rotor in the windmill-brake state.

    Momentum theory: T = 2 rho A w (V_s - w), A = pi R^2, so
    w = V_s/2 - sqrt((V_s/2)^2 - T / (2 pi rho R^2)), the root that vanishes
    with T ([decelerator-FE] after its Ref. 9; the printed formula lacks rho).
    Valid for V_s >= 2 v_h; below that (vortex ring state) the radicand is
    negative and is floored at ``floor`` x (V_s/2)^2 so that iterates stay finite.
    """
    half = sink_rate / 2
    rad = half ** 2 - thrust / (2 * ca.pi * rho * radius ** 2)
    return half - ca.sqrt(ca.fmax(rad, floor * half ** 2))


def momentum_thrust_annulus(rho, annulus_area, induced_velocity, free_stream, sin_disk_aoa=-1.0, smoothing=0.0):
    """Steady momentum-theory thrust of an annulus ([samara-dyn] "Momentum theory thrust"):

        dT_MT = 2 rho dA v_i sqrt(V^2 + 2 V v_i sin(alpha_d) + v_i^2),

    ``v_i`` the induced velocity (opposite to the thrust), ``V`` the free
    stream, ``alpha_d`` the disk angle of attack (positive for flow from above;
    -90 deg, ``sin = -1``, in vertical descent, where the root is |V - v_i|).
    ``smoothing`` [m/s] is added in quadrature under the root so that the
    vortex-ring crossing ``v_i = V`` stays differentiable."""
    rad = free_stream ** 2 + 2 * free_stream * induced_velocity * sin_disk_aoa + induced_velocity ** 2
    return 2.0 * rho * annulus_area * induced_velocity * ca.sqrt(rad + smoothing ** 2)


def turbulent_wake_thrust_annulus(rho, annulus_area, induced_velocity, free_stream, tip_loss, smoothing=0.0,
                                  a_c=0.4):
    """Momentum-side thrust of an annulus in axial descent with the turbulent-wake-state correction
    of Buhl (2005, NREL/TP-500-36834): with the induction ``a = v_i / V``,

        a <= a_c:  F dT_MT = F 2 rho dA v_i |V - v_i|                        (momentum theory)
        a >  a_c:  1/2 rho dA (8/9 V^2 + (4 F - 40/9) v_i V + (50/9 - 4 F) v_i^2)   (Buhl, a_c = 0.4)

    Momentum theory's thrust 1/2 rho dA V^2 4 a (1 - a) peaks at a = 1/2 and falls to 0 at a = 1,
    where measured rotors keep C_T rising to 2 (the turbulent wake state); Buhl's parabola joins it
    with the same value and slope at a = 0.4 and reaches C_T = 2 at a = 1 (F = 1). ``tip_loss`` is
    Prandtl's F (inside Buhl's fit). Written in v_i and V (no division by V), so it holds at rest."""
    mt = tip_loss * momentum_thrust_annulus(rho, annulus_area, induced_velocity, free_stream, -1.0, smoothing)
    V, v, F = free_stream, induced_velocity, tip_loss
    buhl = 0.5 * rho * annulus_area * (8.0 / 9.0 * V ** 2 + (4 * F - 40.0 / 9.0) * v * V + (50.0 / 9.0 - 4 * F) * v ** 2)
    return ca.if_else(v > a_c * V, buhl, mt)


def annulus_apparent_mass(rho, r1, r2):
    """Apparent mass of the air an annulus [r1, r2] moves, ``(8/3) rho (r2^3 - r1^3)`` ([samara-dyn]
    "Apparent mass"; for the whole disk it is the (8/3) rho R^3 of an impermeable disk)."""
    return (8.0 / 3.0) * rho * (r2 ** 3 - r1 ** 3)


def prandtl_tip_loss_sin(r, R, sin_inflow, n_blades=1, smoothing=1e-3):
    """Prandtl's tip loss in the form of [samara-dyn] "Prandtl tip loss function":

        F = (2/pi) acos(exp(-f)),  f = (N_b / 2) (R - r) / (R |sin(phi)|),

    ``phi`` the local inflow angle. ``|sin phi|`` is smoothed as
    ``sqrt(sin^2 + smoothing^2)`` (F -> 1 as the inflow vanishes either way);
    the caller keeps r < R (at r = R, F = 0 with an infinite slope)."""
    s = ca.sqrt(sin_inflow ** 2 + smoothing ** 2)
    f = 0.5 * n_blades * (R - r) / (R * s)
    return (2.0 / ca.pi) * ca.acos(ca.exp(-f))
