"""The von Mises stress of every solid kind in every output path: a small sheared block of the
paper's solid (Jaumann, stress ``tau``) and of the total-Lagrangian solid (stress from F and
PK1), run, exported (``hydrosph export --vtk``) and plotted (``hydrosph plot --field
von_mises``): the exported value is the von Mises stress of the stress the solid carries, and
not zero."""

import meshio
import numpy as np
import pytest
import xarray as xr

import hydrosph
from hydrosph.cli import main
from hydrosph.postprocess import frame_von_mises
from hydrosph.testing import DX, base_config

SOLIDS = {
    "jaumann": {"eos": {}, "continuity": {}, "momentum": {}, "velocity_gradient": {},
                "jaumann": {}},
    "total_lagrangian": {"eos": {}, "continuity": {}, "total_lagrangian": {}},
}


def sheared_block(n: int = 10) -> hydrosph.Body:
    """A block of material "solid" in simple shear, v_x = 40 s-1 * y: its stress grows at once."""
    g = (np.arange(n) + 0.5) * DX
    X, Y = np.meshgrid(g, g)
    x = np.column_stack([X.ravel(), Y.ravel()])
    v = np.column_stack([40.0 * (x[:, 1] - x[:, 1].mean()), np.zeros(len(x))])
    return hydrosph.Body("block", "solid", x, v)


@pytest.fixture(scope="module", params=list(SOLIDS))
def solid_run(request, tmp_path_factory):
    """(solid kind, output file) of 10 steps of the sheared block, 3 frames."""
    out = tmp_path_factory.mktemp(request.param) / "block.nc"
    fields = ["F", "PK1"] if request.param == "total_lagrangian" else []
    cfg = hydrosph.load_config(base_config(SOLIDS[request.param], time={
        "dt": 1e-5, "t_end": 1e-4}, output={"every": 5e-5, "fields": fields}))
    hydrosph.run(cfg, out=out, bodies=[sheared_block()], progress=False).close()
    return request.param, out


def reference_von_mises(ds, kind: str, k: int) -> np.ndarray:
    """The von Mises stress of the stress the solid carries, from what it integrates (tau) or
    from its deformation (F, PK1: Cauchy sigma = P F^T / J, sigma_zz = lambda tr E / J)."""
    if kind == "jaumann":
        sxx, sxy, syy = np.moveaxis(ds.deviatoric_stress.isel(time=k).values, -1, 0)
        szz = -(sxx + syy)
    else:
        F = ds.F.isel(time=k).values.reshape(-1, 2, 2)
        P = ds.PK1.isel(time=k).values.reshape(-1, 2, 2)
        mat = hydrosph.load_config(base_config({})).materials["solid"]
        lam = mat.density * mat.c0 ** 2 - 2 * mat.shear / 3
        E = 0.5 * (np.einsum("nki,nkj->nij", F, F) - np.eye(2))
        J = np.linalg.det(F)
        sigma = np.einsum("nik,njk->nij", P, F) / J[:, None, None]
        zz = lam * np.trace(E, axis1=1, axis2=2) / J
        mean = (sigma[:, 0, 0] + sigma[:, 1, 1] + zz) / 3
        sxx, sxy, syy, szz = sigma[:, 0, 0] - mean, sigma[:, 0, 1], sigma[:, 1, 1] - mean, zz - mean
    return np.sqrt(1.5 * (sxx ** 2 + syy ** 2 + szz ** 2 + 2 * sxy ** 2))


def test_vtk_von_mises_is_that_of_the_stress_the_solid_carries(solid_run, tmp_path):
    kind, run = solid_run
    assert main(["export", str(run), "--vtk", str(tmp_path / "vtk"), "-q"]) == 0
    with xr.open_dataset(run) as ds:
        for k in range(ds.sizes["time"]):
            vm = meshio.read(tmp_path / "vtk" / f"frame_{k:05d}.vtu").point_data["von_mises"]
            ref = reference_von_mises(ds, kind, k)
            np.testing.assert_allclose(vm, ref, rtol=1e-9, atol=1e-9 * ref.max() + 1e-12)
            np.testing.assert_allclose(frame_von_mises(ds, k), ref, rtol=1e-9,
                                       atol=1e-9 * ref.max() + 1e-12)
        assert ref.max() > 1e3      # the block is loaded: about G * strain = 1e6 Pa * 0.004
        if kind == "total_lagrangian":   # its stress is not tau, which stays zero
            assert not ds.deviatoric_stress.values.any()
            assert "solid_stress" in ds.deviatoric_stress_tl.attrs


def test_plot_draws_the_von_mises_stress_of_either_solid(solid_run, tmp_path):
    pytest.importorskip("matplotlib")
    kind, run = solid_run
    assert main(["plot", str(run), "-o", str(tmp_path), "-q", "--field", "von_mises",
                 "--times", "1e-4", "--dpi", "60"]) == 0
    assert (tmp_path / "von_mises_00002.png").stat().st_size > 2000
