"""TARGETs for subprocess tests of `python -m mcaframe run tests.cli_targets:FACTORY`.

Hooks report through files named by environment variables, so a test can wait for an event
(the first cycles ran, a stop hook began) instead of sleeping:
  MCAFRAME_TEST_OUT    directory for markers (`cycling`, `stopping`, `stopped`) and
                       `frames.asc`, every CAN frame the driver sent or received
  MCAFRAME_TEST_STOP_S how long the slow stop hook takes (default 0)
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from mcaframe import Group, Module
from mcaframe.groups.example import build_example
from mcaframe.modules.can import JointDriver, joint_layout

CYCLES_BEFORE_BEACON = 5


def _out() -> Path:
    return Path(os.environ["MCAFRAME_TEST_OUT"])


class Beacon(Module):
    """Prints `cycling` on stderr after a few cycles; its stop hook writes markers around a
    pause of MCAFRAME_TEST_STOP_S seconds (a slow device)."""

    sensor_outputs = ("cycles",)

    def sense(self) -> None:
        self.so[0] += 1
        if self.so[0] == CYCLES_BEFORE_BEACON:
            (_out() / "cycling").write_text("")
            print("cycling", file=sys.stderr, flush=True)

    def stop(self) -> None:
        (_out() / "stopping").write_text("")
        time.sleep(float(os.environ.get("MCAFRAME_TEST_STOP_S", "0")))
        (_out() / "stopped").write_text(str(int(self.so[0])))


class Hold(Module):
    """Enables the driver and commands fixed joint positions."""

    def __init__(self, name: str, joints: list[str]):
        super().__init__(name, controller_outputs=[f"q_{j}" for j in joints] + ["enable"])

    def control(self) -> None:
        self.co[:-1] = 0.1
        self.co[-1] = 1.0


class Sleeper(Module):
    """Takes 50 ms per cycle: a 1 kHz loop runs at about 20 Hz."""

    sensor_outputs = ("n",)

    def sense(self) -> None:
        time.sleep(0.05)
        self.so[0] += 1


def example() -> Group:
    """The example target, plus the beacon."""
    root = build_example()
    root.add(Beacon("beacon"))
    return root


def can_arm() -> Group:
    """A CAN joint driver on the virtual bus with simulated boards, commanded to hold a pose;
    every frame goes to MCAFRAME_TEST_OUT/frames.asc."""
    joints = ["shoulder", "elbow"]
    root = Group("robot")
    arm = root.add(Group("arm"))
    hold = arm.add(Hold("hold", joints))
    driver = arm.add(JointDriver("driver", joint_layout(joints, 2),
                                 log_file=str(_out() / "frames.asc")))
    arm.control_edge(hold, driver)
    root.add(Beacon("beacon"))
    return root


def slow() -> Group:
    root = Group("robot")
    root.add(Sleeper("sleeper"))
    return root
