# The rubber rings of configs/rubber_rings.yaml with the total-Lagrangian solid (term
# total_lagrangian; not in Liu, Shao & Li 2013): each ring's stress comes from its deformation
# gradient in the initial configuration, Saint Venant-Kirchhoff (S = lambda tr(E) I + 2 mu E,
# E = (F^T F - I) / 2, P = F S: rotations of any size give no stress), with the hourglass control
# (alpha = 30) calibrated on the gate and the plate - the same solid and parameters as
# configs/elastic_gate_tl.yaml and configs/elastic_plate_impact_tl.yaml. total_lagrangian acts
# within a body only; the rings touch through momentum (Eq 12, the pressure from continuity and
# the EOS) between the two bodies, and artificial viscosity damps the contact as in the paper's
# case. Geometry, material, dt: configs/rubber_rings.yaml. docs/rubber-rings.md compares both
# solids. Quick preset: --set dx=0.001 --set time.dt=2e-7 (4,408 particles).
title: "Head-on collision of two rubber rings, total-Lagrangian solid (Liu, Shao & Li 2013, 3.1)"
dx: 0.0005
case:
  type: rubber_rings
  inner_radius: 0.03
  outer_radius: 0.04
  centre_distance: 0.09
  speed: 50.0
  material: rubber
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
output:
  every: 5.0e-5
  probe_every: 1.0e-6
terms:
  eos: {enabled: true}
  continuity: {enabled: true}                 # density, hence the contact pressure
  momentum: {enabled: true, between: [[ring_left, ring_right]]}  # contact between the rings
  total_lagrangian: {enabled: true, hourglass: 30.0}   # within each ring
  artificial_viscosity: {enabled: true, alpha: 1.0, beta: 1.0}
