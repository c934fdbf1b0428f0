"""The only module that knows netCDF/xarray: the output contract.

Dims: time, particle, space ("x", "y"), component ("xx", "xy", "yy"), probe, probe_time, gauge.
Frames are appended as the run goes to ``OUT.partial`` (valid after every flush; another process
can read it with ``HDF5_USE_FILE_LOCKING=FALSE``), renamed to ``OUT`` at the end; global
attributes carry the resolved config, the plan, the enabled terms, dx, h, dt and the version.
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

import netCDF4
import numpy as np

from .errors import InputError

#: (variable, field, dims, long_name) of the per-frame particle variables
FRAME_VARS = (
    ("position", "x", ("time", "particle", "space"), "particle position"),
    ("velocity", "v", ("time", "particle", "space"), "particle velocity"),
    ("density", "rho", ("time", "particle"), "density"),
    ("pressure", "p", ("time", "particle"), "pressure (Eq 8)"),
    ("deviatoric_stress", "tau", ("time", "particle", "component"), "deviatoric stress tau"),
)


def check_output_path(path: Path, overwrite: bool) -> None:
    """Refuse, before anything runs, to clobber results or write where we cannot."""
    if path.exists() and not overwrite:
        raise InputError(f"output file {path} already exists; choose another -o path or pass "
                         f"--overwrite (overwrite=True) to replace it")
    if path.exists() and path.is_dir():
        raise InputError(f"output path {path} is a directory; give a file name ending in .nc")
    if not path.parent.exists():
        raise InputError(f"output folder {path.parent} does not exist; create it first")


class OutputWriter:
    """Writes a run into a netCDF4 file frame by frame."""

    def __init__(self, path: Path, sim, version: str, dt_label: str):
        self.path = Path(path)
        self.sim = sim
        self.tmp = self.path.with_name(self.path.name + ".partial")
        self.ds = netCDF4.Dataset(self.tmp, "w", format="NETCDF4")
        ds = self.ds
        cat = sim.registry.fields
        prec = "f8" if sim.config.output.precision == "float64" else "f4"
        n = sim.n
        ds.createDimension("time", None)
        ds.createDimension("particle", n)
        ds.createDimension("space", 2)
        ds.createDimension("component", 3)
        ds.createDimension("probe", len(sim.probe_names))
        ds.createDimension("probe_time", None)
        ds.createDimension("gauge", len(sim.gauge_names))

        def var(name, dtype, dims, units, long_name, **kw):
            v = ds.createVariable(name, dtype, dims, **kw)
            if units is not None:
                v.units = units
            v.long_name = long_name
            return v

        var("time", "f8", ("time",), "s", "simulated time")
        var("probe_time", "f8", ("probe_time",), "s", "simulated time of probe samples")
        var("particle", "i8", ("particle",), None, "stable particle id")[:] = np.arange(n)
        sp = var("space", str, ("space",), None, "spatial axis")
        sp[0], sp[1] = "x", "y"
        co = var("component", str, ("component",), None, "symmetric tensor component")
        for k, c in enumerate(("xx", "xy", "yy")):
            co[k] = c
        pr = var("probe", str, ("probe",), None, "tracked particle name")
        for k, name in enumerate(sim.probe_names):
            pr[k] = name
        groups = sim.store.by_id("group")
        body = var("body", str, ("particle",), None, "body the particle belongs to")
        body[:] = np.array([sim.body_names[g] for g in groups], dtype=object)
        mat = var("material", str, ("particle",), None, "material of the particle")
        mat[:] = np.array([sim.material_names[g] for g in groups], dtype=object)
        mass = var("mass", "f8", ("particle",), cat["m"].units, "particle mass")
        mass[:] = sim.store.by_id("m")
        fixed = var("fixed", "i1", ("particle",), "1", "1 for clamped particles")
        fixed[:] = sim.store.by_id("fixed")
        # CF: body and material are auxiliary coordinates of every per-particle variable
        mass.coordinates = fixed.coordinates = "body material"
        ga = var("gauge", str, ("gauge",), None, "water-level gauge name")
        for k, name in enumerate(sim.gauge_names):
            ga[k] = name
        var("gauge_x", "f8", ("gauge",), "m", "horizontal position of the gauge")[:] = sim.gauge_x
        var("gauge_level", "f8", ("probe_time", "gauge"), "m",
            "water level at the gauge (top of the connected fluid column)").coordinates = "gauge_x"
        var("probe_particle", "i8", ("probe",), None, "particle id of each probe")[:] = sim.probe_pids
        self.frame_vars = []
        for name, fld, dims, long_name in FRAME_VARS:
            chunks = [1 if d == "time" else ds.dimensions[d].size for d in dims]
            v = var(name, prec, dims, cat[fld].units, long_name, chunksizes=chunks)
            v.coordinates = "body material"
            self.frame_vars.append((v, fld))
        for name, long_name in (("probe_position", "probe particle position"),
                                ("probe_displacement", "probe displacement from its initial position")):
            var(name, "f8", ("probe_time", "probe", "space"), "m", long_name).coordinates = "probe_particle"
        # global attributes
        cfg = sim.config
        from . import __version__

        ds.title = cfg.title or "hydrosph run"
        ds.Conventions = "CF-1.8"
        ds.source = f"hydrosph {version}"
        ds.hydrosph_version = __version__
        ds.config = cfg.to_yaml()
        ds.plan = sim.plan.explain(sim.integrated_names())
        ds.terms = ", ".join(sim.plan.term_names)
        ds.dx = sim.dx
        ds.h = sim.h
        ds.dt = dt_label
        ds.kernel = cfg.kernel.type
        ds.integrator = cfg.time.integrator
        ds.n_particles = n
        ds.status = "running"
        ds.created = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        ds.sync()
        self.nframe = 0
        self.nprobe = 0

    def write_frame(self, t: float) -> None:
        k = self.nframe
        self.ds["time"][k] = t
        for v, fld in self.frame_vars:
            v[k] = self.sim.store.by_id(fld)
        self.nframe += 1

    def write_probes(self, times: list[float], positions: list[np.ndarray],
                     levels: list[np.ndarray] | None = None) -> None:
        if not times:
            return
        k = self.nprobe
        m = len(times)
        pos = np.asarray(positions)
        x0 = self.sim.x0_by_id[self.sim.probe_pids]
        self.ds["probe_time"][k:k + m] = np.asarray(times)
        if pos.shape[1]:
            self.ds["probe_position"][k:k + m] = pos
            self.ds["probe_displacement"][k:k + m] = pos - x0[None]
        if levels and len(self.sim.gauge_names):
            self.ds["gauge_level"][k:k + m] = np.asarray(levels)
        self.nprobe += m

    def sync(self) -> None:
        self.ds.sync()

    def close(self, status: str, **attrs) -> None:
        self.ds.status = status
        for k, v in attrs.items():
            setattr(self.ds, k, v)
        self.ds.close()
        # a failed run never replaces earlier results: it stays in OUT.partial
        if status == "completed" or not self.path.exists():
            self.tmp.replace(self.path)
            self.final = self.path
        else:
            self.final = self.tmp
