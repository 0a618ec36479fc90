"""The components of [spin-airplane]: each returns its six coefficients.

Axes and signs (derived here, used everywhere): body axes x forward, y right wing, z down;
the airplane descends along the spin axis with the body rates omega = Omega (cos a cos b,
sin b, sin a cos b), Omega > 0 a right spin, w = Omega b / 2V the signed reduced spin rate.
Coefficients in the seed's normalisations: forces on q S_w, C_m on q S_w c, C_l and C_n on
q S_w b, with C_N along -z (up), C_A along -x (aft), C_Y along +y; C_l > 0 right wing down,
C_m > 0 nose up, C_n > 0 nose right. In a right spin C_l > 0 and C_n > 0 are prospin.

Geometry enters as a dict ``g`` of SI expressions (see :mod:`.model`): lengths from the
fuselage nose aft (x) and heights above the c.g. (z), so that every component is written in
its own terms and the c.g. is one parameter.

Each function returns ``{"C_N": ..., "C_A": ..., "C_m": ..., "C_l": ..., "C_n": ..., "C_Y": ...}``.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from . import tables

SIX = ("C_N", "C_A", "C_m", "C_l", "C_n", "C_Y")
POST_STALL_BLEND = np.radians(10.0)
DEG_ = np.pi / 180   # finite-span reduction of c_n reached 10 deg past the section stall


def zero():
    return {k: 0 for k in SIX}


def add(*parts):
    out = zero()
    for part in parts:
        for k in SIX:
            out[k] = out[k] + part[k]
    return out


def smoothstep(t):
    """C2 step from 0 (t <= 0) to 1 (t >= 1)."""
    t = tables.clamp(t, 0.0, 1.0)
    return t ** 3 * (10 - 15 * t + 6 * t * t)


def smax(a, b, width):
    """Smooth max(a, b), within width/2 of the corner value."""
    return 0.5 * (a + b + ca.sqrt((a - b) ** 2 + width ** 2))


def smin(a, b, width):
    return 0.5 * (a + b - ca.sqrt((a - b) ** 2 + width ** 2))


def gauss(n):
    """Gauss-Legendre nodes and weights on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


# --------------------------------------------------------------------------- sections
def section_normal_axial(alpha_local, kappa, stall):
    """Section normal and axial force coefficients and c.p. at a local angle [rad]
    ([spin-airplane] eqs. 4-5 per unit c q_l): c_n = c_l cos + c_d sin, c_a = -c_l sin + c_d cos.

    ``kappa`` is the finite-span ratio of the post-stall normal force to the 2-D one
    (1: the 2-D section as the seed's eqs. 1-10 state; the seed's Model A used 3-D wing
    data): c_n is multiplied by 1 - (1 - kappa) s, s rising smoothly in sin^2 from the stall
    to 10 deg past it (and back near 180 deg)."""
    cl, cd, xcp, a = _section_polar(alpha_local)
    sa, ca_ = ca.sin(a), ca.cos(a)
    s1, s2 = ca.sin(stall) ** 2, ca.sin(stall + POST_STALL_BLEND) ** 2
    ramp = smoothstep((sa * sa - s1) / (s2 - s1))
    cn = (cl * ca_ + cd * sa) * (1 - (1 - kappa) * ramp)
    cax = -cl * sa + cd * ca_
    return cn, cax, xcp


def _section_polar(alpha_local):
    a = tables.clamp(alpha_local, -np.pi, np.pi)
    sec = [tables.section()(a[k]) for k in range(a.numel())]
    return (ca.vertcat(*[v[0] for v in sec]), ca.vertcat(*[v[1] for v in sec]),
            ca.vertcat(*[v[2] for v in sec]), a)


