"""Grid convergence (hydrosph.convergence): observed order, Richardson extrapolation and GCI on
manufactured sequences of known order, the flags of sequences that do not converge, and the
convergence series of a combined study built by hand (the real runs: test_studyresult.py)."""

import json
import math

import numpy as np
import pytest
import xarray as xr

from hydrosph.convergence import (FLAGS, GRIDS, convergence, convergence_table, gci,
                                  observed_order, series_of)

F_EXACT, C = 0.731, 3.7
SPACINGS = {
    "constant ratio 2": (0.001, 0.002, 0.004),
    "ratios 1.5 and 2": (0.001, 0.0015, 0.003),
    "ratios 3 and 1.2": (0.001, 0.003, 0.0036),
    # ratios so far apart that the fixed-point iteration diverges: bisection takes over
    "ratios 1.25 and 4": (0.002, 0.0025, 0.01),
}


@pytest.mark.parametrize("p", [1.0, 2.0, 1.5])
@pytest.mark.parametrize("spacing", list(SPACINGS))
def test_manufactured_order_and_limit_are_recovered(p, spacing):
    h = np.array(SPACINGS[spacing])
    f = F_EXACT + C * h ** p
    r = gci(h, f)
    assert r.flag == "monotonic"
    assert abs(r.order - p) < 1e-8
    assert abs(r.extrapolated - F_EXACT) < 1e-8
    r21 = h[1] / h[0]
    assert r.gci == pytest.approx(1.25 * abs((f[0] - f[1]) / f[0]) / (r21 ** p - 1), rel=1e-6)
    assert r.h == tuple(h) and r.f == tuple(f)
    assert r.iterations == (1 if spacing == "constant ratio 2" else
                            -1 if spacing == "ratios 1.25 and 4" else r.iterations)


def test_celik_2008_table_1():
    """The worked example of Celik et al. (2008), Table 1, first column: r21 = 1.5, r32 =
    1.333, phi = 6.063, 5.972, 5.863 give p = 1.53, phi_ext = 6.1685, GCI_fine = 2.2 %."""
    r = gci([1.0, 1.5, 2.0], [6.063, 5.972, 5.863])
    assert r.flag == "monotonic"
    assert round(r.order, 2) == 1.53
    assert round(r.extrapolated, 4) == 6.1685
    assert round(100 * r.gci, 1) == 2.2


def test_the_three_finest_of_more_grids_are_used_in_any_order():
    h = np.array([0.008, 0.001, 0.004, 0.002])
    f = F_EXACT + C * h ** 2
    f[0] = 99.0  # the coarsest is off the curve: it must not matter
    r = gci(h, f)
    assert r.h == (0.001, 0.002, 0.004)
    assert abs(r.order - 2) < 1e-8 and abs(r.extrapolated - F_EXACT) < 1e-8


def test_oscillatory_convergence_is_flagged():
    r = gci([0.001, 0.002, 0.004], [1.0, 1.1, 0.95])  # up, then down: s < 0
    assert r.flag == "oscillatory" and r.order > 0
    # with ratios 1.5 and 2, Celik's equation with s = -1 holds at the p returned
    r = gci([0.001, 0.0015, 0.003], [1.0, 1.1, 0.5])
    assert r.flag == "oscillatory"
    eps21, eps32, r21, r32 = 0.1, -0.6, 1.5, 2.0
    q = math.log((r21 ** r.order + 1) / (r32 ** r.order + 1))
    assert r.order * math.log(r21) == pytest.approx(math.log(abs(eps32 / eps21)) + q, rel=1e-12)
    assert r.extrapolated == pytest.approx((r21 ** r.order * 1.0 - 1.1) / (r21 ** r.order - 1))


@pytest.mark.parametrize("spacing", list(SPACINGS))
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_divergence_gives_a_flag_not_a_number(spacing, sign):
    h = np.array(SPACINGS[spacing])
    r = gci(h, F_EXACT + sign * 1e-3 / h)  # the error grows as the grid is refined
    assert r.flag == "divergent"
    assert math.isnan(r.order) and math.isnan(r.extrapolated) and math.isnan(r.gci)


def test_stalled_and_missing_sequences():
    r = gci([0.001, 0.002, 0.004], [2.0, 2.0, 2.0])
    assert r.flag == "undefined" and math.isnan(r.order)
    r = gci([0.001, 0.002, 0.004], [2.0, 2.0, 2.5])  # eps21 = 0
    assert r.flag == "undefined" and math.isnan(r.gci)
    r = gci([0.001, 0.002, 0.004, 0.008], [np.nan, 1.0, 1.1, np.inf])
    assert r.flag == "missing" and math.isnan(r.extrapolated)
    assert observed_order(float("nan"), 1.0, 2.0, 2.0)[1] == "missing"
    r = gci([0.001, 0.002, 0.004], [0.0, 1.0, 3.0])  # f1 = 0: no relative error
    assert r.flag == "monotonic" and r.order == pytest.approx(1.0) and math.isnan(r.gci)


