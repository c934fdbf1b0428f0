"""The test helpers shipped as hydrosph.testing: tiny case, evaluate, check_term, fixtures."""

import subprocess
import sys

import numba
import numpy as np
import pytest

import hydrosph
from hydrosph.terms import PairTerm, TermParams
from hydrosph.testing import (DX, H_FACTOR, TermCheck, TinyCase, base_config, check_term, evaluate,
                              naive, tiny_case)


def continuity_ref(c, pairs):
    return {"drho": naive.continuity(c.x, c.v, c.m, pairs.g)}


# --- a third-party-style pair term that matches its reference but breaks momentum ----------
@numba.njit(inline="always")
def _skew_pair(i, j, xij, yij, r, w, gx, gy, f, c):
    s = f.m[j] * f.rho[j]  # rho_j instead of a symmetric weight: a_i m_i != -a_j m_j
    return (s * gx, s * gy)


class SkewPush(PairTerm):
    """a_i = sum_j m_j rho_j grad_i W_ij (test term, not antisymmetric)."""

    name = "skew_push"
    stage = "interaction"
    gradient = "plain"
    reads = ("m", "rho")
    accumulates = ("a",)
    Params = TermParams
    pair = staticmethod(_skew_pair)


class SkewPlugin:
    @staticmethod
    @hydrosph.hookimpl
    def hydrosph_register_terms(registry):
        registry.add_term(SkewPush)


def skew_ref(c, pairs):
    return {"a": np.einsum("j,ijk->ik", c.m * c.rho, pairs.g)}


# --- tiny_case and evaluate -----------------------------------------------------------------
def test_tiny_case_is_reproducible_and_consistent():
    a, b = tiny_case(seed=3), tiny_case(seed=3)
    assert isinstance(a, TinyCase) and a.n == 14 * 14
    for name in ("x", "v", "rho", "tau", "m"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.x, tiny_case(seed=4).x)
    assert a.dx == DX and a.h == H_FACTOR * DX
    np.testing.assert_array_equal(a.m, a.rho * DX**2)
    np.testing.assert_array_equal(a.bodies[0].x, a.x)
    a.bodies[0].x[0] += 1.0  # bodies hold copies: editing them leaves the case intact
    np.testing.assert_array_equal(a.x, b.x)


def test_two_bodies_follow_body_order():
    c = tiny_case(seed=5, two_bodies=True)
    (a, b) = c.bodies
    assert (a.name, a.material, b.name, b.material) == ("a", "solid", "b", "soft")
    np.testing.assert_array_equal(np.concatenate([a.x, b.x]), c.x)
    np.testing.assert_array_equal(np.concatenate([a.rho, b.rho]), c.rho)
    assert a.x[:, 0].max() < b.x[:, 0].min()


def test_pairs_gradient_modes():
    c = tiny_case(seed=2)
    plain = c.pairs()
    np.testing.assert_array_equal(plain.g, naive.pairs(c.x, c.h)[3])
    np.testing.assert_array_equal(c.pairs("plain").g, plain.g)
    np.testing.assert_array_equal(c.pairs(True).g, c.pairs("corrected").g)
    assert np.abs(c.pairs(True).g - plain.g).max() > 0
    sym = c.pairs("symmetric").g
    np.testing.assert_allclose(sym, -sym.transpose(1, 0, 2), atol=1e-12 * np.abs(sym).max())
    with pytest.raises(ValueError, match="kgc must be"):
        c.pairs("sideways")


def test_evaluate_sets_tau_in_particle_id_order():
    c = tiny_case(seed=1)
    sim = evaluate({"eos": {}}, c.bodies, tau=c.tau)
    np.testing.assert_array_equal(sim.store.by_id("tau"), c.tau)
    np.testing.assert_array_equal(sim.store.by_id("x"), c.x)


# --- check_term -----------------------------------------------------------------------------
def test_check_term_passes_for_a_builtin_and_reports():
    res = check_term("continuity", continuity_ref, kgc=True, case=tiny_case(seed=1))
    assert isinstance(res, TermCheck) and res.term == "continuity" and res.gradient == "corrected"
    assert set(res.fields) == {"drho"} and res.fields["drho"].relative < 1e-12
    assert res.momentum_residual is None  # continuity produces no acceleration
    case = tiny_case(seed=1)
    p = 50.0**2 * (case.rho - 1000.0)
    res = check_term("momentum", lambda c, g: {"a": naive.momentum(p, c.tau, c.rho, c.m, g.g),
                                                "p": p},
                     with_terms={"eos": {}}, case=case, rtol=1e-9, conserves_momentum=True)
    assert set(res.fields) == {"a", "p"} and res.momentum_residual < 1e-13


