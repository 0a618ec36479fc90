"""Samara seed blade-element model of [samara-flex] (seed 001).

Four unknowns (descent velocity V_d, spin rate omega, induced velocity v_i,
coning angle beta) and the four equilibria of [samara-flex] eq. 23:

    momentum_thrust   T - T_m = 0          blade-element thrust = momentum thrust
    weight_support    T - M g = 0          thrust carries the weight
    torque            Q = 0                steady spin
    inplane_force     sum F_cr - F_cT - F_cs = 0   in-plane centrifugal balance

over the 80 blade elements of the report's Appendix B, with its chord law,
its 30 x 80 thickness map (mass distribution, eq. 19) and the normal-force
lift model (eq. 24) with the 3-D lift slope of eq. 25 and the tip loss of
eq. 14. See :mod:`.model` for the two formulations and the flexible
variants; every choice is listed in the README.
"""
from .model import MODEL

__all__ = ["MODEL"]
