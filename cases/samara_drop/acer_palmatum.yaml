# An Acer palmatum samara dropped from rest: the [samara-dyn] monocopter model (unsteady BEM inflow)
# on the rigid blade of its controls model. Geometry and mass model are those of cases/seed001/acer_palmatum.yaml,
# cited here to the same publication ([samara-flex]); the chord law and the thickness map (mass distribution)
# are read from the seed-001 model itself (planform samara_flex_law, inertia samara_flex_mass).
model: samara_drop
title: Acer palmatum samara, drop from rest ([samara-dyn] unsteady BEM, [samara-flex] geometry)
options:
  planform: samara_flex_law   # [samara-flex] App. B chord law (Fig. 7)
  inertia: samara_flex_mass   # I_y3y3 of the [samara-flex] eqs. 19-21 mass model about the spin axis
  inflow: dynamic             # [samara-dyn]: v_i' = (dT_BET - F_P dT_MT) / dm_A
  annulus_radius: coned       # the annuli the coned blade sweeps (radius r cos(theta))
  mass_centre: offset         # spin axis through the mass centre of the eqs. 19-21 masses: 0.100 R outboard of the
                              # report's centre of rotation (derived in the model, not a case number)
parameters:
  mass:              {value: 0.35 g,       source: "[samara-flex] Table 1; App. B mass = 0.00035 (as cases/seed001/acer_palmatum.yaml)"}
  span:              {value: 36.8 mm,      source: "[samara-flex] Table 1 (radius R); App. B span = 0.0368"}
  root_chord:        {value: 8 mm,         source: "[samara-flex] Table 1; App. B chord_root = 0.008"}
  root_cutout:       {value: 0,            source: "[samara-flex] App. B: the blade elements start at the spin axis (r = 1e-5 m)"}
  seed_arm_fraction: {value: 0.15822,      source: "[samara-flex] eq. 21 (0.15822 R, from Fig. 3)"}
  roll_angle:        {value: 7 deg,        source: "[samara-flex] App. B theta_0 = -7 deg: the chord pitched 7 deg leading edge down, +7 deg of roll here"}
  profile_drag:      {value: 0.059,        assumed: "twice the Blasius laminar skin friction, 2 x 1.328 / sqrt(Re), at Re = 2000 (a 1 cm chord at 3 m/s)", range: [0.02, 0.3]}
  air_density:       {value: 1.225 kg/m^3, source: "[samara-flex] Table 1 (ISA sea level)"}
  gravity:           {value: 9.81 m/s^2,   source: "[samara-flex] Table 1"}
  release:
    cone_angle:      {value: 0 deg,        assumed: "released with the wing level (the slides' rig releases from a tether at a single angle it does not give)", range: [-30 deg, 60 deg]}
    spin_rate:       {value: 0 rad/s,      assumed: "dropped from rest; a hand release may start a slow spin", range: [0 rad/s, 10 rad/s]}
    sink_rate:       {value: 0 m/s,        assumed: "dropped from rest; a hand release may start a slow fall", range: [0 m/s, 0.5 m/s]}
numerics:
  method: auto
reference:
  free_flight:
    source: "Lee, Lee & Sohn (2014), Exp. Fluids 55:1718: free flight of an Acer palmatum samara (a different specimen)"
    values:
      sink_rate_m_s: 1.2
      spin_rate_rad_s: 130.9
      cone_angle_deg: 22
