# What KGC (Eq 15-16) and the two parts of CD-FSIT (Eq 27-31) do in the dam break through an
# elastic gate (paper 3.2), each switched off, at the resolution of docs/validation.md
# (dx = 1 mm, 16,804 particles, 0.2 s: 80,000 steps; 25-40 min a variant with one thread).
#   hydrosph study configs/studies/gate_ablation.yaml -o runs/gate_ablation --plot
# Quick look (the gate 3 particles thick): --set dx=0.00166 --set time.t_end=0.1
base: ../elastic_gate.yaml
description: KGC and CD-FSIT ablation of the elastic gate (Liu, Shao & Li 2013, 3.2)
set: ["time.t_end=0.2"]
variants:
  shipped: {}                                                    # KGC and CD-FSIT on
  no_kgc: {terms.kgc.enabled: false}                             # the plain kernel gradient
  eq11: {terms.continuity.interface_correction: false}           # Eq 11 instead of Eq 31
  no_fs_repulsion: {terms.repulsion.between: [[fluid, wall], [solid, wall]]}  # Eq 27-30 at walls only
  no_fsit:                                                       # both: Eq 11-12 alone
    terms.continuity.interface_correction: false
    terms.repulsion.between: [[fluid, wall], [solid, wall]]
