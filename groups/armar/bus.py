"""One CAN JointDriver per subsystem bus, as on ARMAR, with simulated boards by default.

`driver_options` are JointDriver keyword arguments shared by every subsystem, plus
`channels` ({subsystem: channel}) for hardware: one bus per subsystem, e.g. can0..can4.
Simulated boards tick every `board_period` = 2.5 ms of simulated time by default (four ticks
per 10 ms cycle keep the joints' position and velocity loops stable and cost a quarter of a
1 kHz board simulation); pass board_period=0.001 for 1 kHz. Without an interface (or with
"virtual") each subsystem gets its own virtual channel, so two robots in one process never
hear each other.
"""

from __future__ import annotations

import itertools

from mcaframe.modules.can.driver import JointDriver
from mcaframe.modules.can.spec import JointSpec

BOARD_PERIOD = 0.0025
_channel_numbers = itertools.count(1)


def joint_driver(subsystem: str, joints: list[JointSpec], driver_options: dict | None = None,
                 name: str = "driver") -> JointDriver:
    options = dict(driver_options or {})
    channels = options.pop("channels", None) or {}
    if subsystem in channels:
        options["channel"] = channels[subsystem]
    if options.get("interface", "virtual") == "virtual" and not options.get("channel") \
            and "bus" not in options:
        options["channel"] = f"armar-{subsystem}-{next(_channel_numbers)}"
    options.setdefault("board_period", BOARD_PERIOD)
    return JointDriver(name, joints, **options)
