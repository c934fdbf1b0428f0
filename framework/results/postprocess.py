"""Helpers of the post-processing commands (``export``, ``plot``, ``status``).

What they share: the integer ids of the body, material, phase and probe labels of a run, the
von Mises stress of the solids, the choice of frames, the output folder checks and a progress
line. Everything here reads a dataset opened with :func:`hydrosph.runs.output.open_run`.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..fields import PHASES


def von_mises(tau: np.ndarray) -> np.ndarray:
    """Von Mises equivalent stress of a 2D deviatoric stress, plane strain.

    The solver stores the in-plane components ``tau = (xx, xy, yy)`` of the deviatoric stress
    (Eq 5 of Liu, Shao & Li 2013 keeps the 1/3 of the trace: plane strain, docs/physics.md);
    the deviator is traceless in 3D, so ``tau_zz = -(tau_xx + tau_yy)``, and

        vM = sqrt(3/2 tau:tau),  tau:tau = tau_xx^2 + tau_yy^2 + tau_zz^2 + 2 tau_xy^2

    (the standard equivalent stress sqrt(3 J2), J2 = tau:tau / 2; the pressure does not enter).

    Parameters
    ----------
    tau : array (..., 3)
        ``deviatoric_stress`` components xx, xy, yy [Pa].

    Returns
    -------
    numpy.ndarray (...)
        von Mises stress [Pa].
    """
    tau = np.asarray(tau, dtype=float)
    xx, xy, yy = tau[..., 0], tau[..., 1], tau[..., 2]
    zz = -(xx + yy)
    return np.sqrt(1.5 * (xx * xx + yy * yy + zz * zz + 2.0 * xy * xy))


def stress_variables(ds) -> list[str]:
    """The per-frame variables that hold a solid's deviatoric stress (xx, xy, yy): those the
    run marks ``solid_stress`` (``deviatoric_stress`` of the paper's solid, ``deviatoric_stress_tl``
    of the total-Lagrangian one, a plugin's own), or ``deviatoric_stress`` in a file written
    before the mark. Empty when none of them evolves: a total-Lagrangian run written before its
    solid's stress was (``tau`` alone, and no ``tau <- dtau`` in the ``integrated:`` line of the
    run's plan, so it is zero)."""
    names = [n for n, v in ds.data_vars.items()
             if v.dims[:2] == ("time", "particle") and "solid_stress" in v.attrs]
    if not names and "deviatoric_stress" in ds:
        names = ["deviatoric_stress"]
    if names == ["deviatoric_stress"]:
        lines = [ln for ln in str(ds.attrs.get("plan", "")).splitlines()
                 if ln.strip().startswith("integrated:")]
        if lines and "tau <-" not in lines[0]:
            return []
    return names


def frame_von_mises(ds, k: int) -> np.ndarray | None:
    """The von Mises stress [Pa] of every particle in frame ``k``, from the deviatoric stress
    its solid carries (the sum of :func:`stress_variables`: a particle has one of them, the
    others are zero there); None when the run holds no evolving solid stress."""
    names = stress_variables(ds)
    if not names:
        return None
    return von_mises(sum(ds[n].isel(time=k).values.astype(float) for n in names))


def prepare_dir(out_dir: str | Path, overwrite: bool, what: str = "export",
                empty: bool = True) -> Path:
    """Create ``out_dir`` (and its parents) or accept an existing folder.

    Parameters
    ----------
    out_dir : path
        The folder to write into.
    overwrite : bool
        Accept a folder that already holds files; without it a non-empty folder is refused.
    what : str
        The command named in the messages.
    empty : bool
        Refuse a folder that holds any file (``export``); ``plot`` checks its own file names
        instead.

    Raises
    ------
    InputError
        ``out_dir`` is a file, cannot be created, is not writable, or (with ``empty``) is
        not empty and ``overwrite`` is false.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"{what}: {out} is a file, not a folder; give a folder to write into")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{what}: cannot create the folder {out} ({exc.strerror or exc})") \
            from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InputError(f"{what}: the folder {out} is not writable")
    if empty and not overwrite and any(out.iterdir()):
        raise InputError(f"{what}: the folder {out} is not empty; choose an empty or new folder "
                         f"or pass --overwrite (files of an earlier export are replaced, others "
                         f"kept)")
    return out


def label_ids(values, order=()) -> tuple[np.ndarray, list[str]]:
    """Integer ids of string labels: the names in ``order`` first (those that occur), then the
    others in order of first appearance.

    Returns
    -------
    ids : numpy.ndarray of int32
    names : list of str
        ``names[id]`` is the label of ``id``.
    """
    values = np.asarray(values).astype(str)
    _, first = np.unique(values, return_index=True)
    seen = [str(values[i]) for i in sorted(first)]
    names = [n for n in order if n in seen] + [n for n in seen if n not in order]
    lookup = {n: k for k, n in enumerate(names)}
    return np.array([lookup[v] for v in values], dtype=np.int32), names


def run_labels(ds) -> dict[str, tuple[np.ndarray, list[str]]]:
    """Body, material, phase and probe ids of every particle of a run (``open_run``).

    Bodies keep the order of the particle ids (the order of the config), materials the order
    of the config's ``materials:``, phases the codes of :data:`hydrosph.fields.PHASES`; the
    probe id is the probe's index, -1 for particles that are no probe."""
    import yaml

    cfg = yaml.safe_load(ds.attrs["config"]) or {}
    labels = {"body": label_ids(ds["body"].values),
              "material": label_ids(ds["material"].values, list(cfg.get("materials") or ())),
              "phase": label_ids(ds["phase"].values, PHASES)}
    probe = np.full(ds.sizes["particle"], -1, dtype=np.int32)
    names = [str(n) for n in ds["probe"].values] if "probe" in ds.coords else []
    if names:
        probe[ds["probe_particle"].values.astype(int)] = np.arange(len(names), dtype=np.int32)
    labels["probe"] = (probe, names)
    return labels


def nearest(times: np.ndarray, t: float) -> int:
    """Index of the value of ``times`` nearest ``t``."""
    return int(np.argmin(np.abs(np.asarray(times) - t)))


def progress_printer(label: str, stream=None):
    """A ``progress(done, total, t)`` callback: one line rewritten in place on a terminal,
    else a line at every tenth of the work and at the end."""
    stream = stream or sys.stderr
    tty = hasattr(stream, "isatty") and stream.isatty()
    state = {"next": 0.0}

    def progress(done: int, total: int, t: float) -> None:
        frac = done / total if total else 1.0
        line = f"{label}: {done}/{total} frames (t = {t:.4g} s)"
        if tty:
            print("\r" + line, end="\n" if done == total else "", file=stream, flush=True)
        elif frac >= state["next"] or done == total:
            print(line, file=stream, flush=True)
            state["next"] = frac + 0.1

    return progress
