"""The combined result of a study (hydrosph.studyresult.combine) from tiny real variant runs:
the rings (kgc x three dx, one variant that blows up, one that never ran) and the elastic plate
(reference curves, so the comparison metrics exist, with two sampling intervals and ends)."""

import csv
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import hydrosph
from hydrosph.convergence import FLAGS, gci
from hydrosph.errors import RunError
from hydrosph.references import Series
from hydrosph.studyresult import (COMPARE_METRICS, INTERFACE_METRICS, VariantRecord, combine,
                                  common_time, metrics_csv, read_variant)
from hydrosph.validation import compare, interface, metrics

ROOT = Path(__file__).resolve().parents[1]
# the rings meet at t = 1e-4 s: pair_strain then depends on dx (a real convergence series)
RINGS = ["time.dt=5e-7", "time.t_end=2e-4", "output.every=2e-5", "output.probe_every=5e-6"]
PLATE = ["dx=0.008", "time.t_end=0.002", "output.every=0.001", "time.dt=1.25e-5"]  # divides the sampling
DXS = (0.003, 0.0025, 0.002)

pytestmark = pytest.mark.slow


def _run(directory: Path, name: str, config: str, overrides: list[str], coords: dict,
         base: list[str]) -> VariantRecord:
    """Run one variant the way a study would, and record it."""
    path = directory / f"{name}.nc"
    cfg = hydrosph.load_config(ROOT / "configs" / config, overrides=base + overrides)
    try:
        ds = hydrosph.run(cfg, out=path, unsafe_dx=True, unsafe_dt=True, progress=False)
    except RunError as exc:
        return VariantRecord(name, overrides, coords, path, "failed", 0.3,
                             str(exc).splitlines()[0])
    wall = float(ds.attrs["wall_time_s"])
    ds.close()
    return VariantRecord(name, overrides, coords, path, "completed", wall, None)


@pytest.fixture(scope="module")
def rings(tmp_path_factory):
    """kgc on/off x dx in DXS, a variant that blows up (dt 40 x too large) and one that never
    ran, both at a finer dx than DXS (so the convergence must leave them out); combined with
    plots."""
    d = tmp_path_factory.mktemp("rings_study")
    records = []
    for kgc in (True, False):
        for dx in DXS:
            name = f"{'shipped' if kgc else 'no_kgc'},dx={dx}"
            over = [f"dx={dx}"] + ([] if kgc else ["terms.kgc.enabled=false"])
            records.append(_run(d, name, "rubber_rings.yaml", over, {"kgc": kgc, "dx": dx},
                                RINGS))
    bad = _run(d, "unstable", "rubber_rings.yaml",
               ["dx=0.0015", "time.dt=2e-5", "time.t_end=2e-3", "output.every=1e-4",
                "output.probe_every=2e-5"], {"kgc": True, "dx": 0.0015}, RINGS)
    assert bad.status == "failed" and not bad.path.exists()
    records.append(bad)
    records.append(VariantRecord("never_ran", ["dx=0.0015", "terms.kgc.enabled=false"],
                                 {"kgc": False, "dx": 0.0015}, d / "never_ran.nc", "not run",
                                 None, None))
    ds = combine(records, d, plot=True)
    return d, records, ds


@pytest.fixture(scope="module")
def plate(tmp_path_factory):
    """The elastic plate (total-Lagrangian), two hourglass coefficients; the second sampled
    twice as often and stopped earlier."""
    d = tmp_path_factory.mktemp("plate_study")
    records = [
        _run(d, "hourglass=30", "elastic_plate_impact_tl.yaml", [], {"hourglass": 30.0}, PLATE),
        _run(d, "hourglass=10", "elastic_plate_impact_tl.yaml",
             ["terms.total_lagrangian.hourglass=10", "output.probe_every=2.5e-4",
              "time.t_end=0.0015"], {"hourglass": 10.0}, PLATE),
    ]
    assert all(r.status == "completed" for r in records)
    return d, records, combine(records, d, plot=True)


def _nan_equal(a, b):
    np.testing.assert_allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float),
                               rtol=0, atol=0, equal_nan=True)