# --------------------------------------------------------------------------- finite wing (AERODAS)
def aerodas_constants(f):
    """The finite-wing constants of Spera's AERODAS model ([aerodas] eqs. 5, 8-11) from the
    section's stall data and the wing's aspect ratio AR and thickness t/c; angles in degrees.
    ``f``: AR, tc, cl_max (section), stall_deg (section alpha at c_l max, also the angle of
    the section's pre-stall maximum drag), cd_stall (section c_d there), cd0, slope_deg
    (section lift slope per degree). The section's zero-lift angle is 0 (symmetric)."""
    AR, tc = f["AR"], f["tc"]
    r = AR ** -0.9
    k = {}
    k["ACL1"] = f["stall_deg"] + 18.2 * f["cl_max"] * r                  # eq. 5a
    k["S1"] = f["slope_deg"] / (1 + 18.2 * f["slope_deg"] * r)           # eq. 5b
    k["ACD1"] = f["stall_deg"] + 18.2 * f["cl_max"] * r                  # eq. 5c
    k["CD1max"] = f["cd_stall"] + 0.280 * f["cl_max"] ** 2 * r           # eq. 5d
    k["CL1max"] = f["cl_max"] * (0.67 + 0.33 * ca.exp(-(4.0 / AR) ** 2))  # eq. 5e
    k["RCL1"] = k["S1"] * k["ACL1"] - k["CL1max"]                        # eq. 6c
    k["N1"] = 1 + k["CL1max"] / k["RCL1"]                                # eq. 6d
    k["CL2max"] = 1.190 * (1 - tc ** 2) * (0.65 + 0.35 * ca.exp(-(9.0 / AR) ** 2.3))   # eqs. 8a, 9a, 9b
    k["CD2max"] = 2.3 * ca.exp(-(0.65 * tc) ** 0.9) * (0.52 + 0.48 * ca.exp(-(6.5 / AR) ** 1.1))   # 8b, 10b, 10c
    k["RCL2"] = 1.632 - k["CL2max"]                                      # eq. 11d
    k["N2"] = 1 + k["CL2max"] / k["RCL2"]                                # eq. 11e
    k["CD0"] = f["cd0"]
    return k


def aerodas_lift_drag(x, k):
    """Finite-wing C_L, C_D at 0 <= x <= ~95 deg [rad] ([aerodas] eqs. 6a, 7a, 11a-c, 12a):
    C_L = max(C_L1, C_L2) (C_L2 from A_CL1 on, where C_L1 > C_L2), C_D = C_D1 up to A_CD1, C_D2 beyond, with
    C_D2 = C_D1max + (C_D2max - C_D1max) sin[(alpha - A_CD1)/(90 - A_CD1) 90 deg] (eq. 12a
    with its 90 deg, so that C_D2 = C_D2max at 90 deg)."""
    d = x / DEG_
    cl1 = k["S1"] * d - k["RCL1"] * (ca.fmax(d, 0) / k["ACL1"]) ** k["N1"]
    e = 92.0 - d
    cl2 = -0.032 * (d - 92.0) - ca.sign(e) * k["RCL2"] * (ca.fabs(e) / 51.0) ** k["N2"]
    cl = ca.if_else(d < k["ACL1"], cl1, ca.fmax(cl1, cl2))
    cd1 = k["CD0"] + (k["CD1max"] - k["CD0"]) * (d / k["ACD1"]) ** 2
    cd2 = k["CD1max"] + (k["CD2max"] - k["CD1max"]) * ca.sin((d - k["ACD1"]) / (90.0 - k["ACD1"]) * np.pi / 2)
    cd = ca.if_else(d <= k["ACD1"], cd1, cd2)
    return cl, cd


def finite_wing_normal_axial(alpha_local, k, width):
    """c_n, c_a and the section c.p. of the finite wing at the strips' local angles [rad]:
    AERODAS to 90 deg, odd (c_n) and even (c_a) in alpha for the symmetric section, and past
    90 deg the flat plate's symmetry about 90 deg (c_n(180 - a) = c_n(a), c_a(180 - a) =
    -c_a(a)); the two sides joined over ``width`` about 90 deg, where AERODAS' c_a = -C_L(90)
    is not zero (its C_L crosses zero at 92 deg). AERODAS gives no c.p.: this returns the
    section's (TN 3361); option ``chordwise_cp`` may replace it past stall (:func:`chordwise_cp`)."""
    _, _, xcp, a = _section_polar(alpha_local)
    x = ca.fabs(a)
    sgn = ca.sign(a)
    half = np.pi / 2
    cl_f, cd_f = aerodas_lift_drag(ca.fmin(x, half + 2 * width), k)
    xm = ca.fmax(np.pi - x, 0)
    cl_b, cd_b = aerodas_lift_drag(ca.fmin(xm, half + 2 * width), k)
    cn_f = cl_f * ca.cos(x) + cd_f * ca.sin(x)
    ca_f = -cl_f * ca.sin(x) + cd_f * ca.cos(x)
    cn_b = cl_b * ca.cos(xm) + cd_b * ca.sin(xm)
    ca_b = -(-cl_b * ca.sin(xm) + cd_b * ca.cos(xm))
    s = smoothstep((x - half) / width + 0.5)
    cn = sgn * ((1 - s) * cn_f + s * cn_b)
    cax = (1 - s) * ca_f + s * ca_b
    return cn, cax, xcp


