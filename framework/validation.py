"""Compare a run's probes with published data: peak, time of peak, RMS error; tables and plots.

Used by ``hydrosph compare RUN.nc`` and the validation docs. The reference data are the CSV
files of ``shared/reference`` (provenance in their SOURCES.md), read as they are, never
re-typed. Where they are looked for, first match wins: ``--reference DIR``,
``$HYDROSPH_REFERENCE``, ``../shared/reference`` next to the checkout, and the unchanged copy
in ``docs/validation/reference`` (kept identical by a test).
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError

_ROOT = Path(__file__).resolve().parent.parent


def reference_dir(explicit: str | Path | None = None) -> Path:
    candidates = [explicit, os.environ.get("HYDROSPH_REFERENCE"),
                  _ROOT.parent / "shared" / "reference", _ROOT / "docs" / "validation" / "reference"]
    for c in candidates:
        if c and (Path(c) / "SOURCES.md").exists():
            return Path(c)
    raise InputError("reference data not found: pass --reference DIR (the folder with "
                     "SOURCES.md and the CSV files) or set HYDROSPH_REFERENCE")


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@dataclass(frozen=True)
class Series:
    """One reference curve: label, times [s], values [m], and whether targets apply to it."""

    label: str
    t: np.ndarray
    y: np.ndarray
    target: bool = False


def _series(rows, tcol, ycol, label, target=False, **where) -> Series:
    sel = [r for r in rows if all(r[k] == v for k, v in where.items())]
    t = np.array([float(r[tcol]) for r in sel])
    y = np.array([float(r[ycol]) for r in sel])
    order = np.argsort(t)
    return Series(label, t[order], y[order], target)


def references(case: str, ref: Path) -> dict[str, list[Series]]:
    """Reference curves by displacement component ("dx", "dy") for a case type."""
    if case == "elastic_gate":
        out = {}
        for comp in ("dx", "dy"):
            rows = read_csv(ref / f"antoci2007_gate_tip_{comp}_experiment.csv")
            out[comp] = [_series(rows, "t_s", f"{comp}_m", f"experiment (Antoci 2007), "
                                 f"digitisation {d}", True, digitisation=d) for d in ("A", "B")]
            rows = read_csv(ref / "antoci_gate_tip_numerical_comparators.csv")
            for key in sorted({(r["method"], r["digitisation"]) for r in rows
                               if r["component"] == comp}):
                out[comp].append(_series(rows, "t_s", "disp_m", f"{key[0]} ({key[1]})",
                                         method=key[0], digitisation=key[1], component=comp))
        return out
    if case == "elastic_plate":
        series = [_series(read_csv(ref / "idelsohn2008_obstacle_tip_dx.csv"), "t_s", "dx_m",
                          "PFEM (Idelsohn 2008)", True),
                  _series(read_csv(ref / "liu2013_obstacle_tip_dx.csv"), "t_s", "dx_m",
                          "SPH (Liu, Shao & Li 2013)")]
        rows = read_csv(ref / "obstacle_tip_dx_other_numerical.csv")
        for method in sorted({r["method"] for r in rows}):
            series.append(_series(rows, "t_s", "dx_m", method, method=method))
        return {"dx": series}
    raise InputError(f"no reference data for case type '{case}'; available: elastic_gate, "
                     f"elastic_plate")


PROBES = {"elastic_gate": "gate_tip", "elastic_plate": "plate_tip"}
#: validation targets (issue 3): peak within a fraction of the reference peak, and either the
#: time of the peak (gate) or the onset of motion, i.e. the impact (plate), within a time [s]
TARGETS = {"elastic_gate": {"peak": 0.10, "t_peak": 0.02},
           "elastic_plate": {"peak": 0.10, "onset": 0.01}}


def onset(t: np.ndarray, y: np.ndarray, level: float = 1e-3) -> float:
    """First time |y| exceeds ``level`` [m] (NaN if never)."""
    k = np.flatnonzero(np.abs(y) > level)
    return float(t[k[0]]) if k.size else float("nan")


def metrics(t: np.ndarray, y: np.ndarray, ref: Series) -> dict[str, float]:
    """Peak, time of peak, onset and RMS error of (t, y) against a reference curve, over the
    reference's time span (the run is interpolated onto the reference times it covers)."""
    span = (t >= ref.t.min()) & (t <= ref.t.max())
    ts, ys = (t[span], y[span]) if span.any() else (t, y)
    k, kr = int(np.argmax(ys)), int(np.argmax(ref.y))
    cover = (ref.t >= t.min()) & (ref.t <= t.max())
    err = np.interp(ref.t[cover], t, y) - ref.y[cover]
    return {
        "peak": float(ys[k]), "t_peak": float(ts[k]),
        "ref_peak": float(ref.y[kr]), "ref_t_peak": float(ref.t[kr]),
        "peak_error": float(ys[k] / ref.y[kr] - 1.0), "t_peak_error": float(ts[k] - ref.t[kr]),
        "rms": float(np.sqrt(np.mean(err ** 2))) if err.size else float("nan"),
        "onset": onset(t, y), "ref_onset": onset(ref.t, ref.y),
        "covered": float(cover.mean()),
    }


