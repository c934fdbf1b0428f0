"""Checkpoints: everything a step reads, so that a run continues bit-identically.

A checkpoint holds every array of the particle store (state, rates of the last evaluation and
derived fields, in the current row order, with the particle ids), the neighbour list and its
reference positions, the integrator's own state (``checkpoint_state()``, JSON, and
``checkpoint_arrays()``, arrays: the fast rates of the multi-rate integrator), the time loop's position (time, step, the next
frame and probe times, the frames and samples written) and what the run was made from (the
resolved config, a fingerprint of the generated passes and of the plugin sources, the bodies).
It is one ``.npz`` file next to the output, ``OUT.checkpoint``, written to a temporary file,
synced and renamed, so the file on disk is always a complete checkpoint.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, InputError

FORMAT = 1
#: config fields a resumed run may change: a longer run, another thread count (the gather-form
#: passes give the same numbers on any number of threads)
RESUMABLE_CHANGES = ("time.t_end", "threads")


@dataclass
class Checkpoint:
    """A loaded checkpoint: ``meta`` (JSON-able) and ``arrays`` (name -> ndarray)."""

    meta: dict
    arrays: dict[str, np.ndarray]
    path: Path


def fingerprint(sim) -> str:
    """Hash of what decides the numbers of a step: the generated passes and the plugins'
    source files (a changed plugin gives different results, so a resume is refused)."""
    from ..engine.codegen import _file_hash

    h = hashlib.sha1()
    for cp in (*sim.passes, *sim.after_step):
        h.update(cp.source.encode())
        for t in cp.pass_.terms:
            h.update(_file_hash(t.cls).encode())
    h.update(_file_hash(type(sim.integrator)).encode())
    return h.hexdigest()


def bodies_hash(sim) -> str:
    """Hash of the bodies the run started from (their initial state, in particle-id order)."""
    h = hashlib.sha1()
    for name in ("x0", "v", "rho", "m", "fixed", "group", "mat"):
        h.update(np.ascontiguousarray(sim.store.by_id(name)).tobytes())
    return h.hexdigest()


def save(path: Path, sim, loop: dict) -> None:
    """Write the checkpoint of ``sim`` and the loop position ``loop`` atomically."""
    arrays = {f"field__{k}": v for k, v in sim.store.arrays.items()}
    nl = sim.nl
    arrays.update(pid=sim.store.pid, index_of=sim.store.index_of, nl_start=nl.start,
                  nl_nbr=nl.nbr, nl_x_ref=nl.x_ref if nl.x_ref is not None else np.zeros((0, 2)))
    integ = getattr(sim.integrator, "checkpoint_state", None)
    own = getattr(sim.integrator, "checkpoint_arrays", None)
    arrays.update({f"integrator__{k}": v for k, v in (own() if own else {}).items()})
    sums = {k: _checksum(v) for k, v in arrays.items()}
    meta = {"format": FORMAT, "config": sim.config.model_dump(mode="json"), "checksums": sums,
            "run_id": loop.get("run_id"),
            "fingerprint": fingerprint(sim), "bodies": sim.bodies_hash, "t": sim.t,
            "step": sim.step_count, "rates_current": sim.rates_current,
            "nl_builds": nl.builds, "integrator": integ() if integ else None, "loop": loop}
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as fh:
            text = json.dumps(meta)
            np.savez(fh, meta=np.array(text), meta_sha1=np.array(_text_sum(text)), **arrays)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _text_sum(text: str) -> str:
    return hashlib.sha1(text.encode("utf-8", "surrogatepass")).hexdigest()


def _checksum(a: np.ndarray) -> str:
    """sha1 of an array's bytes, dtype and shape (a flipped byte anywhere in it changes it)."""
    a = np.ascontiguousarray(a)
    h = hashlib.sha1(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.tobytes())
    return h.hexdigest()


def load(path: Path) -> Checkpoint:
    """Read a checkpoint whole and check it: any damage (truncated, bytes changed in an array
    or in its metadata, not a checkpoint at all) is one :class:`InputError` naming the file,
    never a checkpoint half loaded. Every array is checked against the sha1 the checkpoint
    recorded when it was written."""
    if not path.is_file():
        raise InputError(f"no checkpoint {path}: the run stopped before its first checkpoint "
                         f"(or was not made by hydrosph); start it again with --overwrite")

    def damaged(why: str) -> InputError:
        return InputError(f"{path}: a damaged checkpoint ({why}); it cannot be resumed from - "
                          f"start the run again with --overwrite")

    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except MemoryError:
        raise
    except Exception as exc:  # zipfile, numpy's format reader, EOF: all mean a damaged file
        first = (str(exc).strip().splitlines() or [""])[0][:120]
        raise damaged(f"{type(exc).__name__}{': ' + first if first else ''}") from None
    try:
        text, text_sum = str(arrays.pop("meta")), str(arrays.pop("meta_sha1", ""))
        if text_sum and _text_sum(text) != text_sum:
            raise damaged("the checksum of its metadata does not match what was written")
        meta = json.loads(text)
        sums = meta.get("checksums") if isinstance(meta, dict) else None
    except (KeyError, ValueError) as exc:
        raise damaged(f"its metadata: {type(exc).__name__}") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        got = meta.get("format") if isinstance(meta, dict) else None
        raise InputError(f"{path}: checkpoint format {got} is not this version's ({FORMAT}); "
                         f"start the run again with --overwrite")
    if not isinstance(sums, dict) or set(sums) != set(arrays):
        raise damaged("its list of arrays does not match the arrays it holds")
    bad = [k for k, a in arrays.items() if _checksum(a) != sums[k]]
    if bad:
        raise damaged(f"the checksum of {', '.join(bad[:3])} does not match what was written")
    for key in ("config", "fingerprint", "bodies", "t", "step", "loop"):
        if key not in meta:
            raise damaged(f"its metadata has no {key!r}")
    return Checkpoint(meta, arrays, path)


