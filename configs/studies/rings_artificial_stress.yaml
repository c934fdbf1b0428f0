# The rubber rings (paper 3.1) with the artificial stress of Eq 19-26 switched off and at three
# coefficients e: without it the rings should show the tensile instability (clumping and
# fracture in tension; the study's pair_strain, the largest strain of a solid's neighbour pair,
# shows a tear as a value of order 1). dx = 1 mm (4,408 particles), 2 ms: 10,000 steps, about
# a minute a variant.
#   hydrosph study configs/studies/rings_artificial_stress.yaml -o runs/rings_as --plot
base: ../rubber_rings.yaml
description: rubber rings with and without artificial stress (Eq 19-26)
set: ["dx=0.001", "time.dt=2e-7", "time.t_end=2e-3", "output.probe_every=1e-5"]
variants:
  no_artificial_stress: {terms.artificial_stress.enabled: false}
  e0.1: {terms.artificial_stress.e: 0.1}
  e0.3: {terms.artificial_stress.e: 0.3}
  e0.5: {terms.artificial_stress.e: 0.5}
