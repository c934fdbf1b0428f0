"""Coarse water runs: hydrostatic tank, a jet against a wall, and the elastic gate (paper 3.2)."""

from pathlib import Path

import numpy as np
import pytest

import hydrosph
from hydrosph.plugins.cases.tanks import block, tank_walls
from hydrosph.validation import references

ROOT = Path(__file__).resolve().parents[2]
WATER = {"type": "fluid", "density": 1000.0, "compressibility_modulus": 2.0e6, "viscosity": 1e-3}
WALL = {"type": "wall", "density": 1000.0, "compressibility_modulus": 2.0e6}


@pytest.fixture(scope="module")
def tank(tmp_path_factory):
    out = tmp_path_factory.mktemp("tank") / "tank.nc"
    cfg = hydrosph.load_config(ROOT / "configs/hydrostatic_tank.yaml", overrides=[
        "dx=0.01", "time.dt=4e-5", "time.t_end=0.4", "output.every=0.1",
        "output.probe_every=0.01"])
    ds = hydrosph.run(cfg, out=out, progress=False)
    yield ds
    ds.close()


def test_hydrostatic_pressure_within_3_percent(tank):
    last = tank.isel(time=-1)
    water = (last.material == "water").values
    y = last.position.values[water, 1]
    p = last.pressure.values[water]
    depth = 0.1 - y
    deep = depth > 0.03   # below the free-surface rows
    ratio = p[deep] / (1000.0 * 9.81 * depth[deep])
    assert abs(np.median(ratio) - 1.0) < 0.03
    # pressure increases linearly with depth: least-squares slope = rho g within 3 %
    slope = np.polyfit(depth[deep], p[deep], 1)[0]
    assert abs(slope / 9810.0 - 1.0) < 0.03


def test_hydrostatic_tank_keeps_every_particle_and_settles(tank):
    x = tank.position.values[:, (tank.material == "water").values]
    assert x[..., 0].min() > 0 and x[..., 0].max() < 0.2 and x[..., 1].min() > 0
    v = tank.velocity.isel(time=-1).values[(tank.material == "water").values]
    assert np.abs(v).max() < 0.02      # [m/s], vs sqrt(g h) = 1 m/s
    level = tank.gauge_level.sel(gauge="centre").values
    assert np.all(np.abs(level - 0.1) < 0.01)


def test_gauge_output_contract(tank):
    assert tank.gauge_level.dims == ("probe_time", "gauge")
    assert tank.gauge_level.attrs["units"] == "m"
    assert float(tank.gauge_x.sel(gauge="centre")) == pytest.approx(0.1)
    assert set(np.unique(tank.material.values)) == {"water", "wall"}


def test_jet_against_a_wall_leaks_nothing(tmp_path):
    """A water block thrown at 4 m/s against a wall (no gravity): nothing crosses it.

    The impact (water hammer, ~rho c0 v = 0.18 MPa) sends a sheet up the wall; the wall is
    tall enough that it cannot go over the top in the time simulated."""
    dx = 0.005
    water = block(0.05, 0.1, 0.02, 0.07, dx)
    walls = tank_walls(0.15, 0.4, dx, 3)
    v = np.tile([4.0, 0.0], (len(water), 1))
    cfg = hydrosph.load_config({
        "dx": dx, "materials": {"water": WATER, "wall": WALL},
        "time": {"dt": 2e-5, "t_end": 0.04}, "output": {"every": 0.005},
        "gauges": {"at_wall": {"x": 0.145}},
        "terms": {"kgc": {}, "eos": {}, "continuity": {}, "momentum": {},
                  "artificial_viscosity": {"fluid_alpha": 0.1, "fluid_beta": 0.0},
                  "wall_pressure": {}, "repulsion": {"between": [["fluid", "wall"]]}}})
    bodies = [hydrosph.Body("water", "water", water, v),
              hydrosph.Body("walls", "wall", walls, fixed=np.ones(len(walls), bool))]
    ds = hydrosph.run(cfg, out=tmp_path / "jet.nc", bodies=bodies, progress=False)
    x = ds.position.values[:, (ds.material == "water").values]
    assert x[..., 0].max() > 0.15 - 2 * dx          # it did reach the wall
    assert x[..., 0].max() < 0.15                    # and stayed inside
    assert x[..., 1].min() > 0.0
    assert x[-1, :, 1].max() > 0.1                   # the sheet ran up the wall
    level = ds.gauge_level.sel(gauge="at_wall").values
    assert np.isnan(level[0]) and level[-1] > 0.07   # dry at first, then the run-up
    ds.close()


