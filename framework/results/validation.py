"""Compare a run's probes with the reference data its case declares: peak, time of peak, RMS
error; tables and plots; interface diagnostics from the saved frames.

Used by ``hydrosph compare RUN.nc`` and the validation docs. The case of a run (``case.type`` of
its stored config) is looked up in the plugin registry; its class declares the reference curves
and targets (:mod:`hydrosph.results.references`), and its reference files ship with it as package data
(``--reference DIR`` or ``$HYDROSPH_REFERENCE`` read them from another folder). This module knows
no case, file, probe or material name.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from ..pluginmanager import registry_or_default
from .references import COMPONENTS, Series, curves_of, load, targets_of

__all__ = ["Series", "case_class", "case_type", "compare", "interface", "interface_table",
           "metrics", "onset", "plot", "references", "run_series"]


def _source(ds) -> str:
    return str(ds.encoding.get("source") or "the dataset")


def _stored_config(ds) -> dict:
    """The config the run was made with (stored in its ``config`` attribute)."""
    import yaml

    if "config" not in ds.attrs:
        raise InputError(f"{_source(ds)}: not a hydrosph output (it has no `config` "
                         f"attribute); give a netCDF file written by `hydrosph run`")
    try:
        cfg = yaml.safe_load(ds.attrs["config"]) or {}
    except yaml.YAMLError as exc:
        raise InputError(f"{_source(ds)}: its `config` attribute is not YAML ({exc})") from None
    if not isinstance(cfg, dict):
        raise InputError(f"{_source(ds)}: its `config` attribute is not a hydrosph config")
    return cfg


def case_type(ds) -> str:
    """The ``case.type`` of the run's stored config ("" for a run without a case)."""
    return str((_stored_config(ds).get("case") or {}).get("type", ""))


#: a solid resolved by fewer particles across than this is called coarse by `compare`
COARSE_ACROSS = 5


def resolution_note(ds, registry=None) -> str | None:
    """One line on how finely the run resolves its thinnest solid body, from the case's
    ``estimate`` (None when it cannot tell): below :data:`COARSE_ACROSS` particles across, a
    warning that the run is a coarse look and where the full-resolution comparison is."""
    cfg = _stored_config(ds)
    reg = registry_or_default(registry)
    case = (cfg.get("case") or {}).get("type")
    entry = reg.cases.get(case or "")
    if entry is None or getattr(entry.obj, "estimate", None) is None:
        return None
    try:
        est = entry.obj.estimate(entry.obj.Params.model_validate(cfg["case"]), float(ds.attrs["dx"]))
    except Exception:  # an old or hand-made config: no note rather than no comparison
        return None
    materials = cfg.get("materials") or {}

    def phase(material: str) -> str:
        kind = reg.materials.get((materials.get(material) or {}).get("type", ""))
        return kind.obj.phase if kind is not None else ""

    solid = [b for b in (est.bodies if est else ())
             if b.across is not None and phase(b.material) == "solid"]
    if not solid:
        return None
    thin = min(solid, key=lambda b: b.across)
    text = f"resolution: the thinnest solid, '{thin.name}', is {thin.across:.1f} particles across"
    if thin.across < COARSE_ACROSS:
        text += (" - a coarse run: it shows the response's shape and size, not converged "
                 "numbers (docs/validation.md compares the paper's resolution)")
    return text


def case_class(case: str, registry=None) -> type:
    """The registered class of case type ``case``, which must declare reference curves."""
    reg = registry_or_default(registry)
    declared = sorted(n for n, e in reg.cases.items() if curves_of(e.obj))
    listing = ", ".join(declared) or "none"
    if not case:
        raise InputError(f"the run has no `case` in its config (its particles were given "
                         f"directly), so no reference data; case types that declare reference "
                         f"data: {listing}")
    if case not in reg.cases:
        raise InputError(f"case type '{case}' of the run is not registered (is its plugin "
                         f"installed?); case types that declare reference data: {listing}")
    cls = reg.cases[case].obj
    if not curves_of(cls):
        raise InputError(f"no reference data for case type '{case}'; case types that declare "
                         f"reference data: {listing}")
    return cls


