"""Compiles each pass of a plan into one numba-parallel driver, generated as source.

Why generated source: numba inlines calls to jitted functions that are module globals (they are
compile-time constants), but not functions passed in tuples or as arguments (shared/
ENGINE-NOTES.md: ``literal_unroll`` over bodies is 5-6x slower than a hand-fused loop). So for a
plan we write one small module per pass that imports the terms' bodies as globals and calls them
in one loop, summing their returned contributions in local variables. The module is written to
a cache folder under a name that hashes its source and the plugins' sources, so numba's on-disk
cache (``cache=True``) is valid and a second run of the same plan compiles nothing.

Parameters reach the bodies as runtime values: one flat float64 array ``CV`` holds every term's
constants; inside the parallel loop they are wrapped into a per-term namedtuple ``c`` (numba
cannot pass tuples of namedtuples into a parallel region), so changing a value never recompiles.
Terms defined where they cannot be imported by name (e.g. inside a test function) are compiled
from an in-memory namespace instead, without the disk cache.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import sys
from pathlib import Path

import numba
import numpy as np

from .scheduler import Pass, Plan

CODEGEN_VERSION = "3"  # 3: row flags are row{k} (r2 was also the squared distance)


def cache_dir() -> Path:
    root = os.environ.get("HYDROSPH_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "hydrosph")
    path = Path(root) / "stages"
    path.mkdir(parents=True, exist_ok=True)
    return path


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


class _Src:
    def __init__(self):
        self.lines: list[str] = []

    def __call__(self, indent: int, text: str) -> None:
        self.lines.append("    " * indent + text)

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


def _store(spec, name: str, k: int, value: str, op: str) -> str:
    idx = f"[i]" if spec.ncomp == 1 else f"[i, {k}]"
    return f"o_{name}{idx} {op} {value}"


def generate_pass_source(p: Pass, plan: Plan, kernel, masks: list[bool],
                         const_names: list[list[str]],
                         rows: list[bool] | None = None) -> tuple[str, dict]:
    """Source of the driver for one pass, and the globals it imports (name -> object).

    Names of the generated locals: per term k ``c{k}`` (constants), ``m{k}``/``rm{k}``/``row{k}``
    (pair mask, row mask, row flag), ``t{k}`` (body result), ``s{k}_{c}`` (own sums), ``u{k}``
    (finish result); per field ``o_<name>``, ``a_<name>_<c>``; loop locals ``kk, j, xij, yij, r2,
    r, w, dw, gx, gy, cx, cy, sx, sy, gi, gj``. No per-term pattern may match a loop local
    (``r{k}`` once did: ``r2`` was both the third term's row flag and the squared distance).
    """
    fields = plan.fields
    rows = list(rows) if rows is not None else [False] * len(p.terms)
    src = _Src()
    imports: dict[str, object] = {}
    for k, t in enumerate(p.terms):
        imports[f"_T{k}"] = t.cls
    outputs = []
    for t in p.terms:
        for fname in (*t.cls.writes, *t.cls.overrides, *t.cls.constrains, *t.cls.accumulates):
            if fname not in outputs:
                outputs.append(fname)
    any_mask = any(masks) or any(rows)
    src(0, "import numba")
    src(0, "from collections import namedtuple")
    src(0, "from math import sqrt")
    src(0, "from numba import prange")
    offsets = []
    off = 0
    for k, names in enumerate(const_names):
        src(0, f"_C{k} = namedtuple('C{k}', {list(names) or ['unused']!r})")
        offsets.append(off)
        off += len(names)
    for k, t in enumerate(p.terms):
        fn = "pair" if p.kind == "pair" else "particle"
        src(0, f"_b{k} = _T{k}.{fn}")
        if p.kind == "pair" and t.cls.finish is not None:
            src(0, f"_f{k} = _T{k}.finish")
    if p.kind == "pair":
        imports["_K"] = kernel
        src(0, "_kw = _K.w")
        src(0, "_kdw = _K.dwdr")
    src(0, "")
    src(0, "@numba.njit(parallel=True, nogil=True, error_model='numpy', cache=CACHE)")
    if p.kind == "pair":
        src(0, "def run(start, nbr, h, r2max, f, CV, M, R):")
        src(1, "n = start.shape[0] - 1")
        src(1, "x = f.x")
    else:
        src(0, "def run(f, CV, M):")
        src(1, "n = f.x.shape[0]")
    if any_mask:
        src(1, "g = f.group")
    for fname in outputs:
        src(1, f"o_{fname} = f.{fname}")  # a local: writes through f.<name> inside prange are lost
    for k in range(len(p.terms)):
        if masks[k]:
            src(1, f"m{k} = M[{k}]")
        if rows[k]:
            src(1, f"rm{k} = R[{k}]")
    modes = [plan.gradient_of(t) for t in p.terms] if p.kind == "pair" else []
    corrected = "corrected" in modes
    symmetric = "symmetric" in modes
    if corrected or symmetric:
        src(1, "L = f.L")
    src(1, "for i in prange(n):")
    if any_mask:
        src(2, "gi = g[i]")
    for k, names in enumerate(const_names):
        args = ", ".join(f"CV[{offsets[k] + q}]" for q in range(len(names))) or "0.0"
        src(2, f"c{k} = _C{k}({args})")
    if p.kind == "pair":
        for k in range(len(p.terms)):
            if rows[k]:
                src(2, f"row{k} = rm{k}[gi] != 0")
        if all(rows):  # every term restricted to some rows: skip the others entirely
            src(2, f"if not ({' or '.join(f'row{k}' for k in range(len(p.terms)))}):")
            src(3, "continue")
        src(2, "xi = x[i, 0]")
        src(2, "yi = x[i, 1]")
        if corrected or symmetric:
            src(2, "l00 = L[i, 0]; l01 = L[i, 1]; l10 = L[i, 2]; l11 = L[i, 3]")
        acc_names: dict[str, list[str]] = {}
        for fname in outputs:
            if fields[fname].role == "accumulator":
                acc_names[fname] = [f"a_{fname}_{c}" for c in range(fields[fname].ncomp)]
                for v in acc_names[fname]:
                    src(2, f"{v} = 0.0")
        own: dict[int, list[str]] = {}
        for k, t in enumerate(p.terms):
            ncomp = sum(fields[fn].ncomp for fn in (*t.cls.writes, *t.cls.overrides))
            own[k] = [f"s{k}_{c}" for c in range(ncomp)]
            for v in own[k]:
                src(2, f"{v} = 0.0")
        src(2, "for kk in range(start[i], start[i + 1]):")
        src(3, "j = nbr[kk]")
        src(3, "xij = xi - x[j, 0]")
        src(3, "yij = yi - x[j, 1]")
        src(3, "r2 = xij * xij + yij * yij")
        src(3, "if r2 >= r2max or r2 == 0.0:")
        src(4, "continue")
        src(3, "r = sqrt(r2)")
        src(3, "w = _kw(r, h)")
        src(3, "dw = _kdw(r, h) / r")
        src(3, "gx = dw * xij")
        src(3, "gy = dw * yij")
        if corrected:
            src(3, "cx = l00 * gx + l01 * gy")
            src(3, "cy = l10 * gx + l11 * gy")
        if symmetric:  # (L_i + L_j) / 2 . grad W: antisymmetric in i <-> j
            src(3, "sx = 0.5 * ((l00 + L[j, 0]) * gx + (l01 + L[j, 1]) * gy)")
            src(3, "sy = 0.5 * ((l10 + L[j, 2]) * gx + (l11 + L[j, 3]) * gy)")
        if any_mask:
            src(3, "gj = g[j]")
        for k, t in enumerate(p.terms):
            ind = 3
            cond = ([f"row{k}"] if rows[k] else []) + ([f"m{k}[gi, gj] != 0"] if masks[k] else [])
            if cond:
                src(3, f"if {' and '.join(cond)}:")
                ind = 4
            grad = {"plain": "gx, gy", "corrected": "cx, cy", "symmetric": "sx, sy"}[modes[k]]
            src(ind, f"t{k} = _b{k}(i, j, xij, yij, r, w, {grad}, f, c{k})")
            pos = 0
            for v in own[k]:
                src(ind, f"{v} += t{k}[{pos}]")
                pos += 1
            for fname in t.cls.accumulates:
                for v in acc_names[fname]:
                    src(ind, f"{v} += t{k}[{pos}]")
                    pos += 1
        # write this row
        for k, t in enumerate(p.terms):
            if not (t.cls.writes or t.cls.overrides):
                continue
            ind = 2
            if rows[k]:
                src(2, f"if row{k}:")
                ind = 3
            if t.cls.finish is not None:
                src(ind, f"u{k} = _f{k}(i, ({', '.join(own[k])},), f, c{k})")
                vals = [f"u{k}[{c}]" for c in range(len(own[k]))]
            else:
                vals = own[k]
            pos = 0
            for fname in (*t.cls.writes, *t.cls.overrides):
                for c in range(fields[fname].ncomp):
                    src(ind, _store(fields[fname], fname, c, vals[pos], "="))
                    pos += 1
        for fname, names in acc_names.items():
            for c, v in enumerate(names):
                src(2, _store(fields[fname], fname, c, v, "+="))
    else:
        for k, t in enumerate(p.terms):
            ind = 2
            if masks[k]:
                src(2, f"if m{k}[gi] != 0:")
                ind = 3
            src(ind, f"t{k} = _b{k}(i, f, c{k})")
            pos = 0
            for fname in (*t.cls.writes, *t.cls.overrides, *t.cls.constrains):
                for c in range(fields[fname].ncomp):
                    src(ind, _store(fields[fname], fname, c, f"t{k}[{pos}]", "="))
                    pos += 1
            for fname in t.cls.accumulates:
                for c in range(fields[fname].ncomp):
                    src(ind, _store(fields[fname], fname, c, f"t{k}[{pos}]", "+="))
                    pos += 1
    return src.text(), imports


class CompiledPass:
    def __init__(self, p: Pass, func, source: str, cached_file: Path | None):
        self.pass_ = p
        self.func = func
        self.source = source
        self.cached_file = cached_file


def compile_pass(p: Pass, plan: Plan, kernel, masks: list[bool],
                 const_names: list[list[str]], rows: list[bool] | None = None) -> CompiledPass:
    body, imports = generate_pass_source(p, plan, kernel, masks, const_names, rows)
    refs = {name: _importable(obj) for name, obj in imports.items()}
    if all(refs.values()):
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
        path = cache_dir() / f"pass_{p.stage}_{key}.py"
        if not path.exists():
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(source)
            os.replace(tmp, path)
        modname = f"hydrosph_generated_{p.stage}_{key}"
        module = sys.modules.get(modname)
        if module is None:
            spec = importlib.util.spec_from_file_location(modname, path)
            module = importlib.util.module_from_spec(spec)
            sys.modules[modname] = module
            spec.loader.exec_module(module)
        return CompiledPass(p, module.run, source, path)
    namespace = dict(imports)
    namespace["CACHE"] = False
    exec(compile(body, f"<hydrosph pass {p.stage}>", "exec"), namespace)
    return CompiledPass(p, namespace["run"], body, None)
