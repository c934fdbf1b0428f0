"""First contact (issue 20): the first minutes speak, the end state is a frame, status and
compare say what a newcomer needs to read their numbers, a study says when its variants
measure the same."""

import os
import re
import selectors
import subprocess
import sys
import time
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr

import hydrosph
from hydrosph.cli import main
from hydrosph.engine.listening import listening
from hydrosph.results.references import Targets
from hydrosph.runs.progress import CompileReport

ROOT = Path(__file__).resolve().parents[1]
RINGS = ROOT / "configs" / "rubber_rings.yaml"
FAST = ["dx=0.003", "time.dt=2e-7", "output.probe_every=2e-6"]


def readme_first_command() -> list[str]:
    """The `hydrosph run ...` of the README's first set-up command."""
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```bash\n(.*?)\n```", text, re.S).group(1)
    run = next(part for part in block.split("&&") if part.strip().startswith("hydrosph run"))
    return run.split()


def seconds_to_first_line(cmd: list[str], env=None) -> tuple[float, str]:
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=env)
    try:
        sel = selectors.DefaultSelector()
        sel.register(proc.stdout, selectors.EVENT_READ)
        sel.register(proc.stderr, selectors.EVENT_READ)
        for key, _ in sel.select(timeout=60):
            return time.perf_counter() - t0, key.fileobj.readline().decode()
        return float("inf"), ""
    finally:
        proc.kill()
        proc.wait()


def test_the_readme_first_command_speaks_within_two_seconds(tmp_path):
    cmd = readme_first_command()
    assert cmd[:3] == ["hydrosph", "run", "configs/elastic_plate_impact_tl.yaml"]
    out = str(tmp_path / "plate.nc")
    cmd = [sys.executable, "-m", "hydrosph", *cmd[1:cmd.index("-o") + 1], out]
    seconds, line = seconds_to_first_line(cmd)
    assert seconds < 2.0 and line.startswith("hydrosph: run configs/elastic_plate_impact_tl"), \
        (seconds, line)


def test_compiling_is_announced_with_a_count_only_when_it_takes_long():
    lines = []
    report = CompileReport(lines.append)
    report.QUIET_S = 0.05
    report.planned(2)
    report.started("correction")
    time.sleep(0.3)                 # numba compiling: the count is announced
    report.finished("correction")
    report.started("interaction")
    report.finished("interaction")
    report.close()
    assert lines[0].startswith("compiling 2 passes with numba") and "0 done" in lines[0]
    assert lines[1].startswith("compiled 1/2: correction (")
    assert lines[2].startswith("compiled 2/2: interaction (") and "ready in" in lines[3]
    quick = []                      # loaded from the cache at once: nothing to say
    report = CompileReport(quick.append)
    report.planned(1)
    report.started("state")
    report.finished("state")
    report.close()
    time.sleep(CompileReport.QUIET_S + 0.2)
    assert quick == []


def test_a_run_tells_its_listener_every_pass_it_compiles():
    class Names:
        def __init__(self):
            self.planned_n, self.names, self.closed = 0, [], False

        def planned(self, n):
            self.planned_n += n

        def started(self, name):
            self.names.append(name)

        def finished(self, name):
            assert self.names[-1] == name

        def close(self):
            self.closed = True

    cfg = hydrosph.load_config(RINGS, overrides=FAST)
    with listening(Names()) as names:
        sim = hydrosph.Simulation(cfg)
    assert names.closed and names.planned_n == len(names.names) == len(sim.passes) + len(
        sim.after_step) + 1
    assert names.names == [cp.stage for cp in (*sim.passes, *sim.after_step)] + [
        "neighbour search"]


def test_a_multirate_run_counts_its_sub_step_passes_from_the_start():
    """The compile report's total is known before the first pass compiles (no '7/7' followed
    by '8/12' when the solids' sub-step passes come after the main plan's)."""
    class Totals:
        def __init__(self):
            self.total, self.seen = 0, []

        def planned(self, n):
            self.total += n

        def started(self, name):
            self.seen.append(self.total)

        def finished(self, name):
            pass

        def close(self):
            pass

    cfg = hydrosph.load_config(ROOT / "configs" / "elastic_plate_impact_tl.yaml",
                               overrides=["dx=0.004", "time.t_end=0.001"])
    with listening(Totals()) as totals:
        sim = hydrosph.Simulation(cfg)
    assert sim.solid is not None and sim.solid.passes
    n = len(sim.passes) + len(sim.after_step) + 1 + len(sim.solid.passes)
    assert totals.seen == [n] * n


def _run(tmp_path, name: str, *sets, resume=False):
    out = tmp_path / f"{name}.nc"
    argv = ["run", str(RINGS), "-o", str(out), "-q", "--unsafe-dx",
            *[a for s in [*FAST, *sets] for a in ("--set", s)]]
    assert main(argv + (["--resume"] if resume else [])) == 0
    return out


def test_the_end_state_is_always_a_frame(tmp_path):
    """A t_end between two frame times ends with a frame at t_end (it had left the last frame
    at the last multiple of output.every: a quick study measured t = 0, issue 20)."""
    out = _run(tmp_path, "short", "time.t_end=3.3e-5", "output.every=2e-5")
    with hydrosph.open_run(out) as ds:
        assert np.allclose(ds.time.values, [0.0, 2e-5, 3.3e-5], rtol=0, atol=1e-12)
        assert int(ds.frames_written) == ds.sizes["time"] == 3   # allocated exactly
        assert np.isfinite(ds.position.values).all()
    quick = _run(tmp_path, "quick", "time.t_end=1.2e-5", "output.every=2e-5")
    with hydrosph.open_run(quick) as ds:                          # t_end before any frame time
        assert np.allclose(ds.time.values, [0.0, 1.2e-5], rtol=0, atol=1e-12)


