"""Reference data that belong to the case: the shipped files, the declarations of the gate and
the plate, a third-party case with its own references, and what `compare` refuses."""

import hashlib
import importlib
import textwrap
from importlib import resources
from pathlib import Path
from typing import Literal

import numpy as np
import pytest
import xarray as xr
import yaml

import hydrosph
from hydrosph.testing import DX, base_config
from hydrosph.errors import InputError, PluginError
from hydrosph.particles import CaseGeometry, ProbeRef
from hydrosph.pluginmanager import build_registry, default_registry, make_plugin_manager
from hydrosph.references import ReferenceCurve, Targets, default_folder
from hydrosph.validation import compare, interface, references

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = resources.files("hydrosph.plugins.cases") / "reference"


def _manifest() -> dict[str, str]:
    lines = (SHIPPED / "SHA256SUMS").read_text().splitlines()
    return {name.strip(): digest for digest, name in (ln.split(None, 1) for ln in lines if ln)}


def test_shipped_reference_files_match_their_manifest():
    manifest = _manifest()
    shipped = sorted(p.name for p in SHIPPED.iterdir() if p.name != "SHA256SUMS")
    assert sorted(manifest) == shipped and "SOURCES.md" in shipped
    for name, digest in manifest.items():
        assert hashlib.sha256((SHIPPED / name).read_bytes()).hexdigest() == digest, name
    reg = default_registry()[1]
    for entry in reg.cases.values():  # every file a built-in case needs is shipped and listed
        if default_folder(entry.obj) == SHIPPED:
            assert {c.file for c in getattr(entry.obj, "reference_curves", ())} <= set(manifest)


def test_shipped_reference_files_are_identical_to_shared():
    shared = ROOT.parent / "shared" / "reference"
    if not shared.exists():
        pytest.skip("no ../shared/reference next to this checkout (the manifest test still ran)")
    names = sorted(p.name for p in shared.iterdir())
    assert names == sorted(_manifest())
    for name in names:
        assert (shared / name).read_bytes() == (SHIPPED / name).read_bytes(), name


def test_gate_and_plate_declare_the_curves_and_targets_of_the_paper():
    cases = default_registry()[1].cases
    gate = references("elastic_gate")
    comparators = ["Antoci2007_SPH (A)", "Khayyer2018_ISPH-SPH (B)", "Ng2020_SPH-VCPM (B)",
                   "Yang2012_SPH-FEM (A)", "Yang2012_SPH-FEM (B)"]
    for comp in ("dx", "dy"):
        assert [s.label for s in gate[comp]] == [
            "experiment (Antoci 2007), digitisation A",
            "experiment (Antoci 2007), digitisation B", *comparators]
        assert [s.target for s in gate[comp]] == [True, True] + [False] * 5
        assert {s.probe for s in gate[comp]} == {"gate_tip"}
    assert list(gate) == ["dx", "dy"]
    plate = references("elastic_plate")
    assert list(plate) == ["dx"]
    assert [s.label for s in plate["dx"]] == ["PFEM (Idelsohn 2008)", "SPH (Liu, Shao & Li 2013)",
                                              "Bogaers2016_QN-LS", "Sun2019_MPS-DEM"]
    assert cases["elastic_gate"].obj.reference_targets == Targets(peak=0.10, t_peak=0.02)
    assert cases["elastic_plate"].obj.reference_targets == Targets(peak=0.10, onset=0.01)
    for s in (*gate["dx"], *plate["dx"]):
        assert len(s.t) > 5 and np.all(np.diff(s.t) >= 0)


def test_validation_knows_no_case_file_or_probe_names():
    reg = default_registry()[1]
    names = (set(reg.cases) - {"bodies"}) | {"elastic_solid"}   # (bodies: a common word)
    for entry in reg.cases.values():
        for curve in getattr(entry.obj, "reference_curves", ()):
            names |= {curve.file, curve.probe}
    for module in ("validation.py", "references.py"):
        text = (ROOT / "framework" / "results" / module).read_text()
        assert not [n for n in names if n in text], module


