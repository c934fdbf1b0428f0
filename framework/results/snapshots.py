"""Pictures of a run: ``hydrosph plot OUT.nc -o DIR`` (snapshots like the paper's Figs 3, 6, 10
and animations). Needs matplotlib (``pip install "hydrosph[plot]"``).

Which particles each ``field`` colours (walls are always drawn grey, without a colour bar):

``pressure``, ``speed``, ``density``
    the fluid and the solids, on one colour scale: ``pressure`` [Pa], ``speed`` = |velocity|
    [m s-1], ``density`` [kg m-3].
``von_mises``
    the solids by their von Mises stress (plane strain, :func:`hydrosph.results.postprocess.von_mises`
    of the stress each solid carries: ``deviatoric_stress`` of the paper's solid,
    ``deviatoric_stress_tl`` of the total-Lagrangian one); the fluid by ``fluid`` (``pressure``
    or ``speed``, a second colour scale in blues) or in plain light blue (``fluid="none"``).
``displacement``
    the fluid and the solids by |x - x0| [m], x0 the position in the first frame (t = 0).
``body``
    every body that is not a wall in its own colour, named on the colour bar.

``deformed=SCALE`` (``hydrosph plot --deformed SCALE``) draws the deformed shape of the solids,
magnified: each solid particle at x0 + SCALE (x - x0), coloured by ``field`` (von Mises stress,
displacement magnitude - the true one, not magnified - or any other), over the undeformed solids
as grey rings; the fluid and the walls are drawn faint, where they are.

Each particle is a disc of area dx^2 (its volume per unit depth; diameter 1.13 dx) at the
figure's scale (equal aspect, the axes sized to the particles' extent over the frames drawn), so
particles at their initial spacing touch and a uniform lattice looks filled. The picture
shows the particles that are no wall, and 4 dx around them. The colour range is the same in
every picture of one call: the 1st-99th percentile of the pressure, 0 to the 99.5th percentile
of speed and von Mises stress, the 0.5th-99.5th of density, over the frames drawn and over the
fluid particles when the run has fluid (the solids' own pressure and density are on another
scale: they show saturated), else over the solids; ``vrange`` fixes it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from .postprocess import frame_von_mises, nearest, prepare_dir, run_labels, stress_variables

FIELDS = ("pressure", "von_mises", "speed", "density", "displacement", "body")
FLUID_FIELDS = ("pressure", "speed", "none")
WALL_GREY, PLAIN_FLUID, UNDEFORMED = "#b0b0b0", "#9ecae1", "#505050"
_UNITS = {"pressure": "Pa", "von_mises": "Pa", "speed": "m s-1", "density": "kg m-3",
          "displacement": "m"}
_NAMES = {"pressure": "pressure", "von_mises": "von Mises stress", "speed": "speed",
          "density": "density", "displacement": "displacement"}


def pyplot():
    """matplotlib.pyplot on the Agg backend, or one clear error when matplotlib is missing."""
    try:
        import matplotlib
    except ImportError:
        raise InputError('plot needs matplotlib, which is not installed: '
                         'pip install "hydrosph[plot]"') from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def field_values(ds, field: str, k: int) -> np.ndarray:
    """Per-particle values of ``field`` (not ``body``) in frame ``k``."""
    if field == "speed":
        return np.hypot(*np.moveaxis(ds["velocity"].isel(time=k).values, -1, 0))
    if field == "von_mises":
        return frame_von_mises(ds, k)
    if field == "displacement":
        u = ds["position"].isel(time=k).values - ds["position"].isel(time=0).values
        return np.hypot(u[:, 0], u[:, 1])
    return ds[{"pressure": "pressure", "density": "density"}[field]].isel(time=k).values


@dataclass
class Layer:
    """Particles drawn in one style: a constant colour, or values on a colour scale."""

    mask: np.ndarray
    field: str | None = None       # None: constant ``color``
    color: str = WALL_GREY
    cmap: str = "viridis"
    norm: object = None
    label: str = ""
    ticks: tuple = ()               # categorical colour bar (body): (positions, names)
    values: np.ndarray | None = None  # fixed values (body ids); else field_values per frame
    alpha: float = 1.0
    scale: float | None = None      # the deformed shape: x0 + scale (x - x0), x0 of frame 0
    undeformed: bool = False        # drawn where the particles are in frame 0, as rings

    def positions(self, ds, k: int) -> np.ndarray:
        """Where the layer's particles are drawn in frame ``k`` [m]."""
        pos = ds["position"].isel(time=k).values[self.mask]
        if self.scale is None and not self.undeformed:
            return pos
        x0 = ds["position"].isel(time=0).values[self.mask]
        return x0 if self.undeformed else x0 + self.scale * (pos - x0)

    def frame(self, ds, k: int) -> np.ndarray | None:
        if self.field is None:
            return None
        if self.values is not None:
            return self.values[self.mask]
        return field_values(ds, self.field, k)[self.mask]