def test_check_term_takes_kgc_params_from_with_terms():
    case = tiny_case(seed=7, jitter=0.35)
    res = check_term("continuity", continuity_ref, with_terms={"kgc": {"min_determinant": 0.05}},
                     case=case)
    assert res.gradient == "corrected"
    # the reference saw L with the same fallback threshold: the default (0.7) one differs
    default = case.pairs(True).g
    with pytest.raises(AssertionError, match="field 'drho'"):
        check_term("continuity", lambda c, g: {"drho": naive.continuity(c.x, c.v, c.m, default)},
                   with_terms={"kgc": {"min_determinant": 0.05}}, case=case)


def test_check_term_fails_naming_term_field_and_particle_for_a_wrong_reference():
    def wrong(c, pairs):
        ref = naive.continuity(c.x, c.v, c.m, pairs.g)
        ref[17] *= 1.001
        return {"drho": ref}

    with pytest.raises(AssertionError, match=r"term 'continuity', field 'drho': 1 of 196 values "
                                             r"differ .* worst at particle 17"):
        check_term("continuity", wrong, case=tiny_case(seed=1))
    # a wrong component of a vector field is named too
    case = tiny_case(seed=1)
    p = 50.0**2 * (case.rho - 1000.0)
    bad = naive.momentum(p, case.tau, case.rho, case.m, case.pairs().g)
    bad[5, 1] += 1e-6 * np.abs(bad).max()
    with pytest.raises(AssertionError, match=r"term 'momentum', field 'a'.*particle 5 "
                                             r"\(component 1\)"):
        check_term("momentum", lambda c, g: {"a": bad}, with_terms={"eos": {}}, case=case,
                   rtol=1e-9)


def test_check_term_fails_for_a_term_that_breaks_momentum():
    # the one-sided KGC gradient (Eq 15 used literally) matches its reference, not momentum
    case = tiny_case(seed=1)
    p = 50.0**2 * (case.rho - 1000.0)
    ref = lambda c, g: {"a": naive.momentum(p, c.tau, c.rho, c.m, g.g)}  # noqa: E731
    res = check_term("momentum", ref, with_terms={"eos": {}}, kgc="corrected", case=case,
                     rtol=1e-9)
    assert res.momentum_residual > 1e-6  # measured and reported even when not required
    with pytest.raises(AssertionError, match="term 'momentum' does not conserve momentum"):
        check_term("momentum", ref, with_terms={"eos": {}}, kgc="corrected", case=case,
                   rtol=1e-9, conserves_momentum=True)
    # a plugin term, registered from `plugins`: the field matches, momentum does not
    res = check_term(SkewPush, skew_ref, plugins=[SkewPlugin()])
    assert res.fields["a"].relative < 1e-12
    with pytest.raises(AssertionError, match="term 'skew_push' does not conserve momentum"):
        check_term(SkewPush, skew_ref, plugins=[SkewPlugin()], conserves_momentum=True)


def test_check_term_refuses_misuse():
    with pytest.raises(ValueError, match="not registered.*plugins="):
        check_term(SkewPush, skew_ref)  # not in the default registry
    with pytest.raises(ValueError, match="not registered"):
        check_term("no_such_term", skew_ref)
    with pytest.raises(ValueError, match="returns no drho"):
        check_term("continuity", lambda c, g: {})
    with pytest.raises(ValueError, match="does not accumulate 'a'"):
        check_term("continuity", continuity_ref, conserves_momentum=True)
    with pytest.raises(ValueError, match="particle term"):
        check_term("eos", lambda c, g: {"p": 0 * c.rho}, kgc="symmetric")
    with pytest.raises(AssertionError, match="term 'gravity', field 'a': the reference is zero"):
        check_term("gravity", lambda c, g: {"a": 0 * c.v}, params={"gx": 0.0, "gy": 0.0})
    res = check_term("gravity", lambda c, g: {"a": 0 * c.v}, params={"gx": 0.0, "gy": 0.0},
                     allow_zero=True)
    assert res.fields["a"].max_abs == 0 and res.momentum_residual == 0


# --- fixtures and the optional pytest dependency --------------------------------------------
def test_fixtures(tiny_case, registry):
    assert isinstance(tiny_case, TinyCase) and tiny_case.n == 196
    assert "continuity" in registry.terms


def test_importing_hydrosph_testing_does_not_import_pytest():
    code = "import sys, hydrosph.testing; assert 'pytest' not in sys.modules, 'pytest imported'"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


# --- a wrong pair symmetry, named by check_term -----------------------------------------------
@numba.njit(inline="always")
def _skew_once(i, j, xij, yij, r, w, gx, gy, f, c):
    return (f.rho[j] * gx, f.rho[j] * gy)  # times m_j: skew_push's body, declared antisymmetric


