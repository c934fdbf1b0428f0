"""``hydrosph export OUT.nc --vtk DIR``: VTK files (meshio) and .pvd series that read back equal to
the netCDF frames, label ids, probes, --every, --overwrite and the refusals (exit 2)."""

import json
import os
import shutil
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
import xarray as xr
from postrun import foreign_netcdf, tiny_run

from hydrosph.cli import main
from hydrosph.fields import PHASES
from hydrosph.postprocess import label_ids, von_mises


def pvd_entries(path):
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    return [(float(d.get("timestep")), d.get("file")) for d in root.find("Collection")]


def export(run, out, *extra):
    return main(["export", str(run), "--vtk", str(out), *extra])


@pytest.fixture(scope="module")
def rings_vtk(tmp_path_factory):
    out = tmp_path_factory.mktemp("vtk") / "rings"
    assert export(tiny_run("rings"), out, "-q") == 0
    return out


def test_frames_read_back_equal_to_the_netcdf(rings_vtk):
    with xr.open_dataset(tiny_run("rings")) as ds:
        entries = pvd_entries(rings_vtk / "frames.pvd")
        assert [t for t, _ in entries] == list(ds.time.values)
        for k, (t, name) in enumerate(entries):
            assert name == f"frame_{k:05d}.vtu"
            m = meshio.read(rings_vtk / name)
            pos = ds.position.isel(time=k).values
            np.testing.assert_array_equal(m.points[:, :2], pos)
            assert not m.points[:, 2].any()
            assert m.cells[0].type == "vertex" and len(m.cells[0].data) == ds.sizes["particle"]
            pd = m.point_data
            for name3 in ("position", "velocity"):
                np.testing.assert_array_equal(pd[name3][:, :2], ds[name3].isel(time=k).values)
                assert not pd[name3][:, 2].any()
            for name1 in ("density", "pressure"):
                np.testing.assert_array_equal(pd[name1], ds[name1].isel(time=k).values)
            tau = ds.deviatoric_stress.isel(time=k).values
            for j, comp in enumerate(("xx", "xy", "yy")):
                np.testing.assert_array_equal(pd[f"deviatoric_stress_{comp}"], tau[:, j])
            np.testing.assert_allclose(pd["von_mises"], von_mises(tau))
            np.testing.assert_array_equal(pd["mass"], ds.mass.values)
            assert m.field_data["TimeValue"][0] == t


def test_labels_are_ids_with_their_names_in_field_data_json_and_pvd(rings_vtk):
    m = meshio.read(rings_vtk / "frame_00001.vtu")
    labels = json.loads((rings_vtk / "labels.json").read_text())
    assert labels["body"] == ["ring_left", "ring_right"] and labels["phase"] == ["solid"]
    assert labels["probe"] == ["A", "B"]
    assert [f["index"] for f in labels["frames"]] == [0, 1, 2]
    with xr.open_dataset(tiny_run("rings")) as ds:
        names = np.array(labels["body"])[m.point_data["body_id"]]
        np.testing.assert_array_equal(names, ds.body.values.astype(str))
        for k, name in enumerate(labels["body"]):
            assert m.field_data[f"body:{name}"][0] == k
        probe = m.point_data["probe_id"]
        assert sorted(np.flatnonzero(probe >= 0)) == sorted(ds.probe_particle.values)
        assert probe[int(ds.probe_particle.values[1])] == 1
    assert '"ring_left"' in (rings_vtk / "frames.pvd").read_text()   # the comment


def test_probe_series(rings_vtk):
    entries = pvd_entries(rings_vtk / "probes.pvd")
    assert [f for _, f in entries] == [f"probes_{k:05d}.vtu" for k in range(3)]
    with xr.open_dataset(tiny_run("rings")) as ds:
        for t, name in entries:
            m = meshio.read(rings_vtk / name)
            j = int(np.argmin(abs(ds.probe_time.values - t)))
            np.testing.assert_array_equal(m.points[:, :2], ds.probe_position.values[j])
            np.testing.assert_array_equal(m.point_data["probe_displacement"][:, :2],
                                          ds.probe_displacement.values[j])
            np.testing.assert_array_equal(m.point_data["particle"], ds.probe_particle.values)


