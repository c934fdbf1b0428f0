"""The combined result of a study: the outputs of its variants as one labeled dataset.

:func:`combine` reads each variant's output (:func:`hydrosph.runs.output.open_run`, so the
``<name>.nc.partial`` of a failed or interrupted variant counts with what it wrote), computes the
metrics of ``hydrosph compare`` on it (:func:`hydrosph.results.validation.compare` for a case that
declares reference curves, :func:`hydrosph.results.validation.interface` for every run), puts the probe
and gauge samples of every variant on one common time axis, adds the grid convergence of every
scalar metric (:func:`hydrosph.studies.convergence.convergence`) and writes ``DIR/study.nc``,
``DIR/metrics.md``, ``DIR/metrics.csv`` and, with ``plot=True``, one overlay figure per probe
component and gauge in ``DIR/plots/``. A broken variant (no file, a half-written file, a metric
that cannot be computed) gets NaN where its numbers are missing and a note saying why; it never
stops the others. The layout of ``study.nc`` is described in docs/studies.md ("The combined
result"). This module knows no case, probe or physics.
"""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .convergence import FLAGS, convergence, convergence_table, fmt
from ..errors import InputError
from ..pluginmanager import registry_or_default
from ..runs.runfiles import RunFiles

__all__ = ["COMPARE_METRICS", "INTERFACE_METRICS", "METRICS_CSV", "METRICS_MD", "PLOT_DIR",
           "REFERENCE_VALUES", "STUDY_FILE", "VariantData", "VariantRecord", "combine",
           "common_time", "identical_note", "identical_variants", "metrics_csv",
           "metrics_markdown", "plot_study", "read_variant",
           "reference_key"]

STUDY_FILE, METRICS_MD, METRICS_CSV, PLOT_DIR = "study.nc", "metrics.md", "metrics.csv", "plots"

#: the metrics of :func:`hydrosph.results.validation.metrics` kept per (variant, reference): units, name
COMPARE_METRICS = {
    "peak": ("m", "largest value of the probe's displacement component over the reference's "
                  "time span"),
    "t_peak": ("s", "time of the peak"),
    "peak_error": ("1", "peak / reference peak - 1"),
    "t_peak_error": ("s", "time of the peak minus the reference's"),
    "onset": ("s", "first time |displacement| > 1 mm"),
    "rms": ("m", "root mean square difference from the reference curve at the reference times "
                 "the run covers"),
    "covered": ("1", "fraction of the reference's times the run covers"),
}
#: what :func:`hydrosph.results.validation.metrics` reports of the reference alone: coordinates along
#: ``reference`` (name in study.nc, units, long name)
REFERENCE_VALUES = {
    "ref_peak": ("reference_peak", "m", "peak of the reference curve"),
    "ref_t_peak": ("reference_t_peak", "s", "time of the reference curve's peak"),
    "ref_onset": ("reference_onset", "s", "first time |reference| > 1 mm"),
}
#: the metrics of :func:`hydrosph.results.validation.interface`: units, long name
INTERFACE_METRICS = {
    "min_gap": ("1", "smallest fluid-solid particle distance over the frames, in units of dx"),
    "t_min_gap": ("s", "time of the frame of the smallest fluid-solid distance"),
    "inside": ("1", "most fluid particles closer than 0.5 dx to a solid particle in a frame"),
    "rho_interface": ("1", "time average of the mean rho/rho0 - 1 of the fluid within 1.5 dx "
                           "of the solid"),
    "rho_fluid": ("1", "time average of the mean rho/rho0 - 1 of all fluid"),
    "p_noise_interface": ("Pa", "RMS pressure noise (p minus the least-squares plane of its "
                                "neighbours) of the fluid within 1.5 dx of the solid"),
    "p_noise_fluid": ("Pa", "RMS pressure noise of all fluid"),
    "pair_strain": ("1", "largest strain of the solid's initial nearest and diagonal neighbour "
                         "pairs"),
    "t_pair_strain": ("s", "time of the frame of the largest pair strain"),
}
#: metrics without a grid convergence (a fraction of coverage, a yes/no)
NOT_CONVERGED = ("covered", "target_met")
#: the variables of study.nc that a swept parameter must not be called
RESERVED = {"variant", "time", "probe", "space", "gauge", "reference", "series", "grid",
            "status", "wall_time", "error", "overrides", "output_file", "notes",
            "probe_displacement", "probe_position", "gauge_level", "gauge_x", "probe_samples",
            "probe_interval", "probe_t_end", "target_met", "reference_label", "component",
            "reference_probe", "target", *COMPARE_METRICS, *INTERFACE_METRICS,
            *(v[0] for v in REFERENCE_VALUES.values())}