def _range(ds, field: str, mask: np.ndarray, frames, vrange=None):
    """A colour normalisation of ``field`` over ``frames`` (see the module docstring)."""
    from matplotlib.colors import Normalize

    if vrange is not None:
        return Normalize(*map(float, vrange))
    vals = np.concatenate([field_values(ds, field, k)[mask] for k in frames])
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return Normalize(0.0, 1.0)
    lo, hi = {"pressure": (1, 99), "density": (0.5, 99.5)}.get(field, (None, 99.5))
    vmin = 0.0 if lo is None else float(np.percentile(vals, lo))
    vmax = float(np.percentile(vals, hi))
    if vmax <= vmin:
        vmax = vmin + max(abs(vmin), 1.0) * 1e-6
    return Normalize(vmin, vmax)


def _label(ds, field: str, what: str = "") -> str:
    units = _UNITS[field]
    return f"{what}{_NAMES[field]} [{units}]"


def _body_layer(ds, mask: np.ndarray) -> Layer:
    """The particles ``mask`` coloured by body, each body of them named on the colour bar."""
    from matplotlib.colors import BoundaryNorm, ListedColormap

    ids, names = run_labels(ds)["body"]
    keep = sorted(set(ids[mask].tolist()))
    cols = [f"C{j % 10}" for j in range(len(keep))]
    index = np.full(len(names), -1)
    index[keep] = np.arange(len(keep))
    norm = BoundaryNorm(np.arange(len(keep) + 1) - 0.5, len(keep))
    return Layer(mask, "body", cmap=ListedColormap(cols), norm=norm, label="body",
                 ticks=(list(range(len(keep))), [names[j] for j in keep]), values=index[ids])


def layers(ds, field: str, frames, fluid: str = "pressure", vrange=None,
           deformed: float | None = None) -> list[Layer]:
    """The layers of a picture, walls first (grey), then the fluid, then the solids; with
    ``deformed``, the magnified deformed shape of the solids (:func:`deformed_layers`)."""
    if field not in FIELDS:
        raise InputError(f"plot: unknown field {field!r}; choose one of {', '.join(FIELDS)}")
    if fluid not in FLUID_FIELDS:
        raise InputError(f"plot: --fluid {fluid!r}; choose one of {', '.join(FLUID_FIELDS)}")
    if deformed is not None:
        return deformed_layers(ds, field, frames, deformed, vrange)
    phase = ds["phase"].values.astype(str)
    wall, solid, liquid = phase == "wall", phase == "solid", phase == "fluid"
    out = [Layer(wall)] if wall.any() else []
    if field == "body":
        return out + [_body_layer(ds, ~wall)]
    if field != "von_mises":
        scale = liquid if liquid.any() else ~wall  # the solids' own EOS pressure is another scale
        return out + [Layer(~wall, field, cmap=_CMAPS[field], label=_label(ds, field),
                            norm=_range(ds, field, scale, frames, vrange))]
    if not solid.any():
        raise InputError("plot: --field von_mises colours the solids, and this run has none; "
                         "choose pressure, speed, density or body")
    _check_stress(ds)
    if liquid.any() and fluid == "none":
        out.append(Layer(liquid, color=PLAIN_FLUID))
    elif liquid.any():
        out.append(Layer(liquid, fluid, cmap=_blues(), label=_label(ds, fluid, "fluid "),
                         norm=_range(ds, fluid, liquid, frames)))
    return out + [Layer(solid, "von_mises", cmap="inferno", label=_label(ds, "von_mises",
                        "solid "), norm=_range(ds, "von_mises", solid, frames, vrange))]


def check_deformed(scale: float) -> None:
    """A magnification of the deformed shape: finite and > 0."""
    if not (np.isfinite(scale) and scale > 0):
        raise InputError(f"--deformed {scale:g}: give a magnification SCALE > 0, finite (e.g. "
                         f"--deformed 10: displacements drawn 10 times larger)")


