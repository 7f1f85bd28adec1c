"""Damped-least-squares inverse kinematics for one redundant arm, joint limits respected.

Why damped least squares: it stays well behaved at and near singularities (a stretched arm),
where a plain pseudo-inverse explodes. Redundancy (7 joints, 6 task coordinates) is spent on a
null-space term that pulls the arm toward a relaxed posture and keeps the elbow low, which gives
human-like postures (Asfour and Dillmann, IROS 2003, describe the same goal in closed form).

Failure is explicit: a target farther than the chain can reach is rejected at once, and a target
the iteration cannot bring within tolerance from the current configuration and a few
deterministic restarts is reported UNREACHABLE, never silently approximated.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum

import eigenpy
import numpy as np
import pinocchio as pin

from .robot_model import KinematicsError, KinematicState, RobotModel

_max_reduce = np.maximum.reduce  # ndarray.max() without its Python-level wrapper


class IkStatus(IntEnum):
    RUNNING = 0
    SOLVED = 1
    UNREACHABLE = -1


@dataclass(frozen=True)
class IkResult:
    status: IkStatus
    q: np.ndarray  # joint values of the solver's joints, in their order
    position_error: float  # m
    orientation_error: float  # rad (0 when orientation is not constrained)
    iterations: int

    @property
    def success(self) -> bool:
        return self.status == IkStatus.SOLVED


class DlsIkSolver:
    """Immutable solver configuration for one chain; works on a caller's `KinematicState`."""

    def __init__(
        self,
        robot: RobotModel,
        joints: Sequence[str],
        tip_frame: str,
        *,
        damping: float = 0.01,
        max_step: float = 0.35,
        orientation_weight: float = 0.5,
        posture: Sequence[float] | None = None,
        posture_gain: float = 0.03,
        elbow_frame: str | None = None,
        elbow_low_gain: float = 0.0,
        position_tolerance: float = 5e-4,
        orientation_tolerance: float = math.radians(0.5),
        restarts: int = 12,
        seed: int = 7,
    ):
        self.robot = robot
        self.joints = tuple(joints)
        self.tip_frame = tip_frame
        self.tip_id = robot.frame_id(tip_frame)
        self.qi = robot.q_indices(self.joints)
        self.vi = robot.v_indices(self.joints)
        self.lower, self.upper = robot.limits(self.joints)
        self._lower_list, self._upper_list = self.lower.tolist(), self.upper.tolist()
        self.n = len(self.joints)
        self.damping = float(damping)
        self.max_step = float(max_step)
        self.orientation_weight = float(orientation_weight)
        middle = 0.5 * (self.lower + self.upper)
        self.posture = np.clip(
            np.asarray(posture, dtype=float) if posture is not None else middle,
            self.lower,
            self.upper,
        )
        if self.posture.shape != (self.n,):
            raise KinematicsError(
                f"IK posture for '{tip_frame}' has {self.posture.size} values, joints: {self.n}"
            )
        self.posture_gain = float(posture_gain)
        self.elbow_id = robot.frame_id(elbow_frame) if elbow_frame else None
        self.elbow_low_gain = float(elbow_low_gain)
        self.position_tolerance = float(position_tolerance)
        self.orientation_tolerance = float(orientation_tolerance)
        self.reach = robot.chain_reach(self.joints[0], tip_frame)
        self._first_joint = robot.joint_id(self.joints[0])
        self._row_weight = np.array([[1.0], [1.0], [1.0]] + [[self.orientation_weight]] * 3)
        self._err6 = np.zeros(6)
        # Jacobian columns: a slice (a view, no copy) when the joints are consecutive
        vi = self.vi
        consecutive = bool(np.all(np.diff(vi) == 1))
        self._columns = slice(int(vi[0]), int(vi[-1]) + 1) if consecutive else vi
        qi = self.qi
        # the joints' configuration entries: a slice (a view) when consecutive, else qi
        self.q_index = self._q_index = slice(int(qi[0]), int(qi[-1]) + 1) \
            if bool(np.all(np.diff(qi) == 1)) else qi
        self._damp6 = self.damping**2 * np.eye(6)
        self._damp3 = self.damping**2 * np.eye(3)
        rng = np.random.default_rng(seed)
        span = self.upper - self.lower
        self.seeds = [self.posture.copy()] + [
            self.lower + span * (0.1 + 0.8 * rng.random(self.n)) for _ in range(restarts)
        ]

    # one iteration -----------------------------------------------------------------------
    def step(
        self,
        state: KinematicState,
        target_p: np.ndarray,
        target_R: np.ndarray | None,
        *,
        null_space: bool = True,
    ) -> tuple[float, float]:
        """Move state.q one DLS step toward the target; returns the errors *before* the step.

        Written with few numpy calls: on small matrices each call costs microseconds of
        overhead, which dominates the arithmetic.
        """
        model, data = state.model, state.data
        full = pin.computeFrameJacobian(model, data, state.q, self.tip_id, pin.LOCAL_WORLD_ALIGNED)
        tip = pin.updateFramePlacement(model, data, self.tip_id)
        e_pos = target_p - tip.translation
        pos_err = math.sqrt(e_pos @ e_pos)
        cols = self._columns
        if target_R is not None:
            e_rot = pin.log3(target_R @ tip.rotation.T)
            rot_err = math.sqrt(e_rot @ e_rot)
            err = self._err6
            err[:3] = e_pos
            err[3:] = self.orientation_weight * e_rot
            jac = full[:, cols] * self._row_weight
        else:
            rot_err = 0.0
            err = e_pos
            jac = full[:3, cols]
        q = state.q[self._q_index]
        secondary = None
        if null_space and self.posture_gain > 0.0:
            secondary = self.posture_gain * (self.posture - q)
            if self.elbow_id is not None and self.elbow_low_gain > 0.0:
                elbow = pin.getFrameJacobian(model, data, self.elbow_id, pin.LOCAL_WORLD_ALIGNED)
                secondary -= self.elbow_low_gain * elbow[2, cols]
        dq = self._solve(jac, err, q, secondary)
        state.q[self._q_index] = np.minimum(np.maximum(q + dq, self.lower), self.upper)
        return pos_err, rot_err

    def _solve(self, jac, err, q, secondary) -> np.ndarray:
        """dq = z + J^T (J J^T + l^2 I)^-1 (e - J z): the damped task step plus the secondary
        motion z projected into the (damped) null space, with a single small linear solve."""
        damp = self._damp6 if jac.shape[0] == 6 else self._damp3
        # J J^T + l^2 I is symmetric positive definite: Eigen's LDLT through eigenpy solves it
        # for a fraction of numpy.linalg.solve's per-call overhead
        if secondary is None:
            dq = jac.T @ eigenpy.LDLT(jac @ jac.T + damp).solve(err)
        else:
            dq = secondary + jac.T @ eigenpy.LDLT(jac @ jac.T + damp).solve(err - jac @ secondary)
        biggest = _max_reduce(np.abs(dq))
        if biggest > self.max_step:
            dq *= self.max_step / biggest
        # any joint pushed past a limit? (Python over 7 floats: a quarter of 4 numpy calls)
        if not any(x < lo or x > hi for x, lo, hi in zip((q + dq).tolist(), self._lower_list,
                                                          self._upper_list, strict=True)):
            return dq
        # active set: joints already at a limit that the step pushes further are frozen and the
        # task is re-solved with the others (at most twice; the caller's clip is the last word)
        free = np.ones(self.n)
        for _ in range(2):
            pushing = ((q <= self.lower + 1e-9) & (dq < 0.0)) | (
                (q >= self.upper - 1e-9) & (dq > 0.0)
            )
            pushing &= free > 0.0
            if not pushing.any():
                break
            free[pushing] = 0.0
            j = jac * free
            z = None if secondary is None else secondary * free
            if z is None:
                dq = j.T @ eigenpy.LDLT(j @ j.T + damp).solve(err)
            else:
                dq = z + j.T @ eigenpy.LDLT(j @ j.T + damp).solve(err - j @ z)
            dq *= free
            biggest = _max_reduce(np.abs(dq))
            if biggest > self.max_step:
                dq *= self.max_step / biggest
        return dq

    # reachability ------------------------------------------------------------------------
    def within_reach(self, state: KinematicState, target_p: np.ndarray, *,
                     placements_current: bool = False) -> bool:
        """Cheap necessary condition: the target lies inside the chain's reach sphere.

        `placements_current`: the state's joint placements are up to date (skip the update).
        """
        if not placements_current:
            pin.forwardKinematics(state.model, state.data, state.q)
        origin = state.data.oMi[self._first_joint].translation
        d = target_p - origin
        return math.sqrt(float(d @ d)) <= self.reach

    def converged(self, pos_err: float, rot_err: float) -> bool:
        return pos_err <= self.position_tolerance and rot_err <= self.orientation_tolerance

    def search(
        self,
        state: KinematicState,
        target_p: np.ndarray,
        target_R: np.ndarray | None = None,
        *,
        iterations_per_try: int = 60,
        scratch: KinematicState | None = None,
    ) -> IkSearch:
        """`scratch`: a KinematicState of this robot for the search to work in, which the
        caller leaves alone until the search is done (a module reuses one for all its
        searches: making pinocchio Data costs ~0.5 ms here). Default: a new one."""
        return IkSearch(self, state, target_p, target_R, iterations_per_try, scratch)

    def solve(
        self,
        state: KinematicState,
        target_p: np.ndarray,
        target_R: np.ndarray | None = None,
        *,
        iterations_per_try: int = 60,
    ) -> IkResult:
        """Full solve in one call (planning, tests); modules spread `search()` over cycles."""
        search = self.search(state, target_p, target_R, iterations_per_try=iterations_per_try)
        while True:
            result = search.advance(1000)
            if result.status != IkStatus.RUNNING:
                return result


