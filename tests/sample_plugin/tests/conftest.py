pytest_plugins = ["hydrosph.testing.fixtures"]  # tiny_case, registry
