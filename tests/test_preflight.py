"""The preflight (issue 11): particle counts estimated in closed form and checked against the
real geometry, the memory and output-size estimates, `validate` without building anything,
the unsafe flags, and cases without an estimate."""

import math
import re
import time
from pathlib import Path
from typing import Literal

import numpy as np
import pytest

import hydrosph
from hydrosph.cli import main
from hydrosph.errors import PluginError, ResourceError
from hydrosph.kinds import Case
from hydrosph.params import Params
from hydrosph.particles import BodyEstimate, CaseEstimate, CaseGeometry
from hydrosph.pluginmanager import build_registry, default_registry, hookimpl, make_plugin_manager
from hydrosph.preflight import (BASE_MEMORY, available_memory, bytes_per_particle, preflight,
                                resolve_budget)
from hydrosph.testing import base_config

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {name: str(ROOT / "configs" / f"{name}.yaml") for name in (
    "rubber_rings", "hydrostatic_tank", "dam_break", "elastic_gate", "elastic_plate_impact")}
RINGS, GATE = CONFIGS["rubber_rings"], CONFIGS["elastic_gate"]
DXS = (0.013, 0.01, 0.0061, 0.004, 0.0033, 0.0025, 0.002, 0.0017, 0.0013, 0.001, 0.0007)


@pytest.fixture(scope="module")
def reg():
    return default_registry()[1]


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_the_estimate_counts_exactly_what_build_makes(name, reg):
    """Every body's name, material and particle count, at dx from 0.7 mm to 13 mm: exact."""
    checked = 0
    for dx in DXS:
        cfg = hydrosph.load_config(CONFIGS[name], overrides=[f"dx={dx}"])
        case = reg.cases[cfg.case.type].obj
        est = case.estimate(cfg.case, dx)
        try:
            geo = case.build(cfg.case, dx)
        except ValueError:    # dx coarser than a ring: the estimate says so
            assert min(b.across for b in est.bodies) < 1, dx
            continue
        assert [(b.name, b.material, b.n) for b in est.bodies] == \
            [(b.name, b.material, b.n) for b in geo.bodies], dx
        speeds = [np.hypot(*b.v.T).max() if b.v is not None else 0.0 for b in geo.bodies]
        assert est.speed_max == pytest.approx(max(speeds)), dx
        checked += 1
    assert checked >= 9


def test_the_across_of_each_body_is_its_thinnest_size_over_dx(reg):
    cfg = hydrosph.load_config(GATE, overrides=["dx=0.001"])
    est = {b.name: b for b in reg.cases["elastic_gate"].obj.estimate(cfg.case, 0.001).bodies}
    assert est["gate"].across == pytest.approx(5.0) and est["water"].across == pytest.approx(100)
    assert est["walls"].across == 3                         # wall_layers
    cfg = hydrosph.load_config(RINGS, overrides=["dx=0.004"])
    rings = reg.cases["rubber_rings"].obj.estimate(cfg.case, 0.004)
    assert [b.across for b in rings.bodies] == pytest.approx([2.5, 2.5])
    assert rings.speed_max == 50.0


def test_ring_counts_beyond_the_exact_range_come_from_the_area():
    from hydrosph.plugins.cases.rubber_rings import ring_count

    area = np.pi * (0.04 ** 2 - 0.03 ** 2)
    assert ring_count(0.03, 0.04, 1e-5) / (area / 1e-10) == pytest.approx(1.0, abs=1e-4)
    t0 = time.perf_counter()
    assert ring_count(0.03, 0.04, 1e-9) == round(area / 1e-18)
    assert time.perf_counter() - t0 < 0.1


def test_memory_per_particle_is_what_the_store_and_the_neighbour_list_take(reg):
    """The fields' share is exact; the neighbour list's (the interior count, twice as during a
    rebuild) bounds what a list holds."""
    cfg = hydrosph.load_config(RINGS, overrides=["dx=0.002"])
    sim = hydrosph.Simulation(cfg, compile=False)
    per = bytes_per_particle(cfg, reg)
    store = sum(a.nbytes for a in sim.store.arrays.values()) + sim.store.pid.nbytes \
        + sim.store.index_of.nbytes
    assert store == sim.n * per["fields"]
    sim.nl.build(sim.store.arrays["x"])
    interior = (per["neighbours"] - 48) / 16      # neighbours per particle assumed
    assert 0.6 * interior < sim.nl.mean_neighbours <= interior