def flat_plate_centre_of_pressure(alpha_local):
    """Chordwise c.p. x_cp/c from the leading edge of a stalled flat plate ([flat-plate-cp]):
    C_m,c/4 = -C_N (0.25 - 0.175 (1 - 2|alpha|/pi)), i.e. x_cp/c = 0.5 - 0.175 (1 - 2|alpha|/pi),
    0.5 at 90 deg. Continued past 90 deg by the plate's symmetry x_cp(180 - a) = 1 - x_cp(a),
    which is the same straight line, 0.325 + 0.35 |alpha|/pi on [0, 180] deg (no kink at 90)."""
    x = ca.fabs(tables.clamp(alpha_local, -np.pi, np.pi))
    return 0.325 + 0.35 * x / np.pi


def chordwise_cp(alpha_local, xcp_section, stall, law):
    """The strips' c.p.: ``section`` keeps the section's (TN 3361); ``flat_plate`` goes over
    from it to the stalled plate's ([flat-plate-cp]) between the surface's stall and 10 deg
    past it (in sin^2, as the section's post-stall ramp, so back near 180 deg)."""
    if law == "section":
        return xcp_section
    a = tables.clamp(alpha_local, -np.pi, np.pi)
    sa = ca.sin(a)
    s1, s2 = ca.sin(stall) ** 2, ca.sin(stall + POST_STALL_BLEND) ** 2
    ramp = smoothstep((sa * sa - s1) / (s2 - s1))
    return (1 - ramp) * xcp_section + ramp * flat_plate_centre_of_pressure(a)


def flap_effectiveness(chord_ratio):
    """Thin-aerofoil effectiveness tau = d alpha_0 / d delta of a plain flap of chord ratio
    E = c_f/c (Glauert: tau = 1 - (theta_f - sin theta_f)/pi, cos theta_f = 2E - 1)."""
    th = ca.acos(2 * chord_ratio - 1)
    return 1 - (th - ca.sin(th)) / np.pi


def window(eta, lo, hi, width=0.02):
    """Smooth indicator of lo < eta < hi (logistic edges of ``width``)."""
    return 1 / (1 + ca.exp(-(eta - lo) / width)) * 1 / (1 + ca.exp(-(hi - eta) / width))


# --------------------------------------------------------------------------- lifting surfaces
def lifting_surface(alpha, w, beta, s, ref, n):
    """Strip theory of a wing or tail ([spin-airplane] eqs. 1-10; 34-38 for the tail).

    Written as integrals over the span fraction eta = 2y/span in [eta_0, 1] instead of the
    theta-form: with t = Omega y / V = w (span/b) eta, each side's strip sees the velocity
    (in units of V, body axes, the strip's chord plane rolled by the dihedral Gamma)
        u = cos b (cos a -+ t sin a),   n = cos G cos b (sin a +- t cos a) +- sin G sin b
    (upper signs the right wing), local angle alpha_l = atan2(n, u) + d_alpha (the control's
    flap increment) and dynamic pressure Q = u^2 + n^2 (the flow along the span ignored):
        C_N = span/(2 S_w) int c (Q_R c_nR + Q_L c_nL) d eta
        C_A = span/(2 S_w) int c (Q_R c_aR + Q_L c_aL) d eta
        C_l = (span/2)^2/(S_w b) int eta c (Q_L c_nL - Q_R c_nR) d eta      (eq. 8: c_nL - c_nR)
        C_n = (span/2)^2/(S_w b) int eta c (Q_R c_aR - Q_L c_aL) d eta      (eq. 9: c_aR - c_aL)
        C_m = span/(2 S_w c) int c [Q_R c_nR (x_arm - x_cpR c) + Q_L c_nL (x_arm - x_cpL c)] d eta
        C_Y = span/(2 S_w) int c sin G (Q_L c_nL - Q_R c_nR) d eta
    At G = 0 the angles are alpha +- theta, tan theta = t, and Q = cos^2 b (1 + t^2): for a
    rectangular wing over the whole span (eta_0 = 0) these are eqs. 6-10 with
    y = (b/2) tan(theta)/w, regular at w = 0 and for w < 0. The seed ignores the dihedral
    effect and is at b = 0 ("we ignore the dihedral effect"); G enters here only through the
    strip kinematics (first order in G; the cos G of the forces dropped).
    ``s``: span, root_chord, taper, x_arm, kappa, stall, data ("section" | "aerodas"), aerodas
    (its constants), cp ("section" | "flat_plate": the c.p. law, :func:`chordwise_cp`),
    eta_root (eta_0), dihedral, d_R and d_L (functions of eta: the control
    increments of the local angle), width, lx and lz (the surface's offset behind and below the
    c.g. [m]: its velocity from the pitch rate; 0, the seed's, unless given); ``ref``: S, b, c."""
    xi, wt = gauss(n)
    e0 = s.get("eta_root", 0)
    eta = e0 + (1 - e0) * ca.DM(xi)
    W = (1 - e0) * ca.DM(wt)
    span, cr, lam = s["span"], s["root_chord"], s["taper"]
    t = w * (span / ref["b"]) * eta
    c = cr * (1 - (1 - lam) * eta)
    sa, cs, sb, cb = ca.sin(alpha), ca.cos(alpha), ca.sin(beta), ca.cos(beta)
    G = s.get("dihedral", 0)
    sG, cG = ca.sin(G), ca.cos(G)
    # the surface's offset from the c.g. (lx aft, lz down; option htail_kinematics): the body's
    # pitch rate Omega sin b moves it through the air, omega x r = Omega sin b (lz, ., lx)
    k_rate = 2 * w / ref["b"] * sb
    du = k_rate * s.get("lz", 0)
    dn = k_rate * s.get("lx", 0)
    sides = {}
    for side, sg, d in (("R", 1, s.get("d_R")), ("L", -1, s.get("d_L"))):
        u = cb * (cs - sg * t * sa) + du
        nv = cG * (cb * (sa + sg * t * cs) + dn) + sg * sG * sb
        al = ca.atan2(nv, u)
        if d is not None:
            al = al + d(eta)
        if s.get("data", "section") == "aerodas":
            cn, cax, xcp = finite_wing_normal_axial(al, s["aerodas"], s["width"])
        else:
            cn, cax, xcp = section_normal_axial(al, s["kappa"], s["stall"])
        xcp = chordwise_cp(al, xcp, s["stall"], s.get("cp", "section"))
        sides[side] = (u * u + nv * nv, cn, cax, xcp)
    QR, cnR, caR, xR = sides["R"]
    QL, cnL, caL, xL = sides["L"]
    k1 = span / (2 * ref["S"])
    k2 = (span / 2) ** 2 / (ref["S"] * ref["b"])
    cW = c * W
    arm = s["x_arm"]
    return {
        "C_N": k1 * ca.sum1(cW * (QR * cnR + QL * cnL)),
        "C_A": k1 * ca.sum1(cW * (QR * caR + QL * caL)),
        "C_m": k1 / ref["c"] * ca.sum1(cW * (QR * cnR * (arm - xR * c) + QL * cnL * (arm - xL * c))),
        "C_l": k2 * ca.sum1(cW * eta * (QL * cnL - QR * cnR)),
        "C_n": k2 * ca.sum1(cW * eta * (QR * caR - QL * caL)),
        "C_Y": k1 * sG * ca.sum1(cW * (QL * cnL - QR * cnR)),
    }


