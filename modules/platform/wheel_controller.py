"""WheelController: body velocity commands to wheel angle setpoints for a CAN JointDriver,
and the wheels' measured angles for odometry.

Integrates the differential-drive wheel rates into position setpoints (the boards run position
loops), and keeps each setpoint within `max_lead` of the wheel's angle so that a board that
lags (or brakes) never builds up a long catch-up run. Enables the boards once both wheels have
reported; holds on a driver fault.

Wheel angles: a STATE frame carries positions within +-8.39 rad, but wheels turn on. Beyond
`state_range` the angle is reconstructed from the board's documented position loop
(velocity = position_gain * (setpoint - position), the setpoint being the one the board
followed when it replied): angle = setpoint - velocity / position_gain. That is absolute, so
it does not drift like an integral of sampled velocities would (those are taken at the low
point of each cycle's setpoint step and under-read the motion by ~10 %).

Elements: ci `cmd_v, cmd_omega, disable`; si `q_/dq_/stale_` of both wheels, `fault`;
co `q_<left>, q_<right>, enable`; so `angle_<left>, angle_<right>` (rad, unbounded).
"""

from __future__ import annotations

from mcaframe import Module, Parameter

from .diff_drive import DiffDrive


class WheelController(Module):
    max_lead = Parameter(0.4, range=(0.01, 10.0),
                         doc="largest setpoint lead over the wheel's angle, rad")
    angle_limit = Parameter(2000.0, range=(10.0, 2100.0),
                            doc="|setpoint| bound, rad (the SETPOINT frame carries +-2147)")
    state_range = Parameter(8.3, range=(0.1, 8.38),
                            doc="|measured angle| up to which STATE positions are used as is")

    def __init__(self, name: str, drive: DiffDrive, left: str, right: str,
                 position_gain: float = 30.0, **parameter_values):
        self.drive = drive
        self.position_gain = float(position_gain)
        super().__init__(
            name,
            sensor_inputs=(f"q_{left}", f"q_{right}", f"dq_{left}", f"dq_{right}",
                           f"stale_{left}", f"stale_{right}", "fault"),
            sensor_outputs=(f"angle_{left}", f"angle_{right}"),
            controller_inputs=("cmd_v", "cmd_omega", "disable"),
            controller_outputs=(f"q_{left}", f"q_{right}", "enable"),
            **parameter_values,
        )
        self.reset()

    def reset(self) -> None:
        self._ready = False
        self._setpoint = [0.0, 0.0]
        self._followed = [0.0, 0.0]  # setpoint the boards answered in the latest replies
        self._sent = [0.0, 0.0]
        self._angle = [0.0, 0.0]

    def sense(self) -> None:
        si, so = self.si, self.so
        limit = self.state_range
        for k in range(2):
            if si[4 + k] > 0.5:
                continue  # no fresh reply: keep the last angle
            q = float(si[k])
            if -limit < q < limit or not self._ready:
                self._angle[k] = q
            else:
                self._angle[k] = self._followed[k] - float(si[2 + k]) / self.position_gain
        # replies read now answered the previous setpoint; the board had followed the one before
        self._followed = list(self._sent)
        so[0], so[1] = self._angle

    def control(self) -> None:
        si, ci, co = self.si, self.ci, self.co
        if not self._ready:
            if si[4] > 0.5 or si[5] > 0.5:
                co[0], co[1], co[2] = si[0], si[1], 0.0
                return
            self._setpoint = [float(si[0]), float(si[1])]
            self._sent = list(self._setpoint)
            self._followed = list(self._setpoint)
            self._ready = True
        dt = self.time.dt if self.time.dt > 0 else 0.01
        if si[6] > 0.5:
            rates = (0.0, 0.0)
            self._setpoint = list(self._angle)
        else:
            rates = self.drive.wheel_rates(float(ci[0]), float(ci[1]))
        lead, bound = self.max_lead, self.angle_limit
        for k in range(2):
            sp = self._setpoint[k] + rates[k] * dt
            angle = self._angle[k]
            sp = min(max(sp, angle - lead), angle + lead)
            self._setpoint[k] = min(max(sp, -bound), bound)
        self._sent = list(self._setpoint)
        co[0], co[1] = self._setpoint
        co[2] = 0.0 if ci[2] > 0.5 else 1.0
