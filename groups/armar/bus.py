"""One CAN JointDriver per subsystem bus, as on ARMAR, with simulated boards by default.

`driver_options` are JointDriver keyword arguments shared by every subsystem, plus:
  channels      {subsystem: channel} for hardware (one bus per subsystem, e.g. can0..can4)
  board_period  tick of the simulated boards' firmware loop in simulated time (default
                2.5 ms: four ticks per 10 ms cycle keep the joints' loops stable and cost a
                quarter of a 1 kHz board simulation; pass 0.001 for 1 kHz)
Without an interface (or with "virtual") each subsystem gets its own virtual channel, so two
robots in one process never hear each other.
"""

from __future__ import annotations

import itertools

from mcaframe.modules.can.board import SimulatedBoards
from mcaframe.modules.can.driver import JointDriver
from mcaframe.modules.can.spec import JointSpec

BOARD_PERIOD = 0.0025
_channel_numbers = itertools.count(1)


class SubsystemDriver(JointDriver):
    """A JointDriver whose own simulated boards tick every `board_period` seconds.

    Only the simulated-time case differs from JointDriver: with `board_timing="step"` on the
    virtual interface the boards are created here (with the chosen tick) at start() and
    closed at stop(); hardware and threaded boards are JointDriver's business unchanged.
    """

    def __init__(self, name: str, joints: list[JointSpec], *, board_period: float = BOARD_PERIOD,
                 **options):
        self.board_period = float(board_period)
        self._simulate_here = (
            options.get("interface", "virtual") == "virtual" and "bus" not in options
            and options.get("boards", "auto") == "auto"
            and options.get("board_timing", "step") == "step"
        )
        if self._simulate_here:
            options["boards"] = None  # JointDriver must not create its own 1 kHz set
        super().__init__(name, joints, **options)

    def start(self) -> None:
        if self._simulate_here:
            self.boards = SimulatedBoards(
                self.joints, interface="virtual", channel=self.bus_config["channel"],
                period=self.board_period, heartbeat_timeout=max(0.05, 5 * self.time.period),
            )
        super().start()

    def stop(self) -> None:
        boards = self.boards if self._simulate_here else None
        super().stop()
        if boards is not None:
            boards.close()
            self.boards = None


def joint_driver(subsystem: str, joints: list[JointSpec], driver_options: dict | None = None,
                 name: str = "driver") -> JointDriver:
    options = dict(driver_options or {})
    channels = options.pop("channels", None) or {}
    if subsystem in channels:
        options["channel"] = channels[subsystem]
    if options.get("interface", "virtual") == "virtual" and not options.get("channel") \
            and "bus" not in options:
        options["channel"] = f"armar-{subsystem}-{next(_channel_numbers)}"
    return SubsystemDriver(name, joints, **options)
