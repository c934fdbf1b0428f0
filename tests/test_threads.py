"""Threads: the numbers of a run do not depend on the thread count or the threading layer, and
hydrosph's waiting policy (docs/user-guide.md, "Threads"; docs/performance.md, "Sharing the
machine")."""

import importlib.metadata
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hydrosph

ROOT = Path(__file__).resolve().parents[1]
RINGS = ROOT / "configs" / "rubber_rings.yaml"
FAST = ["dx=0.003", "time.dt=2e-7", "time.t_end=1e-4", "output.every=5e-5"]


def _run(tmp_path, threads: int):
    cfg = hydrosph.load_config(RINGS, overrides=[*FAST, f"threads={threads}"])
    return hydrosph.run(cfg, out=tmp_path / f"t{threads}.nc", progress=False, unsafe_dx=True)


def test_one_and_two_threads_give_the_same_numbers(tmp_path):
    a, b = _run(tmp_path, 1), _run(tmp_path, 2)
    floats = [v for v in a.data_vars if a[v].dtype.kind == "f" and v != "last_update"]
    assert floats and all(np.array_equal(a[v].values, b[v].values, equal_nan=True)
                          for v in floats), [v for v in floats
                                             if not np.array_equal(a[v].values, b[v].values,
                                                                   equal_nan=True)]


def test_a_run_records_its_threads_and_its_code(tmp_path):
    import re

    attrs = _run(tmp_path, 1).attrs
    assert re.fullmatch(r"1 numba threads \((tbb|omp|workqueue)\)", attrs["threads"])
    assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?|unknown \(not a git checkout\)",
                        attrs["hydrosph_commit"])


def _probe(env_extra: dict, drop=("NUMBA_THREADING_LAYER", "OMP_WAIT_POLICY")) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env.update(env_extra)
    code = ("import json, os, numpy as np, hydrosph, numba\n"
            "from hydrosph.neighbours import max_displacement2\n"
            "x = np.zeros((64, 2)); max_displacement2(x, x)\n"
            "print(json.dumps({'wait': os.environ.get('OMP_WAIT_POLICY'), "
            "'layer': numba.threading_layer()}))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, timeout=300)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_threads_wait_passively_unless_the_user_chose_a_layer():
    assert _probe({})["wait"] == "PASSIVE"
    chosen = _probe({"NUMBA_THREADING_LAYER": "omp"})
    assert chosen == {"wait": None, "layer": "omp"}  # the user's layer, with its own waiting
    assert _probe({"OMP_WAIT_POLICY": "ACTIVE"})["wait"] == "ACTIVE"  # never overridden


def _has_tbb() -> bool:
    try:
        importlib.metadata.version("tbb")  # a wheel of libraries: no module to import
    except importlib.metadata.PackageNotFoundError:
        return False
    return True


@pytest.mark.skipif(not _has_tbb(), reason="the tbb package is a dependency on x86-64 Linux and Windows only")
def test_tbb_is_the_layer_where_it_is_installed():
    assert _probe({})["layer"] == "tbb"