@dataclass
class VariantRecord:
    """One variant of a study, as the study runner leaves it.

    Attributes
    ----------
    name : str
        Unique label, e.g. ``"no_kgc,dx=0.002"``.
    overrides : list of str
        The ``--set`` strings of this variant (after the study's common ones).
    coords : dict
        One value per swept parameter, the same keys for every variant, e.g.
        ``{"kgc": False, "dx": 0.002}``.
    path : Path
        The variant's output (``DIR/<name>.nc``); may be missing, or only ``<name>.nc.partial``.
    status : str
        ``"completed"``, ``"failed"``, ``"interrupted"`` or ``"not run"``.
    wall_time_s : float or None
        Wall time of the run [s].
    error : str or None
        The one-line error of a failed variant.
    """

    name: str
    overrides: list[str]
    coords: dict[str, object]
    path: Path
    status: str
    wall_time_s: float | None = None
    error: str | None = None


@dataclass
class VariantData:
    """What :func:`read_variant` takes from one output (empty where it has nothing).

    Attributes
    ----------
    file : str
        The file read (``""``: none).
    t : numpy.ndarray
        Probe sample times [s].
    probes, gauges, space : list of str
        The labels of the run's probes, gauges and spatial axes.
    displacement, position : numpy.ndarray
        ``(sample, probe, space)`` [m].
    level : numpy.ndarray
        ``(sample, gauge)`` [m].
    gauge_x : dict
        Position of each gauge [m].
    case : str
        The run's ``case.type``.
    rows : dict
        Per reference key, the row of :func:`hydrosph.results.validation.compare`.
    interface : dict
        :func:`hydrosph.results.validation.interface`.
    notes : list of str
        What could not be read or computed, and why.
    """

    file: str = ""
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    probes: list = field(default_factory=list)
    gauges: list = field(default_factory=list)
    space: list = field(default_factory=list)
    displacement: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)))
    position: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)))
    level: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    gauge_x: dict = field(default_factory=dict)
    case: str = ""
    rows: dict = field(default_factory=dict)
    interface: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)


def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())[:300]


def reference_key(row: dict) -> str:
    """The ``reference`` coordinate of a comparison row: probe, component and curve label (a
    label alone repeats across components)."""
    return f"{row['probe']} {row['component']}: {row['reference']}"


def _read_series(ds, out: VariantData) -> None:
    """The probe and gauge samples of an open output into ``out``."""
    if "probe_time" not in ds.variables:
        out.notes.append("no probe samples (`probe_time`)")
        return
    out.t = np.asarray(ds.probe_time.values, dtype=float)
    out.probes = [str(p) for p in ds.probe.values] if "probe" in ds.coords else []
    out.space = [str(s) for s in ds.space.values] if "space" in ds.coords else []
    shape = (len(out.t), len(out.probes), len(out.space))
    for name in ("displacement", "position"):
        var = f"probe_{name}"
        setattr(out, name, np.asarray(ds[var].values, dtype=float).reshape(shape)
                if var in ds and ds[var].size else np.full(shape, np.nan))
    if "gauge_level" in ds and ds.sizes.get("gauge"):
        out.gauges = [str(g) for g in ds.gauge.values]
        out.level = np.asarray(ds.gauge_level.values, dtype=float)
        if "gauge_x" in ds:
            out.gauge_x = dict(zip(out.gauges, np.asarray(ds.gauge_x.values, dtype=float)))
    else:
        out.level = np.zeros((len(out.t), 0))


def _read_metrics(ds, out: VariantData, registry) -> None:
    """The comparison rows (when the case declares reference curves) and the interface
    metrics of an open output into ``out``; a failure becomes a note."""
    from ..results.references import curves_of
    from ..results.validation import case_type, compare, interface

    reg = registry_or_default(registry)
    try:
        out.case = case_type(ds)
        entry = reg.cases.get(out.case)
        if entry is not None and curves_of(entry.obj):
            out.rows = {reference_key(r): r for r in compare(ds, registry=reg)[1]}
        elif out.case and entry is None:
            out.notes.append(f"compare: case type '{out.case}' is not registered")
    except Exception as exc:  # a broken variant must not stop the study
        out.notes.append(f"compare: {_one_line(exc)}")
    try:
        out.interface = interface(ds, reg)
    except Exception as exc:
        out.notes.append(f"interface: {_one_line(exc)}")


