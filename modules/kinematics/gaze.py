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
    error: float  # rad between camera axis and target direction, before the last step
    within_limits: bool  # False: the target is outside the head's range (angles clamped)


class GazeSolver:
    """Pointing solver for a pan/tilt head; works on a caller's `KinematicState`."""

    NEWTON_RANGE = math.radians(1.0)  # below this error one more step is enough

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
        """Updates state.q for the head joints; other joints (torso, base) are taken as given.

        Each iteration is one frame Jacobian plus scalar arithmetic on 3-vectors and a 2x2
        system: numpy's per-call overhead would cost more than the math.
        """
        model, data = state.model, state.data
        qi, vi = self.qi, self.vi
        i0, i1 = int(qi[0]), int(qi[1])
        c0, c1 = int(vi[0]), int(vi[1])
        lo0, lo1 = float(self.lower[0]), float(self.lower[1])
        hi0, hi1 = float(self.upper[0]), float(self.upper[1])
        ax, ay, az = (float(v) for v in self.axis)
        tx, ty, tz = (float(v) for v in target)
        lam = float(self._damp[0, 0])
        q = state.q
        clamped = False
        err = math.pi
        iterations = self.max_iterations if max_iterations is None else max_iterations
        for _ in range(iterations):
            full = pin.computeFrameJacobian(model, data, q, self.camera_id,
                                            pin.LOCAL_WORLD_ALIGNED)
            cam = pin.updateFramePlacement(model, data, self.camera_id)
            r = cam.rotation.tolist()
            p = cam.translation.tolist()
            a = (r[0][0] * ax + r[0][1] * ay + r[0][2] * az,
                 r[1][0] * ax + r[1][1] * ay + r[1][2] * az,
                 r[2][0] * ax + r[2][1] * ay + r[2][2] * az)
            dx, dy, dz = tx - p[0], ty - p[1], tz - p[2]
            dist = math.sqrt(dx * dx + dy * dy + dz * dz)
            if dist < 1e-9:
                break
            dx, dy, dz = dx / dist, dy / dist, dz / dist
            # w = a x d: the rotation turning a onto d, scaled to the angle between them
            wx, wy, wz = a[1] * dz - a[2] * dy, a[2] * dx - a[0] * dz, a[0] * dy - a[1] * dx
            sin_err = math.sqrt(wx * wx + wy * wy + wz * wz)
            err = math.atan2(sin_err, a[0] * dx + a[1] * dy + a[2] * dz)
            if err <= self.tolerance:
                break
            scale = err / max(sin_err, 1e-12)
            wx, wy, wz = wx * scale, wy * scale, wz * scale
            # the sight line turns too when the camera moves: its rate is -(d x v)/dist, so
            # the relative rate to drive is J_w dq + (d x J_v dq)/dist
            j = full[:, [c0, c1]].tolist()
            cols = []
            for k in range(2):
                vx, vy, vz = j[0][k], j[1][k], j[2][k]
                cols.append((j[3][k] + (dy * vz - dz * vy) / dist,
                             j[4][k] + (dz * vx - dx * vz) / dist,
                             j[5][k] + (dx * vy - dy * vx) / dist))
            (e0, e1) = cols
            m00 = e0[0] * e0[0] + e0[1] * e0[1] + e0[2] * e0[2] + lam
            m01 = e0[0] * e1[0] + e0[1] * e1[1] + e0[2] * e1[2]
            m11 = e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2] + lam
            b0 = e0[0] * wx + e0[1] * wy + e0[2] * wz
            b1 = e1[0] * wx + e1[1] * wy + e1[2] * wz
            det = m00 * m11 - m01 * m01
            dq0 = (m11 * b0 - m01 * b1) / det
            dq1 = (m00 * b1 - m01 * b0) / det
            old0, old1 = float(q[i0]), float(q[i1])
            new0 = min(max(old0 + dq0, lo0), hi0)
            new1 = min(max(old1 + dq1, lo1), hi1)
            clamped = new0 != old0 + dq0 or new1 != old1 + dq1
            q[i0], q[i1] = new0, new1
            if clamped and new0 == old0 and new1 == old1:
                break
            if err < self.NEWTON_RANGE:
                break  # Gauss-Newton from this close leaves an error of order err^2
        # err is the error before the last step (an upper bound while converging); callers
        # that need the exact final error measure it (GazeController does, from the joints)
        return GazeResult(state.q[qi].copy(), err, not clamped or err <= self.tolerance)


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    c = pin.skew(a) @ b
    return math.atan2(math.sqrt(c @ c), float(a @ b))
