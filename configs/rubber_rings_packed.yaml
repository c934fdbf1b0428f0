# The rubber rings (configs/rubber_rings.yaml) with body-fitted particles: each ring's lattice
# relaxed toward a uniform distribution that follows its circles (`packing:`, docs/own-problem.md;
# the lattice rings against these in docs/validation.md). Quick preset: --set dx=0.001 --set time.dt=2e-7.
# Head-on collision of two rubber rings: Liu, Shao & Li (2013) section 3.1, Fig 2-4.
# Paper values: ri = 0.03 m, ro = 0.04 m, centres 0.09 m apart, +-50 m/s, rho0 = 1010 kg/m3,
# G = 1.6e8 Pa, c0 = 852 m/s, dx = 0.0005 m (17,584 particles), dt = 0.5e-7 s, e = 0.3, q = 4.
# Quick preset: --set dx=0.001 --set time.dt=2e-7 (4,408 particles).
title: "Head-on collision of two rubber rings (Liu, Shao & Li 2013, 3.1)"
dx: 0.0005
case:
  type: bodies
  bodies:
    ring_left:
      material: rubber
      shape: {annulus: {centre: [-0.045, 0.0], inner: 0.03, outer: 0.04}}
      initial: {velocity: [50.0, 0.0]}
      packing: {iterations: 200}   # body-fitted particles (docs/own-problem.md)
    ring_right:
      material: rubber
      shape: {annulus: {centre: [0.045, 0.0], inner: 0.03, outer: 0.04}}
      initial: {velocity: [-50.0, 0.0]}
      packing: {iterations: 200}
probes:
  A: {body: ring_left, near: [-0.005, 0.0]}    # on the centre line, the contact side
  B: {body: ring_right, near: [0.005, 0.0]}
materials:
  rubber:
    type: elastic_solid
    density: 1010.0
    shear_modulus: 1.6e+8
    sound_speed: 852.0
kernel:
  type: cubic_spline
  h_factor: 1.3
time:
  dt: 5.0e-8
  t_end: 2.0e-3
  integrator: leapfrog
output:
  every: 5.0e-5
  probe_every: 1.0e-6
terms:
  # KGC: corrected kinematics (continuity, velocity_gradient) at interior particles (det M >= 0.7),
  # force terms on the plain gradient: the measured defaults that keep the rings intact
  # (docs/physics.md, 'Where KGC is applied'); the paper's literal variant: min_determinant 0.05
  # and `gradient: corrected` on momentum, artificial_viscosity and artificial_stress.
  kgc: {enabled: true, min_determinant: 0.7}
  eos: {enabled: true}
  continuity: {enabled: true}
  momentum: {enabled: true}
  velocity_gradient: {enabled: true}
  jaumann: {enabled: true}
  artificial_viscosity: {enabled: true, alpha: 1.0, beta: 1.0}
  artificial_stress: {enabled: true, e: 0.3, q: 4.0}
