import json
from pathlib import Path

import pytest

import hydrosph
from hydrosph.config import make_config_model
from hydrosph.errors import ConfigError

ROOT = Path(__file__).parent.parent
RINGS = "configs/rubber_rings.yaml"


def test_rings_config_loads_with_overrides():
    cfg = hydrosph.load_config(RINGS, overrides=["dx=0.001", "terms.kgc.enabled=false",
                                                 "time.t_end=2e-4"])
    assert cfg.dx == 0.001 and cfg.time.t_end == 2e-4
    assert cfg.terms.kgc.enabled is False
    assert cfg.terms.artificial_stress.e == 0.3 and cfg.terms.artificial_stress.q == 4.0


@pytest.mark.parametrize("override, field", [
    ("time.dt=-1", "time.dt"),
    ("dx=0", "dx"),
    ("terms.artificial_viscosity.alpha=-2", "terms.artificial_viscosity.alpha"),
    ("terms.momentum.typo=1", "terms.momentum.typo"),
    ("materials.rubber.density=heavy", "materials.rubber.density"),
    ("kernel.type=gaussian", "kernel.type"),
    ("time.integrator=rk4", "time.integrator"),
    ("terms.no_such_term.enabled=true", "terms.no_such_term"),
    ("case.inner_radius=0.05", "inner_radius"),
])
def test_config_errors_name_the_field(override, field):
    with pytest.raises(ConfigError) as e:
        hydrosph.load_config(RINGS, overrides=[override])
    assert field in str(e.value)
    assert "Traceback" not in str(e.value)


def test_unknown_key_lists_allowed_keys():
    with pytest.raises(ConfigError, match="allowed keys here: .*h_factor"):
        hydrosph.load_config(RINGS, overrides=["kernel.hfactor=1.2"])


def test_bad_override_syntax():
    with pytest.raises(ConfigError, match="dotted.key=value"):
        hydrosph.load_config(RINGS, overrides=["dx"])
    with pytest.raises(ConfigError, match="'dx' is a value"):
        hydrosph.load_config(RINGS, overrides=["dx.sub=1"])


def test_material_needs_exactly_one_stiffness():
    with pytest.raises(ConfigError, match="exactly one of bulk_modulus"):
        hydrosph.load_config(RINGS, overrides=["materials.rubber.bulk_modulus=7e8"])


def test_schema_has_descriptions_and_units(registry):
    schema = make_config_model(registry).model_json_schema()
    text = json.dumps(schema)
    assert "initial particle spacing [m]" in text
    assert "artificial stress coefficient e" in text
    assert schema["additionalProperties"] is False


@pytest.mark.parametrize("path", sorted(str(p) for p in Path(ROOT, "configs").glob("*.yaml")))
def test_every_shipped_config_validates_and_plans(path):
    """Each config under configs/ loads, builds its bodies and its plan (nothing compiled)."""
    from hydrosph.simulation import Simulation

    sim = Simulation(hydrosph.load_config(path), compile=False)
    assert sim.n > 0 and sim.plan.terms