def deformed_layers(ds, field: str, frames, scale: float, vrange=None) -> list[Layer]:
    """The deformed shape: walls and fluid faint where they are, the solids as grey rings where
    they started, then the solids at x0 + ``scale`` (x - x0) coloured by ``field``."""
    check_deformed(scale)
    phase = ds["phase"].values.astype(str)
    wall, solid, liquid = phase == "wall", phase == "solid", phase == "fluid"
    if not solid.any():
        raise InputError("plot: --deformed draws the deformed shape of the solids, and this run "
                         "has none; leave --deformed out")
    out = [Layer(m, color=c, alpha=0.35) for m, c in ((wall, WALL_GREY), (liquid, PLAIN_FLUID))
           if m.any()]
    out.append(Layer(solid, color=UNDEFORMED, alpha=0.8, undeformed=True))
    if field == "body":
        top = _body_layer(ds, solid)
    else:
        if field == "von_mises":
            _check_stress(ds)
        top = Layer(solid, field, cmap=_CMAPS.get(field, "inferno"),
                    label=_label(ds, field, "solid "),
                    norm=_range(ds, field, solid, frames, vrange))
    top.scale = scale
    return out + [top]


def _check_stress(ds) -> None:
    """Refuse a von Mises picture of a run that holds no evolving stress of its solids
    (:func:`~hydrosph.results.postprocess.stress_variables`), rather than draw it as zero."""
    if not stress_variables(ds):
        raise InputError("plot: this run does not integrate the deviatoric stress tau (its plan "
                         "has no `tau <- dtau`) and holds no other stress of its solids (a "
                         "total-Lagrangian run written before hydrosph wrote their "
                         "deviatoric_stress_tl), so the von Mises stress would show as zero; run "
                         "it again, or choose --field pressure, speed, density, displacement or "
                         "body")


_CMAPS = {"pressure": "turbo", "speed": "viridis", "density": "cividis", "displacement": "viridis"}


def _blues():
    """matplotlib's Blues without its near-white end (still water at p = 0 stays visible)."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap

    return ListedColormap(colormaps["Blues"](np.linspace(0.25, 1.0, 256)), name="fluid_blues")


#: marker area / dx^2 at the figure's scale: a disc of area dx^2 (the particle's volume per unit
#: depth; matplotlib's marker area s is the square of the disc's diameter, hence 4/pi)
DISC_AREA = 4.0 / np.pi


def extent(ds, frames, margin: float = 4.0, lys=()) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) of the particles that are no wall over ``frames``, ``margin`` dx
    around (the walls nearby show; a long empty tank does not), and of the deformed shape of
    the layers ``lys`` that magnify it."""
    dx = float(ds.attrs["dx"])
    keep = ds["phase"].values.astype(str) != "wall"
    pos = _positions(ds, frames, keep if keep.any() else np.ones_like(keep))
    shown = [ly.positions(ds, k) for ly in lys if ly.scale is not None for k in frames]
    if shown:
        pos = np.concatenate([pos, *shown])
        pos = pos[np.isfinite(pos).all(axis=1)]
    (x0, y0), (x1, y1) = pos.min(axis=0), pos.max(axis=0)
    d = margin * dx
    return x0 - d, x1 + d, y0 - d, y1 + d


def _positions(ds, frames, keep=slice(None)) -> np.ndarray:
    """The finite positions of the particles ``keep`` in ``frames``, stacked (point, 2) [m]."""
    pos = np.concatenate([ds["position"].isel(time=k).values[keep] for k in frames])
    return pos[np.isfinite(pos).all(axis=1)]


def _box(ds, frames, box=None, lys=()) -> tuple[float, float, float, float]:
    """``box`` checked, or the :func:`extent` of ``frames`` (and of the layers ``lys``)."""
    if box is None:
        return extent(ds, frames, lys=lys)
    x0, x1, y0, y1 = map(float, box)
    if not (x1 > x0 and y1 > y0):
        raise InputError(f"plot: --extent {x0:g} {x1:g} {y0:g} {y1:g}: give X0 < X1 and "
                         f"Y0 < Y1 [m]")
    pos = _positions(ds, frames)
    inside = ((pos[:, 0] >= x0) & (pos[:, 0] <= x1) & (pos[:, 1] >= y0) & (pos[:, 1] <= y1))
    if len(pos) and not inside.any():  # an empty picture: say where the particles are
        (a0, b0), (a1, b1) = pos.min(axis=0), pos.max(axis=0)
        raise InputError(f"plot: --extent {x0:g} {x1:g} {y0:g} {y1:g}: no particle of the "
                         f"frames drawn lies inside; they span x {a0:.4g} to {a1:.4g} m and "
                         f"y {b0:.4g} to {b1:.4g} m")
    return x0, x1, y0, y1


