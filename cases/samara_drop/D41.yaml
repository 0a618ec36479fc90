# Mechanical samara D41 of [samara-dyn] Table 2 dropped from rest: the monocopter model's unsteady BEM
# inflow on the controls model's rigid blade. Same numbers and assumptions as cases/samara_controls/D41.yaml.
model: samara_drop
title: "Mechanical samara D41 ([samara-dyn] Table 2), drop from rest"
options:
  planform: samara_flex     # assumed: a samara planform (the [samara-flex] App. B law) scaled to Table 2's span and area
  inertia: rod              # the slides' I_y3y3 = f m R^2 / 3 model (I_x3x3 = 0)
  inflow: dynamic           # [samara-dyn]: v_i' = (dT_BET - F_P dT_MT) / dm_A
  annulus_radius: coned     # the annuli the coned blade sweeps (radius r cos(theta))
  mass_centre: offset       # spin axis through the mass centre, mass_centre_offset R from the blade root
parameters:
  mass:           {value: 0.00526 kg,    source: "[samara-dyn] Table 2, D41: mass"}
  span:           {value: 0.135 m,        source: "[samara-dyn] Table 2, D41: span of wing (taken as the blade length R from its root; the tip is R (1 - mass_centre_offset) from the spin axis)"}
  area:           {value: 1.24e-2 m^2,   source: "[samara-dyn] Table 2, D41: surface area (taken as the planform area of one side)"}
  root_cutout:    {value: 0,             assumed: "the blade's surface starts at its root (the nut end), as the slides' integrals from r0 with the pivot at the root", range: [0, 0.2]}
  pitch_inertia:  {value: 7.65e-6 kg*m^2, source: "[samara-dyn] Table 2, D41: I11 (the in-plane axis across the span)"}
  roll_inertia:   {value: 6.59e-7 kg*m^2, source: "[samara-dyn] Table 2, D41: I22 (the span axis)"}
  normal_inertia: {value: 8.29e-6 kg*m^2, source: "[samara-dyn] Table 2, D41: I33 (the blade normal)"}
  roll_angle:     {value: 0 rad,         assumed: "the slides' negligible roll ([samara-dyn] 'Model limitations': negligible roll angle)", range: [-0.2 rad, 0.2 rad]}
  profile_drag:   {value: 0.027,         assumed: "twice the Blasius laminar skin friction, 2 x 1.328 / sqrt(Re), at Re = 1e4 (the order of a 0.1 m chord at a few m/s)", range: [0.01, 0.3]}
  air_density:    {value: 1.225 kg/m^3,  assumed: "ISA sea level (the slides give none)", range: [1.1 kg/m^3, 1.3 kg/m^3]}
  gravity:        {value: 9.81 m/s^2,    assumed: "standard gravity (the slides give none)", range: [9.78 m/s^2, 9.83 m/s^2]}
  mass_centre_offset: {value: 0.1564, assumed: "two-mass rule: a point mass at the root plus a uniform wing of mass fraction b, with Table 2's I11 = m L^2 (b/3 - b^2/4) about the mass centre (b = 0.313); d / L = b / 2 = 1/3 - sqrt(1/9 - I11/(m L^2))", range: [0.05, 0.25]}
  release:
    cone_angle:   {value: 0 deg,         assumed: "released with the wing level (the slides' rig releases from a tether at a single angle it does not give)", range: [-30 deg, 60 deg]}
    spin_rate:    {value: 0 rad/s,       assumed: "dropped from rest; a hand release may start a slow spin", range: [0 rad/s, 10 rad/s]}
    sink_rate:    {value: 0 m/s,         assumed: "dropped from rest; a hand release may start a slow fall", range: [0 m/s, 0.5 m/s]}
numerics:
  method: auto
