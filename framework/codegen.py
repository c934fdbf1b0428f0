"""Generates the source of each pass of a plan: one numba-parallel driver per pass.

Why generated source: numba inlines calls to jitted functions that are module globals (they are
compile-time constants), but not functions passed in tuples or as arguments (measured before the
engine was written: ``literal_unroll`` over bodies is 5-6x slower than a hand-fused loop;
docs/performance.md, "Cost of composition"). So for a
plan we write one small module per pass that imports the terms' bodies as globals and calls them
in one loop, summing their returned contributions in local variables. The module is written to
a cache folder under a name that hashes its source and the plugins' sources, so numba's on-disk
cache (``cache=True``) is valid and a second run of the same plan compiles nothing.

Parameters reach the bodies as runtime values: one flat float64 array ``CV`` holds every term's
constants; inside the parallel loop they are wrapped into a per-term namedtuple ``c`` (numba
cannot pass tuples of namedtuples into a parallel region), so changing a value never recompiles.
A body's result is unpacked into one local per declared component (``t0_0, t0_1 = _b0(...)``),
so a body returning one value too many or too few is a compile error, never a silently dropped
value (:mod:`hydrosph.passes` turns it into a message naming the term).
Terms defined where they cannot be imported by name (e.g. inside a test function) are compiled
from an in-memory namespace instead, without the disk cache.

Two drivers: :func:`pair_driver` (the neighbour loop of ``correction``, ``boundary`` and
``interaction``) and :func:`particle_driver` (one loop over the particles).
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from . import jit
from .scheduler import Pass, Plan

CODEGEN_VERSION = "5"  # 5: drivers over a list of rows (the solid sub-step of multirate)


def cache_dir() -> Path:
    root = os.environ.get("HYDROSPH_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "hydrosph")
    path = Path(root) / "stages"
    path.mkdir(parents=True, exist_ok=True)
    return path


@dataclass(frozen=True)
class PassSpec:
    """What the generated driver of one pass depends on (besides the terms' own code).

    masks[k] / rows[k]: term k is restricted to some body pairs / rows; const_names[k]: the
    names of term k's constants, in the order of ``CV``; subset: the driver loops over the
    rows listed in its last argument ``S`` only (the solid sub-step of the multirate
    integrator), not over every particle."""

    pass_: Pass
    plan: Plan
    kernel: type
    masks: tuple[bool, ...]
    rows: tuple[bool, ...]
    const_names: tuple[tuple[str, ...], ...]
    subset: bool = False

    def outputs(self, k: int) -> list[str]:
        """The fields term k returns values for, in order: writes, overrides, constrains,
        accumulates."""
        c = self.pass_.terms[k].cls
        return [*c.writes, *c.overrides, *c.constrains, *c.accumulates]

    def ncomp(self, names) -> int:
        return sum(self.plan.fields[n].ncomp for n in names)


class _Src:
    def __init__(self):
        self.lines: list[str] = []

    def __call__(self, indent: int, text: str) -> None:
        self.lines.append("    " * indent + text)

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


def _store(spec, name: str, k: int, value: str, op: str) -> str:
    idx = "[i]" if spec.ncomp == 1 else f"[i, {k}]"
    return f"o_{name}{idx} {op} {value}"


def generate_pass_source(spec: PassSpec) -> tuple[str, dict]:
    """Source of the driver for one pass, and the globals it imports (name -> object).

    Names of the generated locals: per term k ``c{k}`` (constants), ``m{k}``/``rm{k}``/``row{k}``
    (pair mask, row mask, row flag), ``t{k}_{c}`` (body results), ``s{k}_{c}`` (own sums),
    ``u{k}_{c}`` (finish results); per field ``o_<name>``, ``a_<name>_<c>``; loop locals ``ii, kk, j,
    xij, yij, r2, r, w, dw, gx, gy, cx, cy, sx, sy, gi, gj``. No per-term pattern may match a
    loop local (``r{k}`` once did: ``r2`` was both the third term's row flag and the squared
    distance).
    """
    src = _Src()
    imports = _header(src, spec)
    if spec.pass_.kind == "pair":
        pair_driver(src, spec)
    else:
        particle_driver(src, spec)
    return src.text(), imports


def _header(src: _Src, spec: PassSpec) -> dict:
    p = spec.pass_
    imports: dict[str, object] = {f"_T{k}": t.cls for k, t in enumerate(p.terms)}
    src(0, "import numba")
    src(0, "from collections import namedtuple")
    src(0, "from math import sqrt")
    src(0, "from numba import prange")
    for k, names in enumerate(spec.const_names):
        src(0, f"_C{k} = namedtuple('C{k}', {list(names) or ['unused']!r})")
    for k, t in enumerate(p.terms):
        src(0, f"_b{k} = _T{k}.{'pair' if p.kind == 'pair' else 'particle'}")
        if p.kind == "pair" and t.cls.finish is not None:
            src(0, f"_f{k} = _T{k}.finish")
    if p.kind == "pair":
        imports["_K"] = spec.kernel
        src(0, "_kw = _K.w")
        src(0, "_kdw = _K.dwdr")
    src(0, "")
    options = ", ".join(f"{k}={v!r}" for k, v in jit.PARALLEL.items() if k != "cache")
    src(0, f"@numba.njit({options}, cache=CACHE)")
    return imports


def _prologue(src: _Src, spec: PassSpec, masked: bool) -> None:
    """Locals bound once per call: the group field, the output arrays, the masks."""
    if masked:
        src(1, "g = f.group")
    outputs = []
    for k in range(len(spec.pass_.terms)):
        outputs += [n for n in spec.outputs(k) if n not in outputs]
    for fname in outputs:
        src(1, f"o_{fname} = f.{fname}")  # a local: writes through f.<name> inside prange are lost
    for k in range(len(spec.pass_.terms)):
        if spec.masks[k]:
            src(1, f"m{k} = M[{k}]")
        if spec.rows[k]:
            src(1, f"rm{k} = R[{k}]")


def _constants(src: _Src, spec: PassSpec) -> None:
    off = 0
    for k, names in enumerate(spec.const_names):
        args = ", ".join(f"CV[{off + q}]" for q in range(len(names))) or "0.0"
        src(2, f"c{k} = _C{k}({args})")
        off += len(names)


def _unpack(k: int, n: int) -> str:
    return ", ".join(f"t{k}_{c}" for c in range(n)) + ("," if n == 1 else "")


def particle_driver(src: _Src, spec: PassSpec) -> None:
    """One parallel loop over the particles; each term's results stored on its rows."""
    fields = spec.plan.fields
    masked = any(spec.masks)
    src(0, "def run(f, CV, M, S):" if spec.subset else "def run(f, CV, M):")
    src(1, "n = f.x.shape[0]")
    _prologue(src, spec, masked)
    _row_loop(src, spec)
    if masked:
        src(2, "gi = g[i]")
    _constants(src, spec)
    for k, t in enumerate(spec.pass_.terms):
        ind = 2
        if spec.masks[k]:
            src(2, f"if m{k}[gi] != 0:")
            ind = 3
        src(ind, f"{_unpack(k, spec.ncomp(spec.outputs(k)))} = _b{k}(i, f, c{k})")
        pos = 0
        c = t.cls
        for op, names in (("=", (*c.writes, *c.overrides, *c.constrains)), ("+=", c.accumulates)):
            for fname in names:
                for q in range(fields[fname].ncomp):
                    src(ind, _store(fields[fname], fname, q, f"t{k}_{pos}", op))
                    pos += 1


def _row_loop(src: _Src, spec: PassSpec) -> None:
    """The parallel loop header: every row, or the rows listed in ``S``."""
    if spec.subset:
        src(1, "for ii in prange(S.shape[0]):")
        src(2, "i = S[ii]")
    else:
        src(1, "for i in prange(n):")


def pair_driver(src: _Src, spec: PassSpec) -> None:
    """The gather loop: for each row i, every neighbour j; sums in locals, stored on row i."""
    p, plan = spec.pass_, spec.plan
    masked = any(spec.masks) or any(spec.rows)
    modes = [plan.gradient_of(t) for t in p.terms]
    src(0, "def run(start, nbr, h, r2max, f, CV, M, R, S):" if spec.subset else
        "def run(start, nbr, h, r2max, f, CV, M, R):")
    src(1, "n = start.shape[0] - 1")
    src(1, "x = f.x")
    _prologue(src, spec, masked)
    if "corrected" in modes or "symmetric" in modes:
        src(1, f"L = f.{plan.corrector}")
    _row_loop(src, spec)
    if masked:
        src(2, "gi = g[i]")
    _constants(src, spec)
    for k in range(len(p.terms)):
        if spec.rows[k]:
            src(2, f"row{k} = rm{k}[gi] != 0")
    if all(spec.rows):  # every term restricted to some rows: skip the others entirely
        src(2, f"if not ({' or '.join(f'row{k}' for k in range(len(p.terms)))}):")
        src(3, "continue")
    src(2, "xi = x[i, 0]")
    src(2, "yi = x[i, 1]")
    if "corrected" in modes or "symmetric" in modes:
        src(2, "l00 = L[i, 0]; l01 = L[i, 1]; l10 = L[i, 2]; l11 = L[i, 3]")
    acc, own = _sum_locals(src, spec)
    _neighbour_loop(src, spec, modes, masked, acc, own)
    _store_row(src, spec, acc, own)


def _sum_locals(src: _Src, spec: PassSpec) -> tuple[dict[str, list[str]], dict[int, list[str]]]:
    """Zeroed local sums: per accumulator field, and per term for its own (written) fields."""
    fields = spec.plan.fields
    acc: dict[str, list[str]] = {}
    for k in range(len(spec.pass_.terms)):
        for fname in spec.outputs(k):
            if fields[fname].role == "accumulator" and fname not in acc:
                acc[fname] = [f"a_{fname}_{c}" for c in range(fields[fname].ncomp)]
    for names in acc.values():
        for v in names:
            src(2, f"{v} = 0.0")
    own = {}
    for k, t in enumerate(spec.pass_.terms):
        own[k] = [f"s{k}_{c}" for c in range(spec.ncomp((*t.cls.writes, *t.cls.overrides)))]
        for v in own[k]:
            src(2, f"{v} = 0.0")
    return acc, own


def _neighbour_loop(src: _Src, spec: PassSpec, modes: list[str], masked: bool,
                    acc: dict[str, list[str]], own: dict[int, list[str]]) -> None:
    src(2, "for kk in range(start[i], start[i + 1]):")
    for line in ("j = nbr[kk]", "xij = xi - x[j, 0]", "yij = yi - x[j, 1]",
                 "r2 = xij * xij + yij * yij", "if r2 >= r2max or r2 == 0.0:", "    continue",
                 "r = sqrt(r2)", "w = _kw(r, h)", "dw = _kdw(r, h) / r", "gx = dw * xij",
                 "gy = dw * yij"):
        src(3, line)
    if "corrected" in modes:
        src(3, "cx = l00 * gx + l01 * gy")
        src(3, "cy = l10 * gx + l11 * gy")
    if "symmetric" in modes:  # (L_i + L_j) / 2 . grad W: antisymmetric in i <-> j
        src(3, "sx = 0.5 * ((l00 + L[j, 0]) * gx + (l01 + L[j, 1]) * gy)")
        src(3, "sy = 0.5 * ((l10 + L[j, 2]) * gx + (l11 + L[j, 3]) * gy)")
    if masked:
        src(3, "gj = g[j]")
    for k, t in enumerate(spec.pass_.terms):
        ind = 3
        cond = ([f"row{k}"] if spec.rows[k] else []) + (
            [f"m{k}[gi, gj] != 0"] if spec.masks[k] else [])
        if cond:
            src(3, f"if {' and '.join(cond)}:")
            ind = 4
        grad = {"plain": "gx, gy", "corrected": "cx, cy", "symmetric": "sx, sy"}[modes[k]]
        targets = own[k] + [v for fname in t.cls.accumulates for v in acc[fname]]
        src(ind, f"{_unpack(k, len(targets))} = _b{k}(i, j, xij, yij, r, w, {grad}, f, c{k})")
        for pos, v in enumerate(targets):
            src(ind, f"{v} += t{k}_{pos}")


def _store_row(src: _Src, spec: PassSpec, acc: dict[str, list[str]],
               own: dict[int, list[str]]) -> None:
    """Store row i: written fields (through ``finish`` when the term has one), then sums."""
    fields = spec.plan.fields
    for k, t in enumerate(spec.pass_.terms):
        if not (t.cls.writes or t.cls.overrides):
            continue
        ind = 2
        if spec.rows[k]:
            src(2, f"if row{k}:")
            ind = 3
        vals = own[k]
        if t.cls.finish is not None:
            vals = [f"u{k}_{c}" for c in range(len(own[k]))]
            unpack = ", ".join(vals) + ("," if len(vals) == 1 else "")
            src(ind, f"{unpack} = _f{k}(i, ({', '.join(own[k])},), f, c{k})")
        pos = 0
        for fname in (*t.cls.writes, *t.cls.overrides):
            for c in range(fields[fname].ncomp):
                src(ind, _store(fields[fname], fname, c, vals[pos], "="))
                pos += 1
    for fname, names in acc.items():
        for c, v in enumerate(names):
            src(2, _store(fields[fname], fname, c, v, "+="))


# --------------------------------------------------------------------------- loading
def _importable(obj) -> str | None:
    mod = getattr(obj, "__module__", None)
    qual = getattr(obj, "__qualname__", "")
    if not mod or "<locals>" in qual or mod == "__main__":
        return None
    module = sys.modules.get(mod)
    if module is None or getattr(module, "__file__", None) is None:
        return None
    return f"{mod}:{qual}"


def _file_hash(obj) -> str:
    try:
        return hashlib.sha1(Path(inspect.getsourcefile(obj)).read_bytes()).hexdigest()
    except (TypeError, OSError):
        return "nofile"


def load_pass(spec: PassSpec):
    """The generated driver of a pass: ``(run function, source, cached file or None)``."""
    body, imports = generate_pass_source(spec)
    refs = {name: _importable(obj) for name, obj in imports.items()}
    if not all(refs.values()):
        namespace = dict(imports)
        namespace["CACHE"] = False
        exec(compile(body, f"<hydrosph pass {spec.pass_.stage}>", "exec"), namespace)
        return namespace["run"], body, None
    header = [f"# generated by hydrosph.codegen v{CODEGEN_VERSION}; do not edit"]
    for name, ref in refs.items():
        mod, qual = ref.split(":")
        head, *rest = qual.split(".")
        header.append(f"from {mod} import {head} as {name}" if not rest else
                      f"from {mod} import {head} as _{name}_h; {name} = _{name}_h." + ".".join(rest))
    header.append("CACHE = True")
    source = "\n".join(header) + "\n" + body
    key = hashlib.sha1((source + numba.__version__ + np.__version__ + "".join(
        _file_hash(o) for o in imports.values())).encode()).hexdigest()[:20]
    stage = spec.pass_.stage
    path = cache_dir() / f"pass_{stage}_{key}.py"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(source)
        os.replace(tmp, path)
    modname = f"hydrosph_generated_{stage}_{key}"
    module = sys.modules.get(modname)
    if module is None:
        loader_spec = importlib.util.spec_from_file_location(modname, path)
        module = importlib.util.module_from_spec(loader_spec)
        sys.modules[modname] = module
        loader_spec.loader.exec_module(module)
    return module.run, source, path
