# What KGC (Eq 15-16) and the two parts of CD-FSIT (Eq 27-31) do in the dam break onto an
# elastic plate (paper 3.3, the total-Lagrangian plate), each switched off, at the resolution of
# docs/validation.md (dx = 2 mm, 12,752 particles, 0.3 s: 60,000 steps; 12-25 min a variant with
# one thread).
#   hydrosph study configs/studies/plate_ablation.yaml -o runs/plate_ablation --plot
# Quick look (the plate 3 particles thick): --set dx=0.004
base: ../elastic_plate_impact_tl.yaml
description: KGC and CD-FSIT ablation of the elastic plate, total-Lagrangian solid (Liu, Shao & Li 2013, 3.3)
set: ["time.t_end=0.3"]
variants:
  shipped: {}                                                    # KGC and CD-FSIT on
  no_kgc: {terms.kgc.enabled: false}                             # the plain kernel gradient
  eq11: {terms.continuity.interface_correction: false}           # Eq 11 instead of Eq 31
  no_fs_repulsion: {terms.repulsion.between: [[fluid, wall], [solid, wall]]}  # Eq 27-30 at walls only
  no_fsit:                                                       # both: Eq 11-12 alone
    terms.continuity.interface_correction: false
    terms.repulsion.between: [[fluid, wall], [solid, wall]]
