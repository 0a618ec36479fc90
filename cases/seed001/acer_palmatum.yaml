# Acer palmatum samara with the report's equations 9-24 written dimensionally (U^2, element width dr, exact pi).
model: samara_seed
title: Acer palmatum samara, [samara-flex] eqs. 9-24 written dimensionally (rigid wing)
options:
  formulation: consistent
  flexibility: rigid
parameters:
  mass:                 {value: 0.35 g,       source: "[samara-flex] Table 1; App. B mass = 0.00035"}
  span:                 {value: 36.8 mm,      source: "[samara-flex] Table 1 (radius R); App. B span = 0.0368"}
  root_chord:           {value: 8 mm,         source: "[samara-flex] Table 1; App. B chord_root = 0.008"}
  pitch_angle:          {value: -7 deg,       source: "[samara-flex] App. B theta_0 = -7*3.14/180 (Table 1 prints 7 deg)"}
  lift_slope_2d:        {value: 5.138 /rad,   source: "[samara-flex] App. B Cl_alpha_2d = 5.138 (the text of section 3.3 says 4.9)"}
  edge_correction:      {value: 1.125,        source: "[samara-flex] App. B E = 1.125 (Jones edge correction for aspect ratio 4, Fig. 8)"}
  induced_power_factor: {value: 1.18,         source: "[samara-flex] eq. 31 and App. B k = 1.18"}
  air_density:          {value: 1.225 kg/m^3, source: "[samara-flex] Table 1 (ISA sea level)"}
  gravity:              {value: 9.81 m/s^2,   source: "[samara-flex] Table 1"}
  seed_arm_fraction:    {value: 0.15822,      source: "[samara-flex] eq. 21 (0.15822 R, from Fig. 3)"}
initial_guess:
  descent_velocity: {value: 1 m/s,     source: "[samara-flex] App. B vpasolve start [1 40 0.5 0.1]"}
  spin_rate:        {value: 40 rad/s,  source: "[samara-flex] App. B vpasolve start [1 40 0.5 0.1]"}
  induced_velocity: {value: 0.5 m/s,   source: "[samara-flex] App. B vpasolve start [1 40 0.5 0.1]"}
  cone_angle:       {value: 0.1 rad,   source: "[samara-flex] App. B vpasolve start [1 40 0.5 0.1]"}
numerics:
  method: auto
reference:
  free_flight:
    source: "[samara-flex] section 4.1, citing Lee Sujin et al. (2014): free-fall coning about 19.4 deg, descent about 1.26 m/s (a different specimen)"
    note: "not a target this formulation should meet: a different specimen, and eqs. 9-24 written dimensionally fall about twice as fast as the printed code, whose section loads are far larger (V for V^2, r for dr); see docs/seed001.md, 'Why they differ'"
    values:
      sink_rate_m_s: 1.26
      cone_angle_deg: 19.4
  printed_code:
    source: "[samara-flex] section 4.1, Table 'First iteration results' (the printed code, not this formulation)"
    note: "the printed code's own numbers, dimensional slips included; this formulation is expected to differ (docs/seed001.md)"
    values:
      sink_rate_m_s: 1.402
      spin_rate_rad_s: 30.142
      induced_velocity_m_s: 1.103
      cone_angle_rad: 0.349
