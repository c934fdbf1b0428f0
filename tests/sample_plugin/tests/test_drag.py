"""The sample plugin's own tests: its term checked the way hydrosph checks its built-in terms,
with hydrosph.testing only (run by hydrosph's tests/test_plugin_entrypoint.py once installed)."""

import numpy as np
import pytest

from hydrosph import testing
from hydrosph.testing import check_term
from hydrosph_sample_plugin import drag


@pytest.mark.parametrize("k", [0.5, 50.0])
def test_linear_drag_is_minus_k_v(k, tiny_case):  # fixture of hydrosph.testing.fixtures
    res = check_term(drag.LinearDrag, lambda case, grads: {"a": -k * case.v},
                     params={"k": k}, plugins=[drag], case=tiny_case)
    assert res.fields["a"].relative < 1e-12


def test_linear_drag_on_one_body_only():
    case = testing.tiny_case(two_bodies=True)  # body "a" (left half) and body "b"
    on_a = np.arange(case.n) < case.bodies[0].n
    check_term(drag.LinearDrag, lambda c, grads: {"a": np.where(on_a[:, None], -3.0 * c.v, 0.0)},
               params={"k": 3.0, "on": ["a"]}, plugins=[drag], case=case)


def test_linear_drag_is_found_through_its_entry_point(registry):
    assert registry.terms["linear_drag"].obj is drag.LinearDrag
    check_term("linear_drag", lambda case, grads: {"a": -10.0 * case.v})  # default k = 10
