"""Reading a run's output: comparison with reference data (validation, references), pictures
(snapshots), ParaView files (export) and what they share (postprocess)."""