def read_variant(record: VariantRecord, registry=None) -> VariantData:
    """Everything :func:`combine` takes from one variant's output; never raises.

    Parameters
    ----------
    record : VariantRecord
        The variant; its ``path`` or ``path.partial`` is read with
        :func:`hydrosph.runs.output.open_run` (trimmed to what was completely written).
    registry : hydrosph.registry.Registry, optional
        Where the case is looked up (default: the installed plugins).

    Returns
    -------
    VariantData
        Empty (with a note) when there is no readable output.
    """
    from ..runs.output import open_run

    out = VariantData()
    path, partial = Path(record.path), RunFiles(Path(record.path)).partial
    try:
        ds = open_run(path)
    except InputError as exc:
        out.notes.append(f"output: {_one_line(exc)}" if path.exists() or partial.exists()
                         else "no output file")
        return out
    except Exception as exc:
        out.notes.append(f"output: {_one_line(exc)}")
        return out
    try:
        out.file = path.name if path.exists() else partial.name
        _read_series(ds, out)
        _read_metrics(ds, out, registry)
    except Exception as exc:
        out.notes.append(f"output: {_one_line(exc)}")
    finally:
        ds.close()
    return out


def common_time(times: list[np.ndarray]) -> np.ndarray:
    """The common time axis of several sample series.

    From the earliest first sample (0 for every run) to the latest last sample, at the finest
    sampling interval among the series (the median spacing of each); the latest end is
    appended when the step does not divide the span.

    Parameters
    ----------
    times : list of numpy.ndarray
        Each series' increasing sample times [s] (empty ones are ignored).

    Returns
    -------
    numpy.ndarray
        The axis; the union of the times when no series has two samples.
    """
    times = [np.asarray(t, dtype=float) for t in times if len(t)]
    if not times:
        return np.zeros(0)
    start, end = min(t[0] for t in times), max(t[-1] for t in times)
    steps = [float(np.median(np.diff(t))) for t in times if len(t) > 1]
    steps = [s for s in steps if s > 0]
    if not steps:
        return np.unique(np.concatenate(times))
    step = min(steps)
    n = int(np.floor((end - start) / step + 1e-6))
    axis = start + step * np.arange(n + 1)
    if end - axis[-1] > 1e-6 * step:
        axis = np.append(axis, end)
    return axis


