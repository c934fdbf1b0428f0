"""Grid convergence: observed order, Richardson extrapolation and the Grid Convergence Index.

The procedure of Celik et al. (2008), "Procedure for estimation and reporting of uncertainty
due to discretization in CFD applications", J. Fluids Eng. 130, 078001, after Roache (1994),
"Perspective: a method for uniform reporting of grid refinement studies", J. Fluids Eng. 116,
405-413. With the three finest grid spacings h1 < h2 < h3 and a quantity f1, f2, f3 on them::

    r21 = h2 / h1,  r32 = h3 / h2,  eps21 = f2 - f1,  eps32 = f3 - f2,  s = sign(eps32 / eps21)
    p   = |ln|eps32 / eps21| + q(p)| / ln r21,  q(p) = ln((r21^p - s) / (r32^p - s))
    f_ext    = (r21^p f1 - f2) / (r21^p - 1)
    e_a21    = |(f1 - f2) / f1|
    GCI_fine = 1.25 e_a21 / (r21^p - 1)

``p`` is found by fixed-point iteration from q = 0 (for a constant ratio r21 = r32, q = 0 and
the first step is exact); where the iteration does not converge (refinement ratios far apart,
e.g. r21 = 1.25 and r32 = 4) the same equation is solved by bisection. Each result carries a
flag (:data:`FLAGS`) instead of a number that means nothing: a divergent or stalled sequence
gives NaN.

:func:`gci` works on plain numbers; :func:`convergence` applies it to the metrics of a combined
study (:mod:`hydrosph.studies.studyresult`) for every series of variants that differ only in their
grid spacing. This module knows no metric, case or physics.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["FLAGS", "GCIResult", "GRIDS", "SAFETY_FACTOR", "convergence", "convergence_table",
           "fmt", "gci", "observed_order", "series_of"]

#: the safety factor of the GCI for three or more grids (Roache 1994; Celik et al. 2008)
SAFETY_FACTOR = 1.25

#: what a result's ``flag`` means
FLAGS = {
    "monotonic": "monotonic convergence: p, the extrapolated value and the GCI hold",
    "oscillatory": "oscillatory convergence (s < 0): p, the extrapolated value and the GCI are "
                   "computed with s = -1 as Celik et al. (2008) prescribe; read them with care",
    "divergent": "the differences do not shrink with the grid spacing as any positive order "
                 "would make them: nothing computed (NaN)",
    "undefined": "eps21 or eps32 is zero (to round-off: a stalled sequence), or no order up to "
                 "the largest a float can hold solves the equation for p: nothing computed (NaN)",
    "missing": "fewer than three grids with a finite value: nothing computed (NaN)",
}

#: the names of the three grids, finest first (h1 < h2 < h3)
GRIDS = ("fine", "medium", "coarse")


@dataclass(frozen=True)
class GCIResult:
    """The outcome of :func:`gci` on three grids.

    Attributes
    ----------
    order : float
        The observed order of convergence p (NaN unless the flag is monotonic or oscillatory).
    extrapolated : float
        The Richardson-extrapolated value f_ext.
    gci : float
        GCI_fine, a fraction of f1 (0.01: 1 %); NaN also when f1 = 0.
    flag : str
        A key of :data:`FLAGS`.
    h : tuple of float
        The grid spacings used, h1 < h2 < h3.
    f : tuple of float
        The values on them, f1, f2, f3.
    iterations : int
        Fixed-point iterations taken (0: none needed; -1: p found by bisection, where the
        fixed-point iteration does not converge).
    """

    order: float
    extrapolated: float
    gci: float
    flag: str
    h: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    f: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    iterations: int = 0


def _q(p: float, r21: float, r32: float, s: float) -> float:
    """q(p) = ln((r21^p - s) / (r32^p - s)); NaN where undefined (p = 0 with s = 1)."""
    try:
        num, den = math.pow(r21, p) - s, math.pow(r32, p) - s
    except OverflowError:
        return math.nan
    if not (num > 0 and den > 0 and math.isfinite(num) and math.isfinite(den)):
        return math.nan
    return math.log(num / den)


def _fixed_point(ln_ratio: float, r21: float, r32: float, s: float, tol: float,
                 max_iter: int) -> tuple[float, int]:
    """Celik's iteration p <- |ln|eps32/eps21| + q(p)| / ln r21 from q = 0; NaN when it does
    not converge or converges to a mirror solution (the inner term negative: no positive
    order solves the equation there)."""
    ln_r21 = math.log(r21)
    p = abs(ln_ratio) / ln_r21
    for k in range(1, max_iter + 1):
        q = 0.0 if r21 == r32 else _q(p, r21, r32, s)
        if not math.isfinite(q):
            return math.nan, k
        inner = ln_ratio + q
        new = abs(inner) / ln_r21
        if abs(new - p) <= tol * max(1.0, new):
            return (new if inner > 0 and new > 0 else math.nan), k
        p = new
    return math.nan, max_iter


def _residual(p: float, ln_ratio: float, r21: float, r32: float, s: float) -> float:
    """p ln r21 - ln|eps32/eps21| - q(p): zero at the observed order."""
    return p * math.log(r21) - ln_ratio - _q(p, r21, r32, s)


def _bisect(ln_ratio: float, r21: float, r32: float, s: float) -> tuple[float, bool]:
    """The positive root of :func:`_residual` by bisection where the fixed-point iteration
    fails (it diverges when the refinement ratios differ much). Returns (p, divergent): p NaN
    when there is no root below the largest order a float can hold; ``divergent`` when the
    residual is already positive as p -> 0 (no positive order explains the differences)."""
    p_max = min(100.0, 700.0 / math.log(max(r21, r32)))
    grid = np.geomspace(1e-9, p_max, 400)
    res = np.array([_residual(p, ln_ratio, r21, r32, s) for p in grid])
    ok = np.isfinite(res)
    change = np.flatnonzero(ok[:-1] & ok[1:] & (np.sign(res[:-1]) != np.sign(res[1:])))
    if not change.size:
        first = res[ok][0] if ok.any() else math.nan
        return math.nan, bool(first > 0)
    lo, hi = grid[change[0]], grid[change[0] + 1]
    f_lo = res[change[0]]
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        f_mid = _residual(mid, ln_ratio, r21, r32, s)
        if f_mid == 0 or hi - lo <= 4 * np.finfo(float).eps * mid:
            break
        if math.copysign(1.0, f_mid) == math.copysign(1.0, f_lo):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    return 0.5 * (lo + hi), False


def observed_order(eps21: float, eps32: float, r21: float, r32: float, tol: float = 1e-14,
                   max_iter: int = 1000) -> tuple[float, str, int]:
    """The observed order p of Celik et al. (2008), Eq 3-5.

    By the fixed-point iteration p <- |ln|eps32/eps21| + q(p)| / ln r21; where it does not
    converge (refinement ratios far apart) the same equation is solved by bisection.

    Parameters
    ----------
    eps21, eps32 : float
        f2 - f1 and f3 - f2 (fine to coarse).
    r21, r32 : float
        h2 / h1 and h3 / h2, both > 1.
    tol : float
        Stop when successive p differ by less than ``tol * max(1, p)``.
    max_iter : int
        Fixed-point iterations before bisection takes over.

    Returns
    -------
    (p, flag, iterations)
        ``p`` is NaN unless ``flag`` is ``monotonic`` or ``oscillatory`` (:data:`FLAGS`);
        ``iterations``: of the fixed point, -1 where bisection found p.
    """
    if not (math.isfinite(eps21) and math.isfinite(eps32)):
        return math.nan, "missing", 0
    if min(abs(eps21), abs(eps32)) <= 8 * np.finfo(float).eps * max(abs(eps21), abs(eps32)):
        return math.nan, "undefined", 0  # also both zero: a stalled sequence
    s = math.copysign(1.0, eps32 / eps21)
    ln_ratio = math.log(abs(eps32 / eps21))
    p, k = _fixed_point(ln_ratio, r21, r32, s, tol, max_iter)
    if not math.isfinite(p):
        p, divergent = _bisect(ln_ratio, r21, r32, s)
        if not math.isfinite(p):
            return math.nan, ("divergent" if divergent else "undefined"), k
        k = -1
    return p, ("monotonic" if s > 0 else "oscillatory"), k


def gci(h, f, safety: float = SAFETY_FACTOR) -> GCIResult:
    """Observed order, Richardson extrapolation and GCI of a quantity on three or more grids.

    Parameters
    ----------
    h : sequence of float
        Grid spacings (any order; at least three distinct, positive). The three finest are used.
    f : sequence of float
        The quantity on each grid (same order as ``h``).
    safety : float
        The GCI's safety factor (1.25 for three grids).

    Returns
    -------
    GCIResult
        With flag ``missing`` when fewer than three grids have a finite value.

    Raises
    ------
    ValueError
        When ``h`` and ``f`` differ in length, or a spacing is not positive or repeats.
    """
    h, f = np.asarray(h, dtype=float), np.asarray(f, dtype=float)
    if h.shape != f.shape or h.ndim != 1:
        raise ValueError(f"gci: h and f must be two sequences of one length, not {h.shape} "
                         f"and {f.shape}")
    if np.any(~(h > 0)) or len(np.unique(h)) != len(h):
        raise ValueError(f"gci: grid spacings must be positive and distinct, not {h.tolist()}")
    keep = np.isfinite(f)
    if keep.sum() < 3:
        return GCIResult(math.nan, math.nan, math.nan, "missing")
    order = np.argsort(h[keep])[:3]
    (h1, h2, h3), (f1, f2, f3) = h[keep][order], f[keep][order]
    r21, r32 = float(h2 / h1), float(h3 / h2)
    p, flag, its = observed_order(f2 - f1, f3 - f2, r21, r32)
    grids = {"h": (float(h1), float(h2), float(h3)), "f": (float(f1), float(f2), float(f3)),
             "iterations": its}
    if flag not in ("monotonic", "oscillatory"):
        return GCIResult(math.nan, math.nan, math.nan, flag, **grids)
    rp = r21 ** p
    f_ext = (rp * f1 - f2) / (rp - 1.0)
    e_a21 = abs((f1 - f2) / f1) if f1 != 0 else math.nan
    return GCIResult(float(p), float(f_ext), float(safety * e_a21 / (rp - 1.0)), flag, **grids)


def _key(value) -> str:
    """A hashable, printable form of one coordinate value."""
    return str(value.item() if hasattr(value, "item") else value)


def series_of(ds, refinement: str = "dx") -> list[dict]:
    """The convergence series of a combined study: groups of variants that agree in every swept
    parameter but ``refinement``, with three or more distinct finite values of it.

    Parameters
    ----------
    ds : xarray.Dataset
        A combined study (:func:`hydrosph.studies.studyresult.combine`): dimension ``variant``, one
        coordinate per swept parameter (listed in the attribute ``swept_parameters``).
    refinement : str
        The coordinate that holds the grid spacing.

    Returns
    -------
    list of dict
        Per series: ``label`` (``"kgc=False,e=0.3"``, or ``"all"`` when ``refinement`` is the
        only parameter), ``values`` (the other parameters' values), ``variants`` (all of the
        series, in study order) and ``grids`` (the names of its three finest completed variants
        with distinct spacings, finest first; fewer when fewer completed).
    """
    if refinement not in ds.coords:
        return []
    params = [p for p in json.loads(ds.attrs.get("swept_parameters", "[]")) if p != refinement]
    names = [str(v) for v in ds.variant.values]
    h = np.asarray(ds[refinement].values, dtype=float)
    status = [str(s) for s in ds.status.values] if "status" in ds else ["completed"] * len(names)
    groups: dict[tuple, dict] = {}
    for k, name in enumerate(names):
        vals = tuple(_key(ds[p].values[k]) for p in params)
        g = groups.setdefault(vals, {"values": dict(zip(params, vals)), "variants": []})
        g["variants"].append(k)
    out = []
    for vals, g in groups.items():
        ks = [k for k in g["variants"] if np.isfinite(h[k])]
        if len({h[k] for k in ks}) < 3:
            continue
        done, seen = [], set()
        for k in sorted((k for k in ks if status[k] == "completed"), key=lambda k: h[k]):
            if h[k] not in seen:
                seen.add(h[k])
                done.append(k)
        label = ",".join(f"{p}={v}" for p, v in zip(params, vals)) or "all"
        out.append({"label": label, "values": g["values"],
                    "variants": [names[k] for k in g["variants"]],
                    "grids": [names[k] for k in done[:3]]})
    return out


def _metric_results(ds, metric: str, series: list[dict], refinement: str) -> dict:
    """:func:`gci` of one metric on every series (and every other dimension of the metric)."""
    da = ds[metric]
    rest = [d for d in da.dims if d != "variant"]
    shape = (len(series), *(da.sizes[d] for d in rest))
    out = {k: np.full(shape, np.nan) for k in ("order", "extrapolated", "gci")}
    out["flag"] = np.full(shape, "missing", dtype=object)
    for i, s in enumerate(series):
        if len(s["grids"]) < 3:
            continue
        sub = da.sel(variant=s["grids"]).transpose("variant", *rest).values.astype(float)
        h = np.asarray(ds[refinement].sel(variant=s["grids"]).values, dtype=float)
        for idx in np.ndindex(*shape[1:]):
            r = gci(h, sub[(slice(None), *idx)])
            for key in ("order", "extrapolated", "gci"):
                out[key][(i, *idx)] = getattr(r, key)
            out["flag"][(i, *idx)] = r.flag
    return {"dims": ("series", *rest), **out}


def _describe(ds, metric: str) -> tuple[str, str]:
    attrs = ds[metric].attrs
    return attrs.get("long_name", metric), attrs.get("units", "1")


def convergence(ds, metrics: list[str] | None = None, refinement: str = "dx"):
    """The grid convergence of a combined study's scalar metrics, as a Dataset to merge in.

    Parameters
    ----------
    ds : xarray.Dataset
        A combined study (:func:`hydrosph.studies.studyresult.combine`).
    metrics : list of str, optional
        The metric variables (dims ``(variant,)`` or ``(variant, reference)``); default: the
        attribute ``scalar_metrics`` of ``ds`` (a JSON list).
    refinement : str
        The coordinate that holds the grid spacing.

    Returns
    -------
    xarray.Dataset
        Empty when no series has three spacings. Else dimension ``series`` (coordinate: the
        series labels; ``series_<parameter>``: the other parameters' values) and ``grid``
        (``fine``, ``medium``, ``coarse``): ``grid_variant(series, grid)``, ``grid_spacing
        (series, grid)``, and per metric ``<metric>_order``, ``<metric>_extrapolated``,
        ``<metric>_gci`` and ``<metric>_convergence`` (the flag, :data:`FLAGS`) along
        ``series`` and the metric's other dimensions.
    """
    import xarray as xr

    series = series_of(ds, refinement)
    if not series:
        return xr.Dataset()
    if metrics is None:
        metrics = json.loads(ds.attrs.get("scalar_metrics", "[]"))
    coords = {"series": ("series", [s["label"] for s in series],
                         {"long_name": f"variants that differ only in {refinement}"}),
              "grid": ("grid", list(GRIDS), {"long_name": "grid of the GCI: h1 < h2 < h3"})}
    for p in series[0]["values"]:
        coords[f"series_{p}"] = ("series", [s["values"][p] for s in series],
                                 {"long_name": f"{p} of the series"})
    out = xr.Dataset(coords=coords)
    out = out.assign(_grid_variables(ds, series, refinement))
    for m in metrics:
        if m not in ds or "variant" not in ds[m].dims:
            continue
        res = _metric_results(ds, m, series, refinement)
        long_name, units = _describe(ds, m)
        dims = res["dims"]
        out[f"{m}_order"] = (dims, res["order"], {
            "units": "1", "long_name": f"observed order of convergence of {long_name}"})
        out[f"{m}_extrapolated"] = (dims, res["extrapolated"], {
            "units": units, "long_name": f"Richardson-extrapolated {long_name}"})
        out[f"{m}_gci"] = (dims, res["gci"], {
            "units": "1", "long_name": f"grid convergence index of the finest grid of {long_name} "
                                       f"(fraction of its value, safety factor {SAFETY_FACTOR})"})
        out[f"{m}_convergence"] = (dims, res["flag"].astype(str), {
            "long_name": f"convergence of {long_name}: " + ", ".join(FLAGS)})
    return out


def _grid_variables(ds, series: list[dict], refinement: str) -> dict:
    """``grid_variant`` and ``grid_spacing`` (series, grid) of :func:`convergence`."""
    names = np.full((len(series), 3), "", dtype=object)
    h = np.full((len(series), 3), np.nan)
    for i, s in enumerate(series):
        for j, v in enumerate(s["grids"]):
            names[i, j] = v
            h[i, j] = float(ds[refinement].sel(variant=v))
    units = ds[refinement].attrs.get("units", "1")
    return {"grid_variant": (("series", "grid"), names.astype(str),
                             {"long_name": "variant on each grid (empty: fewer than three "
                                           "completed variants)"}),
            "grid_spacing": (("series", "grid"), h, {"units": units,
                                                     "long_name": f"{refinement} of each grid"})}


def fmt(v) -> str:
    """A value for a table: numbers with 4 significant digits (``-`` for NaN), booleans as
    True/False, anything else as text."""
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, float, np.integer, np.floating)):
        return "-" if np.isnan(v) else f"{v:.4g}"
    return str(v)


def _table_rows(ds, metric: str, i: int, grids: list[str]) -> list[str]:
    """The rows of one metric (one per reference curve when it has them) of one series."""
    da = ds[metric]
    rest = [d for d in da.dims if d != "variant"]
    labels = [str(x) for x in ds[rest[0]].values] if rest else [""]
    vals = da.sel(variant=grids).transpose("variant", *rest).values if grids else None
    cells: dict[str, list[str]] = {}  # the same numbers for several references: one row
    for k, label in enumerate(labels):
        at = (i, k) if rest else (i,)
        f = [fmt(vals[(j, k) if rest else j]) for j in range(3)] if vals is not None \
            else ["-"] * 3
        gci = float(ds[f"{metric}_gci"].values[at])
        cells.setdefault(f"{' | '.join(f)} | {fmt(ds[f'{metric}_order'].values[at])} | "
                         f"{fmt(ds[f'{metric}_extrapolated'].values[at])} | "
                         f"{'-' if math.isnan(gci) else f'{100 * gci:.3g} %'} | "
                         f"{ds[f'{metric}_convergence'].values[at]} |", []).append(label or "-")
    if len(cells) == 1 and len(labels) > 1:  # the metric does not depend on the curve
        return [f"| {metric} | each of the {len(labels)} curves | {row}" for row in cells]
    return [f"| {metric} | {'; '.join(names)} | {row}" for row, names in cells.items()]


def convergence_table(ds) -> str:
    """Markdown tables of the convergence variables of a study (:func:`convergence` merged
    into it), one per series: f1, f2, f3 (finest first), p, f_ext, GCI_fine and the flag of
    every metric. Empty when the study has no convergence series."""
    if "series" not in ds.dims:
        return ""
    metrics = [m for m in json.loads(ds.attrs.get("scalar_metrics", "[]"))
               if f"{m}_order" in ds]
    refinement = ds.attrs.get("refinement", "dx")
    out = []
    for i, label in enumerate(ds.series.values):
        grids = [str(g) for g in ds.grid_variant.values[i] if str(g)]
        h = ", ".join(fmt(x) for x in ds.grid_spacing.values[i])
        out += [f"### Series {label}", "",
                f"Grids (fine, medium, coarse): {', '.join(grids) or 'fewer than three completed'}"
                f" ({refinement} = {h}).", "",
                "| metric | reference | f1 (fine) | f2 | f3 (coarse) | order p | extrapolated | "
                "GCI fine | convergence |", "|---|---|---|---|---|---|---|---|---|"]
        rows = [_table_rows(ds, m, i, grids if len(grids) == 3 else []) for m in metrics
                if np.isfinite(ds[m].sel(variant=grids).values).any() or len(grids) < 3]
        out += [r for rs in rows for r in rs]
        out.append("")
        if len(rows) < len(metrics):
            out += ["Metrics with no finite value on these grids are left out (flag missing "
                    "in study.nc).", ""]
    out.append("Flags: " + "; ".join(f"{k}: {v}" for k, v in FLAGS.items()) + ".")
    return "\n".join(out)
