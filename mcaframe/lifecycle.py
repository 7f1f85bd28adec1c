"""The module lifecycle: its states, the legal transitions, and the one place running hooks.

                  configure               start                 stop
    unconfigured -----------> configured -------> running  -----------> stopped
                                                     ^                      |
                                                     +------- start --------+
    reset:  every state but error keeps its state; error -> stopped
    a raising hook: -> error (configure: stays unconfigured, the next start tries again)
    stop in error: stays error (the kernel stops a failed module once, as part of the failure)

  configure  once, before the first start: what needs the compiled plan (bound vectors, final
             parameters, the container's period). `Plan.start()` configures what is not yet.
  start      open resources. The default calls reset(), so a module that only defines reset()
             starts every run from its initial run state; a module whose run state must survive
             a start overrides start() without calling super().start(), and says why.
  stop       close what start opened. A start() that raises closes what it opened itself:
             stop() follows only a start that succeeded (and a failure in the cycles).
  reset      back to the initial run state (idempotent; the plan zeroes the vectors).

Anything else (start a running module, stop one never started, start a failed one without a
reset) is refused with TransitionError, without calling the hook. A hook that raises is
reported as LifecycleError naming the module's path and the hook; `Plan.start/stop/reset` then
treat the module's top-level group as a failing cycle does (mcaframe.plan): the group is
stopped and left out, the error is in `Plan.errors`, and the executor fails the run.
"""

from __future__ import annotations

import logging
from enum import StrEnum
from typing import TYPE_CHECKING

from mcaframe.errors import LifecycleError, MCAFrameError, TransitionError
from mcaframe.failure_site import user_location

if TYPE_CHECKING:
    from mcaframe.module import Module

log = logging.getLogger("mcaframe.plan")


class Lifecycle(StrEnum):
    """A module's lifecycle state (`module.lifecycle`); compares equal to its value string."""

    UNCONFIGURED = "unconfigured"
    CONFIGURED = "configured"
    RUNNING = "running"
    STOPPED = "stopped"
    ERROR = "error"


HOOKS = ("configure", "start", "stop", "reset")

TRANSITIONS: dict[str, dict[Lifecycle, Lifecycle]] = {
    "configure": {Lifecycle.UNCONFIGURED: Lifecycle.CONFIGURED},
    "start": {Lifecycle.CONFIGURED: Lifecycle.RUNNING, Lifecycle.STOPPED: Lifecycle.RUNNING},
    "stop": {Lifecycle.RUNNING: Lifecycle.STOPPED, Lifecycle.ERROR: Lifecycle.ERROR},
    "reset": {Lifecycle.UNCONFIGURED: Lifecycle.UNCONFIGURED,
              Lifecycle.CONFIGURED: Lifecycle.CONFIGURED, Lifecycle.RUNNING: Lifecycle.RUNNING,
              Lifecycle.STOPPED: Lifecycle.STOPPED, Lifecycle.ERROR: Lifecycle.STOPPED},
}
"""hook -> {state it may run in: state after it}; the state diagram above as data."""


def allowed(module: Module, hook: str) -> bool:
    """True if `hook` is a legal transition from the module's current state."""
    return Lifecycle(module.lifecycle) in TRANSITIONS[_known(hook)]


def transition(module: Module, hook: str, *, cycle: int = 0, time: float | None = None,
               unit: str | None = None, container: str | None = None) -> None:
    """Run one lifecycle hook of `module` and move it to the next state.

    Raises TransitionError, without calling the hook, if the module's state does not allow it,
    and LifecycleError (path, hook, cause) if the hook raised; the module is then in `error`
    (a failed configure leaves it `unconfigured`)."""
    moves = TRANSITIONS[_known(hook)]
    state = Lifecycle(module.lifecycle)
    if state not in moves:
        raise TransitionError(module.path, hook, state, tuple(moves))
    try:
        getattr(module, hook)()
    except Exception as exc:  # noqa: BLE001 - re-raised as LifecycleError
        module.error = exc
        module.lifecycle = state if hook == "configure" else Lifecycle.ERROR
        raise LifecycleError(module.path, hook, cycle, exc, time=time, unit=unit,
                             location=user_location(exc, module),
                             container=container) from exc
    module.lifecycle = moves[state]


def stop_after_failure(module: Module) -> None:
    """Stop a module whose top-level group failed: its stop hook runs (running or failed
    module alike) and a failing stop hook is logged with path and hook, never raised, so it
    cannot hide the failure being handled."""
    if not allowed(module, "stop"):
        return
    try:
        transition(module, "stop")
    except LifecycleError as error:
        log.error("%s (while stopping after a failure)", error)


def _known(hook: str) -> str:
    if hook not in TRANSITIONS:
        raise MCAFrameError(f"unknown lifecycle hook {hook!r} (hooks: {', '.join(HOOKS)})")
    return hook
