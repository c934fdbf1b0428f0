"""hydrosph: composable SPH for hydro-elastic fluid-structure interaction.

Import root mapping: ``hydrosph`` <- framework/, ``hydrosph.plugins`` <- plugins/.

Python API::

    import hydrosph
    cfg = hydrosph.load_config("configs/rubber_rings.yaml", overrides=["dx=0.001"])
    ds = hydrosph.run(cfg, out="rings.nc")          # xarray.Dataset

    # your own particles, same config for everything else (case: null allowed)
    body = hydrosph.Body(name="block", material="rubber", x=xy, v=uv, fixed=mask)
    ds = hydrosph.run(cfg, bodies=[body])
"""

__version__ = "0.1.0"

import os as _os
import sys as _sys

# before netCDF4 (and so HDF5) is imported: the file a run writes is not locked, so another
# process can open the running output (HDF5 reads this once, when the library starts)
#: False when netCDF4 was loaded before hydrosph with HDF5's locking on (runs then warn)
READABLE_WHILE_RUNNING = ("netCDF4" not in _sys.modules
                          or _os.environ.get("HDF5_USE_FILE_LOCKING", "").upper() == "FALSE")
_os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

from .config import load_config  # noqa: E402
from .errors import (ConfigError, HydrosphError, InputError, PlanError, PluginError,  # noqa: E402
                     ResourceError, RunError, RunInterrupted)
from .kinds import Case, Integrator, Kernel, Material  # noqa: E402
from .params import Params  # noqa: E402
from .particles import Body, BodyEstimate, CaseEstimate, CaseGeometry, ProbeRef  # noqa: E402
from .pluginmanager import hookimpl  # noqa: E402
from .output import open_run  # noqa: E402
from .runner import run  # noqa: E402
from .simulation import Simulation  # noqa: E402

__all__ = [
    "Body", "BodyEstimate", "Case", "CaseEstimate", "CaseGeometry", "ConfigError",
    "HydrosphError", "InputError", "Integrator", "Kernel", "Material", "Params", "PlanError",
    "PluginError", "ProbeRef", "ResourceError", "RunError", "RunInterrupted", "Simulation",
    "hookimpl", "load_config", "open_run", "run", "__version__",
]
