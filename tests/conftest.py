"""The suite uses the helpers third-party plugins use: ``hydrosph.testing`` and its fixtures."""

pytest_plugins = ["hydrosph.testing.fixtures"]  # tiny_case, registry

# tests/sample_plugin is a separate package with its own test suite, run by
# test_plugin_entrypoint.py in the environment where the plugin is installed
collect_ignore = ["sample_plugin"]
