"""``hydrosph plot OUT.nc -o DIR``: PNG snapshots of the expected size for every field, frame
choice, grid, GIF animation, the von Mises formula, marker size, and the refusals (exit 2)."""

import shutil
import sys

import numpy as np
import pytest
import xarray as xr
from postrun import foreign_netcdf, tiny_run

from hydrosph.cli import main
from hydrosph.errors import InputError
from hydrosph.postprocess import von_mises

PIL = pytest.importorskip("PIL.Image")
pytest.importorskip("matplotlib")


def plot(run, out, *extra):
    return main(["plot", str(run), "-o", str(out), "-q", *extra])


def png_size(path):
    assert path.stat().st_size > 5000
    with PIL.open(path) as im:
        assert im.format == "PNG"
        return im.size


def test_von_mises_of_known_deviators():
    s = 3.0e6
    # uniaxial stress s along x: deviator (2s/3, 0, -s/3), tau_zz = -s/3 -> vM = s
    assert von_mises(np.array([2 * s / 3, 0.0, -s / 3])) == pytest.approx(s)
    # pure shear tau_xy = s -> vM = sqrt(3) s (tau_xy counted twice)
    assert von_mises(np.array([[0.0, s, 0.0]]))[0] == pytest.approx(np.sqrt(3) * s)
    assert von_mises(np.zeros((4, 3))).tolist() == [0.0] * 4


@pytest.mark.parametrize("field, ncbar", [("pressure", 1), ("speed", 1), ("density", 1),
                                          ("von_mises", 2), ("body", 1)])
def test_every_field_on_the_water_case(tmp_path, field, ncbar):
    assert plot(tiny_run("plate"), tmp_path, "--field", field, "--times", "5e-6",
                "--dpi", "100") == 0
    w, h = png_size(tmp_path / f"{field}_00001.png")
    # the map panel: 6 in along the longer side of the particles' extent, the other side to
    # scale; margins 0.95 + 0.1 in, 1.41 in per colour bar, 0.55 + 0.6 in (snapshots.layout)
    from hydrosph.snapshots import extent

    with xr.open_dataset(tiny_run("plate")) as ds:
        x0, x1, y0, y1 = extent(ds, [1])
    pw, ph = 6 * min(1, (x1 - x0) / (y1 - y0)), 6 * min(1, (y1 - y0) / (x1 - x0))
    assert (w, h) == (round(100 * (0.95 + pw + 1.41 * ncbar + 0.1)),
                      round(100 * (0.55 + ph + 0.6)))


def test_default_times_grid_and_rings(tmp_path):
    assert plot(tiny_run("rings"), tmp_path, "--field", "von_mises") == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"von_mises_0000{k}.png"
                                                          for k in range(3)]
    assert plot(tiny_run("rings"), tmp_path, "--field", "body", "--grid") == 0
    w, h = png_size(tmp_path / "body_grid.png")
    w1, h1 = png_size(tmp_path / "von_mises_00000.png")
    assert w > w1 and h > h1                          # 2 x 2 panels (one empty) of 3.6 in


def test_nearest_frames_and_a_time_outside_the_run(tmp_path, capsys):
    assert plot(tiny_run("rings"), tmp_path, "--times", "0.9e-6", "1.2e-6") == 0
    assert [p.name for p in tmp_path.iterdir()] == ["pressure_00001.png"]
    assert plot(tiny_run("rings"), tmp_path / "b", "--times", "1") == 2
    assert "no frame near t = 1 s" in capsys.readouterr().err


def test_existing_files_are_not_replaced_without_overwrite(tmp_path, capsys):
    assert plot(tiny_run("rings"), tmp_path, "--times", "0") == 0
    f = tmp_path / "pressure_00000.png"
    f.write_bytes(b"precious")
    assert plot(tiny_run("rings"), tmp_path, "--times", "0") == 2
    assert "already exists" in capsys.readouterr().err and f.read_bytes() == b"precious"
    assert plot(tiny_run("rings"), tmp_path, "--times", "0", "--overwrite") == 0
    png_size(f)


