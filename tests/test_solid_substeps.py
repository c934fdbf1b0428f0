"""The solids' sub-step of a multi-rate run, checked before the run against their stability
limit: the real failure (a steel gate in 40 sub-steps, accepted before, blew up at the first
step), its refusal with the smallest count that passes (which runs), and ``auto`` reported by
``validate``, ``plan`` and the output."""

import re

import pytest

import hydrosph
from hydrosph.cli import main
from hydrosph.preflight import SOLID_CFL

#: the total-Lagrangian gate of steel (E = 200 GPa, nu = 0.3): P-wave speed 5,856 m/s, so its
#: limit h / c_p at dx = 2 mm is 4.44e-7 s against the water's 5.8e-5 s
MATERIAL = ("materials.rubber={type: elastic_solid, density: 7850.0, youngs_modulus: 2.0e+11, "
            "poisson_ratio: 0.3}")
STEEL = ["configs/elastic_gate_tl_ic.yaml", "--unsafe-dx", "--set", "dx=0.002", "--set",
         MATERIAL, "--set", "time.dt=1.5e-5"]


def substeps(n) -> list[str]:
    return ["--set", f"time.solid_substeps={n}"]


def test_forty_substeps_of_a_steel_gate_blow_up_at_the_first_step(tmp_path, capsys):
    """The failure the check is for: 3.75e-7 s sub-steps, 0.84 of the limit (which the old
    check, at 1 x, let through), blow up at once."""
    code = main(["run", *STEEL, *substeps(40), "--unsafe-dt", "-q", "--set", "time.t_end=3e-5",
                 "--set", "output.every=1.5e-5", "-o", str(tmp_path / "steel.nc")])
    err = capsys.readouterr().err
    assert code == 1 and "became unstable at t = 1.5e-05 s (step 1)" in err, err
    assert "body 'gate'" in err


def test_validate_refuses_them_and_names_the_smallest_count_that_passes(capsys):
    assert main(["validate", *STEEL, *substeps(40)]) == 2
    err = capsys.readouterr().err
    assert "time.solid_substeps = 40: the solids' sub-step time.dt / 40 = 3.75e-07 s" in err
    assert "0.845 x their stability limit" in err and "material 'rubber'" in err
    need = int(re.search(r"use time.solid_substeps >= (\d+)", err).group(1))
    assert need == 68   # ceil(1.5e-5 / (0.5 * 4.44e-7))
    assert main(["validate", *STEEL, *substeps(need - 1)]) == 2
    capsys.readouterr()
    assert main(["validate", *STEEL, *substeps(need)]) == 0
    out = capsys.readouterr().out
    assert f"solids: {need} sub-steps per step, each 2.21e-07 s (0.5 x their stability" in out
    assert main(["validate", *STEEL, *substeps(40), "--unsafe-dt"]) == 0   # as for time.dt


def test_the_suggested_count_runs(tmp_path):
    ds = hydrosph.run(hydrosph.load_config(STEEL[0], overrides=[
        "dx=0.002", MATERIAL, "time.dt=1.5e-5", "time.solid_substeps=68",
        "time.t_end=1.5e-3", "output.every=7.5e-4"]), out=tmp_path / "steel.nc",
        progress=False, unsafe_dx=True)
    assert ds.attrs["status"] == "completed" and ds.attrs["solid_substeps"].startswith("68 ")
    ds.close()


def test_an_adaptive_step_is_checked_at_its_first_step(capsys):
    args = [a if a != "time.dt=1.5e-5" else "time.dt=null" for a in STEEL]
    assert main(["validate", *args, *substeps(40)]) == 2
    assert "(the first adaptive step, 1.45e-05 s) / 40" in capsys.readouterr().err


def test_more_than_1000_substeps_asks_for_a_smaller_step(capsys):
    stiff = MATERIAL.replace("density: 7850.0", "density: 1000.0").replace("2.0e+11", "1.0e+13")
    args = [{MATERIAL: stiff, "time.dt=1.5e-5": "time.dt=5e-5"}.get(a, a) for a in STEEL]
    assert main(["validate", *args, *substeps(1000)]) == 2   # c_p = 1.1e5 m/s: 3,900 needed
    err = capsys.readouterr().err
    assert "more than 1000: use a smaller time.dt" in err


def test_auto_reports_the_count_it_takes(tmp_path, capsys):
    gate = ["configs/elastic_gate.yaml", "--set", "time.solid_substeps=auto", "--set",
            "dx=0.0025", "--unsafe-dx", "--set", "time.dt=1.5e-5"]
    assert main(["validate", *gate]) == 0
    # 1.5e-5 s / (cfl 0.25 x h / c_p = 5.32e-6 s) -> 3
    assert ("solids: auto: 3 sub-steps per step at the first step (from the solids' cfl h / "
            "(c + |v|max)") in capsys.readouterr().out
    assert main(["plan", *gate, "--no-compile"]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if ln.startswith("time: multirate"))
    assert "solids auto sub-steps (3 of 5e-06 s at the first step" in line, line
    ds = hydrosph.run(hydrosph.load_config(gate[0], overrides=[
        "dx=0.005", "time.solid_substeps=auto", "time.t_end=1e-5", "output.every=5e-6"]),
        out=tmp_path / "gate.nc", progress=False, unsafe_dx=True)
    assert ds.attrs["solid_substeps"].startswith("auto: 1 at the first step")
    ds.close()


def test_the_factor_is_below_where_the_measured_runs_blew_up():
    # docs/user-guide.md "Time integration": 0.61 x blew up, 0.56 x and 0.5 x ran; the shipped
    # gate steps at 0.29 x
    assert 0.29 < SOLID_CFL <= 0.56
