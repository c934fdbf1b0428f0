"""Python API: user-built bodies, clamped particles, observer hooks, errors on bad input."""

import numpy as np
import pytest

import hydrosph
from hydrosph.testing import DX, base_config
from hydrosph.pluginmanager import build_registry, make_plugin_manager

TERMS = {"eos": {}, "continuity": {}, "momentum": {}, "velocity_gradient": {}, "jaumann": {},
         "artificial_viscosity": {}}


def block(nx=10, ny=6, x0=0.0):
    g = np.arange(nx) * DX + x0
    h = np.arange(ny) * DX
    X, Y = np.meshgrid(g, h)
    return np.column_stack([X.ravel(), Y.ravel()])


def test_run_from_user_bodies_with_clamped_particles():
    x = block()
    v = np.zeros_like(x)
    v[:, 1] = 2.0  # the free part moves up, the clamped column stays
    fixed = x[:, 0] < 0.5 * DX
    cfg = hydrosph.load_config(base_config(TERMS, probes={"tip": {"body": "beam",
                                                                  "near": [9 * DX, 0.0]}}))
    ds = hydrosph.run(cfg, bodies=[hydrosph.Body("beam", "solid", x, v, fixed=fixed)])
    pos = ds.position.values
    assert np.array_equal(pos[-1][fixed], pos[0][fixed])
    assert (pos[-1][~fixed, 1] > pos[0][~fixed, 1]).any()
    assert list(ds.probe.values) == ["tip"]
    assert ds.probe_displacement.sel(probe="tip", space="y").values[-1] > 0
    assert list(np.unique(ds.body.values)) == ["beam"]


def test_bad_bodies_are_input_errors():
    cfg = hydrosph.load_config(base_config(TERMS))
    with pytest.raises(hydrosph.InputError, match="shape"):
        hydrosph.run(cfg, bodies=[hydrosph.Body("b", "solid", np.zeros((5, 3)))])
    with pytest.raises(hydrosph.InputError, match="NaN"):
        hydrosph.run(cfg, bodies=[hydrosph.Body("b", "solid", np.full((5, 2), np.nan))])
    with pytest.raises(hydrosph.ConfigError, match="material 'steel'"):
        hydrosph.run(cfg, bodies=[hydrosph.Body("b", "steel", block())])
    with pytest.raises(hydrosph.ConfigError, match="case: required"):
        hydrosph.run(cfg)
    with pytest.raises(hydrosph.ConfigError, match="between: unknown body, material or phase 'x'"):
        c2 = hydrosph.load_config(base_config({**TERMS, "continuity": {"between": [["x", "b"]]}}))
        hydrosph.run(c2, bodies=[hydrosph.Body("b", "solid", block())])


class Recorder:
    def __init__(self):
        self.steps, self.frames, self.end = [], [], None

    @hydrosph.hookimpl
    def hydrosph_step_end(self, simulation, step, time):
        self.steps.append((step, time))

    @hydrosph.hookimpl
    def hydrosph_output_written(self, simulation, path, time):
        self.frames.append(time)

    @hydrosph.hookimpl
    def hydrosph_run_end(self, simulation, path, status):
        self.end = status


def test_observer_hooks_are_called(tmp_path):
    rec = Recorder()
    pm = make_plugin_manager(extra_plugins=[rec], autoload=False)
    reg = build_registry(pm)
    cfg = hydrosph.load_config(base_config(TERMS), registry=reg)
    hydrosph.run(cfg, out=tmp_path / "o.nc", bodies=[hydrosph.Body("b", "solid", block())],
                 registry=reg, plugin_manager=pm)
    assert [s for s, _ in rec.steps] == list(range(1, 11))
    assert np.isclose(rec.steps[-1][1], 1e-4)
    assert np.allclose(rec.frames, [0.0, 1e-4])
    assert rec.end == "completed"


def test_a_supersonic_particle_stops_the_run_with_a_clear_error(tmp_path):
    cfg = hydrosph.load_config(base_config({"eos": {}, "momentum": {}}))
    x = np.array([[0.0, 0.0], [0.01, 0.0], [0.0, 0.01], [0.5, 0.5]])
    v = np.zeros_like(x)
    v[3] = [80.0, 0.0]                      # the materials' c0 is at most 50 m/s
    out = tmp_path / "run.nc"
    with pytest.raises(hydrosph.RunError, match=r"particle 3 of body 'b' .* moves at 80 m/s, "
                                                r"faster than the largest sound speed c0 = 50"):
        hydrosph.run(cfg, out=out, bodies=[hydrosph.Body("b", "solid", x, v)], progress=False)
    with hydrosph.open_run(out) as ds:        # what ran is kept in OUT.partial, marked failed
        assert ds.attrs["status"] == "failed"
