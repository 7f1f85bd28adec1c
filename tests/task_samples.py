"""A small robot-free catalogue and simulated subsystems for the task planner's tests.

Three subsystems a, b, c (a and b can lift together), actions with every parameter kind, two
events. `ScriptedInterface` completes an action after its ``duration`` parameter (or the
subsystem's default) and fails the attempts listed in ``fail_attempts``; `build_world` makes a
root group with one gated group per subsystem and a `TaskRunner`, wired.
"""

from __future__ import annotations

from mcaframe import Group, Module
from mcaframe.task import (
    ActionSpec,
    Catalogue,
    EventSpec,
    ObjectSpec,
    ParameterSpec,
    PoseSpec,
    SubsystemSpec,
)
from mcaframe.task.interface import TaskInterface
from mcaframe.task.runner import TaskRunner
from mcaframe.task.wiring import wire_runner

DURATION = ParameterSpec("duration", range=(0.0, 10.0), default=0.1, doc="s")

CATALOGUE = Catalogue(
    "test",
    subsystems=(
        SubsystemSpec("a", "world/a", "world/a/task", ("move", "grasp", "lift", "wait")),
        SubsystemSpec("b", "world/b", "world/b/task", ("move", "lift", "wait")),
        SubsystemSpec("c", "world/c", "world/c/task", ("drive_to", "wait")),
    ),
    actions=(
        ActionSpec("move", (ParameterSpec("offset", "vector", size=3, range=(-1.0, 1.0)),
                            DURATION)),
        ActionSpec("grasp", (ParameterSpec("object", "object"), DURATION)),
        ActionSpec("lift", (ParameterSpec("height", range=(0.0, 0.5), default=0.2), DURATION),
                   subsystems=2),
        ActionSpec("drive_to", (ParameterSpec("goal", "pose"),
                                ParameterSpec("speed", range=(0.0, 1.0), default=0.5),
                                DURATION)),
        ActionSpec("wait", (DURATION,)),
    ),
    objects=(ObjectSpec("bottle"), ObjectSpec("cup", (1.0, 0.2, 0.8, 0.0, 0.0, 0.0))),
    poses=(PoseSpec("table", (2.0, 0.0, 0.0, 0.0, 0.0, 1.57)),
           PoseSpec("home", (0.0, 0.0, 0.0, 0.0, 0.0, 0.0))),
    events=(EventSpec("person_detected", "a person offers something"),
            EventSpec("go", "the operator says go")),
)

CATALOGUE_TOML = """
[catalogue]
name = "test"
[catalogue.subsystems.a]
group = "world/a"
interface = "world/a/task"
actions = ["move", "grasp", "lift", "wait"]
[catalogue.subsystems.b]
group = "world/b"
interface = "world/b/task"
actions = ["move", "lift", "wait"]
[catalogue.subsystems.c]
group = "world/c"
interface = "world/c/task"
actions = ["drive_to", "wait"]
[catalogue.actions.move.parameters]
offset = { kind = "vector", size = 3, range = [-1, 1] }
duration = { range = [0, 10], default = 0.1, doc = "s" }
[catalogue.actions.grasp.parameters]
object = { kind = "object" }
duration = { range = [0, 10], default = 0.1, doc = "s" }
[catalogue.actions.lift]
subsystems = 2
[catalogue.actions.lift.parameters]
height = { range = [0, 0.5], default = 0.2 }
duration = { range = [0, 10], default = 0.1, doc = "s" }
[catalogue.actions.drive_to.parameters]
goal = { kind = "pose" }
speed = { range = [0, 1], default = 0.5 }
duration = { range = [0, 10], default = 0.1, doc = "s" }
[catalogue.actions.wait.parameters]
duration = { range = [0, 10], default = 0.1, doc = "s" }
[catalogue.objects.bottle]
[catalogue.objects.cup]
pose = [1.0, 0.2, 0.8, 0.0, 0.0, 0.0]
[catalogue.poses.table]
pose = [2.0, 0.0, 0.0, 0.0, 0.0, 1.57]
[catalogue.poses.home]
pose = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
[catalogue.events]
person_detected = "a person offers something"
go = "the operator says go"
"""


class ScriptedInterface(TaskInterface):
    """Completes each action after its ``duration``; fails attempts in ``fail_attempts``
    (1-based, counted over every request it starts). Logs (time, action, parameters)."""

    def __init__(self, name: str, subsystem: str, *, fail_attempts=(), failure_code=7.0,
                 catalogue=CATALOGUE):
        super().__init__(name, catalogue, subsystem, controller_outputs=("busy",))
        self.fail_attempts = set(fail_attempts)
        self.failure_code = failure_code
        self.started: list[tuple[float, str, dict]] = []
        self.ran_while_idle = 0

    def reset(self) -> None:
        super().reset()
        self.started = []
        self.elapsed = 0.0
        self.length = 0.0
        self.attempt = 0
        self.stopped = 0

    def begin(self, action: str, parameters: dict) -> None:
        self.attempt += 1
        self.started.append((self.time.now, action, parameters))
        self.elapsed = 0.0
        self.length = float(parameters["duration"])

    def end(self) -> None:
        self.stopped += 1

    def control(self) -> None:
        super().control()
        self.co[self.CO.busy] = 1.0 if self.running else 0.0
        if not self.running:
            return
        self.elapsed += self.time.dt
        if self.elapsed >= self.length - 1e-9:
            if self.attempt in self.fail_attempts:
                self.fail(self.failure_code)
            else:
                self.succeed()


class Events(Module):
    """Raises catalogue events at given times (levels held from then on), or for one cycle
    only at each of the times in ``pulses``."""

    def __init__(self, name: str, times: dict[str, float],
                 pulses: dict[str, list[float]] | None = None):
        self.times = dict(times)
        self.pulses = dict(pulses or {})
        super().__init__(name, sensor_outputs=CATALOGUE.event_names)

    def sense(self) -> None:
        now, half = self.time.now, 0.5 * self.time.dt
        for k, event in enumerate(CATALOGUE.event_names):
            at = self.times.get(event)
            pulse = any(abs(now - t) < half for t in self.pulses.get(event, ()))
            self.so[k] = 1.0 if pulse or (at is not None and now >= at) else 0.0


def build_world(task_net, *, fail: dict | None = None, events: dict | None = None,
                pulses: dict | None = None, replanner=None):
    """(root, runner, interfaces): groups world/a, world/b, world/c, gated by the runner."""
    root = Group("world")
    runner = root.add(TaskRunner("tasks", task_net, replanner=replanner))
    interfaces = {}
    for sub in CATALOGUE.subsystem_names:
        group = root.add(Group(sub))
        interfaces[sub] = group.add(ScriptedInterface("task", sub,
                                                      fail_attempts=(fail or {}).get(sub, ())))
    wire_runner(root, runner)
    clock = root.add(Events("events", events or {}, pulses))
    root.sensor_edge(clock, runner, {e: e for e in CATALOGUE.event_names})
    return root, runner, interfaces
