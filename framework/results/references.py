"""Reference data that belong to a case: the curves it is validated against and the targets.

A case class declares, as class attributes (all optional)::

    reference_curves = (ReferenceCurve(...), ...)   # what to compare a run's probes with
    reference_targets = Targets(peak=0.10, ...)     # what the curves marked ``target`` must meet
    reference_folder = None                         # default: the folder ``reference`` next to
                                                    # the case's module (package data)

The CSV files are read as they are (one header row, one point per row), never re-typed. The
framework knows no case, file, probe or column name: everything comes from the declarations, so
a third-party case brings its own references in its own package. ``hydrosph compare`` and
:mod:`hydrosph.results.validation` use this module.
"""

from __future__ import annotations

import csv
import os
import string
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import InputError, PluginError

#: the displacement components a curve may compare, and their column in ``probe_displacement``
COMPONENTS = {"dx": 0, "dy": 1}
#: the environment variable that overrides every case's reference folder
ENV = "HYDROSPH_REFERENCE"


@dataclass(frozen=True)
class Targets:
    """Validation targets of the curves marked ``target``; any subset, ``None``: not checked.

    Parameters
    ----------
    peak : float, optional
        The run's peak within this fraction of the reference's peak (0.10: 10 %).
    t_peak : float, optional
        The time of the run's peak within this many seconds of the reference's.
    onset : float, optional
        The onset of motion (first |d| > 1 mm, e.g. an impact) within this many seconds.
    """

    peak: float | None = None
    t_peak: float | None = None
    onset: float | None = None

    def __bool__(self) -> bool:
        return any(v is not None for v in (self.peak, self.t_peak, self.onset))

    def met(self, m: Mapping[str, float]) -> bool:
        """Whether the metrics ``m`` of :func:`hydrosph.results.validation.metrics` meet every
        target (a target the run is too short to judge is not met)."""
        return self.verdict(m)[0] is True

    def verdict(self, m: Mapping[str, float]) -> tuple[bool | None, str]:
        """``(True, "")`` when every target is met; ``(False, why)`` naming each missed target,
        by how much and its tolerance; ``(None, why)`` when the run ends before the
        reference's feature a target needs (its peak, its onset), so it cannot be judged.

        ``m``: the metrics of :func:`hydrosph.results.validation.metrics` (``t_run_end`` is
        the run's last probe time)."""
        end = m.get("t_run_end", float("inf"))
        missed, unjudged = [], []
        if self.peak is not None or self.t_peak is not None:
            if end < m.get("ref_t_peak", float("-inf")):
                unjudged.append(f"the run ends at {end:.3f} s, before the reference's peak at "
                                f"{m['ref_t_peak']:.3f} s")
            else:
                if self.peak is not None and abs(m["peak_error"]) > self.peak:
                    missed.append(f"peak {100 * m['peak_error']:+.1f} % (target "
                                  f"{100 * self.peak:.0f} %)")
                if self.t_peak is not None and abs(m["t_peak_error"]) > self.t_peak:
                    missed.append(f"peak {abs(m['t_peak_error']):.3f} s "
                                  f"{'late' if m['t_peak_error'] > 0 else 'early'} (target "
                                  f"{self.t_peak:g} s)")
        if self.onset is not None:
            err = m["onset"] - m["ref_onset"]
            if err != err and end < m["ref_onset"]:  # no motion yet, and none expected yet
                unjudged.append(f"the run ends at {end:.3f} s, before the reference's onset at "
                                f"{m['ref_onset']:.3f} s")
            elif not abs(err) <= self.onset:
                missed.append("no onset (|d| stays under 1 mm)" if err != err else
                              f"onset {abs(err):.4f} s {'late' if err > 0 else 'early'} "
                              f"(target {self.onset:g} s)")
        if missed:
            return False, "; ".join(missed + [f"not judged: {u}" for u in unjudged])
        if unjudged:
            return None, "; ".join(unjudged)
        return True, ""

    def describe(self) -> str:
        """The targets in words, e.g. ``peak within 10 %, time of peak within 0.02 s``."""
        what = []
        if self.peak is not None:
            what.append(f"peak within {100 * self.peak:.0f} %")
        if self.t_peak is not None:
            what.append(f"time of peak within {self.t_peak} s")
        if self.onset is not None:
            what.append(f"onset of motion (impact) within {self.onset} s")
        return ", ".join(what)


@dataclass(frozen=True)
class Series:
    """One reference curve as read: label, times [s], values [m], and whether targets apply."""

    label: str
    t: np.ndarray
    y: np.ndarray
    target: bool = False
    probe: str = ""
    component: str = ""