def test_the_dataset_has_a_labeled_variant_dimension(rings):
    d, records, ds = rings
    assert list(ds.variant.values) == [r.name for r in records]
    assert ds.kgc.dims == ("variant",) and ds.kgc.dtype == bool
    assert ds.dx.dims == ("variant",) and ds.dx.attrs["units"] == "m"
    assert set(ds.dims) >= {"variant", "time", "probe", "space", "gauge"}
    assert ds.probe_displacement.dims == ("variant", "time", "probe", "space")
    assert ds.gauge_level.dims == ("variant", "time", "gauge")
    assert list(ds.probe.values) == ["A", "B"] and list(ds.space.values) == ["x", "y"]
    one = ds.sel(variant="no_kgc,dx=0.003")
    assert one.status == "completed" and not bool(one.kgc) and float(one.dx) == 0.003
    off = ds.where(ds.kgc == False, drop=True)  # noqa: E712 - the documented idiom
    assert list(off.variant.values) == [r.name for r in records if r.coords["kgc"] is False]
    assert list(ds.status.values) == [r.status for r in records]
    _nan_equal(ds.wall_time.values, [np.nan if r.wall_time_s is None else r.wall_time_s
                                     for r in records])
    assert ds.overrides.sel(variant="no_kgc,dx=0.003") == "dx=0.003; terms.kgc.enabled=false"


def test_broken_variants_are_kept_with_nan_and_a_note(rings):
    d, records, ds = rings
    bad = ds.sel(variant="unstable")
    assert bad.status == "failed" and "unstable" in str(bad.error.values)
    assert bad.output_file == "unstable.nc.partial"  # what it wrote before it blew up
    assert int(bad.probe_samples) > 2 and np.isfinite(float(bad.pair_strain))
    gone = ds.sel(variant="never_ran")
    assert gone.output_file == "" and gone.notes == "no output file" and gone.error == ""
    assert int(gone.probe_samples) == 0
    assert np.isnan(gone.probe_displacement.values).all()
    assert all(np.isnan(float(gone[m])) for m in INTERFACE_METRICS)
    for name in ds.variant.values[:6]:
        assert ds.notes.sel(variant=name) == "" and ds.error.sel(variant=name) == ""


def test_units_and_long_names_on_every_variable(rings, plate):
    """Every number has units, except a swept parameter's coordinate: a record names the
    parameter (``hourglass``), not the config field, so its units are unknown (dx: metres)."""
    for ds in (rings[2], plate[2], xr.open_dataset(rings[0] / "study.nc"),
               xr.open_dataset(plate[0] / "study.nc")):
        swept = set(json.loads(ds.attrs["swept_parameters"])) - {"dx"}
        for name, var in ds.variables.items():
            assert "long_name" in var.attrs, name
            if var.dtype.kind in "fiu" and name not in swept:
                assert "units" in var.attrs, name


def test_the_common_time_axis(rings):
    d, records, ds = rings
    t = ds.time.values
    runs = {r.name: hydrosph.open_run(r.path) for r in records if r.status != "not run"}
    ends = [float(r.probe_time.values[-1]) for r in runs.values()]
    assert t[0] == 0.0 and t[-1] == pytest.approx(max(ends))
    np.testing.assert_allclose(np.diff(t), 5e-6, rtol=1e-9)  # the finest interval: the rings
    assert ds.time.attrs["units"] == "s" and "NaN outside" in ds.time.attrs["comment"]
    for name, run in runs.items():  # at its own sample times, each variant is itself
        k = np.searchsorted(t, run.probe_time.values - 1e-12)
        np.testing.assert_allclose(ds.probe_displacement.sel(variant=name).values[k],
                                   run.probe_displacement.values, rtol=1e-12, atol=1e-18)
        after = t > float(run.probe_time.values[-1]) * (1 + 1e-9)
        assert np.isnan(ds.probe_displacement.sel(variant=name).values[after]).all()
        assert float(ds.probe_interval.sel(variant=name)) == pytest.approx(
            np.median(np.diff(run.probe_time.values)))
        run.close()


def test_interface_metrics_are_those_of_validation(rings):
    d, records, ds = rings
    for r in records:
        if r.status == "not run":
            continue
        run = hydrosph.open_run(r.path)
        want = interface(run)
        run.close()
        assert set(want) == set(INTERFACE_METRICS)
        for k, v in want.items():
            _nan_equal(ds[k].sel(variant=r.name), v)
            assert ds[k].attrs["source"] == "hydrosph.validation.interface"


def test_study_nc_is_the_returned_dataset(rings):
    d, records, ds = rings
    assert not [p.name for p in d.iterdir() if ".tmp" in p.name]  # written atomically
    with xr.open_dataset(d / "study.nc") as back:
        xr.testing.assert_equal(back, ds)
        assert back.kgc.dtype == bool
        assert list(back.where(back.kgc == True, drop=True).variant.values)[:3] == [  # noqa: E712
            f"shipped,dx={dx}" for dx in DXS]