def stall_extent(u, t, sharpness):
    """Spanwise extent of stall eta_s = min(1, t/u) of the wing whose local angle falls
    outboard ([spin-airplane] eq. 12, eta_s = 2 y_s / b with alpha - theta(y_s) = alpha_stall,
    t = tan(alpha - alpha_stall), u its reduced spin rate >= 0), smoothed as
    (1 + (u/t)^k)^(-1/k): 1 at u = 0 with k - 1 vanishing derivatives, t/u for u >> t."""
    r2 = (u / t) ** 2 + 1e-200          # a positive base: d(r2^k)/dk = r2^k log(r2) is then 0, not NaN, at u = 0
    return (1 + r2 ** (sharpness / 2)) ** (-1.0 / sharpness)


def rotational_increment(alpha, w, s, ref, sm, x_cp_rot):
    """McCormick's rotational-flow increments ([spin-airplane] eqs. 11-17; 39-41 for the tail).

    The separated fluid on the upper surface turns with the surface, so its pressure is
    p = p_c + rho/2 Omega^2 (y^2 - y_e^2) out to the edge y_e of the stalled region, where it
    meets p_c (eqs. 14-15). The suction p_c - p adds to the normal force at x_cp = 0.5 chord:
        C'_N = (Omega/V)^2 / S_w  sum_sides int_0^ye (y_e^2 - y^2) c dy
        C'_l = (Omega/V)^2 / (S_w b) [int_L y(...) c dy - int_R y(...) c dy]
        C'_m = (Omega/V)^2 / (S_w c) sum_sides int (...) c (x_arm - x_cp' c) dy
    For a rectangular wing and a right spin (y_eR = b/2, y_eL = eta_s b/2) these are
    eq. 12 C'_N = (w^2/3)(1 + eta_s^3), eq. 11 at eta_s = 1, and C'_l = -(w^2/16)(1 - eta_s^4):
    the seed's corrected eq. 16 with the sign that makes it damping ("C'_l ... is always
    damping"); eq. 17's lost minus: C'_m = C'_N (x_cg - x_cp'). The tail uses its own span in
    y, i.e. its own reduced rate w b_t/b (eqs. 39-40 as printed omit (b_t/b)^2: option
    ``htail_rotational``). Zero below the stall (smoothly over ``sm["angle_width"]``). With
    ``s["eta_root"]`` (the exposed span) the integrals start at the fuselage's side."""
    span, cr, lam = s["span"], s["root_chord"], s["taper"]
    u = w * span / ref["b"]
    t = ca.tan(tables.clamp(alpha - s["stall"], 1e-3, 1.4))
    eL = stall_extent(ca.fmax(u, 0), t, sm["sharpness"])      # right spin: left wing partly stalled
    eR = stall_extent(ca.fmax(-u, 0), t, sm["sharpness"])
    on = smoothstep((alpha - s["stall"]) / sm["angle_width"] + 0.5)
    xi, wt = gauss(4)                                        # exact: the integrands are polynomials in y
    k = (2 * w / ref["b"]) ** 2
    slope = cr * (1 - lam) / (span / 2)                      # c(y) = c_r - slope y
    out = zero()
    y0 = s.get("eta_root", 0) * span / 2                    # exposed span: from the fuselage's side
    for e, side in ((eR, +1), (eL, -1)):
        ye = e * span / 2
        L = ye if isinstance(y0, (int, float)) and y0 == 0 else smax(ye - y0, 0, 1e-3 * span)
        y = y0 + L * ca.DM(xi)
        c = cr - slope * y
        f = (ye ** 2 - y ** 2) * c * ca.DM(wt) * L
        out["C_N"] = out["C_N"] + k / ref["S"] * ca.sum1(f)
        out["C_l"] = out["C_l"] - side * k / (ref["S"] * ref["b"]) * ca.sum1(f * y)
        out["C_m"] = out["C_m"] + k / (ref["S"] * ref["c"]) * ca.sum1(f * (s["x_arm"] - x_cp_rot * c))
    return {key: on * v for key, v in out.items()}


