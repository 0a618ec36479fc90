# A double-winged 3D-printed model seed of Rabault, Fauli & Carlson (PRL 122, 024501, 2019; Fauli, Rabault &
# Carlson, PRE 100, 013108, 2019) dropped in water: the flat-wing seed with the wings 35 deg from the vertical
# (the study's psi = 35 deg, radius of curvature coded 10000 mm = flat). Geometry from the study's own code
# (repository jerabaul29/EffectFoldAngleAutorotatingSeeds at commit 151df28, model/figure_2D_maps.py and
# model/generate_seed_profile.py); the drops are /work/shared/data/rabault_double_wing_seed_drops_summary.csv
# (cases/seed002/rabault_double_wing_seed_drops_summary.csv). The seed is rigid: two wings, the cone held by its
# shape, spinning as one body about its symmetry axis (the mass centre, by symmetry).
model: samara_drop
title: "Rabault double-winged model seed, flat wings at psi = 35 deg, in water"
options:
  planform: rectangular     # the study's wings: constant chord (set_wing_chord(0.015))
  inertia: rod              # not used with coning: held (the seed turns as one body with spin_inertia)
  inflow: dynamic           # [samara-dyn]: v_i' = (dT_BET - F_P dT_MT) / dm_A
  annulus_radius: coned     # the annuli the coned wings sweep
  mass_centre: axis         # two identical wings: the mass centre is on the spin axis
  coning: held              # a rigid printed seed: the cone is its shape
parameters:
  blades:          {value: 2,           source: "Rabault et al. 2019: double-winged seeds (the study's code doubles one wing's force: 'the seed has 2 wings')"}
  mass:            {value: 1.08 g,      assumed: "the drops' mass_g taken as the seed's net loading (weight minus buoyancy over g; the study's own model uses a 1.2 g net loading, 'lead minus buoyancy in water'); the printed body's own net weight is not in the data", range: [0.27 g, 4.8 g]}
  span:            {value: 79.36 mm,    assumed: "root at 4.36 mm along the span (the study's radial offset 2.5 mm = 4.36 mm x cos 55 deg) plus the study's wing length 75 mm (figure_2D_maps.py total_length = 0.075)", range: [75 mm, 82 mm]}
  root_cutout:     {value: 0.05493,     assumed: "4.36 mm / 79.36 mm: the wing starts at the study's radial offset 2.5 mm from the axis (generate_seed_profile.py radial_offset)", range: [0, 0.1]}
  area:            {value: 1.125e-3 m^2, source: "Rabault et al. code: chord 0.015 m (set_wing_chord) x wing length 0.075 m, one wing"}
  held_cone_angle: {value: 55 deg,      source: "Rabault et al.: psi = 35 deg between the wing and the vertical (generate_seed_profile.py angle_base), so 55 deg above the horizontal"}
  roll_angle:      {value: 15 deg,      source: "Rabault et al. code: set_wing_pitch(15), angle of attack = inflow angle - pitch (leading edge down 15 deg; +15 deg of roll here, as the palmatum case's sign test)"}
  profile_drag:    {value: 0.0485,      assumed: "twice the Blasius laminar skin friction, 2 x 1.328 / sqrt(Re), at Re = 3000 (a 15 mm chord at 0.2 m/s in water)", range: [0.02, 0.3]}
  air_density:     {value: 1000 kg/m^3, source: "the study's fluid, water: its code's rho = 1000.0 and nu = 1.0e-6 m^2/s (the parameter is the fluid density)"}
  gravity:         {value: 9.81 m/s^2,  source: "Rabault et al. code: g = 9.81"}
  spin_inertia:    {value: 7.46e-7 kg*m^2, assumed: "the net loading spread as two uniform rods of the tip radius 45.5 mm: m (R cos 55 deg)^2 / 3 (only the transient depends on it; the printed wings' mass is not in the data)", range: [1e-7 kg*m^2, 3e-6 kg*m^2]}
  release:
    spin_rate:     {value: 0 rad/s,     assumed: "dropped from rest", range: [0 rad/s, 2 rad/s]}
    sink_rate:     {value: 0 m/s,       assumed: "dropped from rest", range: [0 m/s, 0.05 m/s]}
numerics:
  method: auto
reference:
  drops:
    source: "cases/seed002/rabault_double_wing_seed_drops_summary.csv, psi = 35 deg, flat (10000 mm), mass 1.08 g: mean of 3 drops (u_mean, 2 pi f_mean)"
    values:
      sink_rate_m_s: 0.09735
      spin_rate_rad_s: 4.1186
