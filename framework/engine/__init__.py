"""The engine: the plan (scheduler), the generated and compiled passes (codegen, passes, jit),
their set-up checks (checks), the threading layer (threads), who hears about compiling
(listening), the neighbour search, the frame schedule and the solids' sub-steps. No physics, no
files: the run wing drives it."""
