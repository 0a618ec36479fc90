"""The rigid samara blade of [samara-dyn] "Stability analysis" and appendix, written once
for the steady controls model and the unsteady drop.

Frame and the consistent reading of the slides (every departure is listed in
docs/samara_dynamics.md):

* Inertial axes with Z down; the blade's pivot (the spin axis, through the
  centre of mass) descends at ``v0`` (positive down). The mass centre sits
  ``d = mass_centre_offset R`` along the span from the blade's root (0 in the
  slides' model and the controls model); element arms are ``r - d``, so the
  elements between the root and the mass centre turn on the other side of
  the axis. Moments are taken about the mass centre: the weight has none. Body axes by the
  yaw-pitch-roll sequence of the slides' Fig. 1: yaw ``phi`` (spin, rate
  ``phi_dot`` > 0), coning ``theta`` (pitch about the hinge; positive lifts
  the tip, as observed coning is), roll ``psi`` about the span axis x3
  (positive puts the leading edge down). y3 is the chord direction (toward
  the leading edge, the direction of travel at psi = 0), z3 the blade normal.
* A blade element at span radius r moves relative to the air with body
  components ``v_y = u cos(theta) sin(psi) + r (phi_dot cos(theta) cos(psi) - theta_dot sin(psi))``
  and ``v_z = u cos(theta) cos(psi) - r (theta_dot cos(psi) + phi_dot cos(theta) sin(psi))``,
  ``u = v0 - v_i`` (the descent relative to the air the annulus has set in motion
  downward; v_i = 0 in the controls model). These are the appendix's
  ``|U| cos(alpha)`` and ``-|U| sin(alpha)`` with the sign of its ``theta_dot``
  reversed: the appendix's |U|^2 = r^2 phi_dot^2 cos^2 theta + (r theta_dot + v0 cos theta)^2
  belongs to a coning angle measured downward, while its equations of
  motion (and the observed coning) take it upward; here both use upward.
* Loads: :func:`samara_nlp.aero.section_loads` (the slides' C_L = 2 pi sin(alpha),
  C_D = C_L sin(alpha) + C_D0); moments about the pivot ``M_y3 = -int r dF_z3``,
  ``M_z3 = int r dF_y3`` (appendix); no spanwise force (blade elements).
* Equations of motion with the roll held (the slides' "negligible roll
  rate"): :func:`samara_nlp.mechanics.held_roll_accelerations`; for the
  slides' thin rod (I_x3 = 0, I_y3 = I_z3 = f m R^2 / 3)
  ``theta'' = (M_y3 cos psi - M_z3 sin psi) / I - phi_dot^2 sin theta cos theta`` and
  ``phi'' cos theta = (M_y3 sin psi + M_z3 cos psi) / I + 2 phi_dot theta_dot sin theta``;
  vertically ``v0' = g + cos(theta) (F_y3 sin psi + F_z3 cos psi) / m``.
  The slides print sin(phi) for sin(psi), drop cos(theta) and sin(theta)
  factors, and give the weight with the opposite sign; their steady forms
  follow from these with theta'' = phi'' = theta_dot = v0' = 0.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from samara_nlp.aero import angle_of_attack, lift_coefficient, section_loads
from samara_nlp.mechanics import held_roll_accelerations

N_SAMARA_FLEX = 80        # stations of the [samara-flex] App. B chord law
GAUSS = np.polynomial.legendre.leggauss(2)


def panels(n):
    """Composite two-point Gauss-Legendre on [0, 1] in ``n`` equal panels:
    (points, weights, panel index of each point, panel edges)."""
    edges = np.linspace(0.0, 1.0, n + 1)
    mid, half = 0.5 * (edges[:-1] + edges[1:]), 0.5 * np.diff(edges)
    pts = np.concatenate([mid + half * g for g in GAUSS[0]])
    wts = np.concatenate([half * w for w in GAUSS[1]])
    idx = np.concatenate([np.arange(n)] * len(GAUSS[0]))
    order = np.argsort(pts)
    return pts[order], wts[order], idx[order], edges


def samara_flex_chord(s, span, root_chord):
    """The [samara-flex] App. B chord law (the A. palmatum planform of cases/seed001) at span
    fractions ``s``: linear between its 80 stations (exact: the law is linear in the station
    index piecewise), stations at r_i = i R / 79 (the report's first station, 1e-5 m, is
    taken as 0: 0.03 % of R)."""
    from samara_nlp.models.samara_seed.model import chord_distribution   # the law itself, not a copy

    r_st = span * ca.DM(np.linspace(0.0, 1.0, N_SAMARA_FLEX))
    c_st = chord_distribution(r_st, root_chord)
    out = []
    for si in np.asarray(s, float):
        k = min(int(np.floor(si * (N_SAMARA_FLEX - 1))), N_SAMARA_FLEX - 2)
        t = si * (N_SAMARA_FLEX - 1) - k
        out.append((1 - t) * c_st[k] + t * c_st[k + 1])
    return ca.vertcat(*out)


def samara_flex_shape(s):
    """The same law's shape as numbers: chord / mean chord at fractions s (the App. B law
    evaluated with [samara-flex] Table 1's root chord 8 mm and radius 36.8 mm)."""
    c = np.asarray(ca.evalf(samara_flex_chord(np.linspace(0, 1, 2001), 0.0368, 0.008))).ravel()
    mean = np.trapezoid(c, dx=1.0 / 2000)
    cs = np.asarray(ca.evalf(samara_flex_chord(s, 0.0368, 0.008))).ravel()
    return cs / mean