def test_convergence_of_real_runs(rings):
    d, records, ds = rings
    assert list(ds.series.values) == ["kgc=True", "kgc=False"]
    assert list(ds.series_kgc.values) == ["True", "False"]
    for i, label in enumerate(("shipped", "no_kgc")):  # the failed and missing ones are left out
        grids = [f"{label},dx={dx}" for dx in sorted(DXS)]
        assert list(ds.grid_variant.values[i]) == grids
        for m in ("pair_strain", "t_pair_strain"):
            want = gci(ds.dx.sel(variant=grids).values, ds[m].sel(variant=grids).values)
            got = ds.isel(series=i)
            assert str(got[f"{m}_convergence"].values) == want.flag and want.flag in FLAGS
            _nan_equal(got[f"{m}_order"], want.order)
            _nan_equal(got[f"{m}_extrapolated"], want.extrapolated)
            _nan_equal(got[f"{m}_gci"], want.gci)
    assert ds.pair_strain_extrapolated.attrs["units"] == ds.pair_strain.attrs["units"]
    # no fluid in the rings: the fluid metrics are NaN everywhere and flagged, not invented
    assert set(ds.min_gap_convergence.values) == {"missing"}
    md = (d / "metrics.md").read_text()
    assert "### Series kgc=True" in md and "### Series kgc=False" in md
    assert "| pair_strain | - |" in md


def test_metrics_csv_and_md(rings):
    d, records, ds = rings
    rows = list(csv.DictReader(io.StringIO((d / "metrics.csv").read_text())))
    assert [r["variant"] for r in rows] == [r.name for r in records]
    assert list(rows[0])[:9] == ["variant", "kgc", "dx", "status", "wall_time_s", "error",
                                 "overrides", "output_file", "notes"]
    assert set(INTERFACE_METRICS) <= set(rows[0])
    for row, rec in zip(rows, records):
        assert row["status"] == rec.status and row["kgc"] == str(rec.coords["kgc"])
        assert float(row["dx"]) == rec.coords["dx"]
        strain = float(ds.pair_strain.sel(variant=rec.name))
        assert (row["pair_strain"] == "") == math.isnan(strain)
        if row["pair_strain"]:
            assert float(row["pair_strain"]) == pytest.approx(strain, rel=1e-9)
    assert (d / "metrics.csv").read_text() == metrics_csv(ds)
    md = (d / "metrics.md").read_text()
    assert "## Variants" in md and "8 variants: 6 completed, 1 failed, 1 not run." in md
    for r in records:
        assert f"| {r.name} |" in md
    assert "The case declares no reference curves" in md


def test_overlay_plots_are_written(rings, plate):
    for d, names in ((rings[0], ["probe_A_x", "probe_A_y", "probe_B_x", "probe_B_y"]),
                     (plate[0], ["probe_plate_tip_x", "probe_plate_tip_y", "gauge_column"])):
        files = sorted(p.stem for p in (d / "plots").iterdir())
        assert files == sorted(names)
        for name in names:
            data = (d / "plots" / f"{name}.png").read_bytes()
            assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_compare_metrics_are_those_of_validation(plate):
    d, records, ds = plate
    assert ds.peak.dims == ("variant", "reference")
    for r in records:
        run = hydrosph.open_run(r.path)
        rows = compare(run)[1]
        run.close()
        assert [f"{x['probe']} {x['component']}: {x['reference']}" for x in rows] == \
            list(ds.reference.values)
        for k, row in enumerate(rows):
            assert ds.reference_label.values[k] == row["reference"]
            assert ds.component.values[k] == row["component"]
            assert ds.reference_probe.values[k] == row["probe"]
            assert bool(ds.target.values[k]) == row["target"]
            assert float(ds.reference_peak.values[k]) == row["ref_peak"]
            for m in COMPARE_METRICS:
                _nan_equal(ds[m].sel(variant=r.name).values[k], row[m])
            _nan_equal(ds.target_met.sel(variant=r.name).values[k],
                       np.nan if row["pass"] is None else float(row["pass"]))
    assert ds.peak.attrs["units"] == "m" and ds.rms.attrs["units"] == "m"
    assert ds.t_peak.attrs["units"] == "s" and ds.peak_error.attrs["units"] == "1"
    target = ds.where(ds.target, drop=True)
    assert list(target.reference_label.values) == ["PFEM (Idelsohn 2008)"]
    assert "series" not in ds.dims  # dx is not swept


