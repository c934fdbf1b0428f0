"""Studies on Dask distributed (issue 12): a tiny study on a LocalCluster of two workers, a
failing variant, a rerun that skips what is done, a worker killed mid-task, the same study on a
real `dask scheduler` with two `dask worker` processes, and invalid study files refused."""

import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import hydrosph
from hydrosph.cli import main

ROOT = Path(__file__).resolve().parents[2]
RINGS = ROOT / "configs" / "rubber_rings.yaml"
TINY = f"""
base: {RINGS}
set: ["time.dt=2e-7", "time.t_end=6e-5", "output.every=2e-5", "output.probe_every=4e-6"]
variants:
  shipped: {{}}
  no_kgc: {{terms.kgc.enabled: false}}
grid:
  dx: [0.003, 0.0025]
"""
#: variables that depend on the wall clock or the file, not on the physics
CLOCK = {"wall_time", "output_file"}


def write(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text))
    return path


def env1():
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    env.pop("HDF5_USE_FILE_LOCKING", None)
    return env


def cold(root: Path) -> dict:
    """The environment of a fresh install: empty hydrosph and numba caches, and no
    NUMBA_NUM_THREADS anywhere (issue 20: every variant whose passes were not cached failed
    with numba's 'Cannot set NUMBA_NUM_THREADS ... once the threads have been launched')."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_NUM_THREADS", "HDF5_USE_FILE_LOCKING")}
    for name in ("HYDROSPH_CACHE_DIR", "NUMBA_CACHE_DIR"):
        folder = root / name.lower()
        assert not folder.exists() or not any(folder.iterdir())
        folder.mkdir(parents=True, exist_ok=True)
        env[name] = str(folder)
    return env


def study_cmd(*args, env=None, **kw):
    return subprocess.Popen([sys.executable, "-m", "hydrosph", "study", *map(str, args)],
                            cwd=ROOT, env=env or env1(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def same_results(a: Path, b: Path) -> None:
    with xr.open_dataset(a) as x, xr.open_dataset(b) as y:
        assert list(x.variant.values) == list(y.variant.values)
        for name in x.variables:
            if name in CLOCK:
                continue
            eq = np.array_equal(x[name].values, y[name].values,
                                equal_nan=x[name].dtype.kind == "f")
            assert eq, name


def _cluster(env, workers: int = 1):
    """A real `dask scheduler` and its `dask worker` processes: (address, [processes])."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen(["dask", "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    time.sleep(2.0)
    procs += [subprocess.Popen(["dask", "worker", address, "--nthreads", "1", "--no-dashboard"],
                               env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
              for _ in range(workers)]
    return address, procs


def _stop(procs, kill: bool = False) -> None:
    """End the scheduler and worker processes of :func:`_cluster` (``kill``: SIGKILL)."""
    for p in procs:
        if kill:
            p.kill()
        else:
            p.terminate()
    for p in procs:
        p.wait(timeout=30)


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    """The tiny study on a LocalCluster of two worker processes, from empty caches."""
    root = tmp_path_factory.mktemp("study")
    spec = write(root / "tiny.yaml", TINY)
    proc = study_cmd(spec, "-o", root / "local", "--workers", "2", "--plot",
                     env=cold(root / "caches"))
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    return spec, root / "local", out, err


def test_the_combined_result_is_labeled_by_variant_and_coordinates(local):
    spec, out, stdout, stderr = local
    assert "4 of 4 variants completed" in stdout and "study: variant" not in stderr
    assert "study: 4 done, 0 failed" in stderr                       # the progress lines
    with xr.open_dataset(out / "study.nc") as ds:
        assert sorted(ds.variant.values) == sorted(["shipped,dx=0.003", "shipped,dx=0.0025",
                                                    "no_kgc,dx=0.003", "no_kgc,dx=0.0025"])
        assert ds.kgc.dims == ("variant",) and ds.dx.dims == ("variant",)
        assert list(ds.where(ds.kgc == False, drop=True).variant.values) == [  # noqa: E712
            "no_kgc,dx=0.003", "no_kgc,dx=0.0025"]
        assert float(ds.sel(variant="shipped,dx=0.0025").dx) == 0.0025
        assert set(ds.status.values) == {"completed"}
        assert ds.probe_displacement.dims == ("variant", "time", "probe", "space")
        assert np.isfinite(ds.probe_displacement.values).all()
        assert ds.pair_strain.attrs["long_name"] and "units" in ds.wall_time.attrs
    for name in ("metrics.md", "metrics.csv"):
        assert (out / name).stat().st_size > 200
    assert len(list((out / "plots").glob("*.png"))) >= 2
    for v in ("shipped,dx=0.003", "no_kgc,dx=0.0025"):    # each variant's own output
        with hydrosph.open_run(out / f"{v}.nc") as ds:
            assert ds.attrs["status"] == "completed"


def test_a_rerun_skips_what_is_done(local, capsys):
    spec, out, _, _ = local
    stamps = {p.name: p.stat().st_mtime_ns for p in out.glob("*.nc")}
    assert main(["study", str(spec), "-o", str(out), "-q"]) == 0
    assert "4 of 4 variants completed" in capsys.readouterr().out
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("*.nc") if p.name != "study.nc"} == {
        k: v for k, v in stamps.items() if k != "study.nc"}


