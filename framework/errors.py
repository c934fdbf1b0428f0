"""Exceptions with messages meant for people.

Every error a user can cause (bad config, bad input, an impossible plan) is raised as a
:class:`HydrosphError` subclass whose message names the offending field or term and the fix.
The CLI prints the message alone (no traceback) and exits with code 2.
"""


class HydrosphError(Exception):
    """Base class of user-facing errors (CLI exit code 2)."""


class ConfigError(HydrosphError):
    """The configuration is invalid; the message names the field and the fix."""


class PlanError(HydrosphError):
    """The enabled terms cannot be composed into a plan (missing producer, two owners, ...)."""


class PluginError(HydrosphError):
    """A plugin registered something invalid (duplicate name, unknown field, ...)."""


class InputError(HydrosphError):
    """Bad user-supplied input other than the config (particle arrays, output path, ...)."""


class ResourceError(HydrosphError):
    """The run would need more memory, disk or time steps than there are; the message gives the
    estimate (:func:`hydrosph.runs.preflight.preflight`) and the field to change."""


class RunError(Exception):
    """The simulation failed while running (non-finite state, ...). CLI exit code 1."""


class RunInterrupted(Exception):
    """A signal (SIGTERM, SIGHUP, SIGINT), or the stop file ``OUT.stop`` (``by``; as SIGTERM),
    stopped the run after a complete step; its frame and checkpoint were written. The CLI
    exits with 128 + the signal number (143, 129, 130)."""

    def __init__(self, signum: int, path, t: float, by=None):
        import signal

        self.signum, self.path, self.t, self.by = signum, path, t, by
        self.exit_code = 128 + signum
        who = f"the stop file {by}" if by is not None else signal.Signals(signum).name
        super().__init__(f"{who} stopped the run at t = {t:.6g} s; the "
                         f"frame of that moment and a checkpoint are in {path} (status "
                         f"interrupted): continue it with --resume")