def _on_axis(axis: np.ndarray, t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``y`` (sample, ...) sampled at ``t``, linearly interpolated onto ``axis``; NaN outside
    [t first, t last] (to a millionth of the axis step)."""
    out = np.full((len(axis), *y.shape[1:]), np.nan)
    if not len(t) or not len(axis):
        return out
    t, first = np.unique(t, return_index=True)
    y = y[first]
    tol = 1e-6 * (float(np.min(np.diff(axis))) if len(axis) > 1 else 1.0)
    inside = (axis >= t[0] - tol) & (axis <= t[-1] + tol)
    at = np.clip(axis[inside], t[0], t[-1])
    flat = y.reshape(len(t), -1)
    cols = [np.interp(at, t, flat[:, k]) for k in range(flat.shape[1])]
    if cols:
        out[inside] = np.stack(cols, axis=-1).reshape(len(at), *y.shape[1:])
    return out


def _union(lists) -> list:
    return list(dict.fromkeys(x for xs in lists for x in xs))


def _series_variables(reads: list[VariantData]) -> dict:
    """The probe and gauge variables of study.nc, on the common time axis."""
    axis = common_time([r.t for r in reads])
    probes, space = _union(r.probes for r in reads), _union(r.space for r in reads)
    gauges = _union(r.gauges for r in reads)
    nv, nt = len(reads), len(axis)
    disp = np.full((nv, nt, len(probes), len(space)), np.nan)
    pos, level = disp.copy(), np.full((nv, nt, len(gauges)), np.nan)
    for v, r in enumerate(reads):
        ip = [probes.index(p) for p in r.probes]
        js = [space.index(s) for s in r.space]
        for src, dst in ((r.displacement, disp), (r.position, pos)):
            if src.size:
                dst[v][np.ix_(range(nt), ip, js)] = _on_axis(axis, r.t, src)
        if r.level.size:
            level[v][:, [gauges.index(g) for g in r.gauges]] = _on_axis(axis, r.t, r.level)
    how = ("linear interpolation of each variant's probe samples onto a common axis: from the "
           "earliest to the latest sample of all variants at the finest sampling interval "
           "among them; NaN outside each variant's own first and last sample")
    gx = {g: x for r in reads for g, x in r.gauge_x.items()}
    return {
        "coords": {
            "time": ("time", axis, {"units": "s", "long_name": "common time axis of the probe "
                                    "and gauge samples", "comment": how}),
            "probe": ("probe", np.array(probes, dtype=str), {"long_name": "tracked particle name"}),
            "space": ("space", np.array(space, dtype=str), {"long_name": "spatial axis"}),
            "gauge": ("gauge", np.array(gauges, dtype=str),
                      {"long_name": "water-level gauge name"}),
            "gauge_x": ("gauge", [gx.get(g, np.nan) for g in gauges],
                        {"units": "m", "long_name": "horizontal position of the gauge"})},
        "data": {
            "probe_displacement": (("variant", "time", "probe", "space"), disp, {
                "units": "m", "long_name": "probe displacement from its initial position",
                "comment": how}),
            "probe_position": (("variant", "time", "probe", "space"), pos, {
                "units": "m", "long_name": "probe particle position", "comment": how}),
            "gauge_level": (("variant", "time", "gauge"), level, {
                "units": "m", "long_name": "water level at the gauge", "comment": how})},
        "how": how}


def _sampling_variables(reads: list[VariantData]) -> dict:
    """How each variant was sampled before interpolation."""
    n = np.array([len(r.t) for r in reads], dtype=np.int64)
    step = np.array([float(np.median(np.diff(r.t))) if len(r.t) > 1 else np.nan
                     for r in reads])
    end = np.array([float(r.t[-1]) if len(r.t) else np.nan for r in reads])
    return {"probe_samples": ("variant", n, {"units": "1", "long_name": "probe samples the "
                                              "variant wrote"}),
            "probe_interval": ("variant", step, {"units": "s", "long_name": "median interval "
                                                 "of the variant's probe samples"}),
            "probe_t_end": ("variant", end, {"units": "s", "long_name": "time of the variant's "
                                             "last probe sample"})}


def _coord_values(values: list) -> np.ndarray:
    """One swept parameter's values as an array netCDF can hold: booleans stay booleans,
    numbers (with None as NaN) become numbers, anything else becomes text."""
    vals = [v.item() if isinstance(v, np.generic) else v for v in values]
    if all(isinstance(v, bool) for v in vals):
        return np.array(vals, dtype=bool)
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) or v is None for v in vals):
        if all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
            return np.array(vals, dtype=np.int64)
        return np.array([np.nan if v is None else float(v) for v in vals])
    return np.array(["" if v is None else str(v) for v in vals], dtype=object)


def _check_records(records: list[VariantRecord], out_dir: Path) -> list[str]:
    """The swept parameters of the records; a ValueError for what only the caller can fix."""
    if not records:
        raise ValueError("combine: no variants")
    names = [r.name for r in records]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"combine: variant names must be unique; repeated: {', '.join(dup)}")
    params = list(records[0].coords)
    for r in records:
        if list(r.coords) != params:
            raise ValueError(f"combine: variant '{r.name}' has the parameters "
                             f"{sorted(r.coords)}, the first has {sorted(params)}")
        if Path(r.path).resolve() == (out_dir / STUDY_FILE).resolve():
            raise ValueError(f"combine: variant '{r.name}' writes {STUDY_FILE}, the combined "
                             f"result's name; rename the variant")
    bad = sorted(set(params) & RESERVED | {p for p in params if "/" in p or not p
                                           or p.startswith("series_") or p.startswith("grid_")})
    if bad:
        raise ValueError(f"combine: swept parameter(s) {', '.join(bad)} would clash with a "
                         f"variable of {STUDY_FILE}; rename them")
    return params


def _variant_coords(records: list[VariantRecord], params: list[str], refinement: str) -> dict:
    """``variant`` and one coordinate per swept parameter along it."""
    coords = {"variant": ("variant", [r.name for r in records], {"long_name": "variant name"})}
    for p in params:
        attrs = {"long_name": f"swept parameter {p}"}
        if p == refinement:
            attrs.update(units="m", long_name=f"{p}: grid spacing (initial particle spacing)")
        coords[p] = ("variant", _coord_values([r.coords[p] for r in records]), attrs)
    return coords


def _run_variables(records: list[VariantRecord], reads: list[VariantData]) -> dict:
    """Status, wall time, error, overrides, the file read and the notes of each variant."""
    def text(values):
        return np.array(["" if v is None else str(v) for v in values], dtype=object)

    wall = [np.nan if r.wall_time_s is None else float(r.wall_time_s) for r in records]
    return {
        "status": ("variant", text(r.status for r in records),
                   {"long_name": "state of the variant's run: completed, failed, "
                                 "interrupted or not run"}),
        "wall_time": ("variant", np.array(wall), {"units": "s", "long_name": "wall time of "
                                                  "the variant's run"}),
        "error": ("variant", text(None if r.error is None else " ".join(str(r.error).split())
                                  for r in records),
                  {"long_name": "one-line error of a failed variant (empty: none)"}),
        "overrides": ("variant", text("; ".join(r.overrides) for r in records),
                      {"long_name": "the variant's --set overrides, joined by '; '"}),
        "output_file": ("variant", text(d.file for d in reads),
                        {"long_name": "the output file read (empty: none)"}),
        "notes": ("variant", text("; ".join(d.notes) for d in reads),
                  {"long_name": "what could not be read or computed from the variant's "
                                "output, and why (empty: nothing)"}),
    }


def _interface_variables(reads: list[VariantData]) -> dict:
    """One ``(variant,)`` variable per metric of :func:`hydrosph.results.validation.interface`."""
    keys = _union([list(INTERFACE_METRICS)] + [list(r.interface) for r in reads])
    out = {}
    for k in keys:
        units, long_name = INTERFACE_METRICS.get(k, ("unknown", k))
        vals = np.array([float(r.interface.get(k, np.nan)) for r in reads])
        out[k] = ("variant", vals, {"units": units, "long_name": long_name,
                                    "source": "hydrosph.validation.interface"})
    return out


def _reference_coords(reads: list[VariantData], keys: list[str]) -> dict:
    """The coordinates along ``reference``: key, label, component, probe, target and the
    reference's own peak, time of peak and onset (from the first variant that has each)."""
    first = {k: next(r.rows[k] for r in reads if k in r.rows) for k in keys}
    coords = {
        "reference": ("reference", keys, {"long_name": "reference curve: '<probe> "
                                          "<component>: <label>'"}),
        "reference_label": ("reference", [first[k]["reference"] for k in keys],
                            {"long_name": "label of the reference curve"}),
        "component": ("reference", [first[k]["component"] for k in keys],
                      {"long_name": "displacement component the curve compares"}),
        "reference_probe": ("reference", [first[k]["probe"] for k in keys],
                            {"long_name": "probe the curve compares"}),
        "target": ("reference", np.array([bool(first[k]["target"]) for k in keys]),
                   {"long_name": "whether the case's validation targets apply to the curve"}),
    }
    for key, (name, units, long_name) in REFERENCE_VALUES.items():
        coords[name] = ("reference", np.array([float(first[k][key]) for k in keys]),
                        {"units": units, "long_name": long_name})
    return coords


def _compare_variables(reads: list[VariantData]) -> tuple[dict, dict]:
    """(coordinates, variables) of the ``(variant, reference)`` metrics of
    :func:`hydrosph.results.validation.compare`; empty for a case without reference curves."""
    keys = _union(list(r.rows) for r in reads)
    if not keys:
        return {}, {}
    data = {}
    for m, (units, long_name) in COMPARE_METRICS.items():
        vals = np.array([[float(r.rows[k][m]) if k in r.rows else np.nan for k in keys]
                         for r in reads])
        data[m] = (("variant", "reference"), vals, {"units": units, "long_name": long_name,
                                                    "source": "hydrosph.validation.compare"})

    def met(row):
        return np.nan if row.get("pass") is None else float(bool(row["pass"]))

    data["target_met"] = (("variant", "reference"),
                          np.array([[met(r.rows[k]) if k in r.rows else np.nan for k in keys]
                                    for r in reads]),
                          {"units": "1", "long_name": "1 where the run meets the case's "
                                                      "targets, 0 where it misses them, NaN "
                                                      "where they do not apply"})
    return _reference_coords(reads, keys), data


def _dataset(records: list[VariantRecord], reads: list[VariantData], params: list[str],
             refinement: str):
    """The combined dataset, before the convergence variables."""
    import xarray as xr

    from .. import __version__

    series = _series_variables(reads)
    ref_coords, ref_data = _compare_variables(reads)
    coords = {**_variant_coords(records, params, refinement), **series["coords"], **ref_coords}
    iface = _interface_variables(reads)
    data = {**_run_variables(records, reads), **_sampling_variables(reads), **series["data"],
            **iface, **ref_data}
    ds = xr.Dataset(data, coords=coords)
    metrics = [m for m in (*ref_data, *iface) if m not in NOT_CONVERGED]
    ds.attrs.update({
        "title": "hydrosph study", "Conventions": "CF-1.8", "source": f"hydrosph {__version__}",
        "swept_parameters": json.dumps(params), "scalar_metrics": json.dumps(metrics),
        "refinement": refinement, "time_axis": series["how"],
        "cases": ", ".join(sorted({r.case for r in reads if r.case})),
    })
    return ds


def _header(ds, name: str) -> str:
    units = ds[name].attrs.get("units")
    return f"{name} [{units}]" if units not in (None, "1") else name


def _csv_columns(ds) -> list[tuple[str, object]]:
    """(header, values along variant) of every column of metrics.csv."""
    params = json.loads(ds.attrs.get("swept_parameters", "[]"))
    cols = [("variant", ds.variant.values)] + [(p, ds[p].values) for p in params]
    cols += [("status", ds.status.values), ("wall_time_s", ds.wall_time.values),
             ("error", ds.error.values), ("overrides", ds.overrides.values),
             ("output_file", ds.output_file.values), ("notes", ds.notes.values)]
    cols += [(m, ds[m].values) for m in ds.data_vars
             if ds[m].attrs.get("source") == "hydrosph.validation.interface"]
    if "reference" in ds.dims:
        for m in (*COMPARE_METRICS, "target_met"):
            for k, ref in enumerate(ds.reference.values):
                cols.append((f"{m}[{ref}]", ds[m].values[:, k]))
    return cols


def metrics_csv(ds) -> str:
    """metrics.csv: one row per variant; its parameters, status, wall time [s], error,
    overrides, and every metric (``<metric>[<reference>]`` for each reference curve). Numbers
    with 10 significant digits, NaN as an empty cell."""
    def cell(v):
        if isinstance(v, (bool, np.bool_)):
            return str(bool(v))
        if isinstance(v, (float, np.floating)):
            return "" if np.isnan(v) else f"{v:.10g}"
        return str(v)

    cols = _csv_columns(ds)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([h for h, _ in cols])
    for i in range(ds.sizes["variant"]):
        w.writerow([cell(vals[i]) for _, vals in cols])
    return buf.getvalue()


def _md_table(head: list[str], rows: list[list]) -> list[str]:
    clean = [[" ".join(fmt(c).split()).replace("|", "\\|") for c in row] for row in rows]
    return [f"| {' | '.join(head)} |", f"|{'---|' * len(head)}",
            *(f"| {' | '.join(r)} |" for r in clean)]


def _md_variants(ds) -> list[str]:
    params = json.loads(ds.attrs.get("swept_parameters", "[]"))
    head = ["variant", *params, "status", "wall time [s]", "error", "notes"]
    rows = [[v, *(ds[p].values[i] for p in params), ds.status.values[i],
             ds.wall_time.values[i], ds.error.values[i] or "-", ds.notes.values[i] or "-"]
            for i, v in enumerate(ds.variant.values)]
    status = [str(s) for s in ds.status.values]
    counts = ", ".join(f"{status.count(s)} {s}" for s in dict.fromkeys(status))
    return [f"{len(rows)} variants: {counts}.", "", *_md_table(head, rows)]


def _interface_names(ds) -> list[str]:
    return [m for m in ds.data_vars
            if ds[m].attrs.get("source") == "hydrosph.validation.interface"]


def _md_interface(ds) -> list[str]:
    names = _interface_names(ds)
    if not any(np.isfinite(ds[m].values).any() for m in names):
        return ["No interface metrics: no variant has fluid next to a solid body (or none "
                "completed), so there is nothing to measure here."]
    rows = [[v, *(ds[m].values[i] for m in names)] for i, v in enumerate(ds.variant.values)]
    legend = [f"- {m}: {ds[m].attrs['long_name']}" for m in names]
    return [*_md_table(["variant", *(_header(ds, m) for m in names)], rows), "", *legend]


def _ends_early(ds, k: int) -> str | None:
    """A note on the variants that end before reference ``k``'s peak (their peak is the
    peak so far, and a target cannot be judged)."""
    t_peak = float(ds.reference_t_peak.values[k])
    short = [(str(v), float(e)) for v, e in zip(ds.variant.values, ds.probe_t_end.values)
             if e < t_peak]
    if not short:
        return None
    ends = sorted({e for _, e in short})
    when = f"{ends[0]:.3g} s" if len(ends) == 1 else f"{ends[0]:.3g} to {ends[-1]:.3g} s"
    who = "every variant ends" if len(short) == ds.sizes["variant"] else \
        f"{', '.join(v for v, _ in short)} end"
    return (f"Note: {who} at {when}, before this reference's peak at {t_peak:.3g} s: their "
            f"peak is the peak so far and the target is not judged (target_met empty); run to a "
            f"later time.t_end to compare.")


def _md_references(ds) -> list[str]:
    if "reference" not in ds.dims:
        return ["The case declares no reference curves: no comparison metrics."]
    names = [*COMPARE_METRICS, "target_met"]
    out = []
    for k, ref in enumerate(ds.reference.values):
        kind = "target" if bool(ds.target.values[k]) else "comparison"
        out += [f"### {ref} ({kind})", "",
                f"Reference: peak {fmt(ds.reference_peak.values[k])} m at "
                f"{fmt(ds.reference_t_peak.values[k])} s, onset "
                f"{fmt(ds.reference_onset.values[k])} s.", ""]
        rows = [[v, *(ds[m].values[i, k] for m in names)]
                for i, v in enumerate(ds.variant.values)]
        out += [*_md_table(["variant", *(_header(ds, m) for m in names)], rows), ""]
        note = _ends_early(ds, k)
        out += [note, ""] if note else []
    return out


def identical_variants(ds) -> list[list[str]]:
    """Groups of two or more completed variants whose every metric (interface and reference
    comparison) is the same: whatever they switch made no difference by the end of the run.
    Empty when no metric has a value."""
    names = [*_interface_names(ds), *(m for m in COMPARE_METRICS if m in ds)]
    done = [i for i, s in enumerate(ds.status.values) if str(s) == "completed"]
    if not names or not any(np.isfinite(ds[m].values[done]).any() for m in names):
        return []
    groups: dict[bytes, list[str]] = {}
    for i in done:
        key = np.concatenate([np.ravel(ds[m].values[i]) for m in names]).astype(float)
        groups.setdefault(np.where(np.isnan(key), np.inf, key).tobytes(), []).append(
            str(ds.variant.values[i]))
    return [g for g in groups.values() if len(g) > 1]


def identical_note(ds) -> str | None:
    """One line naming the variants that gave identical metrics (None when none did)."""
    groups = identical_variants(ds)
    if not groups:
        return None
    end = np.nanmax(ds.probe_t_end.values) if ds.sizes.get("variant") else float("nan")
    return (f"identical metrics: {'; '.join(' = '.join(g) for g in groups)} - what these "
            f"variants switch made no difference to any metric by t = {end:.3g} s (e.g. the "
            f"bodies have not met yet); run to a later time.t_end to tell them apart")


def metrics_markdown(ds) -> str:
    """metrics.md: the variants, the interface metrics, the comparison with each reference
    curve and the convergence tables of a combined study."""
    conv = convergence_table(ds)
    same = identical_note(ds)
    lines = ["# Study results", "", "## Variants", "", *_md_variants(ds), "",
             *([f"Note: {same}.", ""] if same else []),
             "## Interface and solid (hydrosph.validation.interface)", "", *_md_interface(ds),
             "", "## Reference curves (hydrosph.validation.compare)", "", *_md_references(ds),
             "", "## Convergence (GCI; Celik et al. 2008)", "",
             conv or f"No convergence series: no group of variants that differ only in "
                     f"{ds.attrs.get('refinement', 'dx')} has three or more values of it.", ""]
    return "\n".join(lines)


def _safe(name: str) -> str:
    """A label as a file-name part."""
    import re

    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", str(name)).strip("_") or "unnamed"


def _atomic(path: Path, write) -> Path:
    """Call ``write(tmp)`` on a temporary name next to ``path``, then rename it to ``path``
    (a reader never sees half a file; an earlier file stays until the new one is complete)."""
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _reference_curves(ds, registry=None) -> dict:
    """The reference curves of the study's case by (probe, space label); empty when it has
    one case that declares none, or several cases."""
    from ..results.references import COMPONENTS
    from ..results.validation import references

    cases = [c for c in ds.attrs.get("cases", "").split(", ") if c]
    if len(cases) != 1:
        return {}
    try:
        refs = references(cases[0], registry=registry_or_default(registry))
    except InputError:
        return {}
    space = [str(s) for s in ds.space.values]
    out = {}
    for comp, series in refs.items():
        if COMPONENTS[comp] < len(space):
            for s in series:
                out.setdefault((s.probe, space[COMPONENTS[comp]]), []).append(s)
    return out


def _overlay(path: Path, t, curves: list[tuple[str, np.ndarray]], refs, ylabel: str,
             title: str) -> Path:
    """One overlay figure: each variant's curve [m, drawn in mm] in colour, the reference
    curves in grey (targets as markers), the legend below the axes (never over a curve)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k, s in enumerate(refs):  # grey, told apart by marker and line style
        style = ("o", "s", "^", "D")[k % 4] if s.target else ("-", "--", "-.", ":")[k % 4]
        ax.plot(s.t, 1e3 * s.y, style, color=("0.35", "0.6")[k % 2], ms=3, mfc="none",
                lw=0.9, label=f"reference: {s.label}")
    colors = plt.get_cmap("tab10" if len(curves) <= 10 else "tab20").colors
    for k, (label, y) in enumerate(curves):
        ax.plot(t, 1e3 * y, color=colors[k % len(colors)], ls=("-", "--", ":", "-.")[
            (k // len(colors)) % 4], lw=1.6,
            label=label if np.isfinite(y).any() else f"{label} (no samples)")
    ax.ticklabel_format(axis="x", style="sci", scilimits=(-2, 3))
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.15), frameon=False,
              ncol=2 if len(curves) + len(refs) > 8 else 1)
    fig.tight_layout()
    _atomic(path, lambda tmp: fig.savefig(tmp, format="png", dpi=120, bbox_inches="tight"))
    plt.close(fig)
    return path


def plot_study(ds, out_dir: str | Path, registry=None) -> list[Path]:
    """Overlay plots of a combined study: ``probe_<probe>_<axis>.png`` per probe and spatial
    axis (each variant's displacement, and the case's reference curves of that probe and
    component), ``gauge_<gauge>.png`` per gauge (each variant's water level).

    Parameters
    ----------
    ds : xarray.Dataset
        A combined study (:func:`combine`).
    out_dir : path
        The folder to write into (created).
    registry : hydrosph.registry.Registry, optional
        Where the case's reference curves are looked up (default: the installed plugins).

    Returns
    -------
    list of Path
        The files written.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    refs = _reference_curves(ds, registry) if ds.sizes.get("probe") else {}
    names, t, written = [str(v) for v in ds.variant.values], ds.time.values, []
    for p in ds.probe.values:
        for s in ds.space.values:
            y = ds.probe_displacement.sel(probe=p, space=s).values
            written.append(_overlay(out_dir / f"probe_{_safe(p)}_{_safe(s)}.png", t,
                                    list(zip(names, y)), refs.get((str(p), str(s)), []),
                                    f"displacement {s} of probe {p} [mm]", f"probe {p}"))
    for g in ds.gauge.values:
        y = ds.gauge_level.sel(gauge=g).values
        written.append(_overlay(out_dir / f"gauge_{_safe(g)}.png", t, list(zip(names, y)),
                                [], f"water level at gauge {g} [mm]", f"gauge {g}"))
    return written


def combine(records, out_dir, registry=None, plot: bool = False, refinement: str = "dx"):
    """Combine the outputs of a study's variants into one labeled dataset and its tables.

    Parameters
    ----------
    records : iterable of VariantRecord
        The variants, in study order (unique names, the same parameter keys).
    out_dir : path
        The study's folder: ``study.nc``, ``metrics.md``, ``metrics.csv`` (and ``plots/``)
        are written there, each under a temporary name first, then renamed.
    registry : hydrosph.registry.Registry, optional
        Where cases are looked up (default: the installed plugins).
    plot : bool
        Also write the overlay plots of :func:`plot_study` into ``out_dir/plots``.
    refinement : str
        The parameter that holds the grid spacing, for the convergence analysis.

    Returns
    -------
    xarray.Dataset
        The combined result (docs/studies.md, "The combined result"), as written to study.nc.

    Raises
    ------
    ValueError
        For what only the caller can fix: no records, repeated names, parameter keys that
        differ between variants or clash with a variable, a variant writing ``study.nc``.
        A broken variant never raises: its numbers are NaN and ``notes`` says why.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    records = list(records)
    params = _check_records(records, out_dir)
    reads = [read_variant(r, registry) for r in records]
    ds = _dataset(records, reads, params, refinement)
    conv = convergence(ds, refinement=refinement)
    if conv.sizes:
        ds = ds.assign_coords(conv.coords).assign(conv.data_vars)
        ds.attrs["convergence"] = ("observed order, Richardson extrapolation and GCI_fine "
                                   "(safety factor 1.25) of the three finest completed grids "
                                   "of each series: Celik et al. 2008, J. Fluids Eng. 130, "
                                   "078001; Roache 1994, J. Fluids Eng. 116, 405")
        ds.attrs["convergence_flags"] = json.dumps(FLAGS)
    _atomic(out_dir / STUDY_FILE, lambda tmp: ds.to_netcdf(tmp, engine="netcdf4"))
    _atomic(out_dir / METRICS_MD, lambda tmp: tmp.write_text(metrics_markdown(ds)))
    _atomic(out_dir / METRICS_CSV, lambda tmp: tmp.write_text(metrics_csv(ds)))
    if plot:
        plot_study(ds, out_dir / PLOT_DIR, registry)
    return ds
