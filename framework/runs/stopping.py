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

    def __init__(self):
        self.signum: int | None = None
        self.until = float("inf")  # ignore further signals until then
        self.old: dict = {}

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
        try:
            yield
        finally:
            if self.signum is None or not self.linger:
                self._restore()
            else:
                self.until = _time.monotonic() + self.GRACE