@dataclass(frozen=True, kw_only=True)
class ReferenceCurve:
    """A reference curve (or a family of them) that a case declares, read from one CSV file.

    Parameters
    ----------
    label : str
        Legend and table label. With ``expand``, a template such as ``"{method}"`` filled in
        with each distinct value of the ``expand`` columns.
    probe : str
        The run's probe to compare (a probe of the case's geometry).
    component : {"dx", "dy"}
        The displacement component of the probe.
    file : str
        The CSV file, relative to the case's reference folder.
    value_column : str
        The column of the values [m].
    time_column : str
        The column of the times [s].
    where : mapping of str to str
        Only the rows whose columns hold these values, e.g. ``{"digitisation": "A"}`` (kept
        as a tuple of (column, value) pairs, so that the curve stays hashable).
    expand : tuple of str
        Columns whose distinct value combinations (in sorted order) each make one curve, e.g.
        ``("method",)``: every method of a file of comparators, however many it holds.
    target : bool
        Whether the case's :class:`Targets` apply to this curve (else it is a comparison).
    """

    label: str
    probe: str
    component: str
    file: str
    value_column: str
    time_column: str = "t_s"
    where: Mapping[str, str] = field(default_factory=dict)
    expand: tuple[str, ...] = ()
    target: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "where", tuple(dict(self.where).items()))  # frozen, hashable
        object.__setattr__(self, "expand", tuple(self.expand))
        if self.component not in COMPONENTS:
            raise PluginError(f"reference curve '{self.label}': component "
                              f"{self.component!r} is not one of {', '.join(COMPONENTS)}")
        names = {f for _, f, _, _ in string.Formatter().parse(self.label) if f is not None}
        if self.expand and not names <= set(self.expand):
            raise PluginError(f"reference curve '{self.label}': its label uses "
                              f"{', '.join(sorted(names - set(self.expand)))}, which are not "
                              f"among its expand columns {', '.join(self.expand)}")

    @property
    def columns(self) -> set[str]:
        """Every column of the file this curve reads."""
        return {self.time_column, self.value_column, *(k for k, _ in self.where), *self.expand}

    def read(self, rows: list[dict[str, str]], path) -> list[Series]:
        """The curve(s) from the rows of its file (``path`` names the file in messages)."""
        sel = [r for r in rows if all(r[k] == v for k, v in self.where)]
        if not sel:
            cond = ", ".join(f"{k} = {v}" for k, v in self.where)
            raise InputError(f"{path}: no rows with {cond} (reference curve '{self.label}')")
        if not self.expand:
            return [self._series(sel, self.label, path)]
        keys = sorted({tuple(r[k] for k in self.expand) for r in sel})
        return [self._series([r for r in sel if tuple(r[k] for k in self.expand) == key],
                             self.label.format(**dict(zip(self.expand, key))), path)
                for key in keys]

    def _series(self, rows, label: str, path) -> Series:
        try:
            t = np.array([float(r[self.time_column]) for r in rows])
            y = np.array([float(r[self.value_column]) for r in rows])
        except ValueError as exc:
            raise InputError(f"{path}: a value that is not a number in column "
                             f"{self.time_column} or {self.value_column} ({exc})") from None
        order = np.argsort(t)
        return Series(label, t[order], y[order], self.target, self.probe, self.component)


def curves_of(case) -> tuple[ReferenceCurve, ...]:
    """The reference curves a case class declares (empty: it has none)."""
    return tuple(getattr(case, "reference_curves", None) or ())


def targets_of(case) -> Targets:
    """The validation targets a case class declares (empty: none)."""
    return getattr(case, "reference_targets", None) or Targets()


def default_folder(case):
    """The case's own reference folder: its ``reference_folder`` attribute if set, else the
    folder ``reference`` next to the module that defines it, as package resources (so an
    installed package needs no checkout). A path or an :mod:`importlib.resources` Traversable.
    """
    folder = getattr(case, "reference_folder", None)
    if folder is not None:
        return Path(folder) if isinstance(folder, (str, os.PathLike)) else folder
    module = sys.modules[case.__module__]
    spec = getattr(module, "__spec__", None)
    package = module.__name__ if hasattr(module, "__path__") else (spec.parent if spec else "")
    if package:
        return resources.files(package) / "reference"
    return Path(module.__file__).resolve().parent / "reference"


def reference_folder(case, override: str | os.PathLike | None = None):
    """Where the reference files of ``case`` are read from, every file it needs checked.

    ``override`` (``--reference DIR``), else ``$HYDROSPH_REFERENCE``, else :func:`default_folder`.
    A folder that does not exist, or lacks a file of the case, is an :class:`InputError` naming
    the path.
    """
    source = "--reference"
    if override is None and os.environ.get(ENV):
        override, source = os.environ[ENV], f"${ENV}"
    if override is not None:
        folder = Path(override)
        if not folder.is_dir():
            raise InputError(f"{source} {folder}: no such folder; give the folder that holds "
                             f"the case's reference files, or leave {source} out to use the "
                             f"data shipped with the case")
    else:
        folder = default_folder(case)
    for name in dict.fromkeys(c.file for c in curves_of(case)):
        if not (folder / name).is_file():
            raise InputError(f"{folder / name}: reference file of case '{case.type}' not "
                             f"found; put it there or point --reference (or ${ENV}) at the "
                             f"folder that holds it")
    return folder


def read_csv(path) -> list[dict[str, str]]:
    """The rows of a CSV file (a path or a Traversable) as dictionaries, values unparsed."""
    with path.open("r", newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def load(case, override: str | os.PathLike | None = None) -> list[Series]:
    """Every reference curve of ``case``, read from its folder, in declaration order (a curve
    with ``expand`` gives one :class:`Series` per value, in sorted order)."""
    folder = reference_folder(case, override)
    files, out = {}, []
    for curve in curves_of(case):
        path = folder / curve.file
        if curve.file not in files:
            files[curve.file] = read_csv(path)
        rows = files[curve.file]
        missing = curve.columns - set(rows[0] if rows else ())
        if missing:
            raise InputError(f"{path}: no column {', '.join(sorted(missing))} (reference "
                             f"curve '{curve.label}' of case '{case.type}')")
        out.extend(curve.read(rows, path))
    return out