def test_reference_curve_and_targets_check_what_a_case_declares():
    with pytest.raises(PluginError, match="component 'dz' is not one of dx, dy"):
        ReferenceCurve(label="x", probe="p", component="dz", file="f.csv", value_column="v")
    with pytest.raises(PluginError, match="uses digitisation, which are not among"):
        ReferenceCurve(label="{method} {digitisation}", probe="p", component="dx",
                       file="f.csv", value_column="v", expand=("method",))
    m = {"peak_error": 0.05, "t_peak_error": 0.03, "onset": 0.1, "ref_onset": 0.105}
    assert Targets(peak=0.1).met(m) and Targets(peak=0.1, onset=0.01).met(m)
    assert not Targets(peak=0.1, t_peak=0.02).met(m) and Targets().met(m) and not Targets()
    assert (Targets(peak=0.1, t_peak=0.02).describe()
            == "peak within 10 %, time of peak within 0.02 s")


# ---------------------------------------------------------------------- a third-party case
class TinyBlockParams(hydrosph.Params):
    type: Literal["tiny_block"] = "tiny_block"


def _tiny_plugin(case):
    class Plugin:
        @hydrosph.hookimpl
        def hydrosph_register_cases(self, registry):
            registry.add_case(case)

    return Plugin()


def test_a_third_party_case_brings_its_own_references(tmp_path):
    """A case defined here, with its own CSV in tmp_path: a block sliding at 1 m/s (no forces
    on it, so its corner's dx is exactly v t) is compared with dx = v t and meets its target."""
    refs = tmp_path / "refs"
    refs.mkdir()
    t = [float(v) for v in np.linspace(0.0, 1e-4, 11)]
    (refs / "slide.csv").write_text("time,dx,source\n" + "".join(  # only "exact" is v t
        f"{ti!r},{f * ti!r},{s}\n" for ti in t for s, f in (("exact", 1.0), ("twice", 2.0))))

    class TinyBlock:
        """A block of elastic solid sliding to the right at 1 m/s."""

        type = "tiny_block"
        Params = TinyBlockParams
        reference_folder = refs
        reference_curves = (ReferenceCurve(label="v t", probe="corner", component="dx",
                                           file="slide.csv", time_column="time",
                                           value_column="dx", where={"source": "exact"},
                                           target=True),)
        reference_targets = Targets(peak=0.01)

        @staticmethod
        def build(p, dx):
            g = np.arange(6) * dx
            x = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
            body = hydrosph.Body("block", "solid", x, np.tile([1.0, 0.0], (len(x), 1)))
            return CaseGeometry(bodies=[body], probes={"corner": ProbeRef("block", 0)})

    pm = make_plugin_manager(extra_plugins=[_tiny_plugin(TinyBlock)], autoload=False)
    reg = build_registry(pm)
    terms = {"eos": {}, "continuity": {}, "momentum": {}, "velocity_gradient": {},
             "jaumann": {}}
    cfg = hydrosph.load_config(base_config(terms, case={"type": "tiny_block"},
                                           output={"every": 5e-5, "probe_every": 1e-5}),
                               registry=reg)
    ds = hydrosph.run(cfg, out=tmp_path / "tiny.nc", registry=reg, plugin_manager=pm)
    table, rows = compare(ds, registry=reg)
    assert [r["reference"] for r in rows] == ["v t"] and rows[0]["pass"] is True
    assert rows[0]["rms"] < 1e-9 and "| corner | reference |" in table
    assert "Targets (peak within 1 %) apply" in table
    with pytest.raises(InputError, match="case type 'tiny_block' of the run is not registered"):
        compare(ds)  # the installed plugins do not have it
    ds.close()


