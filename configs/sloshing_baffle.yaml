# A sloshing tank with an elastic baffle (YAML only, `type: bodies` with a `motion:`; issue 21):
# a closed tank 0.6 m x 0.4 m, water 0.15 m deep, a rubber baffle 0.02 m x 0.1 m clamped in the
# floor at mid-tank; the tank and the baffle's clamp move sideways, d(t) = 0.01 m sin(2 pi t /
# 1.08 s), near the first sloshing mode (omega^2 = g k tanh(k h), k = pi / 0.6 m: T = 1.08 s).
# Coarse (dx = 5 mm, ~4,600 particles): a look at the motion, not a validated result (no
# published data is compared yet; docs/own-problem.md).
title: "Sloshing tank with an elastic baffle (YAML only)"
dx: 0.005
case:
  type: bodies
  bodies:
    water:
      material: water
      shape: {subtract: [{rectangle: [0.0, 0.0, 0.6, 0.15]}, baffle]}
      initial: {hydrostatic: {free_surface: 0.15}}
    tank:
      material: wall
      shape: {subtract: [{walls: {around: {rectangle: [0.0, 0.0, 0.6, 0.4]}, layers: 3}},
                         baffle]}
      motion: {translate: {amplitude: [0.01, 0.0], period: 1.08}}
    baffle:
      material: rubber
      shape: {rectangle: [0.29, -0.015, 0.31, 0.1]}
      clamp: {rectangle: [0.29, -0.015, 0.31, 0.0]}
      motion: {translate: {amplitude: [0.01, 0.0], period: 1.08}}   # its clamp, with the tank
probes:
  baffle_tip: {body: baffle, near: [0.3, 0.1]}
gauges:
  left: {x: 0.02}
  right: {x: 0.58}
materials:
  water: {type: fluid, density: 1000.0, compressibility_modulus: 2.0e+6, viscosity: 1.0e-3}
  wall: {type: wall, density: 1000.0, compressibility_modulus: 2.0e+6}
  rubber: {type: elastic_solid, density: 1100.0, bulk_modulus: 2.0e+7, shear_modulus: 4.27e+6}
time:
  dt: 3.5e-5           # as configs/baffle_tank.yaml (0.83 x the baffle's limit; multirate)
  integrator: multirate
  solid_substeps: 2
  t_end: 3.0
output:
  every: 0.02
  probe_every: 1.0e-3
terms:
  kgc: {enabled: true}
  eos: {enabled: true, fluid_min_pressure: 0.0}
  density_floor: {enabled: true}
  continuity: {enabled: true}
  momentum: {enabled: true}
  viscosity: {enabled: true}
  velocity_gradient: {enabled: true, on: [solid]}
  jaumann: {enabled: true, on: [solid]}
  artificial_viscosity: {enabled: true, alpha: 1.0, beta: 1.0, fluid_alpha: 0.1, fluid_beta: 0.0}
  artificial_stress: {enabled: true, e: 0.3, q: 4.0, between: [[solid, solid]]}
  wall_pressure: {enabled: true}
  repulsion: {enabled: true, between: [[fluid, wall], [fluid, solid], [solid, wall]]}
  gravity: {enabled: true}
