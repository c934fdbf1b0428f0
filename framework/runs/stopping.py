"""Stopping a run cleanly on SIGTERM, SIGHUP and SIGINT (:class:`StopRequest`).

Imports nothing heavy, so the command line can take the signals over before numba, the
plugins and netCDF4 are loaded.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time as _time
from contextlib import contextmanager


class StopRequest:
    """SIGTERM, SIGHUP and SIGINT ask the loop to stop after the step it is in; while it writes
    its last frame and checkpoint, and for ``GRACE`` seconds after, further signals are ignored
    (with a message), so the file is never left half-closed and the exit code is the first
    signal's. Installed only in the main thread (signals arrive there)."""

    SIGNALS = (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)
    GRACE = 5.0
    #: keep ignoring signals for GRACE seconds after the run stopped (the command line sets it:
    #: its process ends right after; from Python the handlers are restored at once)
    linger = False

    #: how often the stop file is looked for [s of wall time]
    FILE_EVERY = 1.0

    def __init__(self, file=None):
        self.signum: int | None = None
        self.until = float("inf")  # ignore further signals until then
        self.old: dict = {}
        #: ``OUT.stop``: its appearance asks the run to stop as SIGTERM would (a study's client
        #: stops the variants running on another machine's workers this way; issue 24)
        self.file = file
        self.by_file = False
        self._next_look = 0.0

    def asked(self) -> bool:
        """Whether the run is asked to stop: a signal, or (looked for once a second) the stop
        file."""
        if self.signum is not None:
            return True
        if self.file is None:
            return False
        now = _time.monotonic()
        if now < self._next_look:
            return False
        self._next_look = now + self.FILE_EVERY
        if os.path.exists(self.file):
            self.signum, self.by_file = signal.SIGTERM, True
            print(f"\nhydrosph: {self.file} asks the run to stop: stopping after this step "
                  f"(frame and checkpoint are written; continue with --resume)",
                  file=sys.stderr, flush=True)
            return True
        return False

    def _handler(self, signum, frame) -> None:
        name = signal.Signals(signum).name
        if self.signum is None:
            self.signum = signum
            print(f"\nhydrosph: {name} received: stopping after this step (frame and checkpoint "
                  f"are written; continue with --resume)", file=sys.stderr, flush=True)
        elif _time.monotonic() < self.until:
            print(f"hydrosph: {name} ignored: already stopping, writing the last frame",
                  file=sys.stderr, flush=True)
        else:  # the grace period is over: the signal does what it did before the run
            self._restore()
            os.kill(os.getpid(), signum)

    def _restore(self) -> None:
        for s, h in self.old.items():
            signal.signal(s, h)

    @contextmanager
    def installed(self):
        if threading.current_thread() is not threading.main_thread():
            yield
            return
        self.old = {s: signal.signal(s, self._handler) for s in self.SIGNALS}
        if EARLY and self.signum is None:  # a signal the set-up did not act on: stop at once
            self.signum = EARLY[0]
        try:
            yield
        finally:
            if self.signum is None or not self.linger:
                self._restore()
            else:
                self.until = _time.monotonic() + self.GRACE


class StopBeforeLoop(Exception):
    """SIGTERM or SIGHUP before the time loop took over the signals (``args[0]``: the
    signal number); SIGINT raises KeyboardInterrupt."""


#: the signals received before a time loop took them over (:func:`early`)
EARLY: list[int] = []


def early(signum, frame):
    """The command line's handler until the time loop installs its own: records the signal
    and stops what runs now (KeyboardInterrupt for SIGINT). numba and llvmlite call back into
    Python from C while they compile, and an exception raised inside such a callback is
    swallowed there (Python prints "Exception ignored ..."); :func:`quiet_swallowed` keeps
    that quiet and :func:`check_early` stops the run at the next safe point instead, and the
    time loop, should one start, stops at its first step (issue 24)."""
    EARLY.append(signum)
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise StopBeforeLoop(signum)


def check_early() -> None:
    """Raise now for a signal that arrived earlier and was swallowed by a C callback."""
    if EARLY:
        if EARLY[0] == signal.SIGINT:
            raise KeyboardInterrupt
        raise StopBeforeLoop(EARLY[0])


def quiet_swallowed() -> None:
    """Let an interrupt swallowed inside a C callback pass without its traceback on stderr
    (it is recorded in :data:`EARLY` and acted on by :func:`check_early`)."""
    previous = sys.unraisablehook
    if getattr(previous, "hydrosph_quiet", False):
        return

    def hook(unraisable):
        if isinstance(unraisable.exc_value, (KeyboardInterrupt, StopBeforeLoop)):
            return
        previous(unraisable)

    hook.hydrosph_quiet = True
    sys.unraisablehook = hook