def chord(planform, s, P, r0, R):
    """Chord at span fractions s of the blade [r0, R] for the planform option."""
    if planform == "rectangular":                      # matches span and area
        return P["area"] / (R - r0) * ca.DM.ones(len(s))
    if planform == "samara_flex":                      # the A. palmatum shape, scaled to span and area
        return P["area"] / (R - r0) * ca.DM(samara_flex_shape(s))
    if planform == "samara_flex_law":                  # the App. B law itself (root chord in metres)
        return samara_flex_chord(s, R, P["root_chord"])
    raise ValueError(f"unknown planform {planform!r}")


class Blade:
    """Quadrature, planform and inertias of one blade; :meth:`loads` and :meth:`accelerations`."""

    def __init__(self, P, planform, inertia, n_panels):
        self.P = P
        self.R = P["span"]
        self.r0 = P["root_cutout"] * self.R
        s, w, idx, edges = panels(n_panels)
        self.s, self.panel, self.edges = s, idx, edges
        L = self.R - self.r0
        self.r = self.r0 + L * ca.DM(s)
        # the spin axis passes through the mass centre, d along the span from the blade's root
        # (the slides' pivot; 0 there): every arm and radius is measured from it
        self.d = P.get("mass_centre_offset", 0.0) * self.R
        self.arm = self.r - self.d
        self.R_tip = self.R - self.d
        self.W = L * ca.DM(w)
        self.chord = chord(planform, s, P, self.r0, self.R)
        self.m, self.g, self.rho, self.cd0 = P["mass"], P["gravity"], P["air_density"], P["profile_drag"]
        self.psi = P["roll_angle"]
        self.I_y = P["pitch_inertia"]
        if inertia == "rod":                           # [samara-dyn]: I_y3y3 = I_z3z3 = f m R^2 / 3, I_x3x3 = 0
            self.I_x, self.I_z = 0.0, self.I_y
        else:                                          # a flat lamina: Table 2's three moments
            self.I_x, self.I_z = P["roll_inertia"], P["normal_inertia"]
        self.area = ca.sum1(self.W * self.chord)

    def velocities(self, v0, spin, theta, theta_dot, v_i=0):
        """Body components (v_y, v_z) of each element's velocity relative to the air."""
        ct, cp, sp = ca.cos(theta), ca.cos(self.psi), ca.sin(self.psi)
        u = v0 - v_i
        r = self.arm
        vy = u * ct * sp + r * (spin * ct * cp - theta_dot * sp)
        vz = u * ct * cp - r * (theta_dot * cp + spin * ct * sp)
        return vy, vz

    def loads(self, v0, spin, theta, theta_dot, v_i=0):
        vy, vz = self.velocities(v0, spin, theta, theta_dot, v_i)
        dFy, dFz, U = section_loads(vy, vz, self.chord, self.rho, self.cd0)
        W, r = self.W, self.arm
        F_y, F_z = ca.sum1(W * dFy), ca.sum1(W * dFz)
        M_y, M_z = -ca.sum1(W * r * dFz), ca.sum1(W * r * dFy)
        ct, cp, sp = ca.cos(theta), ca.cos(self.psi), ca.sin(self.psi)
        # upward force of each element (the blade-element thrust): minus its Z (down) component
        dT = -ct * (sp * dFy + cp * dFz)
        return dict(vy=vy, vz=vz, U=U, dFy=dFy, dFz=dFz, dT=dT, F_y=F_y, F_z=F_z, M_y=M_y, M_z=M_z,
                    thrust=ca.sum1(W * dT), alpha=angle_of_attack(vy, vz))

    def accelerations(self, spin, theta, theta_dot, L):
        """(v0', phi'', theta'') from the loads L."""
        th_acc, spin_acc = held_roll_accelerations(self.I_x, self.I_y, self.I_z, spin, theta, theta_dot,
                                                   self.psi, L["M_y"], L["M_z"])
        v0_acc = self.g - L["thrust"] / self.m
        return v0_acc, spin_acc, th_acc

    def hinge_and_spin_moments(self, L):
        cp, sp = ca.cos(self.psi), ca.sin(self.psi)
        return cp * L["M_y"] - sp * L["M_z"], sp * L["M_y"] + cp * L["M_z"]

    def outputs(self, v0, spin, theta, theta_dot, L):
        """The outputs both models report (names carry units)."""
        P, R = self.P, self.R_tip
        deg = 180 / np.pi
        lam = v0 / (R * spin)                                     # tip-speed ratio lambda_e = v0 / (R phi_dot)
        xb = lam / 0.9                                            # [samara-dyn]: v0 / (r phi_dot) at r = 0.9 R
        cd0_bound = 4 * np.pi * (ca.sqrt(1 + xb ** 2) + xb ** 2 / (2 * (1 + xb ** 2)) - 1)
        disk = self.m * self.g / (np.pi * R ** 2)                 # disk loading Delta = m g / (pi R^2)
        intrinsic = self.rho * v0 ** 2 / (2 * disk)               # [samara-dyn] "intrinsic equilibrium"
        k75 = int(np.argmin(np.abs(self.s - 0.75)))
        Mh, Mn = self.hinge_and_spin_moments(L)
        return {
            "sink_rate_m_s": v0, "spin_rate_rad_s": spin, "spin_rate_hz": spin / (2 * np.pi),
            "cone_angle_deg": theta * deg, "cone_rate_deg_s": theta_dot * deg,
            "roll_angle_deg": self.psi * deg, "profile_drag_coefficient": self.cd0,
            "tip_speed_ratio": lam, "cd0_bound": cd0_bound, "cd0_bound_margin": cd0_bound - self.cd0,
            "cd0_bound_violated": ca.if_else(self.cd0 > cd0_bound, 1.0, 0.0),
            "disk_loading_n_m2": disk, "intrinsic_number": intrinsic, "implied_cl": 1 / intrinsic,
            "cl_75": lift_coefficient(L["alpha"][k75]), "alpha_75_deg": L["alpha"][k75] * deg,
            "thrust_n": L["thrust"], "weight_n": self.m * self.g,
            "hinge_moment_n_m": Mh, "spin_moment_n_m": Mn,
            "form_factor": 3 * self.I_y / (self.m * self.R ** 2), "blade_area_m2": self.area,
        }


OUTPUTS = ["sink_rate_m_s", "spin_rate_rad_s", "spin_rate_hz", "cone_angle_deg", "cone_rate_deg_s", "roll_angle_deg",
           "profile_drag_coefficient", "tip_speed_ratio", "cd0_bound", "cd0_bound_margin", "cd0_bound_violated",
           "disk_loading_n_m2", "intrinsic_number", "implied_cl", "cl_75", "alpha_75_deg", "thrust_n", "weight_n",
           "hinge_moment_n_m", "spin_moment_n_m", "form_factor", "blade_area_m2"]