def test_the_half_pair_list_and_buffers_are_within_their_estimate(reg):
    cfg = hydrosph.load_config(RINGS, overrides=["dx=0.002"])
    sim = hydrosph.Simulation(cfg)
    sim.evaluate()
    half = sim.nl.hnbr.nbytes + sim.nl.hstart.nbytes + sum(
        cp.buffer.nbytes for cp in sim.passes if cp.buffer is not None)
    assert 0.3 * sim.n * bytes_per_particle(cfg, reg)["half pairs"] < half
    assert half <= sim.n * bytes_per_particle(cfg, reg)["half pairs"]
    gather = hydrosph.load_config(RINGS, overrides=["dx=0.002", "neighbours.pairs=gather"])
    assert bytes_per_particle(gather, reg)["half pairs"] == 0


def test_the_output_size_estimate_is_within_10_percent(tmp_path, reg):
    over = ["dx=0.002", "time.dt=5e-7", "time.t_end=5e-6", "output.every=1e-6",
            "output.fields=[L, grad_v]"]
    cfg = hydrosph.load_config(RINGS, overrides=over)
    est = preflight(cfg, reg, out=tmp_path / "r.nc")
    assert est.frames == 6 and est.steps == 10
    assert est.frame_fields == ("position", "velocity", "density", "pressure",
                                "deviatoric_stress", "L", "grad_v")
    hydrosph.run(cfg, out=tmp_path / "r.nc", progress=False).close()
    real = (tmp_path / "r.nc").stat().st_size
    assert abs(est.output_bytes / real - 1) < 0.10, (est.output_bytes, real)


def test_validate_builds_nothing_and_prints_the_estimate(monkeypatch, capsys):
    from hydrosph.plugins.cases import rubber_rings

    def no_build(params, dx):
        raise AssertionError("validate built the geometry")

    monkeypatch.setattr(rubber_rings.RubberRings, "build", staticmethod(no_build))
    assert main(["validate", RINGS, "--set", "dx=0.001"]) == 0
    out = capsys.readouterr().out
    assert "valid (9 terms in the plan, 4,408 particles)" in out
    assert "ring_left: 2,204 (rubber, solid, 10 across)" in out
    assert "nothing built" in out and "memory: about" in out and "iB available (" in out
    assert "output: 41 frames of position, velocity" in out
    assert "dt = 5e-08 s (fixed; stability limit" in out and "40,000 steps" in out


def test_validate_refuses_a_micrometre_dx_in_well_under_a_second(capsys):
    main(["validate", GATE])                     # imports, registry
    for config in (GATE, RINGS):
        t0 = time.perf_counter()
        assert main(["validate", config, "--set", "dx=1e-6"]) == 2
        assert time.perf_counter() - t0 < 0.5
        assert "TiB of memory" in capsys.readouterr().err


def test_the_unsafe_flags_allow_what_they_name(reg, capsys):
    thin = hydrosph.load_config(GATE, overrides=["dx=0.0025"])
    est = preflight(thin, reg, unsafe_dx=True)
    assert {b.name: b.across for b in est.bodies}["gate"] == pytest.approx(2.0)
    fast = hydrosph.load_config(RINGS, overrides=["time.dt=2e-4"])
    est = preflight(fast, reg, unsafe_dt=True)
    assert est.dt == 2e-4 and est.dt_limit == pytest.approx(0.00065 / (968.09 + 50), rel=1e-4)
    assert main(["validate", RINGS, "--set", "time.dt=2e-4", "--unsafe-dt"]) == 0
    assert main(["validate", GATE, "--set", "dx=0.0025", "--unsafe-dx"]) == 0
    assert "gate: 70 (rubber, solid, 2 across)" in capsys.readouterr().out


def test_the_stability_limit_is_the_one_the_run_checks(reg):
    """h / (c + |v|max) of the preflight = the runtime stable_dt / cfl at the start."""
    cfg = hydrosph.load_config(RINGS, overrides=["dx=0.002"])
    sim = hydrosph.Simulation(cfg, compile=False)
    est = preflight(cfg, reg)
    assert est.dt_limit == pytest.approx(sim.stable_dt() / cfg.time.cfl, rel=1e-12)


