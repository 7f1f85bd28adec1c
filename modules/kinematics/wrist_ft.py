"""Wrist force/torque sensing, simulated: what a 6-axis F/T sensor between forearm and hand
would measure, from the world's contact model.

The sensor reports the wrench the hand and whatever it holds or touches exert on it, in the
sensor frame, minus the hand's own weight (a real ATI sensor is tared with the hand mounted).
Contributions:
  * an external wrench at the tool centre point given by the world simulation as sensor
    inputs `ext_fx ... ext_tz` (world frame, torque about the TCP);
  * a held payload of mass `payload_mass` (kg) at the TCP (gravity);
  * contact models evaluated here from the TCP pose and velocity (e.g. `SurfaceContact`, a
    table top the hand presses on), for worlds that do not compute contacts themselves.
Gaussian noise with a fixed seed keeps runs repeatable.

Sensor outputs: `fx, fy, fz` (N), `tx, ty, tz` (Nm) in the sensor frame, `force` (|f|, N).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from mcaframe import Module, Parameter

from .robot_model import ConfigurationInput, RobotModel

GRAVITY = 9.81
EXTERNAL_WRENCH = ("ext_fx", "ext_fy", "ext_fz", "ext_tx", "ext_ty", "ext_tz")
FT_ELEMENTS = ("fx", "fy", "fz", "tx", "ty", "tz", "force")


@dataclass(frozen=True)
class SurfaceContact:
    """A horizontal rigid surface (table top) at `height` over a rectangle, as a spring-damper.

    Force on the hand (world frame) when the TCP is below the surface inside the rectangle.
    """

    height: float
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    stiffness: float = 5000.0  # N/m
    damping: float = 50.0  # N s/m

    def force(self, position: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        x, y, z = position
        depth = self.height - z
        inside = self.x_range[0] <= x <= self.x_range[1] and self.y_range[0] <= y <= self.y_range[1]
        if depth <= 0.0 or not inside:
            return np.zeros(3)
        fz = self.stiffness * depth - self.damping * velocity[2]
        return np.array([0.0, 0.0, max(fz, 0.0)])


class WristForceTorque(Module):
    noise_force = Parameter(0.0, range=(0.0, 10.0), doc="force noise std. dev., N")
    noise_torque = Parameter(0.0, range=(0.0, 1.0), doc="torque noise std. dev., Nm")

    def __init__(
        self,
        name: str,
        robot: RobotModel,
        sensor_frame: str,
        tcp_frame: str,
        *,
        contacts: Sequence[SurfaceContact] = (),
        seed: int = 0,
        **parameter_values,
    ):
        config = robot.configuration_elements([tcp_frame])
        super().__init__(
            name,
            sensor_inputs=config + EXTERNAL_WRENCH + ("payload_mass",),
            sensor_outputs=FT_ELEMENTS,
            **parameter_values,
        )
        self.robot = robot
        self.sensor_id = robot.frame_id(sensor_frame)
        self.tcp_id = robot.frame_id(tcp_frame)
        self.contacts = tuple(contacts)
        self._input = ConfigurationInput(robot, config)
        self._n_config = len(config)
        self.kin = robot.new_state()
        self._rng = np.random.default_rng(seed)
        self._last_tcp: np.ndarray | None = None
        self._reading = False

    def reset(self) -> None:
        self._last_tcp = None
        self._reading = False
        self._changed_snapshots.pop("si", None)

    def sense(self) -> None:
        si = self.si
        quiet = self.noise_force == 0.0 and self.noise_torque == 0.0
        if not self.contacts and quiet:
            k = self._n_config
            # nothing held or touched: a tared sensor reads zero (any() of a list: no numpy call)
            if not any(si[k:k + 7].tolist()):
                if self._reading:
                    self.so[:] = 0.0
                    self._reading = False
                    self._changed_snapshots.pop("si", None)  # recompute on the next load
                return
            if not self.changed("si"):
                return  # same joints, same external wrench: the same reading
        self._reading = True
        st = self.kin
        self._input.load(si, st)
        pin.forwardKinematics(st.model, st.data, st.q)
        sensor = pin.updateFramePlacement(st.model, st.data, self.sensor_id)
        tcp = pin.updateFramePlacement(st.model, st.data, self.tcp_id).translation.copy()
        k = self._n_config
        force = si[k:k + 3].copy()
        torque = si[k + 3:k + 6].copy()
        force[2] -= GRAVITY * si[k + 6]
        if self.contacts:
            dt = self.time.dt if self.time.dt > 0 else 0.01
            velocity = np.zeros(3) if self._last_tcp is None else (tcp - self._last_tcp) / dt
            for contact in self.contacts:
                force += contact.force(tcp, velocity)
        self._last_tcp = tcp
        # wrench about the sensor origin, then into the sensor frame
        torque_s = torque + pin.skew(tcp - sensor.translation) @ force
        rt = sensor.rotation.T
        so = self.so
        so[0:3] = rt @ force
        so[3:6] = rt @ torque_s
        if self.noise_force > 0.0:
            so[0:3] += self.noise_force * self._rng.standard_normal(3)
        if self.noise_torque > 0.0:
            so[3:6] += self.noise_torque * self._rng.standard_normal(3)
        so[6] = float(np.linalg.norm(so[0:3]))