@pytest.fixture(scope="module")
def gate(tmp_path_factory):
    out = tmp_path_factory.mktemp("gate") / "gate.nc"
    cfg = hydrosph.load_config(ROOT / "configs/elastic_gate.yaml", overrides=[
        "dx=0.0025", "time.t_end=0.06", "output.every=0.02", "output.probe_every=0.002"])
    ds = hydrosph.run(cfg, out=out, progress=False, unsafe_dx=True)  # gate 2 particles thick
    yield ds
    ds.close()


def test_coarse_gate_opens_like_the_experiment(gate):
    d = gate.probe_displacement.sel(probe="gate_tip")
    t = gate.probe_time.values
    dx_tip, dy_tip = d.values[:, 0], d.values[:, 1]
    assert dx_tip[-1] > 0.005 and dy_tip[-1] > 0      # opens downstream, the tip rises
    assert np.all(np.diff(dx_tip[t > 0.01]) > 0)       # steadily while the tank empties
    exp = references("elastic_gate")["dx"][0]  # experiment, digitisation A
    ref = np.interp(t[-1], exp.t, exp.y)
    assert 0.5 < dx_tip[-1] / ref < 2.0                # the right order of magnitude


def test_no_fluid_inside_the_gate(gate):
    """No water particle within 0.4 dx of the gate in any frame, counted directly - and
    hydrosph.validation.interface (printed by `compare`) agrees with that count."""
    from hydrosph.validation import interface

    dx = float(gate.attrs["dx"])
    gaps, inside = [], []
    for k in range(gate.sizes["time"]):
        fr = gate.isel(time=k)
        solid = fr.position.values[(fr.material == "rubber").values]
        water = fr.position.values[(fr.material == "water").values]
        d = np.sqrt(((water[:, None, :] - solid[None, :, :]) ** 2).sum(-1)).min(axis=1)
        assert d.min() > 0.4 * dx
        gaps.append(d.min() / dx)
        inside.append((d < 0.5 * dx).sum())
    m = interface(gate)
    assert m["min_gap"] == pytest.approx(min(gaps), rel=1e-12)
    assert m["t_min_gap"] == pytest.approx(float(gate.time[int(np.argmin(gaps))]))
    assert m["inside"] == max(inside) == 0
    assert 0 < m["pair_strain"] < 0.5                       # bends, does not tear
    assert abs(m["rho_interface"]) < 0.01 and abs(m["rho_fluid"]) < 0.01


def test_interface_reads_the_phase_variable_of_new_outputs(gate):
    """Outputs with a per-particle `phase` give the numbers that older outputs (phases from the
    stored config's material types) give."""
    import yaml

    from hydrosph.pluginmanager import default_registry
    from hydrosph.validation import interface

    reg = default_registry()[1]
    materials = yaml.safe_load(gate.attrs["config"])["materials"]
    phase = [reg.materials[materials[m]["type"]].obj.phase for m in gate.material.values]
    old = gate.drop_vars("phase") if "phase" in gate else gate
    np.testing.assert_equal(interface(gate.assign(phase=("particle", phase))), interface(old))


def test_compare_refuses_a_run_without_probe_records(gate):
    """A run that has just started (its .partial file holds no probe record yet)."""
    from hydrosph.errors import InputError
    from hydrosph.validation import compare

    with pytest.raises(InputError, match="too few to compare"):
        compare(gate.isel(probe_time=slice(0, 1)))


def _cli(*args):
    from hydrosph.cli import main

    return main([str(a) for a in args])


def test_compare_prints_the_table_and_writes_table_and_plot(gate, tmp_path, capsys):
    path = Path(gate.encoding["source"])
    table = tmp_path / "gate.md"
    args = ["compare", path, "--table", table, "--plot", tmp_path / "gate.png"]
    assert _cli(*args) == 0
    out = capsys.readouterr().out
    assert "experiment (Antoci 2007), digitisation A" in out and "| dy |" in out
    text = table.read_text()
    assert "comparisons. Onset: first time |d| > 1 mm (coarse for sparse references)." in text
    assert "Interface and solid, from the saved frames" in text and f"| {path} | " in text
    assert (tmp_path / "gate.png").stat().st_size > 10_000
    assert _cli(*args) == 2                  # never overwrites without --overwrite
    assert "already exists" in capsys.readouterr().err