def test_an_extension_drops_the_end_frame_as_a_longer_run_would(tmp_path):
    """Extending a run that ended between frames equals one run to the later t_end: the
    checkpoint is taken before the end frame, so the extension continues without it."""
    straight = _run(tmp_path, "straight", "time.t_end=6e-5", "output.every=2e-5")
    out = _run(tmp_path, "extended", "time.t_end=3.3e-5", "output.every=2e-5")
    _run(tmp_path, "extended", "time.t_end=6e-5", "output.every=2e-5", resume=True)
    with xr.open_dataset(straight) as a, xr.open_dataset(out) as b:
        assert dict(a.sizes) == dict(b.sizes)
        for name in a.variables:
            if name != "last_update":
                assert np.array_equal(a[name].values, b[name].values,
                                      equal_nan=a[name].dtype.kind == "f"), name


def test_status_reads_the_probes_when_no_frame_is_newer(tmp_path):
    """A running run whose only frame is t = 0: its probes tell how far it is (it said 0 s)."""
    out = _run(tmp_path, "run", "time.t_end=4e-5", "output.every=2e-5")
    with netCDF4.Dataset(out, "a") as nc:   # as the file looks while the run is going
        nc["frames_written"][...] = 1
        nc.setncattr("status", "running")
    from hydrosph.runs.runstatus import format_status, run_status

    info = run_status(out)
    assert info["t_last"] == 0.0 and info["t_reached"] == pytest.approx(4e-5)
    assert info["fraction"] == pytest.approx(1.0)
    text = format_status(info)
    assert "4e-05 s (its last probe sample; last frame at 0 s) of 4e-05 s (100.0 %)" in text


# ---------------------------------------------------------------------------- compare
M = {"t_run_end": 0.04, "peak": 0.014, "t_peak": 0.04, "ref_peak": 0.046, "ref_t_peak": 0.16,
     "peak_error": -0.699, "t_peak_error": -0.12, "onset": 0.02, "ref_onset": 0.0436}


def test_a_run_that_ends_before_the_reference_peak_is_not_judged():
    ok, why = Targets(peak=0.1, t_peak=0.02).verdict(M)
    assert ok is None and why == ("the run ends at 0.040 s, before the reference's peak at "
                                  "0.160 s")
    ok, why = Targets(peak=0.1, onset=0.01).verdict(M)           # the onset can be judged
    assert ok is False and why.startswith("onset 0.0236 s early (target 0.01 s)")
    assert "not judged: the run ends at 0.040 s" in why


def test_a_missed_target_says_which_tolerance_and_by_how_much():
    m = dict(M, t_run_end=0.3, peak=0.0468, ref_peak=0.0483, t_peak=0.13, ref_t_peak=0.16,
             peak_error=-0.031, t_peak_error=-0.03, onset=0.1102, ref_onset=0.1)
    ok, why = Targets(peak=0.1, t_peak=0.02, onset=0.01).verdict(m)
    assert ok is False
    assert why == "peak 0.030 s early (target 0.02 s); onset 0.0102 s late (target 0.01 s)"
    assert Targets(peak=0.1).verdict(m) == (True, "")


def test_the_compare_table_explains_its_stars_and_its_missing_rms():
    from hydrosph.results.validation import _table

    row = dict(M, component="dx", probe="tip", reference="experiment A", target=True,
               ref_t_start=0.05, rms=float("nan"), covered=0.0)
    row["pass"], row["verdict"] = Targets(peak=0.1).verdict(row)
    text = _table([row], ["tip"], Targets(peak=0.1))
    assert "| 14.0 * (46.0) |" in text and "not judged: the run ends at 0.040 s" in text
    assert "- experiment A (*): the run ends at 0.040 s, before this reference's peak" in text
    assert ("- RMS n/a for experiment A: none of its points lies within the run's times (0 to "
            "0.040 s; the reference starts at 0.050 s)") in text
    assert "MISSED" not in text


# ---------------------------------------------------------------------------- studies
def _study(strain, status=("completed",) * 3):
    iface = {"source": "hydrosph.validation.interface", "long_name": "x", "units": "1"}
    return xr.Dataset({"status": ("variant", list(status)),
                       "probe_t_end": ("variant", [0.005] * 3),
                       "pair_strain": ("variant", strain, iface),
                       "min_gap": ("variant", [np.nan] * 3, iface)},
                      coords={"variant": ["shipped", "no_kgc", "eq11"]})


def test_a_study_says_which_variants_measured_the_same():
    from hydrosph.studies.studyresult import identical_note, identical_variants, metrics_markdown

    ds = _study([0.1, 0.2, 0.1])
    assert identical_variants(ds) == [["shipped", "eq11"]]
    note = identical_note(ds)
    assert note.startswith("identical metrics: shipped = eq11 - what these variants switch "
                           "made no difference to any metric by t = 0.005 s")
    assert identical_variants(_study([0.1, 0.2, 0.3])) == []
    assert identical_variants(_study([0.1, 0.1, 0.3], ("completed", "failed", "completed"))) == []
    water = _study([np.nan] * 3)   # a water-only case: nothing measured, nothing "identical"
    assert identical_variants(water) == [] and identical_note(water) is None
    from hydrosph.studies.studyresult import _md_interface

    assert _md_interface(water) == ["No interface metrics: no variant has fluid next to a solid "
                                    "body (or none completed), so there is nothing to measure "
                                    "here."]
    assert "| shipped | 0.1 | - |" in "\n".join(_md_interface(ds))