def test_a_changed_base_config_is_not_mixed_with_old_results(local, tmp_path, capsys):
    spec, out, _, _ = local
    changed = write(tmp_path / "tiny.yaml", TINY.replace(   # the same study, edited
        'set: ["time.dt=2e-7"', 'set: ["terms.artificial_viscosity.alpha=0.5", "time.dt=2e-7"'))
    assert main(["study", str(changed), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert "was made with another config" in err and "terms.artificial_viscosity.alpha" in err


def test_the_same_study_on_a_real_dask_scheduler_gives_the_same_result(local, tmp_path):
    """From empty caches too: the scheduler, its two workers and the client all start on
    fresh cache folders, none with NUMBA_NUM_THREADS set."""
    spec, out, _, _ = local
    env = cold(tmp_path / "caches")
    address, procs = _cluster(env, workers=2)
    try:
        proc = study_cmd(spec, "-o", tmp_path / "remote", "--scheduler", address, env=env)
        stdout, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, err
        assert "4 of 4 variants completed" in stdout and "study: variant" not in err
    finally:
        _stop(procs)
    same_results(out / "study.nc", tmp_path / "remote" / "study.nc")


def test_a_failing_variant_is_recorded_and_the_others_complete(tmp_path, capsys):
    spec = write(tmp_path / "fails.yaml", f"""
        base: {RINGS}
        set: ["dx=0.003", "time.dt=2e-7", "time.t_end=4e-4", "output.every=1e-4"]
        unsafe_dt: true
        variants:
          shipped: {{}}
          blowup: {{time.dt: 2.0e-4}}
        """)
    assert main(["study", str(spec), "-o", str(tmp_path / "out"), "--workers", "2", "-q"]) == 1
    out = capsys.readouterr().out
    assert "1 of 2 variants completed" in out and "blowup: failed" in out
    with xr.open_dataset(tmp_path / "out" / "study.nc") as ds:
        status = dict(zip(ds.variant.values, ds.status.values))
        assert status == {"shipped": "completed", "blowup": "failed"}
        err = str(ds.error.sel(variant="blowup").values)
        assert "unstable" in err or "faster than" in err


def test_a_worker_killed_mid_task_is_replaced_and_the_study_completes(tmp_path):
    spec = write(tmp_path / "long.yaml", f"""
        base: {RINGS}
        set: ["dx=0.002", "time.dt=2e-7", "time.t_end=1.2e-3", "output.every=4e-5"]
        unsafe_dx: true
        variants:
          a: {{}}
          b: {{terms.artificial_stress.e: 0.2}}
        """)
    out = tmp_path / "out"
    proc = study_cmd(spec, "-o", out, "--workers", "2", "-q")
    lock = out / "a.nc.lock"
    t0 = time.time()
    while not (lock.exists() and lock.read_text().startswith("pid")):
        assert proc.poll() is None and time.time() - t0 < 300, proc.communicate()
        time.sleep(0.1)
    while not (out / "a.nc.checkpoint").exists():
        time.sleep(0.1)
    worker = int(lock.read_text().split()[1])    # the worker process running variant a
    os.kill(worker, signal.SIGKILL)
    stdout, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert "2 of 2 variants completed" in stdout
    with hydrosph.open_run(out / "a.nc") as ds:
        assert ds.attrs["status"] == "completed"


def test_ctrl_c_stops_the_study_and_a_rerun_continues(tmp_path):
    """SIGINT to the study: finished variants are kept; the same command continues the rest."""
    spec = write(tmp_path / "three.yaml", f"""
        base: {RINGS}
        set: ["dx=0.002", "time.dt=2e-7", "output.every=4e-5"]
        unsafe_dx: true
        variants:
          quick: {{time.t_end: 4.0e-5}}
          long1: {{time.t_end: 2.0e-3}}
          long2: {{time.t_end: 2.0e-3}}
        """)
    out = tmp_path / "out"
    proc = study_cmd(spec, "-o", out, "--workers", "2", "-q")
    t0 = time.time()
    while not ((out / "quick.nc").exists() and (out / "long1.nc.checkpoint").exists()
               and (out / "long2.nc.checkpoint").exists()):
        assert proc.poll() is None and time.time() - t0 < 300, proc.communicate()
        time.sleep(0.1)
    stamp = (out / "quick.nc").stat().st_mtime_ns
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "study stopped: " in err and "run the same command again" in err
    with hydrosph.open_run(out / "quick.nc") as ds:
        assert ds.attrs["status"] == "completed"
    proc = study_cmd(spec, "-o", out, "--workers", "2", "-q")
    stdout, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert "3 of 3 variants completed" in stdout
    assert (out / "quick.nc").stat().st_mtime_ns == stamp       # not run again


@pytest.mark.parametrize("text, says", [
    ("variants: {{a: {{}}}}", "base: required field is missing"),
    ("base: nowhere.yaml", "nowhere.yaml"),
    ("base: {rings}\nvariants: {{}}", "at least one variant"),
    ("base: {rings}\nvariants: {{'a b': {{}}}}", "variant name 'a b'"),
    ("base: {rings}\nvariants: {{a: {{'not a key!': 1}}}}", "is not a dotted config key"),
    ("base: {rings}\ngrid: {{dx: []}}", "dx: give at least one value"),
    ("base: {rings}\ngrid: {{dx: [0.002, 0.002]}}", "listed twice"),
    ("base: {rings}\nvarients: {{a: {{}}}}", "varients: unknown key"),
    ("base: {rings}\nvariants: {{a: {{terms.kgc.enabled: 3}}}}",
     "variant 'a': invalid configuration"),
    ("base: {rings}\nvariants: {{a: {{terms.no_such_term.x: 1}}}}", "terms.no_such_term"),
    ("base: {rings}\ngrid: {{dx: [-1.0]}}", "variant 'dx=-1': invalid configuration"),
    ("base: {rings}\ngrid: {{dx: [0.1]}}", "variant 'dx=0.1'"),
    ("base: {rings}\nset: [dx]", "dotted.key=value"),
    ("base: {rings}\nunsafe_dx: 1", "unsafe_dx: expected true or false"),
    ("- a list", "top level must be a mapping"),
])
def test_invalid_study_files_are_refused_naming_the_field(text, says, tmp_path, capsys):
    spec = tmp_path / "bad.yaml"
    spec.write_text(text.format(rings=RINGS))
    assert main(["study", str(spec), "-o", str(tmp_path / "out"), "-q"]) == 2
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err, err
    assert not (tmp_path / "out").exists()


def test_dry_run_prints_variants_and_plans(tmp_path, capsys):
    spec = write(tmp_path / "tiny.yaml", TINY)
    assert main(["study", str(spec), "-o", str(tmp_path / "out"), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "4 variants" in out and "no_kgc,dx=0.0025: terms.kgc.enabled=false dx=0.0025" in out
    assert "coordinates: kgc=False, dx=0.0025" in out and "Plan:" in out
    assert not (tmp_path / "out").exists()


def test_the_study_schema_is_printed(capsys):
    import json

    assert main(["schema", "--study"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert {"base", "set", "variants", "grid"} <= set(schema["properties"])
    assert all(p.get("description") for p in schema["properties"].values())


def _long_study(tmp_path):
    return write(tmp_path / "long.yaml", f"""
        base: {RINGS}
        set: ["dx=0.002", "time.dt=2e-7", "time.t_end=4e-3", "output.every=4e-5"]
        unsafe_dx: true
        variants:
          a: {{}}
          b: {{terms.artificial_stress.e: 0.2}}
        """)


def _running(out: Path, name: str, proc, timeout: float = 300) -> None:
    t0 = time.time()
    while not (out / f"{name}.nc.checkpoint").exists():
        assert proc.poll() is None and time.time() - t0 < timeout, proc.communicate()
        time.sleep(0.1)


def test_ctrl_c_on_an_external_scheduler_stops_the_runs_on_the_workers(tmp_path):
    """Issue 24: the client's Ctrl-C stopped only the client; the variants kept running on the
    workers. Now each running variant is asked to stop (its stop file) and writes its
    checkpoint; the queued one never starts; the same command continues both."""
    env = env1()
    address, procs = _cluster(env)
    try:
        out = tmp_path / "out"
        proc = study_cmd(_long_study(tmp_path), "-o", out, "--scheduler", address, "-q",
                         env=env)
        _running(out, "a", proc)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 130, err
        assert "study stopped" in err and "still running" not in err
        assert lock_free(out / "a.nc.lock")              # the run itself has stopped
        with hydrosph.open_run(out / "a.nc.partial") as ds:
            assert ds.attrs["status"] == "interrupted"
        assert not (out / "b.nc.partial").exists()        # queued: never started
    finally:
        _stop(procs)


def test_a_dead_scheduler_is_said_and_nothing_is_combined(tmp_path):
    """Issue 24: a scheduler that dies marked every variant failed and wrote study.nc while a
    run went on. Now the client says what each variant's files show and combines nothing."""
    env = env1()
    address, procs = _cluster(env)
    try:
        out = tmp_path / "out"
        proc = study_cmd(_long_study(tmp_path), "-o", out, "--scheduler", address, "-q",
                         env=env)
        _running(out, "a", proc)
        procs[0].kill()                                   # the scheduler dies
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 1, err
        assert "scheduler at " + address + " went away" in err and "Traceback" not in err
        assert "not started (b)" in err
        assert not (out / "study.nc").exists() and not (out / "metrics.md").exists()
    finally:
        _stop(procs, kill=True)


def lock_free(lock: Path) -> bool:
    from hydrosph.runs.runfiles import lock_holder

    return lock_holder(lock) is None
