"""``hydrosph plot --deformed SCALE``: the solids drawn at x0 + SCALE (x - x0) over their
undeformed shape, on the total-Lagrangian gate bending under the water; bad SCALE refused
(exit 2)."""

import numpy as np
import pytest
import xarray as xr
from postrun import tiny_run

from hydrosph.cli import main

PIL = pytest.importorskip("PIL.Image")
pytest.importorskip("matplotlib")


def plot(run, out, *extra):
    return main(["plot", str(run), "-o", str(out), "-q", *extra])


def test_the_deformed_shape_of_the_gate_is_drawn_magnified(tmp_path):
    from hydrosph.snapshots import layers

    run = tiny_run("gate_tl")
    assert plot(run, tmp_path, "--deformed", "40", "--times", "4e-3", "--dpi", "80") == 0
    png = tmp_path / "deformed_displacement_00002.png"     # --field: displacement by default
    with PIL.open(png) as im:
        assert im.format == "PNG" and im.size[0] > 300
    assert plot(run, tmp_path, "--deformed", "40", "--field", "von_mises", "--grid") == 0
    assert (tmp_path / "deformed_von_mises_grid.png").stat().st_size > 5000
    with xr.open_dataset(run) as ds:
        dx = float(ds.attrs["dx"])
        gate = ds.phase.values.astype(str) == "solid"
        x0, x = ds.position.isel(time=0).values, ds.position.isel(time=2).values
        u = np.hypot(*(x - x0)[gate].T)
        assert 0.02 * dx < u.max() < 0.5 * dx      # the gate moved, far less than dx
        lys = layers(ds, "von_mises", [2], deformed=40.0)
        shape, outline = lys[-1], lys[-2]
        assert outline.undeformed and np.array_equal(outline.positions(ds, 2), x0[gate])
        drawn = shape.positions(ds, 2)
        np.testing.assert_allclose(drawn, x0[gate] + 40.0 * (x - x0)[gate])
        assert np.hypot(*(drawn - x0[gate]).T).max() > 0.8 * dx   # visible: ~dx and more
        assert shape.frame(ds, 2).max() > 0                         # its von Mises stress


@pytest.mark.parametrize("scale", ["0", "-2", "nan", "inf"])
def test_a_bad_scale_is_refused(tmp_path, capsys, scale):
    assert plot(tiny_run("gate_tl"), tmp_path / "out", "--deformed", scale) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --deformed") and "SCALE > 0, finite" in err
    assert not (tmp_path / "out").exists()


def test_deformed_needs_a_solid(tmp_path, capsys):
    with xr.load_dataset(tiny_run("plate")) as ds:
        ds["phase"][:] = "fluid"
        ds.to_netcdf(tmp_path / "fluid.nc")
    assert plot(tmp_path / "fluid.nc", tmp_path / "out", "--deformed", "10") == 2
    assert "--deformed draws the deformed shape of the solids" in capsys.readouterr().err
