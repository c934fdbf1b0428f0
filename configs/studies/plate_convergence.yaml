# Convergence of the dam break onto an elastic plate (paper 3.3) with the total-Lagrangian plate
# at three resolutions: the plate 3, 4 and 6 particles thick (dx = 4, 3, 2 mm: refinement
# ratios 1.33 and 1.5, each a whole number of particles across the 12 mm plate; 2 mm is the
# resolution of docs/validation.md). `hydrosph study` adds the observed order, the
# Richardson-extrapolated value and the Grid Convergence Index (Celik et al. 2008) of every
# scalar metric to metrics.md and study.nc. To 0.3 s (the impact and the first peak of the
# tip): 60,000 steps a variant at dt = 5 us; the finest about 15 minutes with one thread.
#   hydrosph study configs/studies/plate_convergence.yaml -o runs/plate_convergence --plot
base: ../elastic_plate_impact_tl.yaml
description: grid convergence of the elastic plate, total-Lagrangian solid
set: ["time.t_end=0.3"]
grid:
  dx: [0.004, 0.003, 0.002]
