"""The plan derives order from declarations and refuses impossible compositions by name."""

import copy

import numba
import pytest

from hydrosph.errors import PlanError, PluginError
from hydrosph.fields import FieldSpec
from hydrosph.registry import Registry
from hydrosph.scheduler import build_plan
from hydrosph.terms import PairTerm, ParticleTerm, TermParams


def params(**kw):
    return TermParams(**kw)


def plan_of(registry, *names, **overrides):
    sel = {n: params() for n in names}
    sel.update(overrides)
    return build_plan(sel, registry)


def test_paper_plan_order(registry):
    plan = plan_of(registry, "kgc", "eos", "continuity", "momentum", "velocity_gradient",
                   "jaumann", "artificial_viscosity", "artificial_stress")
    stages = [p.stage for p in plan.passes]
    assert stages == ["correction", "state", "interaction", "constitutive"]
    state = [t.name for t in plan.passes[1].terms]
    assert state.index("eos") < state.index("artificial_stress_tensor")  # R reads p
    text = plan.explain()
    assert "kgc" in text and "corrected" in text and "Eq 19-26" in text
    assert sum(p.kind == "pair" for p in plan.passes) == 2  # one shared interaction pass


def test_missing_producer_names_term_and_field(registry):
    with pytest.raises(PlanError) as e:
        plan_of(registry, "momentum")
    msg = str(e.value)
    assert "'momentum'" in msg and "'p'" in msg and "eos" in msg


def test_missing_gradient_names_jaumann(registry):
    with pytest.raises(PlanError, match=r"'jaumann' reads field 'grad_v'.*velocity_gradient"):
        plan_of(registry, "jaumann")


def test_disabled_term_is_not_a_producer(registry):
    with pytest.raises(PlanError, match="'p'"):
        build_plan({"eos": params(enabled=False), "momentum": params()}, registry)


def _pair(i, j, xij, yij, r, w, gx, gy, f, c):
    return (0.0,)


def _particle(i, f, c):
    return (0.0,)


def make(base, **attrs):
    body = numba.njit(inline="always")(_pair if base is PairTerm else _particle)
    attrs.setdefault("Params", TermParams)
    attrs[("pair" if base is PairTerm else "particle")] = staticmethod(body)
    return type(attrs["name"].title(), (base,), attrs)


@pytest.fixture
def reg(registry):
    import copy

    r = Registry()
    r.fields = copy.deepcopy(registry.fields)  # never leak test fields into the shared catalogue
    r.terms = dict(registry.terms)
    r.current_plugin = "tests"
    return r


def test_two_owners_of_one_field(reg):
    r2 = make(ParticleTerm, name="other_eos", stage="state", reads=("rho",), writes=("p",))
    reg.add_term(r2)
    with pytest.raises(PlanError) as e:
        plan_of(reg, "eos", "other_eos")
    assert "'p'" in str(e.value) and "'eos'" in str(e.value) and "'other_eos'" in str(e.value)


def test_missing_requirement(reg):
    needs = make(PairTerm, name="needs_kgc", stage="interaction", reads=("m",),
                 accumulates=("drho",), requires=("corrected_gradient",))
    reg.add_term(needs)
    with pytest.raises(PlanError, match=r"'needs_kgc' requires 'corrected_gradient'.*kgc"):
        plan_of(reg, "needs_kgc")
    assert plan_of(reg, "needs_kgc", "kgc").use_kgc


def test_same_pair_stage_dependency_is_refused(reg):
    reads_grad = make(PairTerm, name="reads_grad", stage="interaction", reads=("grad_v",),
                      accumulates=("drho",))
    reg.add_term(reads_grad)
    with pytest.raises(PlanError, match=r"'reads_grad' reads field 'grad_v'.*same pair stage"):
        plan_of(reg, "reads_grad", "velocity_gradient")


def test_cycle_is_reported(reg):
    reg.fields.add(FieldSpec("qa", "1", "test field a"))
    reg.fields.add(FieldSpec("qb", "1", "test field b"))
    reg.add_term(make(ParticleTerm, name="ta", stage="state", reads=("qb",), writes=("qa",)))
    reg.add_term(make(ParticleTerm, name="tb", stage="state", reads=("qa",), writes=("qb",)))
    with pytest.raises(PlanError, match="Cycle detected"):
        plan_of(reg, "ta", "tb")


def test_duplicate_registration_is_an_error(reg):
    with pytest.raises(PluginError, match="registered twice"):
        reg.add_term(make(PairTerm, name="momentum", stage="interaction", reads=("m",),
                          accumulates=("a",)))


def test_unknown_field_is_an_error(reg):
    reg.add_term(make(PairTerm, name="bad", stage="interaction", reads=("nope",),
                      accumulates=("a",)))
    with pytest.raises(PluginError, match="unknown field 'nope'"):
        reg.check_fields()


def test_override_rules(reg):
    """An override needs an owner in an earlier stage; nobody may read the field in between."""
    same = make(ParticleTerm, name="same_stage", stage="state", reads=("rho",), overrides=("p",))
    between = make(PairTerm, name="reads_p_early", stage="boundary", reads=("p",),
                   accumulates=("drho",))
    reg.add_term(same)
    reg.add_term(between)
    with pytest.raises(PlanError, match="owner 'eos' runs in stage state; an override must run "
                                        "in a later stage"):
        plan_of(reg, "eos", "same_stage")
    with pytest.raises(PlanError, match="'reads_p_early' .*reads field 'p' between its owner "
                                        "'eos' and the override by 'wall_pressure'"):
        plan_of(reg, "eos", "reads_p_early", "wall_pressure")
    plan = plan_of(reg, "eos", "wall_pressure", "momentum")  # momentum reads p after both
    assert [p.stage for p in plan.passes] == ["state", "boundary", "interaction"]


def test_constraint_rules(reg):
    """Only constraint-stage terms rewrite state, and they produce and read nothing else."""
    outside = make(ParticleTerm, name="clamp_in_state", stage="state", reads=("rho",),
                   constrains=("rho",))
    writes = make(ParticleTerm, name="constraint_writes", stage="constraint", reads=("rho",),
                  constrains=("rho",), writes=("p",))
    derived = make(ParticleTerm, name="constraint_reads_p", stage="constraint", reads=("p",),
                   constrains=("rho",))
    for bad, msg in ((outside, "only a term of stage constraint"),
                     (writes, "produces p; a constraint runs after the step"),
                     (derived, "reads 'p', a derived field")):
        r = copy.copy(reg)
        r.terms = dict(reg.terms)
        r.add_term(bad)
        with pytest.raises(PluginError, match=msg):
            r.check_fields()
    ok = make(ParticleTerm, name="rho_cap", stage="constraint", reads=("rho", "rho0"),
              constrains=("rho",))
    reg.add_term(ok)
    reg.check_fields()
    plan = plan_of(reg, "eos", "rho_cap")
    assert [p.stage for p in plan.passes] == ["state", "constraint"]
