"""A third-party plugin installed with pip, found through the `hydrosph` entry point group."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

HERE = Path(__file__).parent
SAMPLE = HERE / "sample_plugin"


@pytest.fixture(scope="module")
def plugin_env(tmp_path_factory):
    """Install the sample plugin with pip into a private target folder (a real entry point)."""
    target = tmp_path_factory.mktemp("site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--target", str(target), str(SAMPLE)],
                   check=True, capture_output=True)
    env = dict(os.environ)
    env["PYTHONPATH"] = str(target) + os.pathsep + env.get("PYTHONPATH", "")
    env.pop("HYDROSPH_DISABLE_PLUGIN_AUTOLOAD", None)
    return env


def run(env, *args, code=None):
    cmd = [sys.executable, "-c", code] if code else [sys.executable, "-m", "hydrosph.cli", *args]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=HERE.parent)


def test_plugin_term_is_listed_with_its_plugin(plugin_env):
    out = run(plugin_env, "plugins")
    assert out.returncode == 0, out.stderr
    line = next(l for l in out.stdout.splitlines() if "linear_drag" in l)
    assert "sample_drag" in line


def test_plugin_term_selectable_from_yaml_and_acts(plugin_env, tmp_path):
    out = run(plugin_env, "plan", "configs/rubber_rings.yaml", "--set", "dx=0.002",
              "--set", "terms.linear_drag.k=50")
    assert out.returncode == 0, out.stderr
    assert "linear_drag" in out.stdout and "external" in out.stdout
    code = textwrap.dedent("""
        import numpy as np, hydrosph
        from hydrosph.simulation import Simulation
        cfg = hydrosph.load_config("configs/rubber_rings.yaml",
            overrides=["dx=0.002", "terms={linear_drag: {k: 50.0}}"])
        sim = Simulation(cfg)
        sim.evaluate()
        f = sim.store.arrays
        assert np.allclose(f["a"], -50.0 * f["v"]), "drag not applied"
        print("ok")
    """)
    res = run(plugin_env, code=code)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "ok"


def test_plugin_own_tests_pass_with_hydrosph_testing(plugin_env, tmp_path):
    """The plugin's test suite (tests/sample_plugin/tests, hydrosph.testing only) passes where
    the plugin is installed; run from elsewhere so that the installed copy is imported."""
    env = dict(plugin_env, PYTHONDONTWRITEBYTECODE="1")  # write nothing into the source tree
    res = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider",
                          str(SAMPLE / "tests")], env=env, capture_output=True, text=True,
                         cwd=tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "4 passed" in res.stdout, res.stdout
    assert f"rootdir: {SAMPLE}" in res.stdout  # the plugin's own pytest config, not hydrosph's


def test_autoload_can_be_disabled(plugin_env):
    env = dict(plugin_env, HYDROSPH_DISABLE_PLUGIN_AUTOLOAD="1")
    out = run(env, "plugins")
    assert out.returncode == 0 and "linear_drag" not in out.stdout
    out = run(env, "validate", "configs/rubber_rings.yaml", "--set", "terms.linear_drag.k=1")
    assert out.returncode == 2 and "terms.linear_drag" in out.stderr