def test_gif_of_all_frames_and_mp4_without_ffmpeg(tmp_path, capsys, monkeypatch):
    assert plot(tiny_run("plate"), tmp_path, "--field", "von_mises", "--animate") == 0
    with PIL.open(tmp_path / "von_mises.gif") as im:
        assert im.n_frames == 3
    from matplotlib import animation

    monkeypatch.setattr(animation.FFMpegWriter, "isAvailable", classmethod(lambda cls: False))
    assert plot(tiny_run("plate"), tmp_path, "--animate", "mp4") == 2
    assert "needs ffmpeg" in capsys.readouterr().err
    assert not (tmp_path / "pressure.mp4").exists()


def test_marker_is_a_disc_of_area_dx2_at_the_axes_scale():
    from hydrosph import snapshots as sn

    plt = sn.pyplot()
    box = (0.0, 0.4, 0.0, 0.1)
    lay = sn.layout(plt, box, 1, 1, False)
    lay.fig.canvas.draw()
    ext = lay.axes[0].get_window_extent()             # after equal aspect was applied
    assert ext.width * 72 / lay.fig.dpi == pytest.approx(lay.points_per_m * 0.4, rel=1e-3)
    assert ext.height * 72 / lay.fig.dpi == pytest.approx(lay.points_per_m * 0.1, rel=1e-3)
    plt.close("all")
    assert sn.DISC_AREA == pytest.approx(4 / np.pi)


def test_von_mises_needs_an_evolved_solid_stress(tmp_path, capsys):
    with xr.load_dataset(tiny_run("plate")) as ds:
        plan = ds.attrs["plan"]
        assert "tau <- dtau" in plan
        ds.attrs["plan"] = plan.replace(", tau <- dtau", "")   # a total-Lagrangian solid's
        ds.to_netcdf(tmp_path / "tl.nc")
        ds.attrs["plan"] = plan
        ds["phase"][:] = "fluid"
        ds.to_netcdf(tmp_path / "fluid.nc")
    assert plot(tmp_path / "tl.nc", tmp_path / "a", "--field", "von_mises") == 2
    assert "does not integrate the deviatoric stress" in capsys.readouterr().err
    assert plot(tmp_path / "fluid.nc", tmp_path / "b", "--field", "von_mises") == 2
    assert "has none" in capsys.readouterr().err


def test_missing_matplotlib_is_one_clear_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    assert plot(tiny_run("rings"), tmp_path) == 2
    err = capsys.readouterr().err
    assert 'pip install "hydrosph[plot]"' in err and "Traceback" not in err


@pytest.mark.parametrize("case", ["missing", "foreign", "no_frame"])
def test_bad_inputs_exit_2(tmp_path, capsys, case):
    run = {"missing": tmp_path / "nothing.nc",
           "foreign": foreign_netcdf(tmp_path / "foreign.nc")}.get(case)
    if case == "no_frame":
        import netCDF4

        run = tmp_path / "r.nc"
        shutil.copy(tiny_run("rings"), run)
        with netCDF4.Dataset(run, "a") as ds:     # a run killed before its first frame
            ds["frames_written"][...] = 0
    assert plot(run, tmp_path / "out") == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "Traceback" not in err


def test_an_extent_with_no_particle_inside_is_refused(tmp_path, capsys):
    assert plot(tiny_run("rings"), tmp_path / "out", "--extent", "5", "6", "5", "6") == 2
    err = capsys.readouterr().err
    assert err.startswith("error: plot: --extent 5 6 5 6: no particle") and " span x " in err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_pick_frames():
    from hydrosph.snapshots import pick_frames

    times = np.linspace(0, 1, 21)
    assert pick_frames(times) == [0, 4, 8, 12, 16, 20]
    assert pick_frames(times, [0.26, 0.24, 0.99]) == [5, 20]
    with pytest.raises(InputError, match="frames span 0 to 1 s"):
        pick_frames(times, [-0.5])


def test_grid_columns():
    from hydrosph.snapshots import grid_columns

    assert grid_columns(6, 1.7) == 3          # rings: 3 x 2
    assert grid_columns(4, 1.75) == 2         # plate tank: 2 x 2
    assert grid_columns(6, 3.5) == 2          # a long tank: 2 x 3
    assert grid_columns(1, 1.0) == 1
