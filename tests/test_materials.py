"""Elastic solids given as Young's modulus and Poisson's ratio: the conversion to the 3D K and G,
the same numbers as K and G given, and the refusals (exit 2, naming the fields)."""

import math

import pytest

import hydrosph
from hydrosph.cli import main
from hydrosph.plugins.materials import ElasticSolid, ElasticSolidParams

RINGS = "configs/rubber_rings.yaml"


@pytest.mark.parametrize("E, nu", [(1.2e7, 0.4), (2.1e11, 0.3), (1.0e6, 0.0), (5e5, -0.5),
                                   (3e6, 0.49)])
def test_youngs_modulus_and_poisson_ratio_give_the_3d_bulk_and_shear_moduli(E, nu):
    p = ElasticSolidParams(density=1100.0, youngs_modulus=E, poisson_ratio=nu)
    K, G = E / (3 * (1 - 2 * nu)), E / (2 * (1 + nu))
    assert p.bulk == pytest.approx(K, rel=1e-14) and p.shear == pytest.approx(G, rel=1e-14)
    props = ElasticSolid.properties(p)
    assert props["G"] == pytest.approx(G, rel=1e-14)
    assert props["c0"] == pytest.approx(math.sqrt(K / 1100.0), rel=1e-14)   # c0 = sqrt(K/rho0)
    assert ElasticSolid.signal_speed(p) == pytest.approx(
        math.sqrt((K + 4 * G / 3) / 1100.0), rel=1e-14)                    # P-wave speed


def test_e_and_nu_describe_the_same_solid_as_k_and_g():
    """The gate's rubber as E, nu gives its K, G; K and G given stay exactly as they are."""
    K, G = 2.0e7, 4.27e6
    E, nu = 9 * K * G / (3 * K + G), (3 * K - 2 * G) / (2 * (3 * K + G))
    a = ElasticSolid.properties(ElasticSolidParams(density=1100.0, bulk_modulus=K,
                                                   shear_modulus=G))
    b = ElasticSolid.properties(ElasticSolidParams(density=1100.0, youngs_modulus=E,
                                                   poisson_ratio=nu))
    assert a == {"rho0": 1100.0, "c0": math.sqrt(K / 1100.0), "G": G}   # bit for bit as before
    assert b["c0"] == pytest.approx(a["c0"], rel=1e-12) and b["G"] == pytest.approx(G, rel=1e-12)
    c = ElasticSolid.properties(ElasticSolidParams(density=1100.0, sound_speed=852.0,
                                                   shear_modulus=G))
    assert c["c0"] == 852.0 and c["G"] == G                              # sound_speed as before


def test_a_config_with_e_and_nu_validates(capsys):
    assert main(["validate", RINGS, "--set", "materials.rubber={type: elastic_solid, density: "
                 "1010.0, youngs_modulus: 4.5e+8, poisson_ratio: 0.4}"]) == 0
    cfg = hydrosph.load_config(RINGS, overrides=[
        "materials.rubber={type: elastic_solid, density: 1010.0, youngs_modulus: 4.5e+8, "
        "poisson_ratio: 0.4}"])
    assert cfg.materials["rubber"].shear == pytest.approx(4.5e8 / 2.8)


def _rubber(**given) -> list[str]:
    fields = ", ".join(f"{k}: {v}" for k, v in given.items())
    return ["--set", f"materials.rubber={{type: elastic_solid, density: 1010.0, {fields}}}"]


@pytest.mark.parametrize("given, words", [
    ({"youngs_modulus": 1e8, "shear_modulus": 1e7},
     ("materials.rubber:", "youngs_modulus given with shear_modulus", "drop shear_modulus",
      "poisson_ratio")),
    ({"poisson_ratio": 0.3, "bulk_modulus": 1e8, "shear_modulus": 1e7},
     ("poisson_ratio given with bulk_modulus and shear_modulus", "youngs_modulus")),
    ({"youngs_modulus": 1e8, "poisson_ratio": 0.3, "bulk_modulus": 1e8, "shear_modulus": 1e7},
     ("youngs_modulus and poisson_ratio given with bulk_modulus and shear_modulus", "not both")),
    ({"youngs_modulus": 1e8, "poisson_ratio": 0.3, "sound_speed": 800.0},
     ("given with sound_speed",)),
    ({"youngs_modulus": 1e8}, ("youngs_modulus needs poisson_ratio",)),
    ({"poisson_ratio": 0.3}, ("poisson_ratio needs youngs_modulus",)),
    ({}, ("no elastic constants", "youngs_modulus [Pa] and poisson_ratio", "shear_modulus")),
    ({"bulk_modulus": 1e8}, ("materials.rubber.shear_modulus: required with bulk_modulus",
                             "youngs_modulus")),
    ({"youngs_modulus": 1e8, "poisson_ratio": 0.5},
     ("materials.rubber.poisson_ratio: 0.5 is outside -1 < nu < 0.5", "incompressible",
      "infinite", "below 0.5")),
    ({"youngs_modulus": 1e8, "poisson_ratio": 0.7}, ("poisson_ratio: 0.7 is outside",
                                                     "incompressible")),
    ({"youngs_modulus": 1e8, "poisson_ratio": -1.0}, ("poisson_ratio: -1 is outside",
                                                      "above -1")),
    ({"youngs_modulus": -1e8, "poisson_ratio": 0.3}, ("materials.rubber.youngs_modulus",)),
])
def test_mixed_missing_or_out_of_range_constants_are_refused(capsys, given, words):
    assert main(["validate", RINGS, *_rubber(**given)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: invalid configuration") and "Traceback" not in err
    for w in words:
        assert w in err, (w, err)