def scale(parts, factor):
    return {k: factor * v for k, v in parts.items()}


def wake_immersion(alpha, g):
    """Horizontal-tail efficiency eta_t ([spin-airplane] "Horizontal Tail Contribution"):
    1 outside the stalled wing's wake, 0 inside it, the wake bounded by the streamwise
    lines from the wing's leading and trailing edges (in the plane of symmetry, x aft, z up;
    the air moves along (cos a, sin a)). With xi the distance of the tail's mid chord below
    the leading-edge line (positive toward the trailing-edge line, which is c sin a further),
    the tail is inside for 0 < xi < c sin a; the two edges are smoothed by logistic steps
    of width ``g["wake_edge_width"]`` [m]."""
    sa, cs = ca.sin(alpha), ca.cos(alpha)
    dx = g["htail_mid_x"] - g["wing_le_x"]
    dz = g["htail_z"] - g["wing_z"]
    xi = dx * sa - dz * cs
    band = g["wing_chord"] * sa
    d = g["wake_edge_width"]
    inside = 1 / (1 + ca.exp(-xi / d)) * 1 / (1 + ca.exp(-(band - xi) / d))
    return 1 - inside


# --------------------------------------------------------------------------- fuselage
def fuselage(alpha, w, beta, g, ref, n, option):
    """Allen/Jorgensen cross-flow for the spinning non-circular fuselage
    ([spin-airplane] eqs. 21-33).

    Strips at x (from the nose; :func:`fuselage_stations`), x_b = x_cg - x forward of the c.g. The local
    velocity of the strip relative to the air (in units of V) is
        (cos a cos b,  sin b + (Omega/V) cos b sin a x_b,  sin a cos b - (Omega/V) sin b x_b),
    giving the local alpha_l, beta_l, Q = q_l/q and the cross-flow angle phi = atan(v/w)
    (eq. 26 with the local angles); at b = 0 these are eqs. 27 and 28 (with V, not b, in eq. 28,
    as eq. 33 has it). Per unit length (on q):
        N' = Q [C1 k sin 2a_l cos(a_l/2) dS_B/dx] + q_n eps b_h c_n(phi)       (eq. 29)
        Y' = -Q [C1 k sin 2b_l cos(b_l/2) dS_B/dx] + Q_c eps b_h c_y(phi)      (eq. 31)
    with c_n = C_xc, c_y = C_yc sin^2(phi) (the seed's Q sin^2(b_l) C_yc is exactly Q_c c_y,
    Q_c = v^2 + w^2 the cross-flow dynamic pressure) and q_n = Q sin^2(a_l) (the seed, eqs.
    29 and 33) or Q_c (option ``crossflow``: the cross-flow dynamic pressure, as the side term
    has it). Integrated in dx (eq. 33 prints d(x/l); eqs. 21-25 need dx), moments with arm x_b
    (eqs. 30, 32) and normalised on S_w (the seed's fuselage coefficients are on S_Bmax and vol).
    C_A = 0 (the zero-lift drag is ignored and both forces are normal to the axis), C_l = 0."""
    x, dx = fuselage_stations(g, n)
    bh, dbh = g["fus_width"](x)
    S_dash = 2 * g["fus_area_factor"] * bh * dbh           # dS_B/dx, S_B = K b_h^2
    xb = g["x_cg"] - x
    Ov = 2 * w / ref["b"]
    sa, cs, sb, cb = ca.sin(alpha), ca.cos(alpha), ca.sin(beta), ca.cos(beta)
    u = cs * cb
    v = sb + Ov * cb * sa * xb
    wv = sa * cb - Ov * sb * xb
    Qc = v * v + wv * wv
    Q = u * u + Qc
    al = ca.atan2(wv, u)
    bl = ca.asin(v / ca.sqrt(Q))
    phi = tables.clamp(ca.atan2(v, wv), -np.pi / 2, np.pi / 2)
    sec = [tables.fuselage_section()(phi[k]) for k in range(n)]
    cn = g["fus_cn_scale"] * ca.vertcat(*[v[0] for v in sec])
    phi_y = side_force_angle(phi, g["fus_cy_reversal"], tables.fuselage_side_force_reversal(), g["angle_width"])
    sec_y = [tables.fuselage_section()(phi_y[k]) for k in range(n)]
    cy = g["fus_cy_scale"] * ca.vertcat(*[v[1] for v in sec_y])
    C1k = g["fus_c1"] * g["fus_k"]
    eps = g["fus_eta"]
    qn = Q * wv * wv / (u * u + wv * wv) if option == "seed" else Qc
    N = Q * C1k * ca.sin(2 * al) * ca.cos(al / 2) * S_dash + qn * eps * bh * cn
    Y = -Q * C1k * ca.sin(2 * bl) * ca.cos(bl / 2) * S_dash + Qc * eps * bh * cy
    S, b, c = ref["S"], ref["b"], ref["c"]
    return {
        "C_N": ca.sum1(N * dx) / S,
        "C_A": 0,
        "C_m": ca.sum1(N * dx * xb) / (S * c),
        "C_l": 0,
        "C_n": ca.sum1(Y * dx * xb) / (S * b),
        "C_Y": ca.sum1(Y * dx) / S,
    }


