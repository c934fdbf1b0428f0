"""A case built in YAML only (issue 21): a still tank with a clamped elastic baffle rising from
its floor, water on both sides, started hydrostatic. After 0.05 s nothing has moved: the
water's speed below 1 % of sqrt(g H), the bottom row's pressure within 1 % of rho g (H - y),
the baffle's tip within 1 % of its thickness of where it started."""

from pathlib import Path

import numpy as np
import pytest

import hydrosph

ROOT = Path(__file__).resolve().parents[2]
G, H, RHO, THICK = 9.81, 0.2, 1000.0, 0.02

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def still(tmp_path_factory):
    out = tmp_path_factory.mktemp("baffle") / "baffle.nc"
    cfg = hydrosph.load_config(ROOT / "configs" / "baffle_tank.yaml")
    ds = hydrosph.run(cfg, out=out, progress=False)
    yield ds
    ds.close()


def test_the_water_stays_still(still):
    last = still.isel(time=-1)
    assert float(last.time) == pytest.approx(0.05, abs=3.5e-5)  # (the step: 3.5e-5 s)
    water = (still.phase == "fluid").values
    speed = np.hypot(*last.velocity.values[water].T)
    assert speed.max() < 0.01 * np.sqrt(G * H)


def test_the_bottom_pressure_is_hydrostatic(still):
    last = still.isel(time=-1)
    x, p = last.position.values, last.pressure.values
    water = (still.phase == "fluid").values
    bottom = water & (x[:, 1] < 0.005) & (np.abs(x[:, 0] - 0.3) > 0.05)
    assert bottom.sum() > 50
    ratio = p[bottom] / (RHO * G * (H - x[bottom, 1]))
    assert abs(ratio.mean() - 1.0) < 0.01


def test_the_baffle_stays_where_it_started(still):
    tip = still.probe_displacement.sel(probe="baffle_tip").values
    assert np.isfinite(tip).all()
    assert np.hypot(*tip.T).max() < 0.01 * THICK
