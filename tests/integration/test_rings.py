"""Coarse rubber-rings runs (dx = 1 mm): the physics of paper section 3.1 and the output contract."""

import numpy as np
import pytest

import hydrosph

RINGS = "configs/rubber_rings.yaml"
RINGS_TL = "configs/rubber_rings_tl.yaml"   # the total-Lagrangian solid (issue 14)


def _coarse(config: str, tmp_path_factory):
    out = tmp_path_factory.mktemp("rings") / "rings.nc"
    cfg = hydrosph.load_config(config, overrides=[
        "dx=0.001", "time.dt=2e-7", "time.t_end=1.6e-3", "output.every=1e-4",
        "output.probe_every=1e-5"])
    return hydrosph.run(cfg, out=out, progress=False)


@pytest.fixture(scope="module")
def coarse(tmp_path_factory):
    ds = _coarse(RINGS, tmp_path_factory)
    yield ds
    ds.close()


@pytest.fixture(scope="module")
def coarse_tl(tmp_path_factory):
    ds = _coarse(RINGS_TL, tmp_path_factory)
    yield ds
    ds.close()


@pytest.fixture(params=["coarse", "coarse_tl"], ids=["updated_lagrangian", "total_lagrangian"])
def either(request):
    """The coarse run of each solid: the paper's (Eq 5-7) and the total-Lagrangian one."""
    return request.getfixturevalue(request.param)


def test_output_contract(coarse):
    ds = coarse
    assert set(ds.dims) >= {"time", "particle", "space", "component", "probe", "probe_time"}
    assert list(ds.space.values) == ["x", "y"]
    assert list(ds.component.values) == ["xx", "xy", "yy"]
    assert list(ds.probe.values) == ["A", "B"]
    assert set(np.unique(ds.body.values)) == {"ring_left", "ring_right"}
    assert set(np.unique(ds.material.values)) == {"rubber"}
    expected = {"position": ("time", "particle", "space"), "velocity": ("time", "particle", "space"),
                "density": ("time", "particle"), "pressure": ("time", "particle"),
                "deviatoric_stress": ("time", "particle", "component"),
                "probe_position": ("probe_time", "probe", "space"),
                "probe_displacement": ("probe_time", "probe", "space")}
    for name, dims in expected.items():
        assert ds[name].dims == dims
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    for name in ds.data_vars:
        assert "long_name" in ds[name].attrs
    assert ds.time.attrs["units"] == "s" and ds.probe_time.attrs["units"] == "s"
    assert ds.sizes["particle"] == 4408              # 2 x 2204 lattice points in the annulus
    for key in ("config", "plan", "terms", "dx", "h", "dt", "hydrosph_version"):
        assert key in ds.attrs
    assert "artificial_stress" in ds.attrs["terms"] and "kgc" in ds.attrs["terms"]
    assert hydrosph.load_config(__import__("yaml").safe_load(ds.attrs["config"])).dx == 0.001
    assert ds.attrs["status"] == "completed"
    assert np.isclose(ds.time.values[-1], 1.6e-3) and ds.sizes["time"] == 17


def test_probes_are_antisymmetric(either):
    d = either.probe_displacement
    a, b = d.sel(probe="A").values, d.sel(probe="B").values
    scale = np.abs(a[:, 0]).max()
    assert scale > 3e-3  # the contact side is pushed in by millimetres
    assert np.abs(a[:, 0] + b[:, 0]).max() < 0.02 * scale
    assert np.abs(a[:, 1] + b[:, 1]).max() < 0.02 * scale


def test_impact_deformation_and_rebound(either):
    ds = either
    left = ds.body.values == "ring_left"
    x = ds.position.values
    width = np.ptp(x[:, left, 0], axis=1)
    height = np.ptp(x[:, left, 1], axis=1)
    assert width.min() < 0.8 * width[0]       # flattened horizontally
    assert height.max() > 1.2 * height[0]     # elongated vertically
    gap = x[:, ~left, 0].min(axis=1) - x[:, left, 0].max(axis=1)
    assert gap.min() < 0.0015                 # contact
    assert gap[-1] > 0.003 and gap[-1] > gap[-3]  # separated again, and still separating
    v = ds.velocity.values
    assert v[-1, left, 0].mean() < -1.0 and v[-1, ~left, 0].mean() > 1.0  # moving apart


def test_total_momentum_stays_zero(either):
    m = either.mass.values
    v = either.velocity.values
    P = (m[None, :, None] * v).sum(axis=1)
    ring_p = m[either.body.values == "ring_left"].sum() * 50.0
    assert np.abs(P).max() < 1e-6 * ring_p


def test_two_identical_runs_are_bit_identical(tmp_path):
    over = ["dx=0.002", "time.dt=2e-7", "time.t_end=4e-5", "output.every=1e-5"]
    ds1 = hydrosph.run(hydrosph.load_config(RINGS, overrides=over), out=tmp_path / "a.nc")
    ds2 = hydrosph.run(hydrosph.load_config(RINGS, overrides=over), out=tmp_path / "b.nc")
    for name in ds1.data_vars:
        if name != "last_update":                      # the wall clock of the last flush
            assert np.array_equal(ds1[name].values, ds2[name].values), name
    ds1.close(), ds2.close()


#: what switching each rings term off must do: run without it, or be refused naming the field
#: left without a producer (the plan's check, before anything runs)
TOGGLES = {
    "kgc": "runs", "continuity": "runs", "momentum": "runs", "artificial_viscosity": "runs",
    "artificial_stress": "runs", "jaumann": "runs",
    "eos": "term 'artificial_stress_tensor' reads field 'p'",
    "velocity_gradient": "term 'jaumann' reads field 'grad_v'",
}


@pytest.mark.parametrize("term, expected", sorted(TOGGLES.items()))
def test_every_term_can_be_toggled_off(term, expected, tmp_path):
    over = ["dx=0.004", "time.dt=2e-7", "time.t_end=2e-6", "output.every=1e-6",
            f"terms.{term}.enabled=false"]
    cfg = hydrosph.load_config(RINGS, overrides=over)
    assert sorted(TOGGLES) == sorted(cfg.listed_terms())     # every term of the config listed
    if expected != "runs":
        with pytest.raises(hydrosph.PlanError) as e:
            hydrosph.run(cfg, out=tmp_path / "t.nc", unsafe_dx=True)
        assert expected in str(e.value) and "disable terms." in str(e.value)
        assert not (tmp_path / "t.nc").exists()
        return
    ds = hydrosph.run(cfg, out=tmp_path / "t.nc", unsafe_dx=True)  # 2.5 across: coarse, fast
    assert term not in ds.attrs["terms"].split(", ")
    assert np.isfinite(ds.position.values).all()
    ds.close()


def test_body_and_material_are_coordinates(coarse):
    assert "body" in coarse.coords and "material" in coarse.coords
    assert coarse.position.sel(particle=0).body.item() == "ring_left"