def test_compare_overlays_several_runs_with_labels(gate, tmp_path, capsys):
    """An ablation: several runs of one case, one table each, one figure, one label per run."""
    path = Path(gate.encoding["source"])
    assert _cli("compare", path, path, "--label", "kgc on", "kgc off") == 0
    out = capsys.readouterr().out
    assert out.count("| dx | experiment (Antoci 2007), digitisation A |") == 2
    assert out.startswith("kgc on: ") and "\nkgc off: " in out
    assert "\n| kgc on | " in out and "\n| kgc off | " in out   # the interface table, one row each
    png = tmp_path / "both.png"
    assert _cli("compare", path, path, "--label", "a", "b", "--plot", png) == 0
    assert png.stat().st_size > 10_000
    assert _cli("compare", path, path, "--label", "only one") == 2
    assert "--label: 1 labels for 2 runs" in capsys.readouterr().err


def test_compare_refuses_what_it_cannot_compare(tank, tmp_path, capsys):
    assert _cli("compare", tmp_path / "missing.nc") == 2
    assert "no such file" in capsys.readouterr().err
    assert _cli("compare", Path(tank.encoding["source"])) == 2
    assert ("no reference data for case type 'hydrostatic_tank'; case types that declare "
            "reference data: elastic_gate, elastic_plate") in capsys.readouterr().err


def test_metrics_of_a_reference_against_itself_are_exact():
    from hydrosph.validation import metrics

    pfem = references("elastic_plate")["dx"][0]
    m = metrics(pfem.t, pfem.y, pfem)
    assert m["peak_error"] == 0 and m["t_peak_error"] == 0 and m["rms"] == 0
    assert 0.045 < m["ref_peak"] < 0.05 and 0.24 < m["ref_t_peak"] < 0.27  # SOURCES.md
    shifted = metrics(pfem.t + 0.01, pfem.y, pfem)
    assert shifted["t_peak_error"] == pytest.approx(0.01) and shifted["rms"] > 0


def _bottom_ratio(ds, dx: float) -> np.ndarray:
    """Per frame: median over the lowest water row of p / (rho0 g depth)."""
    water = (ds.material == "water").values
    out = []
    for k in range(ds.sizes["time"]):
        y = ds.position.values[k, water, 1]
        p = ds.pressure.values[k, water]
        low = y < y.min() + 0.5 * dx
        out.append(np.median(p[low] / (1000.0 * 9.81 * (0.1 - y[low]))))
    return np.array(out)


@pytest.mark.parametrize("hydrostatic, t_end", [(True, 1.0), (False, 0.5)])
def test_density_diffusion_keeps_the_tank_hydrostatic(hydrostatic, t_end, tmp_path):
    """delta-SPH with the hydrostatic correction (Fourtakas 2019): the bottom pressure within
    1 % of rho0 g H from 0.5 s to 1 s, steady; the plain Molteni-Colagrossi form drifts down
    (0.946 at 0.5 s, 0.924 at 1 s measured)."""
    cfg = hydrosph.load_config(ROOT / "configs/hydrostatic_tank.yaml", overrides=[
        "dx=0.01", "time.dt=4e-5", f"time.t_end={t_end}", "output.every=0.05",
        "terms.density_diffusion.enabled=true",
        f"terms.density_diffusion.hydrostatic={str(hydrostatic).lower()}"])
    with hydrosph.run(cfg, out=tmp_path / "tank.nc", progress=False) as ds:
        ratio = _bottom_ratio(ds, 0.01)
        times = ds.time.values
    if hydrostatic:
        late = times >= 0.5 - 1e-9
        assert np.all(np.abs(ratio[late] - 1.0) < 0.01), ratio  # 0.991 (-0.9 %) measured
        assert np.all(np.abs(ratio - 1.0) < 0.015), ratio       # the start-up transient
        assert np.ptp(ratio[late]) < 0.002, ratio  # no drift
    else:
        assert ratio[-1] < 0.96 and ratio[-1] < ratio[2] - 0.01, ratio
