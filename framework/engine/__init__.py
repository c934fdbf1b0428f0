"""The engine: the plan (scheduler), the generated and compiled passes (codegen, passes, jit,
threads), the neighbour search, the frame schedule and the solids' sub-steps. No physics, no
files: the run wing drives it."""
