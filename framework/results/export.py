"""ParaView export of a run: ``hydrosph export OUT.nc --vtk DIR``.

The data files are written by `meshio <https://github.com/nschloe/meshio>`_: one VTK XML
unstructured grid (``.vtu``) per exported frame, the particles as points (z = 0) with one
vertex cell each. ``frames.pvd`` is only the list of those files with their simulated times
(a VTK "Collection", built here with :mod:`xml.etree.ElementTree` because meshio has no
``.pvd`` writer); ParaView opens it as a time series. The export is written into
``DIR.partial`` and renamed to ``DIR`` when complete, so ``DIR`` never holds half an export
(a kill midway leaves ``DIR.partial``, which the next export replaces). Files written into DIR:

``frame_NNNNN.vtu``
    frame NNNNN of the netCDF file (its index there, so ``--every 2`` writes 00000, 00002, ...).
    Point data: every per-frame variable under its netCDF name; vectors (dimension ``space``)
    padded to 3 components with z = 0 (``position``, ``velocity``, ...); tensors as one scalar
    array per component, ``deviatoric_stress_xx``, ``deviatoric_stress_xy``,
    ``deviatoric_stress_yy`` (``grad_v_yx`` ...); ``von_mises`` (plane strain, computed by
    :func:`hydrosph.results.postprocess.frame_von_mises` from the stress each solid carries:
    ``deviatoric_stress`` of the paper's solid, ``deviatoric_stress_tl`` of the total-Lagrangian
    one; left out when the run holds neither, e.g. water alone); the static ``mass`` and
    ``fixed``; the integer labels ``body_id``, ``material_id``, ``phase_id`` and ``probe_id``
    (the probe's index, -1 for the other particles). Field data: ``TimeValue`` (ParaView's
    time of a single file) and one one-element integer array per label, ``body:NAME``,
    ``material:NAME``, ``phase:NAME``, ``probe:NAME``, holding its id.
``frames.pvd``
    the time series of the frame files.
``probes_NNNNN.vtu``, ``probes.pvd``
    the probe particles alone at the probe sample nearest each exported frame: points at
    ``probe_position``, point data ``probe_displacement`` (3 components), ``probe_id`` and
    ``particle``. The full probe history (every sample) stays in the netCDF file.
``labels.json``
    the id -> name lists of body, material, phase and probe, the exported frames (file, index,
    time [s]) and the source file. The .pvd files carry the same lists as an XML comment.
"""

from __future__ import annotations

import json
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..errors import InputError
from .postprocess import frame_von_mises, nearest, prepare_dir, run_labels

#: files a previous export wrote (removed first with ``overwrite=True``; nothing else is)
OWN_FILES = ("frame_*.vtu", "probes_*.vtu", "frames.pvd", "probes.pvd", "labels.json")








def pad3(a: np.ndarray) -> np.ndarray:
    """(n, 2) -> (n, 3) with a zero z component (ParaView's vectors have 3)."""
    a = np.asarray(a)
    return np.concatenate([a, np.zeros((a.shape[0], 3 - a.shape[1]), a.dtype)], axis=1)


def frame_variables(ds) -> list[str]:
    """The per-frame particle variables of a run: dims ``(time, particle[, component])``."""
    return [name for name, v in ds.data_vars.items()
            if v.dims[:2] == ("time", "particle") and v.ndim in (2, 3)]


def frame_point_data(ds, k: int) -> dict[str, np.ndarray]:
    """Point data of frame ``k``: vectors padded to 3, tensors one scalar per component,
    ``von_mises`` from the solids' stresses (:func:`~hydrosph.results.postprocess.frame_von_mises`)."""
    out = {}
    for name in frame_variables(ds):
        var = ds[name]
        values = var.isel(time=k).values
        if var.ndim == 2:
            out[name] = values
        elif var.dims[2] == "space":
            out[name] = pad3(values)
        else:
            for j, comp in enumerate(ds[var.dims[2]].values):
                out[f"{name}_{comp}"] = np.ascontiguousarray(values[:, j])
    vm = frame_von_mises(ds, k)
    if vm is not None:
        out["von_mises"] = vm
    return out


