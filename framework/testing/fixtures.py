"""pytest fixtures for plugin test suites.

Enable them in the plugin's top-level ``conftest.py``::

    pytest_plugins = ["hydrosph.testing.fixtures"]

Fixtures
--------
tiny_case
    A fresh :func:`hydrosph.testing.tiny_case` (default arguments) per test.
registry
    The process-wide registry (built-ins and installed entry points), once per session.
"""

import pytest

from .case import tiny_case as _tiny_case


@pytest.fixture(name="tiny_case")
def tiny_case_fixture():
    """A fresh default :class:`~hydrosph.testing.TinyCase` (tests may modify it)."""
    return _tiny_case()


@pytest.fixture(scope="session", name="registry")
def registry_fixture():
    """The default :class:`~hydrosph.registry.Registry` (built-ins and installed entry points)."""
    from ..pluginmanager import default_registry

    return default_registry()[1]
