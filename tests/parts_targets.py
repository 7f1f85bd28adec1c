"""TARGETs for the parts tests: small groups whose parts run as real processes
(`mcaframe part NAME --target parts_targets:FACTORY --deployment FILE`, cwd tests/)."""

from __future__ import annotations

from mcaframe import Group, Module

PAIR_DEPLOYMENT = """
[deployment]
name = "pair"
target = "parts_targets:pair"

[parts.fast]
modules = ["counter"]
rate_hz = 200
realtime = true

[parts.slow]
rest = true
rate_hz = 100
stale_after_ms = 150
"""


class Counter(Module):
    """Counts its cycles (sensor output) and commands twice its input's last value."""

    sensor_outputs = ("count",)
    controller_inputs = ("echo",)
    controller_outputs = ("doubled",)

    def sense(self) -> None:
        self.so[0] += 1.0

    def control(self) -> None:
        self.co[0] = 2.0 * self.ci[0]


class Reader(Module):
    """Reads the count and sends it back down."""

    sensor_inputs = ("count",)
    sensor_outputs = ("seen",)
    controller_outputs = ("echo",)

    def sense(self) -> None:
        self.so[0] = self.si[0]

    def control(self) -> None:
        self.co[0] = self.si[0]


def pair() -> Group:
    robot = Group("robot")
    counter = robot.add(Counter("counter"))
    reader = robot.add(Reader("reader"))
    robot.sensor_edge(counter, reader)
    robot.control_edge(reader, counter)
    return robot


ARM_DEPLOYMENT = """
[deployment]
name = "arm"
target = "parts_targets:arm"

[parts.execution]
modules = ["driver"]
rate_hz = 200
stale_after_ms = 100

[parts.coordination]
rest = true
rate_hz = 100
"""

SLOW_DEPLOYMENT = """
[deployment]
name = "slow"
target = "parts_targets:slow_pair"

[parts.fast]
modules = ["counter"]
rate_hz = 100

[parts.slow]
rest = true
rate_hz = 100
stale_after_ms = 60
"""


class Hold(Module):
    """Enables the driver and commands fixed joint positions."""

    def __init__(self, name: str, joints: list[str]):
        super().__init__(name, controller_outputs=[f"q_{j}" for j in joints] + ["enable"])

    def control(self) -> None:
        self.co[:-1] = 0.1
        self.co[-1] = 1.0


def arm() -> Group:
    """A CAN joint driver (simulated boards on the virtual bus) commanded from another part."""
    from mcaframe.modules.can import JointDriver, joint_layout

    joints = ["shoulder", "elbow"]
    robot = Group("robot")
    hold = robot.add(Hold("hold", joints))
    driver = robot.add(JointDriver("driver", joint_layout(joints, 2)))
    robot.control_edge(hold, driver)
    return robot


class SlowCounter(Counter):
    """A counter that takes 80 ms per cycle: a 100 Hz part runs at about 12 Hz."""

    def sense(self) -> None:
        import time

        time.sleep(0.08)
        super().sense()


def slow_pair() -> Group:
    robot = Group("robot")
    counter = robot.add(SlowCounter("counter"))
    reader = robot.add(Reader("reader"))
    robot.sensor_edge(counter, reader)
    robot.control_edge(reader, counter)
    return robot


LOGGED_DEPLOYMENT = """
[deployment]
name = "logged"
target = "parts_targets:logged_pair"

[parts.fast]
modules = ["counter"]
rate_hz = 200
realtime = true

[parts.slow]
rest = true
rate_hz = 100

[parts.log]
record = true
"""


class _CounterNotes:
    """A side recording of every kind the Recorder offers: a declared CDR topic, JSON, and CAN
    frames, each once per flush."""

    def __init__(self, module: Module, recorder) -> None:
        self.module, self.recorder = module, recorder
        self.topic = f"/{module.path}/raw"
        recorder.add_topic(self.topic, "std_msgs/msg/String", "string data\n")

    def flush(self) -> None:
        now, count = self.module.time.now, int(self.module.so[0])
        stamp = self.recorder.log_time_ns(now)
        self.recorder.log_message(self.topic, now, stamp.to_bytes(8, "little") + bytes([count]))
        self.recorder.log_json(f"/{self.module.path}/notes", now, {"count": count})
        self.recorder.log_frames(now, [(0x100 + count, bytes([count, 1]), False)], "counter")

    def close(self) -> None:
        self.recorder.log_json(f"/{self.module.path}/notes", self.module.time.now,
                               {"closed": True})


class LoggedCounter(Counter):
    """A counter that records beside its ports (as a CAN driver records its frames)."""

    def record_side_topics(self, recorder) -> _CounterNotes:
        return _CounterNotes(self, recorder)


def logged_pair() -> Group:
    robot = Group("robot")
    counter = robot.add(LoggedCounter("counter"))
    reader = robot.add(Reader("reader"))
    robot.sensor_edge(counter, reader)
    robot.control_edge(reader, counter)
    return robot