def test_a_case_package_ships_references_next_to_its_module(tmp_path, monkeypatch):
    """The default folder: ``reference/`` next to the case's module, as package resources."""
    pkg = tmp_path / "hydrosph_tinycases"
    (pkg / "reference").mkdir(parents=True)
    (pkg / "reference" / "d.csv").write_text("t_s,dy_m,method\n0.2,2e-3,B\n0.0,0,A\n0.1,1e-3,A\n"
                                             "0.0,0,B\n")
    (pkg / "__init__.py").write_text(textwrap.dedent('''
        from hydrosph.references import ReferenceCurve

        class Case:
            type = "tiny_package_case"
            reference_curves = (ReferenceCurve(label="method {method}", probe="p",
                                               component="dy", file="d.csv",
                                               value_column="dy_m", expand=("method",)),)
        '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    case = importlib.import_module("hydrosph_tinycases").Case
    assert Path(str(default_folder(case))) == pkg / "reference"
    series = references(case)["dy"]
    assert [s.label for s in series] == ["method A", "method B"]
    assert series[0].t.tolist() == [0.0, 0.1] and series[1].y.tolist() == [0.0, 2e-3]
    assert not series[0].target and series[0].probe == "p"


# ---------------------------------------------------------------------- what compare refuses
def _fake_run(case_type: str, probe: str = "gate_tip", n: int = 20) -> xr.Dataset:
    """Probe records of a run of ``case_type`` (no frames): enough for compare()."""
    t = np.linspace(0.0, 0.2, n)
    d = np.stack([0.2 * t, 0.05 * t], axis=1)[:, None, :]
    return xr.Dataset({"probe_displacement": (("probe_time", "probe", "space"), d)},
                      coords={"probe_time": t, "probe": [probe], "space": ["x", "y"]},
                      attrs={"dx": 0.01, "config": yaml.safe_dump({"case": {"type": case_type}})})


def test_compare_refuses_a_case_without_references_and_names_those_with():
    with pytest.raises(InputError, match=r"no reference data for case type 'hydrostatic_tank'; "
                                         r"case types that declare reference data: "
                                         r"elastic_gate, elastic_plate"):
        compare(_fake_run("hydrostatic_tank"))
    with pytest.raises(InputError, match="no `case` in its config"):
        compare(_fake_run(""))


def test_compare_refuses_a_file_that_is_not_a_hydrosph_output(tmp_path, capsys):
    with pytest.raises(InputError, match="not a hydrosph output"):
        compare(xr.Dataset({"a": ("x", [1.0, 2.0])}))
    path = tmp_path / "other.nc"
    xr.Dataset({"a": ("x", [1.0, 2.0])}).to_netcdf(path)
    from hydrosph.cli import main

    assert main(["compare", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: not a hydrosph output (it has no `config` attribute)" in err
    with pytest.raises(InputError, match="no probe records"):
        compare(_fake_run("elastic_gate").drop_vars(["probe_displacement", "probe"]))


def test_reference_folder_override_must_exist_and_hold_the_files(tmp_path, monkeypatch):
    ds = _fake_run("elastic_gate")
    table, _ = compare(ds)
    copy = tmp_path / "copy"
    copy.mkdir()
    for name in _manifest():
        (copy / name).write_bytes((SHIPPED / name).read_bytes())
    assert compare(ds, copy)[0] == table
    monkeypatch.setenv("HYDROSPH_REFERENCE", str(copy))
    assert compare(ds)[0] == table
    missing = tmp_path / "nowhere"
    with pytest.raises(InputError, match=f"--reference {missing}: no such folder"):
        compare(ds, missing)
    monkeypatch.setenv("HYDROSPH_REFERENCE", str(missing))
    with pytest.raises(InputError, match=rf"\$HYDROSPH_REFERENCE {missing}: no such folder"):
        compare(ds)
    monkeypatch.delenv("HYDROSPH_REFERENCE")
    (copy / "antoci_gate_tip_numerical_comparators.csv").unlink()
    with pytest.raises(InputError, match=f"{copy}/antoci_gate_tip_numerical_comparators.csv: "
                                         f"reference file of case 'elastic_gate' not found"):
        compare(ds, copy)
    assert compare(_fake_run("elastic_plate", "plate_tip"), copy)[1]  # the plate's are there


def test_compare_cli_names_a_missing_reference_folder(tmp_path, capsys):
    from hydrosph.cli import main

    path = tmp_path / "gate.nc"
    _fake_run("elastic_gate").to_netcdf(path)
    assert main(["compare", str(path), "--reference", str(tmp_path / "none")]) == 2
    assert f"--reference {tmp_path / 'none'}: no such folder" in capsys.readouterr().err


# ---------------------------------------------------------------------- interface phases
def _two_frames(types: dict, phase=None) -> xr.Dataset:
    """The hand-made run of test_properties: two solid particles and one fluid particle."""
    cfg = {"materials": {"water": {"type": types["water"], "density": 1000.0,
                                   "sound_speed": 40.0},
                         "rubber": {"type": types["rubber"], "density": 1100.0,
                                    "sound_speed": 60.0, "shear_modulus": 1e6}}}
    pos = np.array([[[0.0, 0.0], [DX, 0.0], [0.0, 3 * DX]],
                    [[0.0, 0.0], [1.1 * DX, 0.0], [1.1 * DX, 0.3 * DX]]])
    rho = np.array([[1100.0, 1100.0, 1000.0], [1100.0, 1100.0, 1002.0]])
    data = {"position": (("time", "particle", "space"), pos),
            "density": (("time", "particle"), rho)}
    if phase is not None:  # a new output: its phase and reference density are written
        data["phase"] = ("particle", phase)
        data["rho0"] = ("particle", [1100.0, 1100.0, 1000.0])
    return xr.Dataset(data, coords={"time": [0.0, 0.5],
                                    "material": ("particle", ["rubber", "rubber", "water"])},
                      attrs={"dx": DX, "config": yaml.safe_dump(cfg)})


def test_interface_takes_phases_from_the_phase_variable_or_the_material_classes():
    known = interface(_two_frames({"water": "fluid", "rubber": "elastic_solid"}))
    assert known["min_gap"] == pytest.approx(0.3) and known["inside"] == 1
    unknown = {"water": "my_liquid", "rubber": "my_rubber"}  # types no plugin registers
    stored = interface(_two_frames(unknown, phase=["solid", "solid", "fluid"]))
    np.testing.assert_equal(stored, known)
    with pytest.raises(InputError, match=r"materials.rubber: type 'my_rubber' is not registered"):
        interface(_two_frames(unknown))
    walls = interface(_two_frames(unknown, phase=["wall", "wall", "fluid"]))
    assert np.isnan(walls["min_gap"]) and np.isnan(walls["pair_strain"])  # no solid


def test_compare_says_how_coarse_a_run_is():
    """The thinnest solid in particles across, from the case's estimate (no particles built)."""
    import yaml

    from hydrosph.validation import resolution_note

    cfg = hydrosph.load_config("configs/elastic_plate_impact_tl.yaml")
    for dx, across, coarse in ((0.004, "3.0", True), (0.002, "6.0", False)):
        ds = xr.Dataset(attrs={"dx": dx, "config": yaml.safe_dump(cfg.model_dump(mode="json"))})
        note = resolution_note(ds)
        assert f"the thinnest solid, 'plate', is {across} particles across" in note
        assert ("a coarse run" in note) is coarse
    rings = hydrosph.load_config("configs/rubber_rings.yaml")
    assert "'ring_left', is 20.0" in resolution_note(xr.Dataset(attrs={
        "dx": 0.0005, "config": yaml.safe_dump(rings.model_dump(mode="json"))}))