def test_water_case_labels_every_and_progress(tmp_path, capsys):
    out = tmp_path / "plate"
    assert export(tiny_run("plate"), out, "--every", "2") == 0
    captured = capsys.readouterr()
    assert "export: 2/2 frames" in captured.err and "frames.pvd" in captured.out
    assert [f for _, f in pvd_entries(out / "frames.pvd")] == ["frame_00000.vtu",
                                                                "frame_00002.vtu"]
    m = meshio.read(out / "frame_00002.vtu")
    labels = json.loads((out / "labels.json").read_text())
    with xr.open_dataset(tiny_run("plate")) as ds:
        phase = ds.phase.values.astype(str)
        assert labels["phase"] == [p for p in PHASES if p in set(phase)]
        np.testing.assert_array_equal(np.array(labels["phase"])[m.point_data["phase_id"]], phase)
        np.testing.assert_array_equal(
            np.array(labels["material"])[m.point_data["material_id"]],
            ds.material.values.astype(str))
        np.testing.assert_array_equal(m.point_data["fixed"], ds.fixed.values)
        np.testing.assert_array_equal(m.point_data["pressure"], ds.pressure.values[2])
    assert labels["material"][:2] == ["water", "wall"]      # the config's order


def test_label_ids_order():
    ids, names = label_ids(["b", "a", "b", "c"], order=["c", "x"])
    assert names == ["c", "b", "a"] and ids.tolist() == [1, 2, 1, 0]


def test_a_partial_output_is_exported(tmp_path):
    shutil.copy(tiny_run("rings"), tmp_path / "r.nc.partial")
    assert export(tmp_path / "r.nc", tmp_path / "vtk", "-q") == 0
    assert len(pvd_entries(tmp_path / "vtk" / "frames.pvd")) == 3


def test_non_empty_folder_refused_then_overwrite(tmp_path, capsys):
    out = tmp_path / "vtk"
    assert export(tiny_run("rings"), out, "-q") == 0
    (out / "notes.txt").write_text("mine")
    before = (out / "frame_00001.vtu").stat().st_mtime_ns
    assert export(tiny_run("rings"), out, "-q") == 2
    err = capsys.readouterr().err
    assert "not empty" in err and "--overwrite" in err and "Traceback" not in err
    assert (out / "frame_00001.vtu").stat().st_mtime_ns == before
    assert export(tiny_run("rings"), out, "-q", "--every", "2", "--overwrite") == 0
    assert not (out / "frame_00001.vtu").exists()      # the earlier export's files went
    assert (out / "notes.txt").read_text() == "mine"    # the user's file stayed


@pytest.mark.parametrize("case", ["missing", "foreign", "dir_is_file", "under_a_file",
                                  "every_0", "not_writable"])
def test_refusals_exit_2_with_one_message(tmp_path, capsys, case):
    run, out = tiny_run("rings"), tmp_path / "vtk"
    extra = []
    if case == "missing":
        run = tmp_path / "nothing.nc"
    elif case == "foreign":
        run = foreign_netcdf(tmp_path / "foreign.nc")
    elif case == "dir_is_file":
        out.write_text("x")
    elif case == "under_a_file":
        (tmp_path / "f").write_text("x")
        out = tmp_path / "f" / "vtk"
    elif case == "every_0":
        extra = ["--every", "0"]
    elif case == "not_writable":
        if os.geteuid() == 0:
            pytest.skip("root writes anywhere")
        out.mkdir()
        out.chmod(0o500)
    assert export(run, out, "-q", *extra) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err
    expected = {"missing": "no such file", "foreign": "not a hydrosph output",
                "dir_is_file": "is a file", "under_a_file": "cannot create",
                "every_0": "--every", "not_writable": "not writable"}[case]
    assert expected in err
