# Samara-wing decelerator, Ref. 4 drop test 4, as analysed in [decelerator-FE].
model: decelerator
title: Ref. 4 drop-test article, test 4 ([decelerator-FE] Tables 1-3)
options:
  section.table: tn3361
  cp_law: tn3361
  fabric.membrane: cord_net
  fabric.weights: tributary
  tip_mass.inertia: linear_density
parameters:
  centerbody:
    weight:                            {value: 31.4 lb, source: "[decelerator-FE] Table 1, first row (31.4-lb article)"}
    roll_inertia:                      {value: 0.0461 slug*ft**2, source: "[decelerator-FE] Table 1, first row (31.4-lb article)"}
    pitch_inertia:                     {value: 0.0482 slug*ft**2, source: "[decelerator-FE] Table 1, first row (31.4-lb article)"}
    pitch_inertia_error:               {value: 0, assumed: "Table 1 as given; range: a pendulum measurement of a moment of inertia is good to about 1 % (Table 1's three digits alone: +-0.1 %), and the coning moment depends on the pitch-roll difference, a few per cent of the pitch inertia", range: [-0.01, 0.01]}
    cg_height:                         {value: 3.270 in, source: "[decelerator-FE] Table 1, first row (31.4-lb article), axial c.g. from base"}
    diameter:                          {value: 7.377 in, assumed: "uniform solid cylinder with the mass and both inertias of [decelerator-FE] Table 1, first row (31.4-lb article): d = sqrt(8 I_roll/m); a real, non-uniform body: +-10 %", range: [6.639 in, 8.114 in]}
    length:                            {value: 6.673 in, assumed: "uniform solid cylinder with the mass and both inertias of [decelerator-FE] Table 1, first row (31.4-lb article): L = sqrt(12 (I_pitch/m - d^2/16)); a real, non-uniform body: +-10 %", range: [6.006 in, 7.340 in]}
    axial_force_coefficient:           {value: 0.948, assumed: "flat-faced cylinder in axial flow at L/d = 0.90, Hoerner 'Fluid-Dynamic Drag' (1965) ch. 3 values interpolated (recalled, not checked against the book); base area; range: from L/d = 2 (0.85) to a disk (1.17)", range: [0.80, 1.17]}
    crossflow_drag_coefficient:        {value: 1.2, assumed: "subcritical 2-D cross-flow drag of a circular cylinder, Jorgensen NASA TR R-474 (1977); range: near the drag crisis it falls toward 0.8", range: [0.8, 1.2]}
    crossflow_factor:                  {value: 0.549, assumed: "Jorgensen eta at L/d = 0.90 from the AeroSandbox fit in models/data/jorgensen_eta_vs_fineness.csv (extrapolated below L/d = 1.46)", range: [0.45, 0.65]}
  wing:
    chord:                             {value: 7.2 in, source: "[decelerator-FE] Table 2, test 4"}
    span:                              {value: 21.1 in, source: "[decelerator-FE] Table 2, test 4"}
    attachment_radius:                 {value: 3.688 in, assumed: "wing root on the upper rim: y_w = d/2; range: a fitting's offset either way", range: [3.209 in, 4.205 in]}
    attachment_height:                 {value: 3.403 in, assumed: "wing root on the upper face: z_w = L - c.g. height; range: the face or somewhat below it on the side", range: [2.893 in, 3.607 in]}
  fabric:
    areal_mass:                        {value: 0.05 lb/ft^2, source: "[decelerator-FE] Results of Computations: polyethylene 'approximately 0.05 lb/ft^2'"}
    modulus:                           {value: 2e6 lbf/ft, source: "[decelerator-FE] Results of Computations: 'estimated to be 2e6 lb/ft'"}
    slack_strain_width:                {value: 1e-7, assumed: "smoothing of the tension-only switch, well below the 1e-5..1e-4 equilibrium strains; tests show the result does not depend on it", range: [3e-8, 3e-7]}
    hem_width:                         {value: 0.375 in, assumed: "[decelerator-FE] Formulations: the leading and trailing edges are hemmed; the width is not given: a 3/8-in single-fold hem, about what the seed's equal weights add to the edges at its 5 chord nodes (0.075 c: 0.36-0.54 in); range: a cut or sealed edge to a 3/4-in hem", range: [0 in, 0.75 in]}
    poisson_ratio:                     {value: 0.3, assumed: "fabric.membrane: tension_field; the seed gives none: a typical value for polymer films and woven fabrics under biaxial tension; range: loosely woven cloth to a polyethylene film", range: [0.1, 0.45]}
    shear_modulus_ratio:               {value: 1e-4, assumed: "fabric.membrane: woven; the seed's cord net has no shear stiffness and the seed gives none: the initial in-plane shear rigidity of woven fabrics is 1e-5..1e-3 of their tensile stiffness (Kawabata-type measurements, recalled, not checked); range: none to ten times that", range: [0, 1e-3]}
    compressive_stiffness_ratio:       {value: 1e-6, assumed: "the residual stiffness of a slack cord or a wrinkled or slack membrane (Zhang & Kiendl 2024 keep such a reduction factor); far below the ratio of taut strain (1e-4) to the chord lines' contraction (up to 0.1), so that it carries no load (1e-4 moves test 6's cone by 2 deg); a test shows 0..1e-5 moves spin and sink by under 0.3 % and the cone by under 0.3 deg", range: [0, 1e-5]}
  tip_mass:
    weight:                            {value: 0.282 lb, source: "[decelerator-FE] Table 2, test 4"}
    cg_chord_fraction:                 {value: 35.6 percent, source: "[decelerator-FE] Table 2, test 4"}
    rod_radius:                        {value: 5.326 mm, assumed: "solid steel rod (7850 kg/m^3) as long as the tip chord, radius from its weight; range: brass to a hollow or aluminium rod", range: [4.527 mm, 6.923 mm]}
    crossflow_drag_coefficient:        {value: 0, assumed: "the seed gives the tip rod no aerodynamic load; 1.2 (a circular cylinder in subcritical cross-flow) adds its drag", range: [0, 1.2]}
  inflow:
    thrust_fraction:                   {value: 0.9, source: "[decelerator-FE] Force and Moment Evaluations: 0.9 x total weight"}
    interference_exponent:             {value: 1.7, source: "[decelerator-FE] w_CB/V_s = (R/r)^1.7 (its Ref. 10)"}
    interference_limit:                {value: 1.8, source: "[decelerator-FE] held at its r/R = 1.8 value inboard"}
  air_density:                       {value: 1.225 kg/m^3, assumed: "ISA sea level; the tests' altitude is not given; range: sea level to about 6500 ft, or a cold day", range: [1.00 kg/m^3, 1.25 kg/m^3]}
  gravity:                           {value: 9.80665 m/s^2, assumed: "standard gravity; range: equator to pole", range: [9.780 m/s^2, 9.832 m/s^2]}
  mesh:
    strips:                            {value: 10, source: "[decelerator-FE] Results of Computations: five spanwise by 10 chordwise, 50 nodal masses"}
    chord_nodes:                       {value: 5, source: "[decelerator-FE] Results of Computations: five spanwise by 10 chordwise, 50 nodal masses"}
numerics:
  method: auto
  tolerance: {value: 1e-9, assumed: "forces to 1e-9 of the weight: the cords' stiffness (1e6 lbf/ft) times round-off in the node positions sets the floor"}
reference:
  calculated:
    source: "[decelerator-FE] Table 3, test 4, calculated"
    values: {spin_rate_hz: 9.37, sink_rate_ft_s: 98.3, cone_angle_deg: 20.1}
  measured:
    source: "[decelerator-FE] Table 3, test 4, measured (Ref. 4 drop tests)"
    values: {spin_rate_hz: 9.07, sink_rate_ft_s: 95.4, cone_angle_deg: 28}
