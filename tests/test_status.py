"""``hydrosph status OUT[.partial]``: where a run is, for a finished run, a ``.partial``, a file
with a ``last_update`` variable, and a file another process holds open for writing."""

import json
import os
import shutil
import subprocess
import sys
import time

import netCDF4
import pytest
from postrun import foreign_netcdf, tiny_run

from hydrosph.cli import main
from hydrosph.runstatus import format_status, run_status

HYDROSPH = [sys.executable, "-m", "hydrosph"]


def test_a_finished_run(capsys):
    assert main(["status", str(tiny_run("rings"))]) == 0
    out = capsys.readouterr().out
    assert "completed" in out and "2e-06 s of 2e-06 s (100.0 %)" in out
    for line in ("frames          3", "probe samples   3", "particles       256",
                 "last update", "4 steps"):
        assert line in out, line
    assert "(file modification time)" not in out      # the run records its last flush


def _without_last_update(src, dst):
    """A copy of an output without the ``last_update`` variable (as older outputs are)."""
    import xarray as xr

    with xr.open_dataset(src) as ds:
        ds.drop_vars("last_update").to_netcdf(dst)


def test_json_and_the_partial_of_a_running_run(tmp_path, capsys):
    part = tmp_path / "r.nc.partial"
    _without_last_update(tiny_run("rings"), part)
    with netCDF4.Dataset(part, "a") as ds:      # as it looks while the run goes on
        ds.status = "running"
        ds.delncattr("wall_time_s")
    assert main(["status", str(tmp_path / "r.nc"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["path"] == str(part) and info["status"] == "running"
    assert info["frames"] == 3 and info["wall_time_s"] is None
    assert info["last_update_from"] == "mtime"
    assert info["last_update"] == pytest.approx(os.path.getmtime(part))
    assert "not recorded" in format_status(info)


def test_last_update_variable_wins_over_mtime(tmp_path):
    path = tmp_path / "r.nc"
    shutil.copy(tiny_run("rings"), path)
    stamp = time.time() - 7200
    with netCDF4.Dataset(path, "a") as ds:
        ds["last_update"][...] = stamp
    info = run_status(path)
    assert info["last_update"] == stamp and info["last_update_from"] == "last_update"
    assert "2.0 h ago" in format_status(info)


WRITER = """
import sys, time
import hydrosph  # as in a run: hydrosph switches HDF5's file locking off before netCDF4 loads
import netCDF4
ds = netCDF4.Dataset(sys.argv[1], "a")
ds.status = "running"
ds.sync()
print("open", flush=True)
sys.stdin.readline()           # hold the file open until the test is done
ds.close()
"""


def _status_while_open(tmp_path, env):
    """``hydrosph status`` in a second process while a third holds the file open for writing
    with netCDF4 (as a run does)."""
    path = tmp_path / "r.nc.partial"
    shutil.copy(tiny_run("rings"), path)
    writer = subprocess.Popen([sys.executable, "-c", WRITER, str(path)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert writer.stdout.readline().strip() == "open"
        return subprocess.run([*HYDROSPH, "status", str(path)], capture_output=True, text=True,
                              env=env, timeout=120)
    finally:
        writer.communicate("done\n", timeout=60)


def test_status_of_a_file_open_for_writing(tmp_path):
    """No environment variable anywhere: the file a hydrosph process writes is readable."""
    env = {k: v for k, v in os.environ.items() if k != "HDF5_USE_FILE_LOCKING"}
    res = _status_while_open(tmp_path, env)
    assert res.returncode == 0, res.stderr
    assert "running" in res.stdout and "frames          3" in res.stdout


@pytest.mark.parametrize("case", ["missing", "foreign"])
def test_bad_inputs_exit_2(tmp_path, capsys, case):
    path = tmp_path / "nothing.nc" if case == "missing" else foreign_netcdf(tmp_path / "f.nc")
    assert main(["status", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1
