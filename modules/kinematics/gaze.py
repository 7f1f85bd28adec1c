"""Head gaze: pan/tilt angles that point a camera axis at a 3D point, within joint limits.

Solved generically (any two joints, any camera frame and axis) by a few Gauss-Newton steps on
the pointing error, so it also handles cameras mounted off the joint axes and heads on a
moving torso and platform. Warm-started from the previous solution it converges in one or two
iterations per cycle while the target moves smoothly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .robot_model import KinematicState, RobotModel


@dataclass(frozen=True)
class GazeResult:
    q: np.ndarray  # pan, tilt
    error: float  # rad between the camera axis and the direction to the target
    within_limits: bool  # False: the target is outside the head's range (angles clamped)


class GazeSolver:
    """Pointing solver for a pan/tilt head; works on a caller's `KinematicState`."""

    def __init__(
        self,
        robot: RobotModel,
        joints: Sequence[str],
        camera_frame: str,
        axis: Sequence[float] = (1.0, 0.0, 0.0),
        *,
        tolerance: float = math.radians(0.05),
        max_iterations: int = 8,
        damping: float = 1e-3,
    ):
        self.robot = robot
        self.joints = tuple(joints)
        self.camera_id = robot.frame_id(camera_frame)
        self.qi = robot.q_indices(self.joints)
        self.vi = robot.v_indices(self.joints)
        self.lower, self.upper = robot.limits(self.joints)
        axis = np.asarray(axis, dtype=float)
        self.axis = axis / np.linalg.norm(axis)
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self._damp = damping * damping * np.eye(len(self.joints))

    def error(self, state: KinematicState, target: np.ndarray) -> float:
        """Angle between the camera axis and the line of sight to `target` (state updated)."""
        state.update()
        cam = state.data.oMf[self.camera_id]
        return _angle(cam.rotation @ self.axis, target - cam.translation)

    def solve(self, state: KinematicState, target: np.ndarray, max_iterations=None) -> GazeResult:
        """Updates state.q for the head joints; other joints (torso, base) are taken as given."""
        model, data = state.model, state.data
        qi = self.qi
        clamped = False
        err = math.pi
        for _ in range(self.max_iterations if max_iterations is None else max_iterations):
            full = pin.computeFrameJacobian(
                model, data, state.q, self.camera_id, pin.LOCAL_WORLD_ALIGNED
            )
            pin.updateFramePlacement(model, data, self.camera_id)
            cam = data.oMf[self.camera_id]
            a = cam.rotation @ self.axis
            d = target - cam.translation
            dist = math.sqrt(d @ d)
            if dist < 1e-9:
                break
            d = d / dist
            err = _angle(a, d)
            if err <= self.tolerance:
                break
            # rotation that turns a onto d, plus the sight line swinging as the camera moves
            skew_d = pin.skew(d)
            omega = skew_d @ a  # d x a
            omega *= -err / max(math.sqrt(omega @ omega), 1e-12)  # turns a onto d
            # the sight line also turns when the camera moves: its angular rate is -(d x v)/r,
            # so the relative rate to drive is J_w dq + (d x J_v dq)/r
            jac = full[:, self.vi]
            jw_eff = jac[3:] + (skew_d @ jac[:3]) / dist
            dq = np.linalg.solve(jw_eff.T @ jw_eff + self._damp, jw_eff.T @ omega)
            q = state.q[qi]
            new = np.minimum(np.maximum(q + dq, self.lower), self.upper)
            clamped = bool(np.any(new != q + dq))
            state.q[qi] = new
            if clamped and np.allclose(new, q):
                break
        else:
            err = self.error(state, target)
        if clamped:
            err = self.error(state, target)
        return GazeResult(state.q[qi].copy(), err, not clamped or err <= self.tolerance)


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    c = pin.skew(a) @ b
    return math.atan2(math.sqrt(c @ c), float(a @ b))
