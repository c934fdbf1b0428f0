"""Test helpers for hydrosph terms, the ones the built-in terms are tested with.

A plugin tests its term exactly as the built-ins are tested: evaluate it once on a tiny
disordered particle set and compare with an O(N^2) NumPy reference written from the equations::

    from hydrosph.testing import check_term

    def test_linear_drag():
        check_term(LinearDrag, lambda case, grads: {"a": -10.0 * case.v},
                   params={"k": 10.0}, plugins=[drag])

Contents
--------
naive
    O(N^2) NumPy references of every built-in term (test oracles, never used by a run).
tiny_case, TinyCase, Pairs
    A jittered lattice with random v, rho and tau; its naive all-pairs geometry.
base_config, evaluate, DX, H_FACTOR
    The tiny case's config dict; a simulation with exactly the given terms, evaluated once.
check_term, TermCheck, FieldError
    One term against its reference, with an optional momentum-conservation check.
hydrosph.testing.fixtures
    pytest fixtures ``tiny_case`` and ``registry``; enable them with
    ``pytest_plugins = ["hydrosph.testing.fixtures"]`` in a top-level conftest.py.

pytest is not needed to import this package (only the fixtures module imports it).
"""

from . import naive
from .case import DX, H_FACTOR, Pairs, TinyCase, base_config, evaluate, tiny_case
from .check import FieldError, TermCheck, check_term

__all__ = [
    "DX", "FieldError", "H_FACTOR", "Pairs", "TermCheck", "TinyCase", "base_config",
    "check_term", "evaluate", "naive", "tiny_case",
]