def time_text(t: float, t_max: float) -> str:
    """``t = 0.150 s``, or in ms for runs shorter than 0.1 s."""
    if t_max < 0.1:
        return f"t = {t * 1e3:.3f} ms"
    return f"t = {t:.3f} s"


@dataclass
class Layout:
    """A figure of ``n`` map panels of equal size and the colour-bar axes beside them."""

    fig: object
    axes: list
    caxes: list
    points_per_m: float


def grid_columns(n: int, aspect: float) -> int:
    """Columns of a grid of ``n`` panels of width/height ``aspect``: the whole figure nearest
    2:1 (on a log scale), an empty panel costing as much as a factor 1.65 off."""
    def cost(ncol: int) -> float:
        nrow = -(-n // ncol)
        return abs(np.log(ncol * aspect / nrow / 2.0)) + 0.5 * (nrow * ncol - n)

    return min(range(1, n + 1), key=cost)


def layout(plt, box, n: int, ncbar: int, grid: bool) -> Layout:
    """Panels sized to the aspect of ``box`` (x0, x1, y0, y1), so that equal aspect leaves the
    axes exactly their size and one metre is ``points_per_m`` points everywhere."""
    xr, yr = box[1] - box[0], box[3] - box[2]
    ncol = 1 if not grid else grid_columns(n, xr / yr)
    nrow = -(-n // ncol)
    size = 3.6 if grid and n > 1 else 6.0
    pw, ph = (size, size * yr / xr) if xr >= yr else (size * xr / yr, size)
    left, bottom, top, hgap, vgap = 0.95, 0.55, 0.6 + 0.15 * grid, 1.0, 0.8
    cbw, cbpad, cbtext = 0.16, 0.25, 1.0
    width = left + ncol * pw + (ncol - 1) * hgap + ncbar * (cbpad + cbw + cbtext) + 0.1
    height = bottom + nrow * ph + (nrow - 1) * vgap + top
    fig = plt.figure(figsize=(width, height))
    axes = []
    for j in range(n):
        r, c = divmod(j, ncol)
        x = left + c * (pw + hgap)
        y = height - top - (r + 1) * ph - r * vgap
        ax = fig.add_axes([x / width, y / height, pw / width, ph / height])
        ax.set_xlim(box[0], box[1])
        ax.set_ylim(box[2], box[3])
        ax.set_aspect("equal")
        axes.append(ax)
    x = left + ncol * pw + (ncol - 1) * hgap
    caxes = [fig.add_axes([(x + cbpad + i * (cbpad + cbw + cbtext)) / width,
                           bottom / height, cbw / width, nrow * ph / height + (nrow - 1)
                           * vgap / height]) for i in range(ncbar)]
    return Layout(fig, axes, caxes, points_per_m=72.0 * pw / xr)


def draw(ax, ds, layer_list, k: int, size: float) -> list:
    """Scatter every layer of frame ``k``; ``size`` is the marker area [points^2]."""
    out = []
    for layer in layer_list:
        p = layer.positions(ds, k)
        values = layer.frame(ds, k)
        if values is None and layer.undeformed:   # an outline: rings, not discs
            out.append(ax.scatter(p[:, 0], p[:, 1], s=size, facecolors="none",
                                  edgecolors=layer.color, linewidths=0.6, alpha=layer.alpha))
        elif values is None:
            out.append(ax.scatter(p[:, 0], p[:, 1], s=size, c=layer.color, linewidths=0,
                                  alpha=layer.alpha))
        else:
            out.append(ax.scatter(p[:, 0], p[:, 1], s=size, c=values, cmap=layer.cmap,
                                  norm=layer.norm, linewidths=0, alpha=layer.alpha))
    from matplotlib.ticker import MaxNLocator

    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(5))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return out


def colour_bars(plt, lay: Layout, layer_list) -> None:
    """One colour bar per coloured layer, units in the label (Pa shown as kPa/MPa)."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.ticker import FuncFormatter

    coloured = [ly for ly in layer_list if ly.field is not None]
    for cax, ly in zip(lay.caxes, coloured):
        cb = lay.fig.colorbar(ScalarMappable(norm=ly.norm, cmap=ly.cmap), cax=cax)
        if ly.ticks:
            cb.set_ticks(ly.ticks[0], labels=ly.ticks[1])
            cb.set_label(ly.label)
            continue
        vmax = max(abs(ly.norm.vmin), abs(ly.norm.vmax))
        scale, unit = next(((f, u) for f, u in ((1e9, "GPa"), (1e6, "MPa"), (1e3, "kPa"))
                            if "[Pa]" in ly.label and vmax >= 10 * f), (1.0, None))
        if "[m]" in ly.label and vmax < 0.1:   # displacements: mm
            scale, unit = 1e-3, "mm"
        if unit:
            cb.formatter = FuncFormatter(lambda v, _, f=scale: f"{v / f:g}")
            cb.update_ticks()
        base = "[Pa]" if "[Pa]" in ly.label else "[m]"
        cb.set_label(ly.label.replace(base, f"[{unit}]") if unit else ly.label)


def pick_frames(times: np.ndarray, wanted=None, n_default: int = 6) -> list[int]:
    """Frame indices nearest the ``wanted`` times (default: ``n_default`` evenly spread).

    Raises
    ------
    InputError
        A wanted time further than one frame interval outside the frames' span.
    """
    times = np.asarray(times)
    if wanted is None or len(wanted) == 0:
        return sorted(set(np.linspace(0, len(times) - 1, min(n_default, len(times)))
                          .round().astype(int).tolist()))
    gap = float(np.max(np.diff(times))) if len(times) > 1 else 0.0
    for t in wanted:
        if t < times[0] - gap or t > times[-1] + gap:
            raise InputError(f"plot: no frame near t = {t:g} s; the frames span "
                             f"{times[0]:g} to {times[-1]:g} s")
    return sorted({nearest(times, float(t)) for t in wanted})


def _refuse_existing(paths, overwrite: bool) -> None:
    existing = [p for p in paths if p.exists()]
    if existing and not overwrite:
        raise InputError(f"plot: {existing[0]} already exists"
                         + (f" (and {len(existing) - 1} more)" if len(existing) > 1 else "")
                         + "; choose another folder or pass --overwrite")


def _title(ds, field: str, fluid: str, deformed: float | None = None) -> str:
    title = str(ds.attrs.get("title", "")).split(" (")[0]
    what = {"body": "bodies"}.get(field, _NAMES.get(field, field))
    if deformed is not None:
        what = f"deformed x {deformed:g}, solids by {what}"
    elif field == "von_mises" and (ds["phase"].values.astype(str) == "fluid").any():
        what += f" (solid), fluid: {fluid}"
    return f"{title}: {what}, dx = {1e3 * float(ds.attrs['dx']):g} mm"


def snapshots(path, out_dir, field: str = "pressure", times=None, grid: bool = False,
              fluid: str = "pressure", vrange=None, overwrite: bool = False,
              dpi: int = 150, box=None, deformed: float | None = None) -> list[Path]:
    """PNG snapshots of a run coloured by ``field`` (module docstring: which particles).

    Parameters
    ----------
    path : path
        A run's output (``OUT.nc`` or ``OUT.nc.partial``), read with
        :func:`hydrosph.runs.output.open_run`.
    out_dir : path
        Folder for the pictures (created): ``FIELD_NNNNN.png`` per frame (NNNNN: the frame's
        index in the file), or ``FIELD_grid.png`` with ``grid``.
    field : one of :data:`FIELDS`.
    times : list of float, optional
        Simulated times [s]; the nearest frame of each is drawn. Default: 6 evenly spread.
    grid : bool
        All times in one figure instead of one file each.
    fluid : ``"pressure"``, ``"speed"`` or ``"none"``
        How the fluid is coloured with ``field="von_mises"``.
    vrange : (float, float), optional
        Fixed colour range of ``field`` (its units: Pa, m s-1, kg m-3).
    overwrite : bool
        Replace existing picture files (refused otherwise, before anything is drawn).
    dpi : int
        Resolution of the PNG files.
    box : (x0, x1, y0, y1), optional
        The region drawn [m] (default: every particle that is no wall, 4 dx around, over the
        frames drawn; splash far from the rest widens it: give ``box`` to zoom in).
    deformed : float, optional
        Draw the solids' deformed shape magnified ``deformed`` times (module docstring), into
        ``deformed_FIELD_NNNNN.png`` (``deformed_FIELD_grid.png``).

    Returns
    -------
    list of Path
        The files written.
    """
    from ..runs.output import open_run

    plt = pyplot()
    ds = open_run(path)
    try:
        if ds.sizes.get("time", 0) == 0:
            raise InputError(f"{path}: no frame written yet; nothing to plot")
        frames = pick_frames(ds["time"].values, times)
        lys = layers(ds, field, frames, fluid, vrange, deformed)
        out = prepare_dir(out_dir, overwrite, "plot", empty=False)
        stem = field if deformed is None else f"deformed_{field}"
        files = ([out / f"{stem}_grid.png"] if grid else
                 [out / f"{stem}_{k:05d}.png" for k in frames])
        _refuse_existing(files, overwrite)
        groups = [frames] if grid else [[k] for k in frames]
        for file, group in zip(files, groups):
            _figure(plt, ds, lys, group, _box(ds, frames, box, lys),
                    _title(ds, field, fluid, deformed), grid).savefig(file, dpi=dpi)
            plt.close("all")
        return files
    finally:
        ds.close()


def _figure(plt, ds, lys, frames, box, title: str, grid: bool):
    """One figure: a panel per frame of ``frames``, the colour bars, the titles."""
    ncbar = sum(ly.field is not None for ly in lys)
    lay = layout(plt, box, len(frames), ncbar, grid)
    size = DISC_AREA * (float(ds.attrs["dx"]) * lay.points_per_m) ** 2
    t_max = float(ds["time"].values[-1])
    for ax, k in zip(lay.axes, frames):
        draw(ax, ds, lys, k, size)
        ax.set_title(time_text(float(ds["time"].values[k]), t_max), fontsize=10)
    colour_bars(plt, lay, lys)
    lay.fig.suptitle(title, fontsize=10, y=1 - 0.12 / lay.fig.get_figheight())
    return lay.fig


def animate(path, out_dir, field: str = "pressure", fmt: str = "gif", fluid: str = "pressure",
            vrange=None, overwrite: bool = False, fps: int = 10, dpi: int = 100,
            progress=None, box=None, deformed: float | None = None) -> Path:
    """An animation of every frame of a run: ``FIELD.gif`` (matplotlib's PillowWriter) or
    ``FIELD.mp4`` (ffmpeg, which must be on the PATH).

    Parameters are those of :func:`snapshots`, and ``fmt`` (``"gif"`` or ``"mp4"``), ``fps``
    (frames per second of the animation) and ``progress`` (called as
    ``progress(done, total, t)`` per frame drawn); with ``deformed`` the file is
    ``deformed_FIELD.gif``.

    Returns
    -------
    Path
        The file written.
    """
    from ..runs.output import open_run

    plt = pyplot()
    writer = _writer(fmt, fps)
    ds = open_run(path)
    try:
        if ds.sizes.get("time", 0) == 0:
            raise InputError(f"{path}: no frame written yet; nothing to animate")
        frames = list(range(ds.sizes["time"]))
        lys = layers(ds, field, frames, fluid, vrange, deformed)
        out = prepare_dir(out_dir, overwrite, "plot", empty=False)
        file = out / (f"{field}.{fmt}" if deformed is None else f"deformed_{field}.{fmt}")
        _refuse_existing([file], overwrite)
        fig = _figure(plt, ds, lys, [0], _box(ds, frames, box, lys),
                      _title(ds, field, fluid, deformed), False)
        _save_animation(fig, ds, lys, frames, file, writer, dpi, progress)
        plt.close("all")
        return file
    finally:
        ds.close()


def _writer(fmt: str, fps: int):
    from matplotlib import animation

    if fmt == "gif":
        return animation.PillowWriter(fps=fps)
    if fmt == "mp4":
        if not animation.FFMpegWriter.isAvailable():
            raise InputError("plot: --animate mp4 needs ffmpeg on the PATH, and there is none; "
                             "install ffmpeg or write a GIF (--animate gif)")
        return animation.FFMpegWriter(fps=fps)
    raise InputError(f"plot: --animate {fmt!r}; choose gif or mp4")


def _save_animation(fig, ds, lys, frames, file: Path, writer, dpi: int, progress) -> None:
    """Update the one panel of ``fig`` frame by frame into ``writer``."""
    ax = fig.axes[0]
    arts = list(ax.collections)
    t_max = float(ds["time"].values[-1])
    times = ds["time"].values
    with writer.saving(fig, str(file), dpi):
        for done, k in enumerate(frames, 1):
            for art, ly in zip(arts, lys):
                art.set_offsets(ly.positions(ds, k))
                values = ly.frame(ds, k)
                if values is not None:
                    art.set_array(values)
            ax.set_title(time_text(float(times[k]), t_max), fontsize=10)
            writer.grab_frame()
            if progress:
                progress(done, len(frames), float(times[k]))
