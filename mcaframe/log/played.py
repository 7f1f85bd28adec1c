"""PlayedModule: the stand-in replay puts where a recorded module is played from the log."""

from __future__ import annotations

from mcaframe.module import Module


class PlayedModule(Module):
    """Carries a recorded module's element names; replay writes its vectors from the log.

    It never computes anything: a module that is played does not run, so rebuilding it needs
    neither its class nor its constructor arguments (`recorded_class` says what it stood for).
    """

    recorded_class = ""