def fuselage_stations(g, n):
    """Strip centres x and widths dx along the fuselage: n strips split over its three pieces
    (nose, cabin, tail cone; a quarter, a quarter, the rest), equal within each. The width law
    changes form at the pieces' ends (dS_B/dx jumps where the tail cone starts): with strips of
    one width over the whole length a strip centre crossing an end as a length changes made
    the residual jump (0.16 deg of alpha between nose lengths 1.2830 and 1.2834 m, measured);
    strips that end where the pieces end keep it smooth in every length."""
    ln, lc, l = g["fus_nose_length"], g["fus_cabin_length"], g["fus_length"]
    n_nose = max(1, round(n / 4))
    n_cabin = max(1, round(n / 4))
    n_tail = max(1, n - n_nose - n_cabin)
    xs, ws = [], []
    for a, length, m in ((0, ln, n_nose), (ln, lc, n_cabin), (ln + lc, l - ln - lc, n_tail)):
        xi = ca.DM((np.arange(m) + 0.5) / m)
        xs.append(a + length * xi)
        ws.append(length / m * ca.DM.ones(m))
    return ca.vertcat(*xs), ca.vertcat(*ws)


def side_force_angle(phi, reversal, table_reversal, width=0.0):
    """The cross-flow angle at which the side-force table is read: |phi| stretched so that
    the table's change of sign (``table_reversal``, about 18 deg) falls at ``reversal``
    (linear on [0, reversal] onto [0, table_reversal], and on [reversal, 90 deg] onto
    [table_reversal, 90 deg]); odd in phi; the two pieces blended over ``width`` about the
    corner (a kink would put a fold wherever a strip's phi crosses it). [spin-airplane]
    Fig. 6c: Model A's side force, correlated by eq. 26, is prospin over the usable range
    phi = 0-30 deg."""
    x = ca.fabs(phi)
    half = np.pi / 2
    lo = x * table_reversal / reversal
    hi = table_reversal + (x - reversal) * (half - table_reversal) / (half - reversal)
    if isinstance(width, (int, float)) and width == 0:
        return ca.sign(phi) * ca.if_else(x <= reversal, lo, hi)
    s = smoothstep((x - reversal) / width + 0.5)
    return ca.sign(phi) * ((1 - s) * lo + s * hi)


