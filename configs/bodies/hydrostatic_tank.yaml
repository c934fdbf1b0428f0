# configs/hydrostatic_tank.yaml with its geometry written as `type: bodies` (docs/own-problem.md):
# the same particles, masses, clamps and probes as the `hydrostatic_tank` case plugin builds
# (tests/test_bodies.py checks them bit for bit).
# Still water in a tank: the simplest check of walls (CD-SBT) and the weakly-compressible fluid.
# After settling, the pressure at depth d is rho0 g d (tests/integration/test_water.py: within 3 %).
title: "Hydrostatic tank (water 0.2 m x 0.1 m)"
dx: 0.005
case:
  type: bodies
  bodies:
    water:
      material: water
      shape: {rectangle: [0.0, 0.0, 0.2, 0.1]}
      initial: {hydrostatic: {free_surface: 0.1}}
    walls:
      material: wall
      shape: {walls: {around: {rectangle: [0.0, 0.0, 0.2, 0.15]}, layers: 3, open: [top]}}
gauges:
  centre: {x: 0.1}
materials:
  water: {type: fluid, density: 1000.0, compressibility_modulus: 2.0e+6, viscosity: 1.0e-3}
  wall: {type: wall, density: 1000.0, compressibility_modulus: 2.0e+6}
time:
  dt: 2.0e-5
  t_end: 1.0
output:
  every: 0.05
  probe_every: 0.005
terms:
  kgc: {enabled: true}
  eos: {enabled: true, fluid_min_pressure: 0.0}  # no tension in the water
  density_floor: {enabled: true}              # rho >= rho0 where p = 0 (splash particles)
  continuity: {enabled: true}
  momentum: {enabled: true}
  viscosity: {enabled: true}
  artificial_viscosity: {enabled: true, fluid_alpha: 0.1, fluid_beta: 0.0}
  wall_pressure: {enabled: true}
  repulsion: {enabled: true, between: [[fluid, wall]]}
  gravity: {enabled: true}
