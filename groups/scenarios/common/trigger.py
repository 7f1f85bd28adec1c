"""The planning level in its simplest form, for scenarios whose net needs one start event."""

from __future__ import annotations

from mcaframe import Module, Parameter


class Trigger(Module):
    """Planning level in its simplest form: asks for one event once, `delay` s after start
    (a one-cycle pulse: the rising edge a coordination net reacts to)."""

    delay = Parameter(0.2, range=(0.0, 3600.0), doc="seconds after start")

    def __init__(self, name: str, event: str, **parameters):
        super().__init__(name, controller_outputs=(event,), **parameters)
        self.reset()

    def reset(self) -> None:
        self.fired = False

    def control(self) -> None:
        if self.fired:
            self.co[0] = 0.0
        elif self.time.now >= self.delay:
            self.co[0] = 1.0
            self.fired = True
