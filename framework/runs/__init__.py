"""One run: set-up (preflight, bodies, particles, selections), the simulation and its time loop
(runner), its files (output, checkpoint, runfiles), probes and blow-up checks (diagnostics),
progress and status."""
