"""A robot description loaded through pinocchio, with the name lookups kinematics modules need.

pinocchio's Model/Data split is kept on purpose: `RobotModel` is the immutable description that
many modules share; each module owns a `KinematicState` (its own pinocchio Data and
configuration vector), so no module's computation disturbs another's.

The mobile base is a planar root joint (x, y, theta) built as a composite of two prismatic
joints and one revolute joint, so that its configuration and velocity indices coincide
(pinocchio's JointModelPlanar stores theta as cos/sin) and world-frame kinematics of a wheeled
robot come out of the same model.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from mcaframe.errors import MCAFrameError

BASE_JOINT = "base"
BASE_COORDINATES = ("base_x", "base_y", "base_theta")


class KinematicsError(MCAFrameError):
    """A robot model, joint or frame name, or kinematic request is invalid."""


class RobotModel:
    """Immutable robot description: pinocchio Model plus joint/frame name maps and limits."""

    def __init__(self, model: pin.Model, source: str = "<model>", planar_base: bool = False):
        self.model = model
        self.source = source
        self.planar_base = planar_base
        first = 2 if planar_base else 1
        names = tuple(model.names[i] for i in range(first, model.njoints))
        self.joint_names: tuple[str, ...] = names
        self._joint_ids = {model.names[i]: i for i in range(1, model.njoints)}
        self.dof = sum(model.nvs[i] for i in range(first, model.njoints))

    @classmethod
    def from_urdf(cls, path: str | Path, planar_base: bool = True) -> RobotModel:
        """Load a URDF from disk (never from the network); optionally under a planar base joint."""
        path = Path(path)
        if not path.is_file():
            raise KinematicsError(f"robot model file not found: '{path}'")
        try:
            if planar_base:
                root = pin.JointModelComposite(3)
                root.addJoint(pin.JointModelPX())
                root.addJoint(pin.JointModelPY())
                root.addJoint(pin.JointModelRZ())
                model = pin.buildModelFromUrdf(str(path), root, BASE_JOINT)
            else:
                model = pin.buildModelFromUrdf(str(path))
        except (ValueError, RuntimeError) as error:
            raise KinematicsError(f"cannot parse robot model '{path}': {error}") from error
        return cls(model, source=str(path), planar_base=planar_base)

    # name lookups -------------------------------------------------------------------------
    def joint_id(self, name: str) -> int:
        try:
            return self._joint_ids[name]
        except KeyError:
            raise KinematicsError(
                f"joint '{name}' not in robot model '{self.source}' "
                f"(joints: {', '.join(self.joint_names)})"
            ) from None

    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise KinematicsError(f"frame '{name}' not in robot model '{self.source}'")
        return self.model.getFrameId(name)

    def q_indices(self, joints: Sequence[str]) -> np.ndarray:
        """Configuration indices of one-coordinate (revolute/prismatic) joints.

        Continuous joints store cos/sin, so q and v indices differ after them: use
        `v_indices` for Jacobian columns.
        """
        out = []
        for name in joints:
            jid = self.joint_id(name)
            if self.model.nqs[jid] != 1:
                raise KinematicsError(
                    f"joint '{name}' of '{self.source}' has {self.model.nqs[jid]} configuration "
                    "coordinates; only revolute/prismatic joints can be driven by this module"
                )
            out.append(self.model.idx_qs[jid])
        return np.array(out, dtype=np.intp)

    def limits(self, joints: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper position limits of the named one-coordinate joints."""
        idx = self.q_indices(joints)
        return self.model.lowerPositionLimit[idx].copy(), self.model.upperPositionLimit[idx].copy()

    def v_indices(self, joints: Sequence[str]) -> np.ndarray:
        return np.array([self.model.idx_vs[self.joint_id(n)] for n in joints], dtype=np.intp)

    def chain_reach(self, first_joint: str, tip_frame: str) -> float:
        """Upper bound of the distance from `first_joint`'s origin to `tip_frame` (sum of links)."""
        model = self.model
        first = self.joint_id(first_joint)
        frame = model.frames[self.frame_id(tip_frame)]
        total = float(np.linalg.norm(frame.placement.translation))
        jid = frame.parentJoint
        while jid != first:
            if jid == 0:
                raise KinematicsError(f"frame '{tip_frame}' is not below joint '{first_joint}'")
            total += float(np.linalg.norm(model.jointPlacements[jid].translation))
            jid = model.parents[jid]
        return total

    def support_joints(self, frames: Sequence[str]) -> tuple[str, ...]:
        """Joints (base excluded) that move any of `frames`, in model order."""
        model = self.model
        wanted: set[int] = set()
        for frame in frames:
            jid = model.frames[self.frame_id(frame)].parentJoint
            wanted.update(int(j) for j in model.supports[jid])
        first = 2 if self.planar_base else 1
        return tuple(model.names[j] for j in sorted(wanted) if j >= first)

    def configuration_elements(self, frames: Sequence[str]) -> tuple[str, ...]:
        """Sensor-input element names a module needs to place `frames`: q_<joint>..., base."""
        names = tuple(f"q_{j}" for j in self.support_joints(frames))
        return names + (BASE_COORDINATES if self.planar_base else ())

    def new_state(self) -> KinematicState:
        return KinematicState(self)


