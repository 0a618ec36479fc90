# Mechanical samara B41 of [samara-dyn] Table 2 ("Physical properties of the mechanical samaras"),
# in the slides' steady controls model. Table 2 gives no chord distribution, pivot or polar: those are
# assumed below, each with its rule and a plausible range.
model: samara_controls
title: "Mechanical samara B41 ([samara-dyn] Table 2), controls model"
options:
  planform: samara_flex     # assumed: a samara planform (the [samara-flex] App. B law) scaled to Table 2's span and area
  inertia: rod              # the slides' I_y3y3 = f m R^2 / 3 model (I_x3x3 = 0); `lamina` uses all three moments
parameters:
  mass:           {value: 0.00526 kg,    source: "[samara-dyn] Table 2, B41: mass"}
  span:           {value: 0.150 m,        source: "[samara-dyn] Table 2, B41: span of wing (taken as the tip radius R from the spin axis)"}
  area:           {value: 1.24e-2 m^2,   source: "[samara-dyn] Table 2, B41: surface area (taken as the planform area of one side)"}
  root_cutout:    {value: 0,             assumed: "the blade spans from the spin axis, as the slides' integrals from r0 with the pivot at the root", range: [0, 0.2]}
  pitch_inertia:  {value: 7.62e-6 kg*m^2, source: "[samara-dyn] Table 2, B41: I11 (the in-plane axis across the span: the large moment)"}
  roll_inertia:   {value: 5.80e-7 kg*m^2, source: "[samara-dyn] Table 2, B41: I22 (the span axis: the small moment)"}
  normal_inertia: {value: 8.18e-6 kg*m^2, source: "[samara-dyn] Table 2, B41: I33 (the blade normal; I33 = I11 + I22 to 0.4 %: a flat lamina)"}
  roll_angle:     {value: 0 rad,         assumed: "the slides' negligible roll ([samara-dyn] 'Model limitations': negligible roll angle)", range: [-0.2 rad, 0.2 rad]}
  profile_drag:   {value: 0.027,         assumed: "twice the Blasius laminar skin friction, 2 x 1.328 / sqrt(Re), at Re = 1e4 (the order of a 0.1 m chord at a few m/s)", range: [0.01, 0.3]}
  air_density:    {value: 1.225 kg/m^3,  assumed: "ISA sea level (the slides give none)", range: [1.1 kg/m^3, 1.3 kg/m^3]}
  gravity:        {value: 9.81 m/s^2,    assumed: "standard gravity (the slides give none)", range: [9.78 m/s^2, 9.83 m/s^2]}
numerics:
  method: auto
reference:
  slides_intrinsic:
    source: "[samara-dyn] 'Intrinsic equilibrium of autorotation': 1/C_L ~ 1.618, so C_L ~ 0.618 (a claim for seeds in general, not for B41)"
    values:
      implied_cl: 0.618
