"""Tiny runs shared by the tests of ``export``, ``plot`` and ``status`` (made once per test
session, in a temporary folder): the rubber rings (solids only, 256 particles, 3 frames), the
elastic plate (water, an elastic plate and walls, 3,627 particles, 3 frames) and the
total-Lagrangian gate bending under the water (3 frames, 4 ms)."""

import atexit
import functools
import shutil
import tempfile
from pathlib import Path

import hydrosph

ROOT = Path(__file__).parent.parent
TINY = {
    "rings": ("configs/rubber_rings.yaml",
              ["dx=0.004", "time.dt=5e-7", "time.t_end=2e-6", "output.every=1e-6"]),
    "plate": ("configs/elastic_plate_impact.yaml",
              ["dx=0.004", "time.t_end=1e-5", "output.every=5e-6", "output.probe_every=5e-6"]),
    # the total-Lagrangian gate under the water's load, 4 ms (800 multi-rate steps)
    "gate_tl": ("configs/elastic_gate_tl_ic.yaml",
                ["dx=0.0025", "time.t_end=4e-3", "output.every=2e-3", "output.probe_every=1e-3"]),
}


@functools.lru_cache(maxsize=None)
def tiny_run(name: str) -> Path:
    """The output file of tiny run ``name`` (do not modify it: copy it first)."""
    folder = Path(tempfile.mkdtemp(prefix=f"hydrosph-{name}-"))
    atexit.register(shutil.rmtree, folder, True)
    config, overrides = TINY[name]
    out = folder / f"{name}.nc"
    hydrosph.run(hydrosph.load_config(ROOT / config, overrides=overrides), out=out,
                 progress=False, unsafe_dx=True).close()   # 2.5 particles across: a tiny run
    return out


def foreign_netcdf(path: Path) -> Path:
    """A netCDF file that is no hydrosph output (no ``config`` attribute)."""
    import netCDF4

    with netCDF4.Dataset(path, "w") as ds:
        ds.createDimension("time", 2)
        ds.createVariable("time", "f8", ("time",))[:] = [0.0, 1.0]
    return path