def references(case, ref_dir=None, registry=None) -> dict[str, list[Series]]:
    """The reference curves of a case (a case type or a case class) by displacement component
    ("dx", "dy"), each list in the order the case declares them.

    ``ref_dir`` overrides the case's reference folder (as ``--reference``).
    """
    cls = case_class(case, registry) if isinstance(case, str) else case
    out: dict[str, list[Series]] = {}
    for s in load(cls, ref_dir):
        out.setdefault(s.component, []).append(s)
    return out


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
        "t_run_end": float(t.max()),
        "peak": float(ys[k]), "t_peak": float(ts[k]),
        "ref_peak": float(ref.y[kr]), "ref_t_peak": float(ref.t[kr]),
        "peak_error": float(ys[k] / ref.y[kr] - 1.0), "t_peak_error": float(ts[k] - ref.t[kr]),
        "rms": float(np.sqrt(np.mean(err ** 2))) if err.size else float("nan"),
        "onset": onset(t, y), "ref_onset": onset(ref.t, ref.y),
        "covered": float(cover.mean()),
    }


def run_series(ds, probe: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The probe times and the displacement components ("dx", "dy") of one probe of a run."""
    if "probe_displacement" not in ds or "probe" not in ds.coords:
        raise InputError(f"{_source(ds)}: no probe records (`probe_displacement`); compare "
                         f"needs a run of a case with probes")
    if probe not in list(ds.probe.values):
        raise InputError(f"the run has no probe '{probe}'; probes: "
                         f"{', '.join(map(str, ds.probe.values)) or 'none'}")
    d = ds.probe_displacement.sel(probe=probe).values
    if d.shape[0] < 2:
        raise InputError(f"the run has {d.shape[0]} probe record(s), too few to compare (a run "
                         f"that has just started?); wait for more or lower output.probe_every")
    return ds.probe_time.values, {c: d[:, k] for c, k in COMPONENTS.items()}


def _probes(refs: dict[str, list[Series]]) -> list[str]:
    """The probes of the curves, in order of appearance."""
    return list(dict.fromkeys(s.probe for series in refs.values() for s in series))


def _target_cell(r: dict) -> str:
    """met / MISSED (why) / not judged (why) / - for a row without a target."""
    if not r["target"]:
        return "-"
    if r["pass"] is True:
        return "met"
    return f"{'MISSED' if r['pass'] is False else 'not judged'}: {r['verdict']}"


def _table(rows: list[dict], probes: list[str], targets) -> str:
    """The markdown comparison table of :func:`compare`'s rows, and the notes it needs: a run
    that ends before a reference's peak, a reference with no time inside the run."""
    lines = [f"| {', '.join(probes)} | reference | peak [mm] (ref) | t peak [s] (ref) | "
             f"peak error | onset >1 mm [s] (ref) | RMS [mm] | target |",
             "|---|---|---|---|---|---|---|---|"]
    notes = []
    for r in rows:
        what = r["component"] if len(probes) == 1 else f"{r['probe']} {r['component']}"
        early = r["t_run_end"] < r["ref_t_peak"]
        star = " *" if early else ""
        rms = f"{1e3 * r['rms']:.2f}" if r["rms"] == r["rms"] else "n/a"
        lines.append(
            f"| {what} | {r['reference']} | {1e3 * r['peak']:.1f}{star} "
            f"({1e3 * r['ref_peak']:.1f}) | {r['t_peak']:.3f}{star} ({r['ref_t_peak']:.3f}) | "
            f"{100 * r['peak_error']:+.1f} %{star} | {r['onset']:.3f} ({r['ref_onset']:.3f}) | "
            f"{rms} | {_target_cell(r)} |")
        if early:
            notes.append(f"- {r['reference']} (*): the run ends at {r['t_run_end']:.3f} s, before "
                         f"this reference's peak at {r['ref_t_peak']:.3f} s: its peak so far, "
                         f"not the peak (run to a later time.t_end to compare peaks)")
        if r["rms"] != r["rms"]:
            notes.append(f"- RMS n/a for {r['reference']}: none of its points lies within the "
                         f"run's times (0 to {r['t_run_end']:.3f} s; the reference starts at "
                         f"{r['ref_t_start']:.3f} s)")
    rule = (f"Targets ({targets.describe()}) apply to the rows marked; the others are "
            f"comparisons." if targets else "The case declares no targets: every row is a "
            "comparison.")
    lines.append(f"\n{rule} Onset: first time |d| > 1 mm (coarse for sparse references).")
    lines += [""] + list(dict.fromkeys(notes)) if notes else []
    return "\n".join(lines)


def compare(ds, ref_dir=None, registry=None) -> tuple[str, list[dict]]:
    """The comparison table (markdown) of a run against its case's reference curves, and its
    rows (one per curve: component, probe, reference label, target, pass, and :func:`metrics`).

    Parameters
    ----------
    ds : xarray.Dataset
        A hydrosph output (its stored config names the case).
    ref_dir : path, optional
        A folder to read the case's reference files from instead of the shipped ones.
    registry : hydrosph.registry.Registry, optional
        Where the case type is looked up (default: the installed plugins).
    """
    cls = case_class(case_type(ds), registry)
    refs = references(cls, ref_dir)
    targets = targets_of(cls)
    runs = {p: run_series(ds, p) for p in _probes(refs)}
    rows = []
    for comp, series in refs.items():
        for s in series:
            t, run = runs[s.probe]
            m = metrics(t, run[comp], s)
            target = s.target and bool(targets)
            verdict = targets.verdict(m) if target else (None, "")
            rows.append({"component": comp, "probe": s.probe, "reference": s.label,
                         "target": target, "pass": verdict[0], "verdict": verdict[1],
                         "ref_t_start": float(s.t.min()), **m})
    return _table(rows, _probes(refs), targets), rows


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
    from ..engine.neighbours import NeighbourList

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


def _phases(ds, materials: dict, registry=None) -> np.ndarray:
    """The phase ("fluid", "solid", "wall") of each particle: the run's ``phase`` variable
    where it has one, else each material's from the ``phase`` of its registered type."""
    if "phase" in ds.variables:
        phase = ds["phase"]
        return np.asarray((phase.isel(time=0) if "time" in phase.dims else phase).values,
                          dtype=str)
    reg = registry_or_default(registry)
    by_material = {}
    for name, m in materials.items():
        kind = (m or {}).get("type", "")
        if kind not in reg.materials:
            raise InputError(f"materials.{name}: type '{kind}' is not registered (is its plugin "
                             f"installed?), so its phase is unknown; registered material types: "
                             f"{', '.join(sorted(reg.materials))}")
        by_material[name] = getattr(reg.materials[kind].obj, "phase", "")
    return np.array([by_material.get(str(m), "") for m in ds.material.values], dtype=object)


def _reference_density(ds, materials: dict, registry=None) -> np.ndarray:
    """rho0 of each particle: the run's ``rho0`` variable where it has one, else from each
    material's registered type (``Material.properties``), whatever its parameters are called."""
    if "rho0" in ds.variables:
        return np.asarray(ds["rho0"].values, dtype=float)
    reg = registry_or_default(registry)
    by_material = {}
    for name, m in materials.items():
        entry = reg.materials.get((m or {}).get("type", ""))
        if entry is None:
            raise InputError(f"materials.{name}: type {(m or {}).get('type')!r} is not "
                             f"registered, so its reference density is unknown")
        try:
            params = entry.obj.Params.model_validate(m)
        except ValueError as exc:  # pydantic's ValidationError
            raise InputError(f"materials.{name}: the run's stored config does not validate "
                             f"({' '.join(str(exc).split())[:200]}), so its reference density "
                             f"is unknown") from None
        by_material[name] = float(entry.obj.properties(params)["rho0"])
    return np.array([by_material[str(m)] for m in ds.material.values])


def interface(ds, registry=None) -> dict[str, float]:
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
    no solid. Fluid and solid are the particles of phase "fluid" and "solid": the run's ``phase``
    variable, or (older outputs) the ``phase`` of each material's type in ``registry`` (default:
    the installed plugins)."""
    materials = _stored_config(ds).get("materials") or {}
    phase = _phases(ds, materials, registry)
    fluid, solid = phase == "fluid", phase == "solid"
    dx = float(ds.attrs["dx"])
    out = {k: float("nan") for k in ("min_gap", "t_min_gap", "inside", "rho_interface",
                                      "rho_fluid", "p_noise_interface", "p_noise_fluid",
                                      "pair_strain", "t_pair_strain")}
    if not solid.any():
        return out
    times = ds.time.values
    strain = _pair_strain(ds.position.values, solid, dx)
    k = int(np.argmax(strain))
    out.update(pair_strain=float(strain[k]), t_pair_strain=float(times[k]))
    if not fluid.any():
        return out
    rho0 = _reference_density(ds, materials, registry)
    fr = _fluid_frames(ds, fluid, solid, rho0, dx)
    k = int(np.argmin(fr["gaps"]))

    def rms(chunks):
        v = np.concatenate(chunks) if chunks else np.zeros(0)
        return float(np.sqrt(v.mean())) if v.size else float("nan")

    r_int = fr["r_int"]
    out.update(min_gap=float(fr["gaps"][k]), t_min_gap=float(times[k]),
               inside=float(max(fr["inside"])),
               rho_interface=float(np.nanmean(r_int)) if np.isfinite(r_int).any() else np.nan,
               rho_fluid=float(np.mean(fr["r_all"])),
               p_noise_interface=rms(fr["noise_int"]), p_noise_fluid=rms(fr["noise_all"]))
    return out


def _pair_strain(x: np.ndarray, solid: np.ndarray, dx: float) -> np.ndarray:
    """Per frame of the positions ``x`` (time, particle, space), the largest strain
    ||r|/|r0| - 1| of the solid's initial nearest and diagonal neighbour pairs."""
    s0 = x[0][solid]
    ia, ib = _pairs(s0, 1.5 * dx)  # the initial nearest and diagonal neighbours
    r0 = np.sqrt(((s0[ia] - s0[ib]) ** 2).sum(-1))
    return np.array([float(np.abs(np.sqrt(((xs[ia] - xs[ib]) ** 2).sum(-1)) / r0 - 1.0).max())
                     if ia.size else 0.0 for xs in (frame[solid] for frame in x)])