def test_plate_time_axis_takes_the_finest_sampling(plate):
    d, records, ds = plate
    np.testing.assert_allclose(np.diff(ds.time.values), 2.5e-4, rtol=1e-9)
    assert ds.time.values[-1] == pytest.approx(0.002)
    short = ds.gauge_level.sel(variant="hourglass=10", gauge="column").values
    assert np.isfinite(short[ds.time.values <= 0.0015 + 1e-12]).all()
    assert np.isnan(short[ds.time.values > 0.0015 + 1e-12]).all()
    assert float(ds.gauge_x.sel(gauge="column")) == pytest.approx(0.1)
    rows = list(csv.DictReader(io.StringIO((d / "metrics.csv").read_text())))
    col = "peak[plate_tip dx: PFEM (Idelsohn 2008)]"
    assert float(rows[1][col]) == pytest.approx(float(ds.peak.sel(variant="hourglass=10")[0]),
                                                rel=1e-9)
    md = (d / "metrics.md").read_text()
    assert "### plate_tip dx: PFEM (Idelsohn 2008) (target)" in md


def test_unit_tables_cover_what_validation_returns():
    t = np.linspace(0, 1, 11)
    row = metrics(t, t ** 2, Series("ref", t, 0.9 * t ** 2))
    assert set(COMPARE_METRICS) <= set(row)
    # besides the reference's own values, the run's end (study.nc has it as probe_t_end)
    assert set(row) - set(COMPARE_METRICS) == {"ref_peak", "ref_t_peak", "ref_onset",
                                               "t_run_end"}


def test_common_time_of_plain_series():
    axis = common_time([np.arange(5) * 0.1, np.arange(4) * 0.05, np.zeros(0)])
    np.testing.assert_allclose(axis, np.arange(9) * 0.05)
    axis = common_time([np.array([0.0, 0.3, 0.6, 0.7])])  # the end is kept
    np.testing.assert_allclose(axis, [0.0, 0.3, 0.6, 0.7])
    assert common_time([np.zeros(0)]).size == 0
    np.testing.assert_allclose(common_time([np.array([0.0]), np.array([0.5])]), [0.0, 0.5])


def test_nothing_to_read_is_not_an_error(tmp_path):
    junk = tmp_path / "junk.nc"
    junk.write_bytes(b"not netcdf")
    records = [VariantRecord("a", [], {"e": 0.1}, tmp_path / "a.nc", "failed", None, "boom"),
               VariantRecord("junk", [], {"e": 0.3}, junk, "completed", 1.0, None)]
    assert "not a readable netCDF file" in read_variant(records[1]).notes[0]
    ds = combine(records, tmp_path, plot=True)
    assert ds.sizes["variant"] == 2 and ds.sizes["time"] == 0
    assert list(ds.e.values) == [0.1, 0.3] and list(ds.error.values) == ["boom", ""]
    assert "not a readable netCDF file" in str(ds.notes.values[1])
    assert (tmp_path / "study.nc").exists() and (tmp_path / "metrics.md").exists()
    with xr.open_dataset(tmp_path / "study.nc") as back:
        assert back.sizes["variant"] == 2


def test_what_only_the_caller_can_fix_is_refused(tmp_path):
    def rec(name, coords):
        return VariantRecord(name, [], coords, tmp_path / f"{name}.nc", "not run", None, None)

    with pytest.raises(ValueError, match="no variants"):
        combine([], tmp_path)
    with pytest.raises(ValueError, match="repeated: a"):
        combine([rec("a", {"e": 1}), rec("a", {"e": 2})], tmp_path)
    with pytest.raises(ValueError, match="parameters"):
        combine([rec("a", {"e": 1}), rec("b", {"q": 2})], tmp_path)
    with pytest.raises(ValueError, match="status"):
        combine([rec("a", {"status": 1})], tmp_path)
    with pytest.raises(ValueError, match="study.nc"):
        combine([rec("study", {"e": 1})], tmp_path)
    ds = combine([rec("a", {"e": "x", "n": 1, "m": None}), rec("b", {"e": 2, "n": 3, "m": 0.5})],
                 tmp_path)
    assert list(ds.e.values) == ["x", "2"] and ds.n.dtype == np.int64
    _nan_equal(ds.m.values, [np.nan, 0.5])