def _field_data(labels: dict, t: float) -> ET.Element:
    """VTK ``<FieldData>``: ``TimeValue`` and one integer array per label name (its id)."""
    fd = ET.Element("FieldData")
    arr = ET.SubElement(fd, "DataArray", type="Float64", Name="TimeValue",
                        NumberOfTuples="1", format="ascii")
    arr.text = repr(float(t))
    for kind, (_, names) in labels.items():
        for k, name in enumerate(names):
            arr = ET.SubElement(fd, "DataArray", type="Int32", Name=f"{kind}:{name}",
                                NumberOfTuples="1", format="ascii")
            arr.text = str(k)
    return fd


def write_vtu(path: Path, points: np.ndarray, point_data: dict, field_data: ET.Element) -> None:
    """One ``.vtu`` file by meshio (points, vertex cells, point data), then the field data.

    meshio 5 reads ``<FieldData>`` but does not write it, so the element is inserted into the
    file meshio wrote, right after its ``<UnstructuredGrid>`` tag (VTK's place for it)."""
    import meshio

    n = points.shape[0]
    cells = [("vertex", np.arange(n, dtype=np.int64)[:, None])]
    meshio.write(path, meshio.Mesh(pad3(points), cells, point_data=point_data), "vtu")
    text = path.read_text()
    tag = "<UnstructuredGrid>"
    if tag not in text:  # pragma: no cover - a meshio that writes differently
        raise RuntimeError(f"{path}: no {tag} in the file meshio wrote; cannot add field data")
    path.write_text(text.replace(tag, tag + ET.tostring(field_data, encoding="unicode"), 1))


def write_pvd(path: Path, entries: list[tuple[float, str]], comment: str = "") -> None:
    """A VTK Collection (``.pvd``): the data files with their times, nothing else.

    Parameters
    ----------
    path : path of the ``.pvd`` file.
    entries : (time [s], file name relative to the .pvd) per data file.
    comment : text put in an XML comment (the label lists).
    """
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    if comment:
        root.append(ET.Comment(" " + comment.replace("--", "- -") + " "))
    coll = ET.SubElement(root, "Collection")
    for t, name in entries:
        ET.SubElement(coll, "DataSet", timestep=repr(float(t)), group="", part="0", file=name)
    ET.indent(root)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)




def _write_probes(ds, out: Path, k: int, t: float, labels: dict) -> str | None:
    """``probes_NNNNN.vtu`` for frame ``k``: the probes at the sample nearest ``t``."""
    if not labels["probe"][1] or ds.sizes.get("probe_time", 0) == 0:
        return None
    j = nearest(ds["probe_time"].values, t)
    pos = ds["probe_position"].isel(probe_time=j).values
    data = {"probe_displacement": pad3(ds["probe_displacement"].isel(probe_time=j).values),
            "probe_id": np.arange(pos.shape[0], dtype=np.int32),
            "particle": ds["probe_particle"].values.astype(np.int64)}
    name = f"probes_{k:05d}.vtu"
    fd = _field_data({"probe": labels["probe"]}, t)
    arr = ET.SubElement(fd, "DataArray", type="Float64", Name="probe_time",
                        NumberOfTuples="1", format="ascii")
    arr.text = repr(float(ds["probe_time"].values[j]))
    write_vtu(out / name, pos, data, fd)
    return name


def _clear_own_files(out: Path) -> None:
    for pattern in OWN_FILES:
        for f in out.glob(pattern):
            f.unlink()


