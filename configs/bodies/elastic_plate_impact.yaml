# configs/elastic_plate_impact.yaml with its geometry written as `type: bodies` (docs/own-problem.md):
# the same particles, masses, clamps and probes as the `elastic_plate` case plugin builds
# (tests/test_bodies.py checks them bit for bit).
# Dam break onto an elastic plate clamped at its base (Idelsohn et al. 2008 PFEM, after Walhorn):
# Liu, Shao & Li (2013) section 3.3, Fig 9-11. Paper values: water column 0.146 m x 0.292 m;
# plate 0.012 m x 0.08 m, rho0 = 2500, K = 0.33e6 Pa, G = 0.5e6 Pa (E = 1e6, nu = 0); dt = 5e-6 s;
# about 15,000 particles. Tank 0.584 m x 0.32 m, plate centred at x = 0.292 m (the public setup
# named in shared/reference/SOURCES.md). Water as in configs/elastic_gate.yaml (zeta = 2e6 Pa).
# Full resolution dx = 2 mm (plate 6 particles thick, ~12,800 particles). Quick preset:
# --set dx=0.004 --set time.t_end=0.4 (~3,400 particles).
title: "Dam break onto an elastic plate (Idelsohn et al. 2008; Liu, Shao & Li 2013, 3.3)"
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
      # the tank's walls, less the plate's clamp where it goes through the floor
      shape: {subtract: [{walls: {around: {rectangle: [0.0, 0.0, 0.584, 0.32]}, layers: 3,
                                  open: [top]}}, plate]}
    plate:
      material: plate
      shape: {rectangle: [0.286, -0.006, 0.298, 0.08]}   # 0.012 x 0.08 m on the floor
      clamp: {rectangle: [0.286, -0.006, 0.298, 0.0]}    # the 3 rows below the floor
probes:
  plate_tip: {body: plate, near: [0.2915, 0.08]}          # the top row's particle left of x = 0.292
gauges:
  column: {x: 0.1}
materials:
  water: {type: fluid, density: 1000.0, compressibility_modulus: 2.0e+6, viscosity: 1.0e-3}
  wall: {type: wall, density: 1000.0, compressibility_modulus: 2.0e+6}
  plate: {type: elastic_solid, density: 2500.0, bulk_modulus: 0.33e+6, shear_modulus: 0.5e+6}
time:
  dt: 5.0e-6
  t_end: 0.7
output:
  every: 0.01
  probe_every: 5.0e-4
terms:
  # the same term set and coefficients as configs/elastic_gate.yaml
  kgc: {enabled: true}
  eos: {enabled: true, fluid_min_pressure: 0.0}  # no tension in the water
  density_floor: {enabled: true}              # rho >= rho0 where p = 0 (splash particles)
  continuity: {enabled: true}                 # Eq 11, Eq 31 across materials (CD-FSIT)
  momentum: {enabled: true}                   # fluid and solid see each other's stress
  viscosity: {enabled: true}
  velocity_gradient: {enabled: true, on: [solid]}
  jaumann: {enabled: true, on: [solid]}
  artificial_viscosity: {enabled: true, alpha: 1.0, beta: 1.0, fluid_alpha: 0.1, fluid_beta: 0.0}
  artificial_stress: {enabled: true, e: 0.3, q: 4.0, between: [[solid, solid]]}
  wall_pressure: {enabled: true}
  repulsion: {enabled: true, between: [[fluid, wall], [fluid, solid], [solid, wall]]}
  gravity: {enabled: true}
