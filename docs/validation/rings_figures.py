#!/usr/bin/env python3
"""Figures of a rubber-rings run like the paper's Fig 3 (snapshots) and Fig 4 (probes A, B).

    python docs/validation/rings_figures.py RUN.nc [--out docs/figures]

Needs matplotlib (pip install -e ".[plot]"). Prints a small table of the probe history:
contact time, maximum inward displacement of A and B, their antisymmetry, the time the rings
separate, and the extreme widths/heights of the left ring.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import xarray as xr


def summarise(ds: xr.Dataset) -> dict:
    left = ds.body.values == "ring_left"
    x = ds.position.values
    t = ds.time.values
    gap = x[:, ~left, 0].min(axis=1) - x[:, left, 0].max(axis=1)
    dx0 = float(ds.attrs["dx"])
    contact = t[np.argmax(gap < 1.5 * dx0)] if (gap < 1.5 * dx0).any() else np.nan
    # separated: from this frame on the gap stays above 3 dx
    apart = (t > contact) & (gap > 3 * dx0)
    stays = np.flip(np.cumprod(np.flip(apart))).astype(bool)
    separate = t[np.argmax(stays)] if stays.any() else np.nan
    width = np.ptp(x[:, left, 0], axis=1)
    height = np.ptp(x[:, left, 1], axis=1)
    d = ds.probe_displacement
    a, b = d.sel(probe="A").values, d.sel(probe="B").values
    return {
        "contact_s": float(contact), "separation_s": float(separate),
        "A_dx_max_m": float(a[:, 0].max()), "B_dx_min_m": float(b[:, 0].min()),
        "antisymmetry_dx_m": float(np.abs(a[:, 0] + b[:, 0]).max()),
        "A_dy_absmax_m": float(np.abs(a[:, 1]).max()),
        "width_min_m": float(width.min()), "width_min_t_s": float(t[np.argmin(width)]),
        "height_max_m": float(height.max()), "height_max_t_s": float(t[np.argmax(height)]),
        "width_end_m": float(width[-1]), "height_end_m": float(height[-1]),
        "width_0_m": float(width[0]),
    }


def figures(ds: xr.Dataset, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    d = ds.probe_displacement * 1e3
    t = ds.probe_time * 1e3
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    for probe, style in (("A", "-"), ("B", "--")):
        ax[0].plot(t, d.sel(probe=probe, space="x"), style, label=probe)
        ax[1].plot(t, d.sel(probe=probe, space="y"), style, label=probe)
    ax[0].set(xlabel="t [ms]", ylabel="horizontal displacement [mm]", title="(a) x")
    ax[1].set(xlabel="t [ms]", ylabel="vertical displacement [mm]", title="(b) y")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend()
    fig.suptitle(f"Rubber rings, probes A and B (dx = {ds.attrs['dx']} m) - cf. paper Fig 4")
    fig.tight_layout()
    p = out / "rings_probes.png"
    fig.savefig(p, dpi=110)
    paths.append(p)
    plt.close(fig)

    n = ds.sizes["time"]
    picks = np.unique(np.linspace(0, n - 1, 6).round().astype(int))
    fig, axes = plt.subplots(1, len(picks), figsize=(2.6 * len(picks), 2.9), sharey=True)
    s = np.hypot(*np.moveaxis(ds.deviatoric_stress.values[..., [0, 2]], -1, 0))
    vmax = np.percentile(s, 99)
    for a, k in zip(np.atleast_1d(axes), picks):
        pos = ds.position.values[k]
        a.scatter(pos[:, 0], pos[:, 1], c=s[k], s=0.3, cmap="viridis", vmin=0, vmax=vmax)
        a.set_aspect("equal")
        a.set_title(f"t = {ds.time.values[k] * 1e3:.2f} ms", fontsize=9)
        a.set_xticks([])
    fig.suptitle("Snapshots (colour: |deviatoric normal stress|) - cf. paper Fig 3", fontsize=10)
    fig.tight_layout()
    p = out / "rings_snapshots.png"
    fig.savefig(p, dpi=110)
    paths.append(p)
    plt.close(fig)
    return paths


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="netCDF output of a rubber-rings run")
    ap.add_argument("--out", default="docs/figures", help="folder for the PNG files")
    ap.add_argument("--no-plots", action="store_true")
    args = ap.parse_args(argv)
    with xr.open_dataset(args.run) as ds:
        summary = summarise(ds)
        for k, v in summary.items():
            print(f"{k:22s} {v:.6g}")
        if not args.no_plots:
            for p in figures(ds, Path(args.out)):
                print("wrote", p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
