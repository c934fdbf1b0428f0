# The elastic-gate case of configs/elastic_gate.yaml with the total-Lagrangian solid (term
# total_lagrangian; not in Liu, Shao & Li 2013): the gate's stress comes from its deformation
# gradient in the initial configuration instead of the Jaumann rate (Eq 5-7). Everything else -
# geometry, water, walls, CD-FSIT - is the same. The solid-solid pairs of momentum,
# velocity_gradient, jaumann and artificial_stress are replaced by total_lagrangian; fluid-solid
# pairs still use Eq 12 with the gate's pressure. See configs/elastic_plate_impact_tl.yaml.
# With the hourglass control (alpha = 30) the gate's free-free bending frequency is within 1 % of
# a finite-element continuum (docs/validation.md); it then opens 16 % less than the experiment,
# like the coupled solvers with verified structural models.
title: "Dam break through an elastic gate, total-Lagrangian gate (Antoci et al. 2007; Liu, Shao & Li 2013, 3.2)"
dx: 0.001
case:
  type: elastic_gate
  water_width: 0.1
  water_height: 0.14
  gate_height: 0.079
  gate_thickness: 0.005
  gauge_x: 0.05
materials:
  water: {type: fluid, density: 1000.0, compressibility_modulus: 2.0e+6, viscosity: 1.0e-3}
  wall: {type: wall, density: 1000.0, compressibility_modulus: 2.0e+6}
  rubber: {type: elastic_solid, density: 1100.0, bulk_modulus: 2.0e+7, shear_modulus: 4.27e+6}
time:
  dt: 2.5e-6
  t_end: 0.4
output:
  every: 0.01
  probe_every: 5.0e-4
terms:
  # configs/elastic_gate.yaml's terms, with the gate moved by total_lagrangian
  kgc: {enabled: true}
  eos: {enabled: true, fluid_min_pressure: 0.0}  # no tension in the water
  density_floor: {enabled: true}              # rho >= rho0 where p = 0 (splash particles)
  continuity: {enabled: true}                 # Eq 11, Eq 31 across materials (CD-FSIT)
  momentum: {enabled: true, between: [[fluid, fluid], [fluid, solid], [fluid, wall]]}
  total_lagrangian: {enabled: true, hourglass: 30.0}  # solid-solid: F in the initial frame; hourglass control
  viscosity: {enabled: true}
  artificial_viscosity: {enabled: true, alpha: 1.0, beta: 1.0, fluid_alpha: 0.1, fluid_beta: 0.0}
  wall_pressure: {enabled: true}
  repulsion: {enabled: true, between: [[fluid, wall], [fluid, solid], [solid, wall]]}
  gravity: {enabled: true}
