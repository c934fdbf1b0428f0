"""numba's threading layer: TBB from hydrosph's own dependency, else OpenMP waiting passively.

Threads that wait for work should sleep, not spin, so that runs can share a machine (measured
in docs/performance.md, "Sharing the machine"). TBB's threads sleep. hydrosph depends on the
``tbb`` wheel on x86-64 Linux and Windows for this. pip puts the wheel's ``libtbb.so.12`` in
``<prefix>/lib``, and numba's ``tbbpool`` extension has no rpath to that folder. So in a plain
venv, numba could not load TBB and fell back to OpenMP without a word.

:func:`preload_tbb` loads the library by the path the ``tbb`` distribution's file list gives,
before numba starts its threads. numba's own ``CDLL("libtbb.so.12")`` and the import of
``tbbpool`` then find it already loaded, by its soname. Where TBB cannot be loaded, numba takes
OpenMP, and ``OMP_WAIT_POLICY=PASSIVE`` (set by ``import hydrosph`` unless the user chose a
layer) makes its threads sleep. :func:`layer_notice` says so once per process, when a run
starts. A layer the user chose (``NUMBA_THREADING_LAYER``) is left alone.

This module does not import numba: ``import hydrosph`` stays quick.
"""

from __future__ import annotations

import ctypes
import os
import sys

#: the name of the TBB runtime numba loads, per platform
LIBRARY = {"linux": "libtbb.so.12", "win32": "tbb12.dll"}

#: (path loaded or None, why not) from :func:`preload_tbb`, once per process
_preloaded: tuple[str | None, str] | None = None
_noticed = False


def user_chose_layer() -> bool:
    return "NUMBA_THREADING_LAYER" in os.environ


def tbb_is_a_dependency() -> bool:
    """pyproject.toml's marker: hydrosph installs the tbb wheel on x86-64 Linux and Windows."""
    import platform

    return sys.platform in LIBRARY and platform.machine() in ("x86_64", "AMD64")


def tbb_file() -> str | None:
    """The TBB runtime's path in the installed ``tbb`` distribution (None: not installed)."""
    import importlib.metadata as md

    name = LIBRARY.get(sys.platform)
    if name is None:
        return None
    try:
        dist = md.distribution("tbb")
    except md.PackageNotFoundError:
        return None
    for f in dist.files or []:
        if f.name == name:
            path = os.path.realpath(dist.locate_file(f))
            if os.path.exists(path):
                return path
    return None


def preload_tbb() -> tuple[str | None, str]:
    """Load the ``tbb`` wheel's runtime so numba finds it. Returns ``(path, "")`` when loaded,
    ``(None, reason)`` when not. Does nothing when the user chose a threading layer."""
    global _preloaded
    if _preloaded is not None:
        return _preloaded
    if user_chose_layer():
        _preloaded = (None, f"NUMBA_THREADING_LAYER={os.environ['NUMBA_THREADING_LAYER']} "
                            f"was chosen")
    else:
        path = tbb_file()
        if path is None:
            _preloaded = (None, "the tbb package is not installed" if sys.platform in LIBRARY
                          else f"hydrosph does not install TBB on {sys.platform}")
        else:
            try:
                if sys.platform == "win32":
                    os.add_dll_directory(os.path.dirname(path))
                ctypes.CDLL(path, mode=getattr(os, "RTLD_GLOBAL", 0))
                _preloaded = (path, "")
            except OSError as exc:
                _preloaded = (None, f"{path} does not load: {exc}")
    return _preloaded


def expected_layer() -> str:
    """The layer hydrosph arranged for: 'tbb' when its runtime loaded, else 'omp' (numba's
    next choice), or the user's ``NUMBA_THREADING_LAYER``."""
    if user_chose_layer():
        return os.environ["NUMBA_THREADING_LAYER"]
    return "tbb" if preload_tbb()[0] else "omp"


def layer_notice(layer: str) -> str | None:
    """A one-line notice, the first time a run in this process finds that numba took another
    layer than TBB although hydrosph installs it here (None otherwise, and on later calls)."""
    global _noticed
    if _noticed or user_chose_layer() or layer == "tbb" or not tbb_is_a_dependency():
        return None
    _noticed = True
    path, why = preload_tbb()
    reason = why or (f"{path} loaded, but numba's TBB layer did not start (numba was "
                     f"imported and started its threads before hydrosph?)")
    return (f"note: numba runs on its '{layer}' threading layer, not TBB ({reason}); its idle "
            f"threads are told to wait passively (OMP_WAIT_POLICY="
            f"{os.environ.get('OMP_WAIT_POLICY', 'unset')}), so runs still share the machine, "
            f"somewhat less well (docs/performance.md, 'Sharing the machine')")