def check_belongs(ckpt: Checkpoint, source: Path) -> None:
    """Refuse a resume from a checkpoint that is not the last one of ``source`` (the output to
    continue): another run's (its run id differs: e.g. left by the completed run an
    ``--overwrite`` run replaces, killed before its own first checkpoint), or one that counts
    more frames or probe samples than ``source`` holds. Also refuses a ``source`` that is not a
    complete hydrosph output (a header only, a foreign netCDF file)."""
    from .output import output_identity

    ident = output_identity(source)
    if isinstance(ident, str):
        raise InputError(f"--resume: {source} is not a hydrosph output that can be continued "
                         f"({ident}); start the run again with --overwrite")
    loop = ckpt.meta["loop"]
    mine = ckpt.meta.get("run_id")
    theirs = ident["run_id"]
    t = ckpt.meta["t"]
    if mine != theirs:
        raise InputError(
            f"--resume: {ckpt.path.name} (run {mine or 'of an older hydrosph'}, t = {t:.6g} s, "
            f"{loop['nframe']} frames) is not the checkpoint of {source.name} (run "
            f"{theirs or 'of an older hydrosph'}, {ident['frames']} frames): that run stopped "
            f"before its first checkpoint, so it cannot be continued; start it again with "
            f"--overwrite" + (f" ({source.name.removesuffix('.partial')} is kept until the new "
                              f"run completes)" if source.name.endswith(".partial") else ""))
    if loop["nframe"] > ident["frames"] or loop["nprobe"] > ident["samples"]:
        raise InputError(
            f"--resume: {ckpt.path.name} counts {loop['nframe']} frames and {loop['nprobe']} "
            f"probe samples, {source.name} holds {ident['frames']} and {ident['samples']}: the "
            f"files do not belong together; start the run again with --overwrite")


def config_differences(old: dict, new: dict, prefix: str = "") -> list[str]:
    """Dotted paths where two config dumps differ."""
    if isinstance(old, dict) and isinstance(new, dict):
        out = []
        for k in sorted(set(old) | set(new), key=str):
            out += config_differences(old.get(k), new.get(k), f"{prefix}{k}.")
        return out
    return [] if old == new else [prefix.rstrip(".")]


def check_config(ckpt: Checkpoint, config) -> None:
    """Refuse a resume whose config differs from the checkpoint's (before anything is built):
    only ``RESUMABLE_CHANGES`` may change, and t_end not to before the checkpoint."""
    old, new = ckpt.meta["config"], config.model_dump(mode="json")
    changed = [d for d in config_differences(old, new) if d not in RESUMABLE_CHANGES]
    if changed:
        shown = "; ".join(f"{d} ({value_at(new, d)!r}, the run had {value_at(old, d)!r})"
                          for d in changed)
        raise ConfigError(f"--resume: the config differs from the run's in {shown}; only "
                          f"{', '.join(RESUMABLE_CHANGES)} may change (start again with "
                          f"--overwrite to change anything else)")
    if config.time.t_end < ckpt.meta["t"]:
        raise ConfigError(f"--resume: time.t_end = {config.time.t_end:g} s is before the "
                          f"checkpoint's t = {ckpt.meta['t']:g} s")


def check_resumable(ckpt: Checkpoint, sim) -> None:
    """Refuse a resume whose plugins or bodies differ from the checkpoint's."""
    check_config(ckpt, sim.config)
    if ckpt.meta["fingerprint"] != fingerprint(sim):
        raise InputError("--resume: the plugins or hydrosph changed since the checkpoint was "
                         "written (the generated passes differ), so the run would not continue "
                         "as it started; start it again with --overwrite")
    if ckpt.meta["bodies"] != sim.bodies_hash:
        raise InputError("--resume: the bodies differ from the run's (the case geometry or the "
                         "bodies given from Python); resume with the same ones")


def value_at(tree: dict, dotted: str):
    """The value at ``a.b.c`` of a nested dict (None where a key is missing)."""
    for part in dotted.split("."):
        tree = tree.get(part) if isinstance(tree, dict) else None
    return tree


def restore(sim, ckpt: Checkpoint) -> dict:
    """Put the checkpoint's state into ``sim`` (in place: the field tuple stays valid); returns
    the loop position."""
    A = sim.store.arrays
    for name, a in A.items():
        a[...] = ckpt.arrays[f"field__{name}"]
    sim.store.pid[...] = ckpt.arrays["pid"]
    sim.store.index_of[...] = ckpt.arrays["index_of"]
    nl = sim.nl
    nl.adopt(ckpt.arrays["nl_start"].copy(), ckpt.arrays["nl_nbr"].copy())
    x_ref = ckpt.arrays["nl_x_ref"]
    nl.x_ref = x_ref.copy() if len(x_ref) else None
    meta = ckpt.meta
    nl.builds = meta["nl_builds"]
    sim.t, sim.step_count, sim.rates_current = meta["t"], meta["step"], meta["rates_current"]
    sim.sorted_once = sim.step_count > 0  # the run sorted its particles at its first step
    if meta.get("integrator") is not None:
        sim.integrator.restore_state(meta["integrator"])
    own = {k.split("__", 1)[1]: a for k, a in ckpt.arrays.items() if k.startswith("integrator__")}
    if own:
        sim.integrator.restore_arrays(own)
    sim.refresh_rows()
    return meta["loop"]
