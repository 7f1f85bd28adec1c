"""HandController: a Cartesian hand target in, joint position commands for one arm out.

Three modes (controller input `target_mode`):
  0 HOLD   keep the current commanded posture;
  1 MOVE   point-to-point: first check the target with a full IK search (spread over cycles, so
           a cycle stays short), then move the hand along a straight-line minimum-jerk path
           tracked by damped-least-squares steps; an unreachable target is reported at once
           and the arm does not move;
  2 TRACK  follow a target that changes every cycle (object-level controllers, mimicking),
           a few DLS steps per cycle, joint speed capped.
Targets are world-frame poses (the planar base pose is a sensor input) unless the parameter
`world_frame` is off, then they are in the platform frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from enum import IntEnum

import numpy as np
import pinocchio as pin

from mcaframe import Module, Parameter
from mcaframe.modules.motion.cartesian import CartesianSegment
from mcaframe.modules.motion.min_jerk import MinJerkSegment, plan_min_jerk
from mcaframe.modules.small_vectors import all_finite, same_values

from .dls_ik import DlsIkSolver, IkStatus
from .forward_kinematics import forget_si, pose_elements, si_changed, write_pose
from .robot_model import ConfigurationInput, RobotModel, rpy_to_matrix

TARGET_ELEMENTS = (
    "target_x", "target_y", "target_z", "target_roll", "target_pitch", "target_yaw",
    "target_orient", "target_mode",
)
STATUS_ELEMENTS = ("status", "reached", "position_error", "orientation_error")




class HandMode(IntEnum):
    HOLD = 0
    MOVE = 1
    TRACK = 2


_MODES = (HandMode.HOLD, HandMode.MOVE, HandMode.TRACK)  # HandMode(k) without Enum's call


class HandStatus(IntEnum):
    IDLE = 0  # holding, no target
    PLANNING = 1  # checking that the target is reachable
    MOVING = 2  # on the way
    REACHED = 3  # measured hand within reach_tolerance of the target
    TRACKING = 4  # following a streamed target
    UNREACHABLE = -1  # no joint configuration within limits reaches the target


class HandController(Module):
    """Cartesian control of one arm by damped least squares, with explicit reachability."""

    v_max = Parameter(0.25, range=(0.01, 2.0), doc="hand speed limit of MOVE paths, m/s")
    a_max = Parameter(0.5, range=(0.01, 10.0), doc="hand acceleration limit, m/s^2")
    w_max = Parameter(1.0, range=(0.01, 10.0), doc="hand turn-rate limit, rad/s")
    dw_max = Parameter(2.0, range=(0.01, 50.0), doc="hand angular acceleration limit, rad/s^2")
    joint_speed = Parameter(1.5, range=(0.01, 10.0),
                            doc="cap on commanded joint speed (rad/s): keeps TRACK smooth")
    plan_iterations = Parameter(3, range=(1, 200),
                                doc="IK iterations per cycle while checking reachability")
    track_iterations = Parameter(1, range=(1, 20), doc="DLS steps per cycle while moving")
    reach_tolerance = Parameter(0.01, range=(1e-4, 0.5),
                                doc="measured hand error (m) under which a MOVE is reached")
    world_frame = Parameter(True, doc="targets in the world frame; off: in the platform frame")

    def __init__(
        self,
        name: str,
        robot: RobotModel,
        joints: Sequence[str],
        tip_frame: str,
        *,
        posture: Sequence[float] | None = None,
        elbow_frame: str | None = None,
        elbow_low_gain: float = 0.0,
        posture_gain: float = 0.03,
        **parameter_values,
    ):
        self.robot = robot
        self.joints = tuple(joints)
        inputs = robot.configuration_elements([tip_frame])
        super().__init__(
            name,
            sensor_inputs=inputs,
            sensor_outputs=list(STATUS_ELEMENTS) + pose_elements("hand"),
            controller_inputs=TARGET_ELEMENTS,
            controller_outputs=[f"q_{j}" for j in self.joints],
            **parameter_values,
        )
        self.solver = DlsIkSolver(
            robot, self.joints, tip_frame, posture=posture, elbow_frame=elbow_frame,
            elbow_low_gain=elbow_low_gain, posture_gain=posture_gain,
        )
        self._input = ConfigurationInput(robot, inputs)
        self.measured = robot.new_state()
        self.command = robot.new_state()
        self._search_state = robot.new_state()  # every reachability search works in this one
        self._arm_q = self.solver.qi
        self._arm = self.solver.q_index  # the same joints as a slice when consecutive
        context = np.ones(robot.model.nq, dtype=bool)
        context[self._arm_q] = False
        self._context_q = np.flatnonzero(context)
        self.reset()

    def reset(self) -> None:
        self._tip: pin.SE3 | None = None
        forget_si(self)
        self._initialized = False
        self._holding = False
        self._status = HandStatus.IDLE
        self._mode = HandMode.HOLD
        self._request: np.ndarray | None = None
        self._target_p = np.zeros(3)
        self._target_R: np.ndarray | None = None
        self._search = None
        self._segment: CartesianSegment | None = None
        self._joint_segment: MinJerkSegment | None = None
        self._solution: np.ndarray | None = None
        self._t0 = 0.0
        self._command_error = math.inf
        self._converged_context: np.ndarray | None = None

    # -- sense: where the hand is, how far from the target -----------------------------------
    def sense(self) -> None:
        m = self.measured
        so = self.so
        if si_changed(self) or self._tip is None:
            self._input.load(self.si, m)
            if not self.world_frame:
                m.q[0:3] = 0.0
            pin.forwardKinematics(m.model, m.data, m.q)
            self._tip = pin.SE3(pin.updateFramePlacement(m.model, m.data, self.solver.tip_id))
            write_pose(so, 4, self._tip)
        tip = self._tip
        pos_err = rot_err = 0.0
        if self._mode != HandMode.HOLD:
            d = self._target_p - tip.translation
            pos_err = math.sqrt(float(d @ d))
            if self._target_R is not None:
                rot_err = float(np.linalg.norm(pin.log3(self._target_R @ tip.rotation.T)))
        so[2] = pos_err
        so[3] = rot_err
        if self._status == HandStatus.MOVING and self._motion_done() \
                and pos_err <= self.reach_tolerance:
            self._status = HandStatus.REACHED
        so[0] = float(self._status)
        reached = self._status == HandStatus.REACHED or (
            self._status == HandStatus.TRACKING and pos_err <= self.reach_tolerance
        )
        so[1] = 1.0 if reached else 0.0

    def _motion_done(self) -> bool:
        t = self.time.now - self._t0
        if self._joint_segment is not None:
            return t >= self._joint_segment.duration
        return self._segment is not None and t >= self._segment.duration

    # -- control: plan, move, track ---------------------------------------------------------
    def control(self) -> None:
        cmd = self.command
        if not self._initialized:
            cmd.q[:] = self.measured.q
            self._initialized = True
        cmd.q[self._context_q] = self.measured.q[self._context_q]
        if not self.world_frame:
            cmd.q[0:3] = 0.0
        ci = self.ci
        request = ci[:7]
        if not all_finite(ci):  # no valid target (e.g. an object not seen): hold
            mode, request = HandMode.HOLD, np.zeros(7)
        else:
            mode = _MODES[min(max(int(round(ci[7])), 0), 2)]
        if mode != self._mode or self._request is None or not same_values(request, self._request):
            self._new_request(mode, request)
        if mode == HandMode.HOLD:
            if not self._holding:
                self.co[:] = cmd.q[self._arm]
                self._holding = True
            return  # the commanded posture stays as it is
        self._holding = False
        previous = cmd.q[self._arm].copy()
        if mode == HandMode.MOVE:
            self._move()
        else:
            self._track()
        self._cap_speed(previous)
        self.co[:] = cmd.q[self._arm]

    def _new_request(self, mode: HandMode, request: np.ndarray) -> None:
        self._mode = mode
        self._request = request.copy()
        self._target_p = request[:3].copy()
        self._target_R = rpy_to_matrix(*request[3:6]) if request[6] > 0.5 else None
        self._segment = self._joint_segment = None
        self._search = None
        self._command_error = math.inf
        self._converged_context = None
        if mode == HandMode.HOLD:
            self._status = HandStatus.IDLE
        elif mode == HandMode.MOVE:
            self._search = self.solver.search(self.command, self._target_p, self._target_R,
                                              scratch=self._search_state)
            self._status = HandStatus.PLANNING
        else:
            self._status = HandStatus.TRACKING

    def _move(self) -> None:
        if self._status == HandStatus.PLANNING:
            result = self._search.advance(self.plan_iterations)
            if result.status == IkStatus.UNREACHABLE:
                self._status = HandStatus.UNREACHABLE
                return
            if result.status != IkStatus.SOLVED:
                return
            self._solution = result.q
            cmd = self.command
            pin.forwardKinematics(cmd.model, cmd.data, cmd.q)
            start = pin.SE3(pin.updateFramePlacement(cmd.model, cmd.data, self.solver.tip_id))
            goal = pin.SE3(start.rotation if self._target_R is None else self._target_R,
                           self._target_p)
            self._segment = CartesianSegment(start, goal, v_max=self.v_max, a_max=self.a_max,
                                             w_max=self.w_max, dw_max=self.dw_max)
            self._t0 = self.time.now
            self._status = HandStatus.MOVING
            return
        if self._status not in (HandStatus.MOVING, HandStatus.REACHED):
            return
        t = self.time.now - self._t0
        if self._joint_segment is not None:
            q = self._joint_segment.position(t)
            self.command.q[self._arm] = q
            return
        if (self._command_error <= self.solver.position_tolerance
                and t >= self._segment.duration
                and same_values(self._converged_context, self.command.q[self._context_q])):
            return  # converged and neither torso nor base moved: nothing left to compute
        if self._target_R is None:
            p, R = self._segment.position(t), None
        else:
            p, R, _ = self._segment.sample(t)
        for _ in range(self.track_iterations):
            pos_err, rot_err = self.solver.step(self.command, p, R)
        if t >= self._segment.duration:
            self._command_error = pos_err
            self._converged_context = self.command.q[self._context_q].copy()
            if pos_err > 0.02:
                # the straight line ran into joint limits: finish in joint space instead
                q0 = self.command.q[self._arm].copy()
                speed = np.full(len(q0), 0.5 * self.joint_speed)
                self._joint_segment = plan_min_jerk(q0, self._solution, speed, 2.0 * speed)
                self._t0 = self.time.now

    def _track(self) -> None:
        # the shoulder is placed by torso and base only, the same in measured and command
        if not self.solver.within_reach(self.measured, self._target_p, placements_current=True):
            self._status = HandStatus.UNREACHABLE
            return
        self._status = HandStatus.TRACKING
        context = self.command.q[self._context_q]
        if (self._command_error <= self.solver.position_tolerance
                and self._converged_context is not None
                and same_values(self._converged_context, context)):
            return  # target, torso and base unchanged and already converged
        for _ in range(self.track_iterations):
            pos_err, _ = self.solver.step(self.command, self._target_p, self._target_R)
        self._command_error = pos_err
        self._converged_context = context

    def _cap_speed(self, previous: np.ndarray) -> None:
        dt = self.time.dt if self.time.dt > 0 else 0.01
        step = self.joint_speed * dt
        q = self.command.q[self._arm]
        self.command.q[self._arm] = np.minimum(np.maximum(q, previous - step), previous + step)