def _fluid_frames(ds, fluid: np.ndarray, solid: np.ndarray, rho0: np.ndarray,
                  dx: float) -> dict[str, list]:
    """Per frame, what :func:`interface` pools: the smallest fluid-solid gap [dx] (``gaps``),
    the fluid within 0.5 dx (``inside``), the mean relative density near the solid and of all
    fluid (``r_int``, ``r_all``), and the squared pressure noise there (``noise_int``,
    ``noise_all``: arrays, pooled by the caller)."""
    x, rho = ds.position.values, ds.density.values
    pres = ds.pressure.values if "pressure" in ds else None
    support = 2.0 * float(ds.attrs.get("h", 1.3 * dx))
    out = {k: [] for k in ("gaps", "inside", "r_int", "r_all", "noise_int", "noise_all")}
    for f in range(len(ds.time.values)):
        xf, xs = x[f][fluid], x[f][solid]
        lo, hi = xs.min(axis=0) - 2 * dx, xs.max(axis=0) + 2 * dx
        near = np.all((xf >= lo) & (xf <= hi), axis=1)
        rel = rho[f][fluid] / rho0[fluid] - 1.0
        out["r_all"].append(float(rel.mean()))
        noise = None
        if pres is not None:
            noise = _pressure_noise(xf, pres[f][fluid], support)
            out["noise_all"].append(noise[np.isfinite(noise)] ** 2)
        if not near.any():  # no fluid near the solid in this frame
            out["gaps"].append(np.inf)
            out["inside"].append(0)
            out["r_int"].append(np.nan)
            continue
        d = _nearest(xf[near], xs) / dx
        out["gaps"].append(float(d.min()))
        out["inside"].append(int((d < 0.5).sum()))
        band = d < 1.5
        out["r_int"].append(float(rel[near][band].mean()) if band.any() else np.nan)
        if noise is not None:
            nb = noise[near][band]
            out["noise_int"].append(nb[np.isfinite(nb)] ** 2)
    return out


