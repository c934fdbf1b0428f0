# configs/dam_break.yaml with its geometry written as `type: bodies` (docs/own-problem.md):
# the same particles, masses, clamps and probes as the `dam_break` case plugin builds
# (tests/test_bodies.py checks them bit for bit).
# Dam break in a tank (water and walls only): a water column 0.146 m x 0.292 m collapses in a
# 0.584 m x 0.32 m tank - the elastic-plate case without the plate. The front reaches the right
# wall at ~0.27 s (surge front speed ~2 sqrt(g H) after the first instants).
# Quick preset: --set dx=0.005 --set time.t_end=0.5 (~1,700 water particles).
title: "Dam break (water column 0.146 m x 0.292 m, tank 0.584 m)"
dx: 0.002
case:
  type: bodies
  bodies:
    water:
      material: water
      shape: {rectangle: [0.0, 0.0, 0.146, 0.292]}
      initial: {hydrostatic: {free_surface: 0.292}}
    walls:
      material: wall
      shape: {walls: {around: {rectangle: [0.0, 0.0, 0.584, 0.32]}, layers: 3, open: [top]}}
gauges:
  left: {x: 0.002}
  middle: {x: 0.292}
materials:
  water: {type: fluid, density: 1000.0, compressibility_modulus: 2.0e+6, viscosity: 1.0e-3}
  wall: {type: wall, density: 1000.0, compressibility_modulus: 2.0e+6}
time:
  dt: 5.0e-6
  t_end: 1.0
output:
  every: 0.02
  probe_every: 1.0e-3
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
