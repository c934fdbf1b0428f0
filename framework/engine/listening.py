"""Who hears about the passes being compiled: the run's progress display, ``hydrosph plan``.

Compiling a plan's passes with numba takes seconds to minutes on a cold cache (and a fraction
of a second when they load from it). The engine announces what it compiles here; whoever
wants to show it sets a listener for the duration (:func:`listening`). Nobody listens by
default (the Python API, the workers of a study). A listener has ``planned(n)`` (n more passes
are coming), ``started(name)``, ``finished(name)`` and ``close()``; see
:class:`hydrosph.runs.progress.CompileReport`.
"""

from __future__ import annotations

from contextlib import contextmanager
from contextvars import ContextVar

_LISTENER: ContextVar = ContextVar("hydrosph_compile_listener", default=None)


@contextmanager
def listening(listener):
    """Tell ``listener`` about every pass compiled inside the block (None: nobody)."""
    token = _LISTENER.set(listener)
    try:
        yield listener
    finally:
        _LISTENER.reset(token)
        if listener is not None:
            listener.close()


def planned(n: int) -> None:
    """``n`` more passes will be compiled."""
    listener = _LISTENER.get()
    if listener is not None and n:
        listener.planned(n)


@contextmanager
def compiling(name: str):
    """Around the compilation (or cache load) of one pass."""
    listener = _LISTENER.get()
    if listener is None:
        yield
        return
    listener.started(name)
    try:
        yield
    finally:
        listener.finished(name)
