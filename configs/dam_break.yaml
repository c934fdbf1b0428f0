# Dam break in a tank (water and walls only): a water column 0.146 m x 0.292 m collapses in a
# 0.584 m x 0.32 m tank - the elastic-plate case without the plate. The front reaches the right
# wall at ~0.27 s (surge front speed ~2 sqrt(g H) after the first instants).
# Quick preset: --set dx=0.005 --set time.t_end=0.5 (~1,700 water particles).
title: "Dam break (water column 0.146 m x 0.292 m, tank 0.584 m)"
dx: 0.002
case:
  type: dam_break
  water_width: 0.146
  water_height: 0.292
  tank_width: 0.584
  tank_height: 0.32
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