def run_series(ds, case: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    probe = PROBES[case]
    if probe not in list(ds.probe.values):
        raise InputError(f"the run has no probe '{probe}'; probes: "
                         f"{', '.join(map(str, ds.probe.values)) or 'none'}")
    d = ds.probe_displacement.sel(probe=probe).values
    if d.shape[0] < 2:
        raise InputError(f"the run has {d.shape[0]} probe record(s), too few to compare (a run "
                         f"that has just started?); wait for more or lower output.probe_every")
    return ds.probe_time.values, {"dx": d[:, 0], "dy": d[:, 1]}


def _stored_config(ds) -> dict:
    """The config the run was made with (stored in its ``config`` attribute)."""
    import yaml

    return yaml.safe_load(ds.attrs["config"]) or {}


def case_type(ds) -> str:
    return (_stored_config(ds).get("case") or {}).get("type", "")


def compare(ds, ref_dir=None) -> tuple[str, list[dict]]:
    """The comparison table (markdown) and its rows."""
    case = case_type(ds)
    refs = references(case, reference_dir(ref_dir))
    t, run = run_series(ds, case)
    tol = TARGETS[case]
    rows = []
    for comp, series in refs.items():
        for s in series:
            m = metrics(t, run[comp], s)
            ok = (abs(m["peak_error"]) <= tol["peak"]
                  and abs(m["t_peak_error"]) <= tol.get("t_peak", np.inf)
                  and abs(m["onset"] - m["ref_onset"]) <= tol.get("onset", np.inf))
            rows.append({"component": comp, "reference": s.label, "target": s.target,
                         "pass": ok if s.target else None, **m})
    lines = [f"| {PROBES[case]} | reference | peak [mm] (ref) | t peak [s] (ref) | peak error | "
             f"onset >1 mm [s] (ref) | RMS [mm] | target |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        tgt = ("met" if r["pass"] else "MISSED") if r["target"] else "-"
        lines.append(
            f"| {r['component']} | {r['reference']} | {1e3 * r['peak']:.1f} ({1e3 * r['ref_peak']:.1f}) | "
            f"{r['t_peak']:.3f} ({r['ref_t_peak']:.3f}) | {100 * r['peak_error']:+.1f} % | "
            f"{r['onset']:.3f} ({r['ref_onset']:.3f}) | {1e3 * r['rms']:.2f} | {tgt} |")
    what = [f"peak within {100 * tol['peak']:.0f} %"]
    if "t_peak" in tol:
        what.append(f"time of peak within {tol['t_peak']} s")
    if "onset" in tol:
        what.append(f"onset of motion (impact) within {tol['onset']} s")
    lines.append(f"\nTargets ({', '.join(what)}) apply to the rows marked; the others are "
                 f"comparisons. Onset: first time |d| > 1 mm (coarse for sparse references).")
    return "\n".join(lines), rows


def _nearest(a: np.ndarray, b: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """Distance from each point of ``a`` (n, 2) to the nearest point of ``b`` (m, 2)."""
    out = np.empty(len(a))
    for k in range(0, len(a), chunk):
        d = a[k:k + chunk, None, :] - b[None, :, :]
        out[k:k + chunk] = np.sqrt((d * d).sum(-1).min(axis=1))
    return out


def _neighbour_rows(x: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every (i, j) of points closer than ``radius`` from the cell-list search, both ways, grouped
    by i: (i, j, neighbour count of each point)."""
    from .neighbours import NeighbourList

    nl = NeighbourList(radius, 0.0)
    nl.build(np.ascontiguousarray(x))
    counts = np.diff(nl.start)
    return np.repeat(np.arange(len(x)), counts), nl.nbr, counts


def _pairs(x: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The pairs (i < j) of points closer than ``radius``."""
    i, j, _ = _neighbour_rows(x, radius)
    keep = i < j
    return i[keep], j[keep]


def _pressure_noise(x: np.ndarray, p: np.ndarray, radius: float) -> np.ndarray:
    """p_i minus the value at x_i of the least-squares plane through its neighbours' pressures
    (neighbours within ``radius``; NaN with fewer than 6 or a degenerate stencil). A plane, not
    a mean, so that one-sided stencils (free surface, interface) in a pressure gradient give no
    bias: only the particle-to-particle oscillation remains."""
    owner, nbr, counts = _neighbour_rows(x, radius)
    out = np.full(len(p), np.nan)
    ok = counts >= 6
    if not nbr.size or not ok.any():
        return out
    d = x[nbr] - x[owner]
    cols = np.stack([np.ones(len(d)), d[:, 0], d[:, 1]], axis=1)  # plane a + b.(x_j - x_i)
    sel = np.repeat(ok, counts)
    first = np.concatenate([[0], np.cumsum(counts[ok])[:-1]])  # segment starts among sel rows
    A = np.add.reduceat(np.einsum("ki,kj->kij", cols[sel], cols[sel]), first, axis=0)
    B = np.add.reduceat(cols[sel] * p[nbr][sel, None], first, axis=0)
    good = np.linalg.cond(A) < 1e10  # collinear neighbours: no plane
    idx = np.flatnonzero(ok)[good]
    out[idx] = p[idx] - np.linalg.solve(A[good], B[good][..., None])[:, 0, 0]
    return out


def interface(ds) -> dict[str, float]:
    """What the fluid-solid interface and the solid did, from a run's saved frames.

    * ``min_gap`` - the smallest fluid-solid particle distance over all frames, in units of dx
      (the soft repulsion of Eq 27-30 acts within dx; water inside the solid shows up as a gap
      well below 0.5), and ``t_min_gap`` [s], the frame where it occurs;
    * ``inside`` - the most fluid particles closer than 0.5 dx to a solid particle in any frame;
    * ``rho_interface`` - the time average of the mean relative density rho/rho0 - 1 of the
      fluid particles within 1.5 dx of the solid, and ``rho_fluid`` the same for all fluid
      particles (Eq 11 against Eq 31 shows up as a difference between the two);
    * ``p_noise_interface`` [Pa] - the root mean square, over the fluid particles within 1.5 dx
      of the solid and over the frames, of p_i minus the least-squares plane through the
      pressures of its fluid neighbours within the kernel support 2h, evaluated at x_i (a
      particle-to-particle pressure oscillation; a smooth field gives almost zero), and
      ``p_noise_fluid`` the same over all fluid particles;
    * ``pair_strain`` - the largest strain ||r|/|r0| - 1| (stretch or compression) of the
      solid's initial nearest and diagonal neighbour pairs (a tear: of order 1 or more), and
      ``t_pair_strain`` [s].
    Frames are the run's ``time`` records (``output.every``); NaN where the run has no fluid or
    no solid."""
    materials = _stored_config(ds).get("materials") or {}
    types = {name: m.get("type", "") for name, m in materials.items()}
    mat = ds.material.values
    fluid = np.isin(mat, [m for m, t in types.items() if t == "fluid"])
    solid = np.isin(mat, [m for m, t in types.items() if t in ("elastic_solid", "solid")])
    dx = float(ds.attrs["dx"])
    out = {k: float("nan") for k in ("min_gap", "t_min_gap", "inside", "rho_interface",
                                      "rho_fluid", "p_noise_interface", "p_noise_fluid",
                                      "pair_strain", "t_pair_strain")}
    if not solid.any():
        return out
    x = ds.position.values  # (time, particle, space)
    times = ds.time.values
    s0 = x[0][solid]
    ia, ib = _pairs(s0, 1.5 * dx)  # the initial nearest and diagonal neighbours
    r0 = np.sqrt(((s0[ia] - s0[ib]) ** 2).sum(-1))
    strain = np.array([float(np.abs(np.sqrt(((xs[ia] - xs[ib]) ** 2).sum(-1)) / r0 - 1.0).max())
                       if ia.size else 0.0 for xs in (frame[solid] for frame in x)])
    k = int(np.argmax(strain))
    out.update(pair_strain=float(strain[k]), t_pair_strain=float(times[k]))
    if not fluid.any():
        return out
    rho = ds.density.values
    rho0 = np.array([float(materials[m]["density"]) for m in mat])
    pres = ds.pressure.values if "pressure" in ds else None
    support = 2.0 * float(ds.attrs.get("h", 1.3 * dx))
    gaps, inside, r_int, r_all = [], [], [], []
    noise_int, noise_all = [], []  # squared deviations, pooled over the frames
    for f in range(len(times)):
        xf, xs = x[f][fluid], x[f][solid]
        lo, hi = xs.min(axis=0) - 2 * dx, xs.max(axis=0) + 2 * dx
        near = np.all((xf >= lo) & (xf <= hi), axis=1)
        rel = rho[f][fluid] / rho0[fluid] - 1.0
        r_all.append(float(rel.mean()))
        noise = None
        if pres is not None:
            noise = _pressure_noise(xf, pres[f][fluid], support)
            noise_all.append(noise[np.isfinite(noise)] ** 2)
        if not near.any():  # no fluid near the solid in this frame
            gaps.append(np.inf)
            inside.append(0)
            r_int.append(np.nan)
            continue
        d = _nearest(xf[near], xs) / dx
        gaps.append(float(d.min()))
        inside.append(int((d < 0.5).sum()))
        band = d < 1.5
        r_int.append(float(rel[near][band].mean()) if band.any() else np.nan)
        if noise is not None:
            nb = noise[near][band]
            noise_int.append(nb[np.isfinite(nb)] ** 2)
    k = int(np.argmin(gaps))

    def rms(chunks):
        v = np.concatenate(chunks) if chunks else np.zeros(0)
        return float(np.sqrt(v.mean())) if v.size else float("nan")

    out.update(min_gap=float(gaps[k]), t_min_gap=float(times[k]), inside=float(max(inside)),
               rho_interface=float(np.nanmean(r_int)) if np.isfinite(r_int).any() else np.nan,
               rho_fluid=float(np.mean(r_all)),
               p_noise_interface=rms(noise_int), p_noise_fluid=rms(noise_all))
    return out


def interface_table(runs: list, labels: list[str]) -> str:
    """A markdown table of :func:`interface` for several runs."""
    lines = ["| run | min fluid-solid gap [dx] (t [s]) | fluid within 0.5 dx | "
             "interface fluid rho/rho0 - 1 | all fluid rho/rho0 - 1 | "
             "pressure noise [Pa]: interface, all fluid | largest solid pair strain (t [s]) |",
             "|---|---|---|---|---|---|---|"]
    for ds, label in zip(runs, labels):
        m = interface(ds)
        lines.append(f"| {label} | {m['min_gap']:.2f} ({m['t_min_gap']:.2f}) | {m['inside']:.0f} | "
                     f"{1e3 * m['rho_interface']:+.2f} ‰ | {1e3 * m['rho_fluid']:+.2f} ‰ | "
                     f"{m['p_noise_interface']:.0f}, {m['p_noise_fluid']:.0f} | "
                     f"{m['pair_strain']:.2f} ({m['t_pair_strain']:.2f}) |")
    return "\n".join(lines)


def plot(ds, out: str | Path, ref_dir=None, labels: list[str] | None = None) -> Path:
    """A figure like the paper's Fig 7 (gate: dx and dy) or Fig 11 (plate: dx).

    ``ds`` is one run or a list of runs of the same case (an ablation: each is drawn over the
    references, the first in black, labelled by ``labels`` or by its resolution)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = list(ds) if isinstance(ds, (list, tuple)) else [ds]
    case = case_type(runs[0])
    for other in runs[1:]:
        if case_type(other) != case:
            raise InputError(f"cannot draw runs of different cases in one figure: "
                             f"{case} and {case_type(other)}")
    if labels is None:
        labels = [f"hydrosph (dx = {1e3 * float(r.attrs['dx']):g} mm)" for r in runs]
    refs = references(case, reference_dir(ref_dir))
    comps = list(refs)
    first = runs[0]
    gauges = list(first.gauge.values) if "gauge_level" in first and first.sizes.get("gauge") else []
    ncol = len(comps) + bool(gauges)
    fig, axes = plt.subplots(1, ncol, figsize=(5.5 * ncol, 4 if len(runs) == 1 else 5),
                             squeeze=False)
    # one run: the legend inside; several: below each panel, so that no curve is hidden
    legend = ({"fontsize": 7} if len(runs) == 1 else
              {"fontsize": 7, "loc": "upper center", "bbox_to_anchor": (0.5, -0.2), "ncol": 1,
               "frameon": False})
    styles = [("k", "-")] + [(c, "--") for c in ("tab:purple", "tab:brown", "tab:olive",
                                                 "tab:cyan", "tab:pink")] * 4
    for ax, comp in zip(axes[0], comps):
        for s in refs[comp]:
            if s.target:
                ax.plot(s.t, 1e3 * s.y, "o" if "A" in s.label[-1] else "s", ms=5, mfc="none",
                        label=s.label)
            else:
                ax.plot(s.t, 1e3 * s.y, lw=0.9, alpha=0.7, label=s.label)
        for r, label, (color, ls) in zip(runs, labels, styles):
            t, run = run_series(r, case)
            ax.plot(t, 1e3 * run[comp], color=color, ls=ls, lw=2, label=label)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{comp} of {PROBES[case]} [mm]")
        ax.grid(alpha=0.3)
        ax.legend(**legend)
    if gauges:  # like the paper's Fig 8 (no public reference data: SOURCES.md)
        ax = axes[0][-1]
        for r, label, (color, ls) in zip(runs, labels, styles):
            for g in gauges:
                if "gauge_level" not in r or g not in r.gauge.values:
                    continue
                x = float(r.gauge_x.sel(gauge=g))
                ax.plot(r.probe_time.values, 1e3 * r.gauge_level.sel(gauge=g).values,
                        ls=ls, color=None if len(runs) == 1 else color,
                        label=f"gauge {g} (x = {1e3 * x:g} mm)"
                        + ("" if len(runs) == 1 else f", {label}"))
        ax.set_xlabel("t [s]")
        ax.set_ylabel("water level [mm]")
        ax.grid(alpha=0.3)
        ax.legend(**legend)
    fig.suptitle(first.attrs.get("title", ""), fontsize=9)
    fig.tight_layout()
    out = Path(out)
    fig.savefig(out, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return out
