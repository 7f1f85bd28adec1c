"""WheelController: body velocity commands to wheel angle setpoints for a CAN JointDriver.

Integrates the differential-drive wheel rates into position setpoints (the boards run position
loops), and keeps each setpoint within `max_lead` of the wheel's estimated angle so that a
board that lags (or brakes) never builds up a long catch-up run. Enables the boards once both
wheels have reported; holds on a driver fault.

Elements: ci `cmd_v, cmd_omega, disable`; si `q_/dq_/stale_` of both wheels, `fault`;
co `q_<left>, q_<right>, enable`.
"""

from __future__ import annotations

from mcaframe import Module, Parameter

from .diff_drive import DiffDrive


class WheelController(Module):
    max_lead = Parameter(0.3, range=(0.01, 10.0),
                         doc="largest setpoint lead over the estimated wheel angle, rad")
    angle_limit = Parameter(2000.0, range=(10.0, 2100.0),
                            doc="|setpoint| bound, rad (the SETPOINT frame carries +-2147)")

    def __init__(self, name: str, drive: DiffDrive, left: str, right: str, **parameter_values):
        self.drive = drive
        super().__init__(
            name,
            sensor_inputs=(f"q_{left}", f"q_{right}", f"dq_{left}", f"dq_{right}",
                           f"stale_{left}", f"stale_{right}", "fault"),
            controller_inputs=("cmd_v", "cmd_omega", "disable"),
            controller_outputs=(f"q_{left}", f"q_{right}", "enable"),
            **parameter_values,
        )
        self._init_run_state()

    def _init_run_state(self) -> None:
        self._ready = False
        self._setpoint = [0.0, 0.0]
        self._estimate = [0.0, 0.0]

    def start(self) -> None:
        self._init_run_state()

    def reset(self) -> None:
        self._init_run_state()

    def sense(self) -> None:
        if self._ready:
            si = self.si
            dt = self.time.dt
            self._estimate[0] += float(si[2]) * dt
            self._estimate[1] += float(si[3]) * dt

    def control(self) -> None:
        si, ci, co = self.si, self.ci, self.co
        if not self._ready:
            if si[4] > 0.5 or si[5] > 0.5:
                co[0], co[1], co[2] = si[0], si[1], 0.0
                return
            self._setpoint = [float(si[0]), float(si[1])]
            self._estimate = list(self._setpoint)
            self._ready = True
        dt = self.time.dt if self.time.dt > 0 else 0.01
        if si[6] > 0.5:
            rates = (0.0, 0.0)
            self._setpoint = list(self._estimate)
        else:
            rates = self.drive.wheel_rates(float(ci[0]), float(ci[1]))
        lead, bound = self.max_lead, self.angle_limit
        for k in range(2):
            sp = self._setpoint[k] + rates[k] * dt
            est = self._estimate[k]
            sp = min(max(sp, est - lead), est + lead)
            self._setpoint[k] = min(max(sp, -bound), bound)
        co[0], co[1] = self._setpoint
        co[2] = 0.0 if ci[2] > 0.5 else 1.0