def interface_table(runs: list, labels: list[str], registry=None) -> str:
    """A markdown table of :func:`interface` for several runs (``registry`` as there)."""
    lines = ["| run | min fluid-solid gap [dx] (t [s]) | fluid within 0.5 dx | "
             "interface fluid rho/rho0 - 1 | all fluid rho/rho0 - 1 | "
             "pressure noise [Pa]: interface, all fluid | largest solid pair strain (t [s]) |",
             "|---|---|---|---|---|---|---|"]
    for ds, label in zip(runs, labels):
        m = interface(ds, registry)
        lines.append(f"| {label} | {m['min_gap']:.2f} ({m['t_min_gap']:.2f}) | {m['inside']:.0f} | "
                     f"{1e3 * m['rho_interface']:+.2f} ‰ | {1e3 * m['rho_fluid']:+.2f} ‰ | "
                     f"{m['p_noise_interface']:.0f}, {m['p_noise_fluid']:.0f} | "
                     f"{m['pair_strain']:.2f} ({m['t_pair_strain']:.2f}) |")
    return "\n".join(lines)


def _draw_component(ax, series: list[Series], runs: list, labels: list[str], styles, legend):
    """One panel of :func:`plot`: the reference curves of a component and each run's probe."""
    for s in series:
        if s.target:
            ax.plot(s.t, 1e3 * s.y, "o" if "A" in s.label[-1] else "s", ms=5, mfc="none",
                    label=s.label)
        else:
            ax.plot(s.t, 1e3 * s.y, lw=0.9, alpha=0.7, label=s.label)
    comp = series[0].component
    probes = list(dict.fromkeys(s.probe for s in series))
    for r, label, (color, ls) in zip(runs, labels, styles):
        for probe in probes:
            t, run = run_series(r, probe)
            ax.plot(t, 1e3 * run[comp], color=color, ls=ls, lw=2,
                    label=label if len(probes) == 1 else f"{label}, {probe}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"{comp} of {', '.join(probes)} [mm]")
    ax.grid(alpha=0.3)
    ax.legend(**legend)


def _draw_gauges(ax, gauges: list, runs: list, labels: list[str], styles, legend):
    """The water-level panel of :func:`plot` (no public reference data: SOURCES.md)."""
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


def plot(ds, out: str | Path, ref_dir=None, labels: list[str] | None = None,
         registry=None) -> Path:
    """A figure of the run's probes over its case's reference curves, one panel per
    displacement component, and the water levels where the run has gauges (the gate: like the
    paper's Fig 7; the plate: Fig 11).

    Parameters
    ----------
    ds : xarray.Dataset or list of them
        One run or several runs of the same case (an ablation: each is drawn over the
        references, the first in black).
    out : path
        The PNG file to write.
    ref_dir, registry
        As in :func:`compare`.
    labels : list of str, optional
        A legend label per run (default: its resolution).
    """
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
    refs = references(case_class(case, registry), ref_dir)
    first = runs[0]
    gauges = list(first.gauge.values) if "gauge_level" in first and first.sizes.get("gauge") else []
    ncol = len(refs) + bool(gauges)
    fig, axes = plt.subplots(1, ncol, figsize=(5.5 * ncol, 5), squeeze=False)
    # legends below each panel, never over a curve (with one run as with several)
    legend = {"fontsize": 7, "loc": "upper center", "bbox_to_anchor": (0.5, -0.2), "ncol": 1,
              "frameon": False}
    styles = [("k", "-")] + [(c, "--") for c in ("tab:purple", "tab:brown", "tab:olive",
                                                 "tab:cyan", "tab:pink")] * 4
    for ax, series in zip(axes[0], refs.values()):
        _draw_component(ax, series, runs, labels, styles, legend)
    if gauges:  # like the paper's Fig 8
        _draw_gauges(axes[0][-1], gauges, runs, labels, styles, legend)
    fig.suptitle(first.attrs.get("title", ""), fontsize=9)
    fig.tight_layout()
    out = Path(out)
    fig.savefig(out, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return out