class IkSearch:
    """An IK solve that can be advanced a few iterations at a time (bounded work per cycle).

    Works on its own copy of the configuration: the caller's state is not touched, so a module
    can keep commanding the current posture while the search runs. A try that stops making
    progress (stuck against joint limits) is abandoned early for the next restart.
    """

    STALL_ITERATIONS = 10

    def __init__(self, solver: DlsIkSolver, state: KinematicState, target_p, target_R, per_try,
                 scratch: KinematicState | None = None):
        self.solver = solver
        # everything the search reads from its Data it computes first, so a reused scratch
        # state gives the same results as a fresh one
        self.state = KinematicState(solver.robot) if scratch is None else scratch
        self.state.q[:] = state.q
        self.target_p = np.array(target_p, dtype=float)
        self.target_R = None if target_R is None else np.array(target_R, dtype=float)
        self.per_try = int(per_try)
        self.iterations = 0
        self._try = 0
        self._in_try = 0
        self._try_best = math.inf
        self._since_best = 0
        self._done: IkResult | None = None
        if not solver.within_reach(self.state, self.target_p):
            self._done = self._result(IkStatus.UNREACHABLE, *self._errors())

    def _errors(self) -> tuple[float, float]:
        self.state.update()
        tip = self.state.data.oMf[self.solver.tip_id]
        pos = float(np.linalg.norm(self.target_p - tip.translation))
        rot = 0.0
        if self.target_R is not None:
            rot = float(np.linalg.norm(pin.log3(self.target_R @ tip.rotation.T)))
        return pos, rot

    def _result(self, status: IkStatus, pos: float, rot: float) -> IkResult:
        return IkResult(status, self.state.q[self.solver.qi].copy(), pos, rot, self.iterations)

    def advance(self, max_iterations: int) -> IkResult:
        """Run up to `max_iterations`; status RUNNING means call again next cycle."""
        if self._done is not None:
            return self._done
        solver = self.solver
        qi = solver.qi
        pos = rot = math.inf
        for _ in range(max_iterations):
            # the null-space term is dropped in the second half of a try so that it cannot
            # hold the tip away from the target
            late = self._in_try > self.per_try // 2
            q_before = self.state.q[qi].copy()
            pos, rot = solver.step(self.state, self.target_p, self.target_R, null_space=not late)
            if solver.converged(pos, rot):
                self.state.q[qi] = q_before  # the errors were measured at this configuration
                self._done = self._result(IkStatus.SOLVED, pos, rot)
                return self._done
            self.iterations += 1
            self._in_try += 1
            progress = pos + self.solver.orientation_weight * rot
            if progress < self._try_best - 1e-4:
                self._try_best = progress
                self._since_best = 0
            else:
                self._since_best += 1
            if self._in_try >= self.per_try or self._since_best >= self.STALL_ITERATIONS:
                self._try += 1
                self._in_try = 0
                self._try_best = math.inf
                self._since_best = 0
                if self._try > len(solver.seeds):
                    pos, rot = self._errors()
                    self._done = self._result(IkStatus.UNREACHABLE, pos, rot)
                    return self._done
                self.state.q[qi] = solver.seeds[self._try - 1]
        return IkResult(IkStatus.RUNNING, self.state.q[qi].copy(), pos, rot, self.iterations)