def test_bad_spacings_are_refused():
    with pytest.raises(ValueError, match="distinct"):
        gci([0.001, 0.001, 0.002], [1, 2, 3])
    with pytest.raises(ValueError, match="positive"):
        gci([0.0, 0.001, 0.002], [1, 2, 3])
    with pytest.raises(ValueError, match="one length"):
        gci([0.001, 0.002], [1, 2, 3])


def _study(metric_of):
    """A combined study by hand: kgc x dx (3 values for kgc=True, 2 for kgc=False), metric
    ``m`` (variant,) and ``c`` (variant, reference)."""
    kgc = [True, True, True, False, False, True]
    dx = [0.004, 0.002, 0.001, 0.004, 0.002, 0.0005]
    status = ["completed"] * 5 + ["failed"]  # the finest of kgc=True failed
    names = [f"{'on' if k else 'off'},dx={h}" for k, h in zip(kgc, dx)]
    m = np.array([metric_of(h) for h in dx])
    ds = xr.Dataset(
        {"status": ("variant", status),
         "m": ("variant", m, {"units": "m", "long_name": "a length"}),
         "c": (("variant", "reference"), np.stack([m, -2 * m], axis=1),
               {"units": "s", "long_name": "a time"})},
        coords={"variant": names, "kgc": ("variant", kgc),
                "dx": ("variant", dx, {"units": "m"}), "reference": ["r1", "r2"]},
        attrs={"swept_parameters": json.dumps(["kgc", "dx"]),
               "scalar_metrics": json.dumps(["m", "c"]), "refinement": "dx"})
    return ds


def test_series_of_a_study_use_the_three_finest_completed_grids():
    ds = _study(lambda h: F_EXACT + C * h ** 2)
    series = series_of(ds)
    assert [s["label"] for s in series] == ["kgc=True"]  # kgc=False has two spacings only
    assert series[0]["grids"] == ["on,dx=0.001", "on,dx=0.002", "on,dx=0.004"]
    assert series[0]["variants"] == ["on,dx=0.004", "on,dx=0.002", "on,dx=0.001",
                                     "on,dx=0.0005"]
    assert series_of(ds, refinement="h") == []


def test_convergence_variables_of_a_study():
    ds = _study(lambda h: F_EXACT + C * h ** 2)
    conv = convergence(ds)
    assert list(conv.series.values) == ["kgc=True"]
    assert list(conv.series_kgc.values) == ["True"]
    assert list(conv.grid.values) == list(GRIDS)
    assert list(conv.grid_variant.values[0]) == ["on,dx=0.001", "on,dx=0.002", "on,dx=0.004"]
    np.testing.assert_allclose(conv.grid_spacing.values[0], [0.001, 0.002, 0.004])
    assert conv.grid_spacing.attrs["units"] == "m"
    assert conv.m_order.dims == ("series",) and conv.c_order.dims == ("series", "reference")
    assert abs(float(conv.m_order[0]) - 2) < 1e-8
    assert abs(float(conv.m_extrapolated[0]) - F_EXACT) < 1e-8
    np.testing.assert_allclose(conv.c_extrapolated.values[0], [F_EXACT, -2 * F_EXACT],
                               atol=1e-8)
    assert conv.m_extrapolated.attrs["units"] == "m" and conv.c_extrapolated.attrs["units"] == "s"
    assert conv.m_gci.attrs["units"] == "1" and conv.m_order.attrs["units"] == "1"
    assert str(conv.m_convergence.values[0]) == "monotonic"
    merged = ds.assign_coords(conv.coords).assign(conv.data_vars)
    table = convergence_table(merged)
    assert "### Series kgc=True" in table and "| m | - |" in table and "| c | r2 |" in table
    assert "monotonic" in table and all(k in table for k in FLAGS)


def test_a_study_without_three_spacings_has_no_convergence():
    ds = _study(lambda h: 1.0 + h).isel(variant=[0, 1, 3, 4])
    assert convergence(ds).sizes == {}
    assert convergence_table(ds) == ""


def test_a_metric_equal_for_every_reference_curve_is_one_row():
    ds = _study(lambda h: F_EXACT + C * h ** 2)
    ds["c"] = ds.c.copy(data=np.stack([ds.m.values, ds.m.values], axis=1))
    conv = convergence(ds)
    table = convergence_table(ds.assign_coords(conv.coords).assign(conv.data_vars))
    rows = [r for r in table.splitlines() if r.startswith("| c |")]
    assert rows == [r for r in rows if "| each of the 2 curves |" in r] and len(rows) == 1
