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

# threads that wait for work sleep instead of spinning, so runs share a machine (measured in
# docs/performance.md, "Sharing the machine"): numba takes TBB when it is installed (a
# dependency on x86-64 Linux and Windows), else OpenMP, told here to wait passively. A
# threading layer chosen by the user (NUMBA_THREADING_LAYER) is left as it is, with its waiting.
if "NUMBA_THREADING_LAYER" not in _os.environ:
    _os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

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