def test_an_adaptive_step_counts_at_least_its_first_steps(reg):
    cfg = hydrosph.load_config(RINGS, overrides=["time.dt=null"])
    est = preflight(cfg, reg)
    assert not est.dt_fixed and est.dt == pytest.approx(0.25 * est.dt_limit)
    assert est.steps == math.ceil(2e-3 / est.dt)
    assert "adaptive, first step" in str(est) and "at least" in str(est)


def test_memory_budgets(monkeypatch, reg):
    assert resolve_budget("8G") == (8 * 2 ** 30, "--memory-budget")
    assert resolve_budget("512MiB")[0] == 512 * 2 ** 20
    assert resolve_budget("1.5gb")[0] == 3 * 2 ** 29
    assert resolve_budget(1e9)[0] == 10 ** 9
    avail, source = available_memory()
    assert avail is None or (avail > 0 and source)
    cfg = hydrosph.load_config(GATE)
    need = preflight(cfg, reg).memory_bytes
    assert need > BASE_MEMORY
    with pytest.raises(ResourceError, match=r"dx = 0.001 m: the run needs about .* fits\)"):
        preflight(cfg, reg, memory_budget=need - 1)
    preflight(cfg, reg, memory_budget=need)


def test_an_output_larger_than_the_free_disk_is_refused(tmp_path, monkeypatch, reg):
    import shutil
    from collections import namedtuple

    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda p: usage(10 ** 9, 10 ** 9, 10 ** 6))
    cfg = hydrosph.load_config(RINGS)
    with pytest.raises(ResourceError, match=r"output .*r.nc: the file would be about \d+\.\d MiB "
                                            r"\(41 frames of 17,584 particles\) .*output.every"):
        preflight(cfg, reg, out=tmp_path / "r.nc")
    preflight(cfg, reg)                           # no output file: not checked
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ cases without an estimate
class _BlockParams(Params):
    type: Literal["plain_block"] = "plain_block"


def _registry(case):
    class Plugin:
        @staticmethod
        @hookimpl
        def hydrosph_register_cases(registry):
            registry.add_case(case)

    return build_registry(make_plugin_manager(extra_plugins=[Plugin], autoload=False))


def _case(estimate=None):
    def build(p, dx):
        g = np.arange(6) * dx
        x = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
        return CaseGeometry(bodies=[hydrosph.Body("block", "solid", x,
                                                  np.tile([3.0, 4.0], (len(x), 1)))])

    attrs = {"type": "plain_block", "Params": _BlockParams, "build": staticmethod(build)}
    if estimate is not None:
        attrs["estimate"] = staticmethod(estimate)
    return type("PlainBlock", (Case,), attrs)


def _block_config(reg):
    return hydrosph.load_config(base_config({"eos": {}, "momentum": {}},
                                            case={"type": "plain_block"}), registry=reg)


def test_a_case_without_an_estimate_is_built_to_be_counted():
    reg = _registry(_case())
    est = preflight(_block_config(reg), reg)
    assert est.source == "built" and est.n == 36 and est.speed_max == pytest.approx(5.0)
    assert est.bodies[0].across is None and "built to be counted" in str(est)


@pytest.mark.parametrize("estimate, says", [
    (lambda p, dx: 36, "must return a hydrosph.CaseEstimate"),
    (lambda p, dx: CaseEstimate(()), "must return a hydrosph.CaseEstimate"),
    (lambda p, dx: CaseEstimate((BodyEstimate("block", "solid", -1),)), "n >= 0"),
    (lambda p, dx: 1 / 0, r"estimate\(params, dx=0.01\) raised ZeroDivisionError"),
])
def test_a_faulty_estimate_is_the_case_plugins_error(estimate, says):
    reg = _registry(_case(estimate))
    with pytest.raises(PluginError, match=rf"case 'plain_block' from plugin .*{says}"):
        preflight(_block_config(reg), reg)


def test_an_estimate_that_is_not_callable_is_refused_at_registration():
    case = _case()
    case.estimate = 5
    with pytest.raises(PluginError, match="needs a callable `estimate`"):
        _registry(case)


def test_the_suggested_dx_itself_passes(reg, capsys):
    """The limit in the too-few-particles message is rounded down, so the value it prints works
    (it once printed 0.00167 for the 5 mm gate, which is 2.99 particles across)."""
    assert main(["validate", GATE, "--set", "dx=0.00167"]) == 2
    suggested = re.search(r"use dx <= ([0-9.e-]+) m", capsys.readouterr().err).group(1)
    assert suggested == "0.00166"
    assert main(["validate", GATE, "--set", f"dx={suggested}"]) == 0
