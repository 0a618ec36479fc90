# Samara-wing decelerator, Ref. 1 subscale wind-tunnel article; the tip c.g. is the swept parameter.
model: decelerator
title: Ref. 1 wind-tunnel article, 4.0 lb ([decelerator-FE] Figs. 8-10)
options:
  section.table: tn3361
  cp_law: tn3361
  fabric.membrane: cord_net
  fabric.weights: tributary
  tip_mass.inertia: linear_density
parameters:
  centerbody:
    weight:                            {value: 4 lb, source: "[decelerator-FE] Results of Computations: Ref. 1 articles"}
    roll_inertia:                      {value: 0.00334 slug*ft**2, source: "[decelerator-FE] Results of Computations: Ref. 1 articles"}
    pitch_inertia:                     {value: 0.00395 slug*ft**2, source: "[decelerator-FE] Results of Computations: Ref. 1 articles"}
    pitch_inertia_error:               {value: 0, assumed: "Table 1 as given; range: a pendulum measurement of a moment of inertia is good to about 1 % (Table 1's three digits alone: +-0.1 %), and the coning moment depends on the pitch-roll difference, a few per cent of the pitch inertia", range: [-0.01, 0.01]}
    cg_height:                         {value: 2.815 in, assumed: "uniform solid cylinder: c.g. at mid-length (the text gives none)", range: [2.533 in, 3.096 in]}
    diameter:                          {value: 5.563 in, assumed: "uniform solid cylinder with the mass and both inertias of [decelerator-FE] Results of Computations: Ref. 1 articles: d = sqrt(8 I_roll/m); a real, non-uniform body: +-10 %", range: [5.007 in, 6.119 in]}
    length:                            {value: 5.629 in, assumed: "uniform solid cylinder with the mass and both inertias of [decelerator-FE] Results of Computations: Ref. 1 articles: L = sqrt(12 (I_pitch/m - d^2/16)); a real, non-uniform body: +-10 %", range: [5.066 in, 6.192 in]}
    axial_force_coefficient:           {value: 0.899, assumed: "flat-faced cylinder in axial flow at L/d = 1.01, Hoerner 'Fluid-Dynamic Drag' (1965) ch. 3 values interpolated (recalled, not checked against the book); base area; range: from L/d = 2 (0.85) to a disk (1.17)", range: [0.80, 1.17]}
    crossflow_drag_coefficient:        {value: 1.2, assumed: "subcritical 2-D cross-flow drag of a circular cylinder, Jorgensen NASA TR R-474 (1977); range: near the drag crisis it falls toward 0.8", range: [0.8, 1.2]}
    crossflow_factor:                  {value: 0.551, assumed: "Jorgensen eta at L/d = 1.01 from the AeroSandbox fit in models/data/jorgensen_eta_vs_fineness.csv (extrapolated below L/d = 1.46)", range: [0.45, 0.65]}
  wing:
    chord:                             {value: 3 in, source: "[decelerator-FE] Results of Computations: Ref. 1 articles"}
    span:                              {value: 5 in, source: "[decelerator-FE] Results of Computations: Ref. 1 articles"}
    attachment_radius:                 {value: 2.782 in, assumed: "wing root on the upper rim: y_w = d/2; range: a fitting's offset either way", range: [2.420 in, 3.171 in]}
    attachment_height:                 {value: 2.815 in, assumed: "wing root on the upper face: z_w = L - c.g. height; range: the face or somewhat below it on the side", range: [2.392 in, 2.984 in]}
  fabric:
    areal_mass:                        {value: 0.2 lb/ft^2, source: "[decelerator-FE] Results of Computations: Ref. 1 articles: Kevlar 'weighing 0.2 lb/ft^2'"}
    modulus:                           {value: 2e6 lbf/ft, source: "[decelerator-FE] Results of Computations: 'estimated to be 2e6 lb/ft'"}
    slack_strain_width:                {value: 1e-7, assumed: "smoothing of the tension-only switch, well below the 1e-5..1e-4 equilibrium strains; tests show the result does not depend on it", range: [3e-8, 3e-7]}
    hem_width:                         {value: 0.375 in, assumed: "[decelerator-FE] Formulations: the leading and trailing edges are hemmed; the width is not given: a 3/8-in single-fold hem, about what the seed's equal weights add to the edges at its 5 chord nodes (0.075 c: 0.36-0.54 in); range: a cut or sealed edge to a 3/4-in hem", range: [0 in, 0.75 in]}
    poisson_ratio:                     {value: 0.3, assumed: "fabric.membrane: tension_field; the seed gives none: a typical value for polymer films and woven fabrics under biaxial tension; range: loosely woven cloth to a polyethylene film", range: [0.1, 0.45]}
    shear_modulus_ratio:               {value: 1e-4, assumed: "fabric.membrane: woven; the seed's cord net has no shear stiffness and the seed gives none: the initial in-plane shear rigidity of woven fabrics is 1e-5..1e-3 of their tensile stiffness (Kawabata-type measurements, recalled, not checked); range: none to ten times that", range: [0, 1e-3]}
    compressive_stiffness_ratio:       {value: 1e-6, assumed: "the residual stiffness of a slack cord or a wrinkled or slack membrane (Zhang & Kiendl 2024 keep such a reduction factor); far below the ratio of taut strain (1e-4) to the chord lines' contraction (up to 0.1), so that it carries no load (1e-4 moves test 6's cone by 2 deg); a test shows 0..1e-5 moves spin and sink by under 0.3 % and the cone by under 0.3 deg", range: [0, 1e-5]}
  tip_mass:
    weight:                            {value: 0.1 lb, source: "[decelerator-FE] Results of Computations: Ref. 1 articles"}
    cg_chord_fraction:                 {value: 35.0 percent, assumed: "the one tip c.g. the text names for Figs. 8-10 (its 35 % point); the figures' other values are not in the text; sweep it with --set; range: the tip c.g.s of Table 2 widened to 30-40 %", range: [30 percent, 40 percent]}
    rod_radius:                        {value: 4.913 mm, assumed: "solid steel rod (7850 kg/m^3) as long as the tip chord, radius from its weight; range: brass to a hollow or aluminium rod", range: [4.176 mm, 6.387 mm]}
    crossflow_drag_coefficient:        {value: 0, assumed: "the seed gives the tip rod no aerodynamic load; 1.2 (a circular cylinder in subcritical cross-flow) adds its drag", range: [0, 1.2]}
  inflow:
    thrust_fraction:                   {value: 0.9, source: "[decelerator-FE] Force and Moment Evaluations: 0.9 x total weight"}
    interference_exponent:             {value: 1.7, source: "[decelerator-FE] w_CB/V_s = (R/r)^1.7 (its Ref. 10)"}
    interference_limit:                {value: 1.8, source: "[decelerator-FE] held at its r/R = 1.8 value inboard"}
  air_density:                       {value: 1.225 kg/m^3, assumed: "ISA sea level; the tests' altitude is not given; range: sea level to about 6500 ft, or a cold day", range: [1.00 kg/m^3, 1.25 kg/m^3]}
  gravity:                           {value: 9.80665 m/s^2, assumed: "standard gravity; range: equator to pole", range: [9.780 m/s^2, 9.832 m/s^2]}
  mesh:
    strips:                            {value: 6, source: "[decelerator-FE] Results of Computations: Ref. 1 articles: six chordwise elements, five spanwise"}
    chord_nodes:                       {value: 5, source: "[decelerator-FE] Results of Computations: Ref. 1 articles: six chordwise elements, five spanwise"}
numerics:
  method: auto
  tolerance: {value: 1e-9, assumed: "forces to 1e-9 of the weight: the cords' stiffness (1e6 lbf/ft) times round-off in the node positions sets the floor"}