class ConfigurationInput:
    """Copies q_<joint> and base_x/base_y/base_theta elements of a vector into a state's q.

    Built once from element names; each load is one gather-scatter, not a loop in Python.
    """

    def __init__(self, robot: RobotModel, element_names: Sequence[str]):
        src, dst = [], []
        for k, name in enumerate(element_names):
            if name in BASE_COORDINATES and robot.planar_base:
                src.append(k)
                dst.append(BASE_COORDINATES.index(name))
            elif name.startswith("q_"):
                joint = name[2:]
                jid = robot.joint_id(joint)
                if robot.model.nqs[jid] != 1:
                    raise KinematicsError(
                        f"element '{name}': joint '{joint}' is not a one-coordinate joint"
                    )
                src.append(k)
                dst.append(robot.model.idx_qs[jid])
        self.src = np.array(src, dtype=np.intp)
        self.dst = np.array(dst, dtype=np.intp)

    def load(self, vector: np.ndarray, state: KinematicState) -> None:
        state.q[self.dst] = vector[self.src]


class KinematicState:
    """Mutable per-module kinematic state: configuration vector and pinocchio Data."""

    def __init__(self, robot: RobotModel):
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.q = pin.neutral(robot.model)

    def set_base(self, x: float, y: float, theta: float) -> None:
        if not self.robot.planar_base:
            raise KinematicsError(f"robot model '{self.robot.source}' has no planar base joint")
        self.q[0] = x
        self.q[1] = y
        self.q[2] = theta

    def set_joint(self, name: str, value: float) -> None:
        """Set one joint by name; continuous joints (cos/sin coordinates) take an angle too."""
        jid = self.robot.joint_id(name)
        i = self.model.idx_qs[jid]
        if self.model.nqs[jid] == 1:
            self.q[i] = value
        elif self.model.nqs[jid] == 2 and self.model.nvs[jid] == 1:
            self.q[i] = math.cos(value)
            self.q[i + 1] = math.sin(value)
        else:
            raise KinematicsError(f"joint '{name}' has no single angle to set")

    def update(self) -> None:
        """Placements of every joint and frame for the current configuration."""
        pin.framesForwardKinematics(self.model, self.data, self.q)

    def placement(self, frame_id: int) -> pin.SE3:
        return self.data.oMf[frame_id]

    def frame_jacobian(self, frame_id: int) -> np.ndarray:
        """6 x nv Jacobian (linear; angular) of the frame, world-aligned axes at the frame origin.

        Also refreshes the frame's placement, so one call serves an IK iteration.
        """
        jac = pin.computeFrameJacobian(
            self.model, self.data, self.q, frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        pin.updateFramePlacement(self.model, self.data, frame_id)
        return jac

    def compute_jacobians(self) -> None:
        """Joint placements and joint Jacobians for the current q (one pass for many frames)."""
        pin.computeJointJacobians(self.model, self.data, self.q)

    def frame_jacobian_cached(self, frame_id: int) -> np.ndarray:
        """Frame Jacobian from the last `compute_jacobians()`; also refreshes its placement."""
        pin.updateFramePlacement(self.model, self.data, frame_id)
        return pin.getFrameJacobian(self.model, self.data, frame_id, pin.LOCAL_WORLD_ALIGNED)


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return pin.rpy.rpyToMatrix(roll, pitch, yaw)


def matrix_to_rpy(rotation: np.ndarray) -> np.ndarray:
    return pin.rpy.matrixToRpy(rotation)