class SkewOnce(PairTerm):
    """SkewPush declared antisymmetric (wrongly): the half-pair engine calls it once per pair."""

    name = "skew_once"
    stage = "interaction"
    gradient = "plain"
    reads = ("m", "rho")
    accumulates = ("a",)
    pair_symmetry = "antisymmetric"
    pair_weight = "m"
    Params = TermParams
    pair = staticmethod(_skew_once)


class SkewOncePlugin:
    @staticmethod
    @hydrosph.hookimpl
    def hydrosph_register_terms(registry):
        registry.add_term(SkewOnce)


def test_check_term_names_a_wrong_symmetry_declaration(monkeypatch):
    # the set-up probe refuses it in the half-pair run (the gather run matches the reference)
    with pytest.raises(AssertionError, match=r"check_term: term 'skew_once' declared "
                                             r"antisymmetric, is not: term 'skew_once' .* "
                                             r"declares pair_symmetry 'antisymmetric', but its "
                                             r"pair body is not: .*\[neighbours.pairs: half\]$"):
        check_term(SkewOnce, skew_ref, plugins=[SkewOncePlugin()])
    # without the probe the half-pair results differ, and check_term names the declaration
    import hydrosph.engine.passes as passes

    monkeypatch.setattr(passes, "check_symmetries", lambda *args: None)
    with pytest.raises(AssertionError) as e:
        check_term(SkewOnce, skew_ref, plugins=[SkewOncePlugin()])
    msg = str(e.value)
    assert msg.startswith("check_term: term 'skew_once' declared antisymmetric, is not: its "
                          "pair body matches the reference in the gather loop, not in the "
                          "half-pair loop"), msg
    assert "declare 'mirror'" in msg and "field 'a'" in msg and msg.endswith(
        "[neighbours.pairs: half]")


# --- the fluid of the tiny case and the config= override ----------------------------------------
def test_the_tiny_case_has_a_fluid_material_and_keeps_its_numbers():
    cfg = base_config({"eos": {}})
    assert cfg["materials"]["water"]["type"] == "fluid"
    assert list(cfg["materials"])[:2] == ["solid", "soft"]   # material indices unchanged
    plain, wet = tiny_case(seed=5, two_bodies=True), tiny_case(seed=5, two_bodies=True, fluid=True)
    for name in ("x", "v", "rho", "tau", "m"):
        np.testing.assert_array_equal(getattr(plain, name), getattr(wet, name))
    assert [b.material for b in wet.bodies] == ["solid", "water"]
    assert [b.material for b in tiny_case(fluid=True).bodies] == ["water"]
    assert (wet.material == "water").sum() == len(wet.bodies[1].x)
    assert set(plain.material) == {"solid", "soft"}


def test_check_term_checks_a_fluid_only_term():
    """eos on the fluid only, with its fluid branch (no tension); continuity on the fluid."""
    case = tiny_case(seed=3, two_bodies=True, fluid=True)
    water = case.material == "water"

    def eos_ref(c, grads):
        return {"p": np.where(water, np.maximum(40.0**2 * (c.rho - 1000.0), 0.0), 0.0)}

    res = check_term("eos", eos_ref, params={"on": ["fluid"], "fluid_min_pressure": 0.0},
                     case=case, rtol=1e-12)
    p = res.simulation.store.by_id("p")
    assert (p[water] == 0).any() and (p[water] > 0).any() and not p[~water].any()

    def continuity_ref(c, grads):
        return {"drho": np.where(water, naive.continuity(c.x, c.v, c.m, grads.g), 0.0)}

    check_term("continuity", continuity_ref, case=case, rtol=1e-10,
               params={"on": ["fluid"], "interface_correction": False})


def test_check_term_config_replaces_top_level_keys():
    case = tiny_case(seed=4, two_bodies=True)
    water = {"type": "fluid", "density": 1000.0, "sound_speed": 20.0}
    res = check_term("eos", lambda c, g: {"p": 20.0**2 * (c.rho - 1000.0)}, case=case,
                     config={"materials": {"solid": water, "soft": water},
                             "neighbours": {"skin": 0.5}}, rtol=1e-12)
    cfg = res.simulation.config
    assert set(cfg.materials) == {"solid", "soft"}            # replaced, not merged
    assert cfg.neighbours.skin == 0.5 and cfg.neighbours.pairs == "half"   # merged with pairs
    with pytest.raises(ValueError, match="give the terms as params="):
        check_term("eos", lambda c, g: {}, config={"terms": {"eos": {}}})