def fuselage_width(g):
    """b_h(x) and db_h/dx of the idealised fuselage: a parabolic nose from
    ``nose_ratio`` b_max at x = 0 to b_max at the end of the nose, a constant cabin, and a
    straight tail cone to ``tail_ratio`` b_max at x = l."""
    bmax, ln, lc, l = g["fus_max_width"], g["fus_nose_length"], g["fus_cabin_length"], g["fus_length"]
    rn, rt = g["fus_nose_ratio"], g["fus_tail_ratio"]
    xc = ln + lc

    def f(x):
        s = x / ln
        nose = bmax * (rn + (1 - rn) * (1 - (1 - s) ** 2))
        dnose = bmax * (1 - rn) * 2 * (1 - s) / ln
        tail = bmax * (1 - (1 - rt) * (x - xc) / (l - xc))
        dtail = -bmax * (1 - rt) / (l - xc) + 0 * x
        b = ca.if_else(x < ln, nose, ca.if_else(x < xc, bmax + 0 * x, tail))
        db = ca.if_else(x < ln, dnose, ca.if_else(x < xc, 0 * x, dtail))
        return b, db
    return f


def apparent_mass(fineness):
    """k = k2 - k1 of a prolate spheroid of fineness l/d (Lamb): Munk's apparent-mass factor
    of Allen's eq. 18 ([spin-airplane] 'k = k2 - k1 in Allen's notation')."""
    e = ca.sqrt(1 - 1 / fineness ** 2)
    L = ca.log((1 + e) / (1 - e))
    a0 = 2 * (1 - e * e) / e ** 3 * (0.5 * L - e)
    b0 = 1 / e ** 2 - (1 - e * e) / (2 * e ** 3) * L
    return b0 / (2 - b0) - a0 / (2 - a0)


# --------------------------------------------------------------------------- vertical tail
def shielded_area_geometry(alpha, g, n):
    """Area of the vertical tail inside the horizontal tail's near wake, in side view
    ([spin-airplane] eqs. 42-44, Fig. 4b): the wake of a flat plate of chord c_t is an
    ellipse of length a = 3.8 c_t sin a and width d_f = sqrt(2) c_t sin a (Fig. 4b; eq. 42's
    printed sqrt(c_f) is not a length), centred a_1 = 0.5 c_t sin a downstream of the plate's
    mid chord along the flow (cos a, sin a) (x aft, z up), so that it closes 2.4 c_t
    downstream at 90 deg (Arie & Rouse); only its part above the tail plane (the plate's
    downstream side) shields. Fin strips in z (Gauss), each the overlap of the fin chord and
    the ellipse's chord at that height; min, max and the ellipse's edge smoothed by
    ``g["shield_width"]``."""
    sa, cs = ca.sin(alpha), ca.cos(alpha)
    ct = g["htail_chord"]
    A = 0.5 * g["wake_length"] * ct * sa
    B = 0.5 * g["wake_width"] * ct * sa
    Cx = g["htail_mid_x"] + g["wake_offset"] * ct * sa * cs
    Cz = g["htail_z"] + g["wake_offset"] * ct * sa * sa
    z0, bv = g["fin_root_z"], g["fin_height"]
    zlo = smax(z0, g["htail_z"], g["shield_width"])
    zhi = z0 + bv
    hz = smax(zhi - zlo, 0, g["shield_width"])
    nodes, wts = gauss(n)
    z = zlo + hz * ca.DM(nodes)
    frac = (z - z0) / bv
    xle = g["fin_root_x"] + (z - z0) * ca.tan(g["fin_sweep"])
    xte = xle + g["fin_root_chord"] + (g["fin_tip_chord"] - g["fin_root_chord"]) * frac
    Z = z - Cz
    a2 = cs * cs / A ** 2 + sa * sa / B ** 2
    a1 = 2 * Z * cs * sa * (1 / A ** 2 - 1 / B ** 2)
    a0 = Z * Z * (sa * sa / A ** 2 + cs * cs / B ** 2) - 1
    h2 = (a1 * a1 - 4 * a2 * a0) / (4 * a2 * a2)
    width = g["shield_width"]
    h = ca.sqrt(0.5 * (h2 + ca.sqrt(h2 * h2 + width ** 4)))
    xm = Cx - a1 / (2 * a2)
    lo = smax(xle, xm - h, width)
    hi = smin(xte, xm + h, width)
    length = smax(hi - lo, 0, width)
    return hz * ca.sum1(ca.DM(wts) * length)