def export_vtk(path: str | Path, out_dir: str | Path, every: int = 1, overwrite: bool = False,
               progress=None) -> dict:
    """Write a run as VTK files that ParaView opens (see the module docstring for the files).

    Parameters
    ----------
    path : path
        A run's output (``OUT.nc``, or the ``OUT.nc.partial`` of a running or stopped run:
        the completely written frames), opened with :func:`hydrosph.runs.output.open_run`.
    out_dir : path
        The folder to write into (created); refused when not empty unless ``overwrite``.
    every : int
        Export every ``every``-th frame (the first always).
    overwrite : bool
        Write into a non-empty folder; the files of an earlier export there are removed first.
    progress : callable, optional
        Called as ``progress(done, total, t)`` after each frame.

    Returns
    -------
    dict
        ``{"frames": pvd path, "probes": pvd path or None, "labels": json path, "files": n}``.

    Raises
    ------
    InputError
        Missing or foreign file, a run with no frame, ``every`` < 1, an unusable folder.
    """
    from ..runs.output import open_run

    if int(every) < 1:
        raise InputError(f"export: --every must be a positive integer (got {every})")
    ds = open_run(path)
    try:
        if ds.sizes.get("time", 0) == 0:
            raise InputError(f"{path}: no frame written yet; nothing to export")
        existed = Path(out_dir).exists()
        out = prepare_dir(out_dir, overwrite)
        if not existed:  # (created to check it can be: it appears when the export is whole)
            out.rmdir()
        work = _work_dir(out)
        result = _export_frames(ds, Path(path), work, int(every), progress)
        return _publish(work, out, result)
    finally:
        ds.close()


def _work_dir(out: Path) -> Path:
    """``DIR.partial``, where an export is written before it becomes ``DIR``: a kill or a full
    disk midway leaves the files there (the folder's name says they are incomplete) and ``DIR``
    as it was. What an earlier killed export left there is removed first (only hydrosph's own
    files; a folder holding others is refused)."""
    work = out.with_name(out.name + ".partial")
    if work.exists():
        if not work.is_dir() or any(not any(f.match(p) for p in OWN_FILES)
                                    for f in work.iterdir()):
            raise InputError(f"export: {work}, where the export is written before it is "
                             f"renamed to {out.name}, exists and holds other files; move it "
                             f"away")
        _clear_own_files(work)
    else:
        try:
            work.mkdir()
        except OSError as exc:
            raise InputError(f"export: cannot create {work} ({exc.strerror or exc})") from None
    return work


def _publish(work: Path, out: Path, result: dict) -> dict:
    """Make the complete export in ``work`` the export in ``out``: renamed as a whole when
    ``out`` holds nothing else, else (``--overwrite`` of a folder with other files too) the
    earlier export's files replaced and the new ones moved in, the .pvd lists last."""
    if out.exists():
        _clear_own_files(out)  # (``out`` is empty, or --overwrite was given: prepare_dir)
        if not any(out.iterdir()):
            out.rmdir()
    if not out.exists():
        work.rename(out)
    else:
        files = sorted(work.iterdir(), key=lambda f: f.suffix == ".pvd")
        for f in files:
            os.replace(f, out / f.name)
        work.rmdir()
    return {k: (out / v.name if isinstance(v, Path) else v) for k, v in result.items()}


def _export_frames(ds, source: Path, out: Path, every: int, progress) -> dict:
    labels = run_labels(ds)
    static = {"mass": ds["mass"].values, "fixed": ds["fixed"].values.astype(np.int8),
              **{f"{kind}_id": ids for kind, (ids, _) in labels.items()}}
    times = ds["time"].values
    picks = list(range(0, len(times), every))
    frames, probes = [], []
    for done, k in enumerate(picks, 1):
        t = float(times[k])
        name = f"frame_{k:05d}.vtu"
        data = {**frame_point_data(ds, k), **static}
        write_vtu(out / name, ds["position"].isel(time=k).values, data, _field_data(labels, t))
        frames.append((t, name))
        probe_file = _write_probes(ds, out, k, t, labels)
        if probe_file:
            probes.append((t, probe_file))
        if progress:
            progress(done, len(picks), t)
    names = {kind: list(n) for kind, (_, n) in labels.items()}
    comment = "hydrosph labels (id = index): " + json.dumps(names)
    write_pvd(out / "frames.pvd", frames, comment)
    if probes:
        write_pvd(out / "probes.pvd", probes, comment)
    (out / "labels.json").write_text(json.dumps({
        "source": str(source), "time_units": "s", **names,
        "frames": [{"file": f, "index": k, "time": t} for k, (t, f) in zip(picks, frames)]},
        indent=1) + "\n")
    return {"frames": out / "frames.pvd", "probes": out / "probes.pvd" if probes else None,
            "labels": out / "labels.json", "files": len(frames) + len(probes)}

