"""How the names of a term's ``on`` / ``between`` resolve (body, material or phase), shown by
``hydrosph plan``; an ambiguous name and a name that selects no particle refused before anything
is built; ``body:``, ``material:``, ``phase:`` say which; every shipped config still valid."""

from pathlib import Path

import numpy as np
import pytest

from hydrosph.cli import main
from hydrosph.errors import ConfigError
from hydrosph.selection import Selection

ROOT = Path(__file__).resolve().parents[1]
DAM = "configs/dam_break.yaml"
GATE = "configs/elastic_gate.yaml"
#: the dam break with its wall material called "tank": `between: [[fluid, wall]]` (repulsion)
TANK = [DAM, "--set", "case.wall=tank", "--set", "materials={water: {type: fluid, density: "
        "1000.0, compressibility_modulus: 2.0e+6}, tank: {type: wall, density: 1000.0, "
        "compressibility_modulus: 2.0e+6}}", "--set", "dx=0.01"]
#: the gate with its wall material called "solid", a phase name that means the gate too
SOLID_WALLS = [GATE, "--set", "case.wall=solid", "--set", "materials={water: {type: fluid, "
               "density: 1000.0, compressibility_modulus: 2.0e+6}, solid: {type: wall, density: "
               "1000.0, compressibility_modulus: 2.0e+6}, rubber: {type: elastic_solid, density: "
               "1100.0, bulk_modulus: 2.0e+7, shear_modulus: 4.27e+6}}", "--set", "dx=0.005",
               "--unsafe-dx"]


def test_a_wall_material_of_another_name_is_still_the_phase_wall(capsys):
    assert main(["validate", *TANK]) == 0
    capsys.readouterr()
    assert main(["plan", *TANK, "--no-compile"]) == 0
    out = capsys.readouterr().out
    assert "names in on/between" in out
    assert ("repulsion between fluid-wall: fluid = phase fluid (body water), wall = phase wall "
            "(body walls)") in out
    sel = Selection(["water", "walls"], ["water", "tank"], ["fluid", "wall"], ["water", "tank"])
    assert sel.pairs([["fluid", "wall"]], "terms.repulsion.between", False).tolist() == \
        [[0, 1], [1, 0]]      # the tank's walls take part


def test_the_shipped_names_resolve_to_the_same_particles_either_way(capsys):
    assert main(["plan", GATE, "--set", "dx=0.005", "--unsafe-dx", "--no-compile"]) == 0
    out = capsys.readouterr().out
    assert "wall = material wall = phase wall (body walls)" in out      # not ambiguous
    assert "velocity_gradient on solid: solid = phase solid (body gate)" in out


def test_an_ambiguous_name_is_refused_with_both_meanings_and_how_to_say_which(capsys):
    assert main(["validate", *SOLID_WALLS]) == 2
    err = capsys.readouterr().err
    assert ("error: terms.artificial_stress.between: 'solid' (in [solid, solid]) is ambiguous: "
            "it is material solid (body walls) and phase solid (body gate), which select "
            "different particles; say which: material:solid or phase:solid") in err
    fixed = [*SOLID_WALLS, "--set", "terms.artificial_stress.between=[[phase:solid, phase:solid]]",
             "--set", "terms.velocity_gradient.on=[phase:solid]", "--set",
             "terms.jaumann.on=[phase:solid]", "--set", "terms.repulsion.between=[[fluid, "
             "material:solid], [fluid, phase:solid], [phase:solid, material:solid]]"]
    assert main(["validate", *fixed]) == 0
    capsys.readouterr()
    assert main(["plan", *fixed, "--no-compile"]) == 0
    out = capsys.readouterr().out
    assert "material:solid = material solid (body walls)" in out
    assert "phase:solid = phase solid (body gate)" in out


def test_a_body_named_as_a_phase_of_other_bodies_is_ambiguous():
    sel = Selection(["solid", "b"], ["m", "m"], ["solid", "solid"], ["m"])
    with pytest.raises(ConfigError, match=r"terms.x.on: 'solid' is ambiguous: it is body solid "
                                          r"\(body solid\) and phase solid \(bodies solid, b\)"):
        sel.rows(["solid"], "terms.x.on")
    assert sel.rows(["body:solid"], "terms.x.on").tolist() == [1, 0]
    assert sel.rows(["phase:solid"], "terms.x.on") is None            # every body
    # a term's own defaults name phases
    assert sel.rows(["solid"], "terms.x.on", default=True) is None


def test_a_name_that_selects_no_particle_is_refused(capsys):
    assert main(["validate", DAM, "--set",
                 "terms.repulsion.between=[[fluid, wall], [fluid, solid]]"]) == 2
    err = capsys.readouterr().err
    assert ("error: terms.repulsion.between: 'solid' (in [fluid, solid]) selects no particle "
            "here; bodies: water, walls; materials: water, wall (used by a body: water, wall); "
            "phases: fluid, solid, wall (present: fluid, wall)") in err
    for bad, what in (("[[fluid, body:wall]]", "'body:wall' (in [fluid, body:wall]) selects no"),
                      ("[[fluid, phase:walls]]", "unknown phase in 'phase:walls'"),
                      ("[[fluid, nope]]", "unknown body, material or phase 'nope' (in [fluid, "
                                          "nope]); bodies: water, walls")):
        assert main(["validate", DAM, "--set", f"terms.repulsion.between={bad}"]) == 2
        assert what in capsys.readouterr().err
    assert main(["validate", DAM, "--set", "terms.gravity.on=[solid]"]) == 2
    assert "terms.gravity.on: 'solid' selects no particle here" in capsys.readouterr().err


def test_the_preflight_refuses_it_before_building_a_particle(monkeypatch):
    """validate builds nothing: the case's build() is never called, its estimate suffices."""
    from hydrosph.plugins.cases import tanks

    def no_build(*args):
        raise AssertionError("built")

    monkeypatch.setattr(tanks.DamBreak, "build", staticmethod(no_build), raising=False)
    assert main(["validate", DAM, "--set", "terms.repulsion.between=[[fluid, solid]]"]) == 2


@pytest.mark.parametrize("config", sorted(p.name for p in (ROOT / "configs").glob("*.yaml")))
def test_every_shipped_config_still_validates(config):
    assert main(["validate", f"configs/{config}"]) == 0


def test_masks_of_the_shipped_names_are_unchanged():
    """The gate's bodies: repulsion between fluid-wall, fluid-solid, solid-wall."""
    sel = Selection(["water", "walls", "gate"], ["water", "wall", "rubber"],
                    ["fluid", "wall", "solid"], ["water", "wall", "rubber"])
    m = sel.pairs([["fluid", "wall"], ["fluid", "solid"], ["solid", "wall"]], "w", False)
    np.testing.assert_array_equal(m, [[0, 1, 1], [1, 0, 1], [1, 1, 0]])
    assert sel.rows(["rubber"], "w").tolist() == [0, 0, 1]
