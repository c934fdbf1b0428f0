"""CLI contract: exit codes, one-line errors without tracebacks, never overwrite results."""

import json
import subprocess
from pathlib import Path

from hydrosph.cli import main

ROOT = Path(__file__).parent.parent
RINGS = str(ROOT / "configs" / "rubber_rings.yaml")
#: 2.5 particles across each ring: coarse on purpose (fast), hence --unsafe-dx
TINY = ["--set", "dx=0.004", "--set", "time.t_end=2e-6", "--set", "time.dt=5e-7",
        "--set", "output.every=1e-6", "--unsafe-dx"]


def test_validate_ok(capsys):
    assert main(["validate", RINGS]) == 0
    assert "valid" in capsys.readouterr().out


def test_invalid_config_exit_2_names_field(capsys):
    assert main(["validate", RINGS, "--set", "time.dt=-1"]) == 2
    err = capsys.readouterr().err
    assert "time.dt" in err and "Traceback" not in err


def test_plan_refusal_exit_2(capsys):
    assert main(["plan", RINGS, "--set", "terms.eos.enabled=false"]) == 2
    err = capsys.readouterr().err
    assert "'p'" in err and "eos" in err


def test_plan_prints_passes(capsys):
    assert main(["plan", RINGS, "--set", "dx=0.002"]) == 0
    out = capsys.readouterr().out
    assert "ring_left" in out and "interaction [pair pass]" in out and "tau <- dtau" in out


def test_schema_is_json(capsys):
    assert main(["schema"]) == 0
    assert "properties" in json.loads(capsys.readouterr().out)


def test_plugins_lists_everything(capsys):
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    for name in ("kgc", "artificial_stress", "elastic_solid", "rubber_rings", "wendland_c2",
                 "leapfrog"):
        assert name in out


def test_run_never_overwrites_without_flag(tmp_path, capsys):
    out = tmp_path / "r.nc"
    out.write_text("precious")
    assert main(["run", RINGS, "-o", str(out), "-q", *TINY]) == 2
    assert "already exists" in capsys.readouterr().err
    assert out.read_text() == "precious"
    # an invalid config with --overwrite must not touch the file either
    assert main(["run", RINGS, "-o", str(out), "--overwrite", "-q", "--set", "dx=-1"]) == 2
    assert out.read_text() == "precious"
    assert main(["run", RINGS, "-o", str(out), "--overwrite", "-q", *TINY]) == 0
    assert out.read_bytes()[:4] == b"\x89HDF"


def test_missing_output_folder_exit_2(tmp_path, capsys):
    assert main(["run", RINGS, "-o", str(tmp_path / "no" / "r.nc"), "-q", *TINY]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_unstable_run_exit_1_and_keeps_partial_file(tmp_path, capsys):
    out = tmp_path / "blowup.nc"
    # 40 x the stability limit and 2.5 particles across, on purpose: it must blow up
    rc = main(["run", RINGS, "-o", str(out), "-q", "--set", "dx=0.004", "--set", "time.dt=2e-4",
               "--set", "time.t_end=2e-2", "--set", "output.every=2e-4", "--unsafe-dt",
               "--unsafe-dx"])
    assert rc == 1
    assert "unstable" in capsys.readouterr().err
    assert not out.exists()          # OUT is for completed runs; a failed one stays .partial
    import hydrosph

    with hydrosph.open_run(out) as ds:               # falls back to OUT.partial
        assert ds.attrs["status"] == "failed"
        assert ds.sizes["time"] == int(ds.frames_written) >= 1
        assert ds.sizes["probe_time"] >= 1           # the samples before the blow-up are kept


def test_console_script_installed():
    """The `hydrosph` command that pip installed (not `python -m`) runs and exits 2 on bad
    input."""
    import sysconfig

    script = Path(sysconfig.get_path("scripts")) / "hydrosph"
    assert script.is_file(), f"no console script at {script}; pip install -e . installs it"
    res = subprocess.run([str(script), "--version"], capture_output=True, text=True)
    assert res.returncode == 0 and res.stdout.startswith("hydrosph ")
    res = subprocess.run([str(script), "validate", RINGS, "--set", "dx=-1"], capture_output=True,
                         text=True)
    assert res.returncode == 2 and "dx" in res.stderr and "Traceback" not in res.stderr


def test_run_without_a_terminal_prints_progress_lines(tmp_path, capsys, monkeypatch):
    """Under capture (no tty) `run` logs plain progress lines instead of a bar."""
    from hydrosph.progress import Progress

    monkeypatch.setattr(Progress, "LINE_EVERY", 0.0)
    assert main(["run", RINGS, *TINY, "-o", str(tmp_path / "x.nc")]) == 0
    err = capsys.readouterr().err.splitlines()
    lines = [e for e in err if e.startswith("hydrosph: t = ")]
    assert len(lines) >= 4 and "steps/s" in lines[0] and "ETA" in lines[0]
    assert "(100.0 %)" in lines[-1]
    assert main(["run", RINGS, *TINY, "-q", "-o", str(tmp_path / "y.nc")]) == 0
    assert "hydrosph: t = " not in capsys.readouterr().err