def shielded_area(alpha, g, n, sm):
    """A_s(alpha): the geometry above for alpha >= 40 deg; for alpha_stall < alpha < 40 deg the
    seed's linear extrapolation, taken from 0 at the tail's stall to the 40-deg value; the two
    joined smoothly over ``sm["angle_width"]``."""
    a_full = g["wake_full_angle"]
    geo = shielded_area_geometry(alpha, g, n)
    at_full = shielded_area_geometry(a_full, g, n)
    st = g["htail_stall"]
    ramp = at_full * smax((alpha - st) / (a_full - st), 0, sm["angle_width"] / (a_full - st))
    s = smoothstep((alpha - a_full) / sm["angle_width"] + 0.5)
    # the wake ellipse has no size at sin(alpha) = 0 (its geometry 0/0) where its weight s is 0: at alpha = 0
    # the coefficients were NaN ("not finite on this grid")
    return (1 - s) * ramp + ca.if_else(s > 0, s * geo, 0)


def fin_side_force(beta_v, g, sm):
    """Side-force coefficient of the unshielded fin on its own area: the linear law
    -a_v beta_v below the fin stall (Datcom), the square plate's normal force beyond
    ([spin-airplane] "Input Data, Vertical Tail", Hoerner), blended over ``sm["angle_width"]``
    in |beta_v|. Negative for positive local sideslip."""
    plate = tables.square_plate()
    bv = tables.clamp(beta_v, -np.pi / 2, np.pi / 2)
    mag = ca.sqrt(bv * bv + 1e-12)
    s = smoothstep((mag - g["fin_stall"]) / sm["angle_width"] + 0.5)
    return -((1 - s) * g["fin_lift_slope"] * bv + s * plate(bv))


def vertical_tail(alpha, w, beta, g, ref, sm, A_s, kinematics):
    """Vertical tail ([spin-airplane] eqs. 45-50). The fin's c.p. (l_v aft, h_v up from the
    c.g.) moves sideways at Omega cos(b) (h_v cos a - l_v sin a); the seed keeps only the
    yaw-rate term -Omega l_v sin a (option ``fin_kinematics: seed``; ``rigid_body`` adds the
    roll-rate term Omega cos(b) cos(a) h_v). With v_v = sin b + that velocity / V, the local
    dynamic pressure Q_v = cos^2 b + v_v^2 and sin(beta_v) = v_v / sqrt(Q_v): at b = 0, eq. 45
    (with w, not beta, in the numerator) and eq. 46. Then C_Yv = Q_v eta_v C_yv(beta_v)
    (S_v - A_s)/S_w (eq. 47), the rudder adding tau_r K delta_r to beta_v, C_lv = C_Yv h_v/b (eq. 48, b for the printed h), C_nv = -C_Yv l_v/b
    (eq. 49), C_Nv = C_mv = C_Av = 0 (eq. 50)."""
    Ov = 2 * w / ref["b"]
    cb = ca.cos(beta)
    lv, hv = g["fin_arm"], g["fin_cp_height"]
    move = -Ov * cb * ca.sin(alpha) * lv
    if kinematics == "rigid_body":
        move = move + Ov * cb * ca.cos(alpha) * hv
    vv = ca.sin(beta) + move
    Qv = cb * cb + vv * vv
    beta_v = ca.asin(vv / ca.sqrt(Qv))
    # the rudder (trailing edge right, delta_r > 0) acts as the fin's sideslip increment tau delta_r
    Cy = fin_side_force(beta_v + g["rudder_increment"], g, sm)
    CY = Qv * g["fin_efficiency"] * Cy * (g["fin_area"] - A_s) / ref["S"]
    return {"C_N": 0, "C_A": 0, "C_m": 0, "C_l": CY * hv / ref["b"], "C_n": -CY * lv / ref["b"],
            "C_Y": CY}, beta_v


def vertical_tail_rotational(alpha, w, beta, g, ref, A_s):
    """Impingement of the horizontal tail's wake on the shielded fin ([spin-airplane]
    eqs. 51-56): the wake fluid meets the fin, moving sideways at U_o = Omega cos(b) l_v sin a,
    with the stagnation pressure of eq. 52 over the chord c_v either side of a mid-chord
    stagnation line: int_0^{c_v/2} (1 - (r/c_v)^2) dr = 11 c_v/24, so the fully shielded fin
    gives C'_Yv = (11 S_v / 3 S_w) (w l_v sin a / b)^2 (eq. 54) and a partly shielded one
    the same with A_s (eq. 55), in the direction of the fin's motion relative to the wake:
    +y in a right spin (sign(w)). C'_lv = C'_Yv h_v/b, C'_nv = -C'_Yv l_v/b (eq. 56, b for the
    printed h): prospin roll, antispin yaw."""
    lv, hv = g["fin_arm"], g["fin_cp_height"]
    r = lv * ca.sin(alpha) * ca.cos(beta) / ref["b"]
    CY = 11 * A_s / (3 * ref["S"]) * w * ca.fabs(w) * r * r
    return {"C_N": 0, "C_A": 0, "C_m": 0, "C_l": CY * hv / ref["b"], "C_n": -CY * lv / ref["b"], "C_Y": CY}
