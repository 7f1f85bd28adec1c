"""An arm's task interface: grasp, place, release, move_to, its half of lift_with_both_arms,
mimic_person and its share of a two-handed bar (approach_bar, grasp_bar, carry_bar), on the
arm's HandController; grasp and place are `HandSkills`, mimic_person is `mimic.mimic_target`
on the tracked person, the bar actions a `BarSkill`."""

from __future__ import annotations

import math

from mcaframe.errors import CommandRefused
from mcaframe.modules.kinematics.hand_controller import TARGET_ELEMENTS
from mcaframe.task.catalogue import Catalogue
from mcaframe.task.interface import TaskInterface

from .bar import BAR_ACTIONS, MOVE, OTHER_HAND, BarParameters, BarSkill
from .catalogue import HANDS, OBJECT_HALF_HEIGHT, TRACKED
from .driver_fault import FAIL_DRIVER_FAULT, FAULT_INPUT, fail_on_driver_fault
from .hand_skills import (
    FAIL_NOT_HELD,
    FAIL_NOT_SEEN,
    FAIL_TIMEOUT,
    FAIL_UNREACHABLE,
    HELD,
    PLACED,
    UNREACHABLE,
    HandSkillParameters,
    HandSkills,
)
from .mimic import mimic_target
from .tracked import ObjectPositions, tracked_inputs

FAIL_NOT_HOLDING, FAIL_CANCELLED = 5, 6
FAILURES = {FAIL_UNREACHABLE: "unreachable", FAIL_NOT_HELD: "nothing held",
            FAIL_TIMEOUT: "timeout", FAIL_NOT_SEEN: "object not in reach",
            FAIL_NOT_HOLDING: "nothing to place", FAIL_CANCELLED: "cancelled by the operator",
            FAIL_DRIVER_FAULT: "driver fault"}
"""Failure codes (`hand_skills`, place without holding anything, the operator's cancel, the
driver's fault)."""
RETREAT = 0.08  # a released hand backs off this far towards the body (m)
HAND = ("hand_status", "hand_x", "hand_y", "hand_z")
ARM_OBJECTS = TRACKED + HANDS
"""What an arm sees: the tracked objects and the person's hands."""
TRACK_MODE = 2.0  # HandController target_mode: follow a moving position target
SKILL_INPUTS = {"status": "hand_status", "hand_x": "hand_x", "hand_y": "hand_y",
                "hand_z": "hand_z", "force": "ft_force", "base_x": "base_x", "base_y": "base_y"}


class ArmTaskInterface(HandSkillParameters, BarParameters, TaskInterface):
    """The arm's actions on its hand controller; `grip` goes to the gripper (the world). The
    OTHER_HAND inputs (the other arm's hand and gripper, wired by the robot) serve the bar.

    Operator commands (the live view's ``/mcaframe/task/cancel`` and ``/restart``, naming this
    module): cancel the running action (it fails with `FAIL_CANCELLED`, a grasp backs off with
    the gripper open, and the task net takes the subtask's failure path: a retry, an
    alternative, a replan or the abort), or start the running grasp or place over from its
    first step."""

    def __init__(self, name: str, catalogue: Catalogue, subsystem: str, *,
                 objects: tuple[str, ...] = ARM_OBJECTS, **parameters):
        self.objects: ObjectPositions | None = None
        self.side = subsystem.removesuffix("_arm")
        super().__init__(name, catalogue, subsystem,
                         sensor_inputs=HAND + ("ft_force", "base_x", "base_y", "base_theta")
                         + tracked_inputs(objects) + (FAULT_INPUT,) + OTHER_HAND,
                         sensor_outputs=("step", "grip"),
                         controller_outputs=TARGET_ELEMENTS + ("grip",), **parameters)
        self.objects = ObjectPositions(self, catalogue, objects)
        self.skills = HandSkills(self, SKILL_INPUTS, self._seen, half_height=OBJECT_HALF_HEIGHT)
        self.bar = BarSkill(self, self.skills, subsystem.split("_")[0])

    def reset(self) -> None:
        super().reset()
        self.action = ""
        self.object = ""
        self.request_parameters: dict[str, object] = {}
        self._cancelled = False
        self.mimic: list[float] | None = None  # the hand's target while mimicking
        self.mode = MOVE
        if hasattr(self, "skills"):
            self.skills.reset()
            self.bar.reset()

    def _seen(self) -> list[float] | None:
        if not self.object or self.objects is None:
            return None
        return self.objects.position(self.object)

    # ---- the protocol
    def begin(self, action: str, parameters: dict[str, object]) -> None:
        skills = self.skills
        self.action = action
        self.request_parameters = dict(parameters)
        self.mode = MOVE
        if action in BAR_ACTIONS:
            self.object = str(parameters.get("object") or "")
            centre = self._seen() if self.object else None
            if centre is None and action != "carry_bar":
                self.fail(FAIL_NOT_SEEN)
                return
            self.bar.begin(action, parameters, centre)
        elif action == "grasp":
            self.object = str(parameters["object"])
            skills.start_grasp(float(parameters["approach"]))  # type: ignore[arg-type]
        elif action == "place":
            if skills.grip < 0.5:
                self.fail(FAIL_NOT_HOLDING)
                return
            skills.start_place(parameters["target"])
        elif action == "release":
            skills.grip = 0.0
            hand = skills.hand()
            bx, by = float(self.si[self.SI["base_x"]]), float(self.si[self.SI["base_y"]])
            dx, dy = hand[0] - bx, hand[1] - by
            norm = math.hypot(dx, dy) or 1.0
            skills.go("release")
            skills.reach([hand[0] - RETREAT * dx / norm, hand[1] - RETREAT * dy / norm,
                          hand[2]])
        elif action == "move_to":
            skills.go("move")
            skills.reach(list(parameters["target"][:3]))  # type: ignore[index]
        elif action == "mimic_person":
            self.object = str(parameters["hand"])
            self.mimic = None
        elif action == "lift_with_both_arms":
            hand = skills.hand()
            skills.go("lift")
            skills.reach([hand[0], hand[1], hand[2] + float(parameters["height"])])

    def end(self) -> None:
        self.mimic = None
        self.skills.hold()
        self.skills.step = ""

    def control(self) -> None:
        skills = self.skills
        skills.tick()
        super().control()
        if fail_on_driver_fault(self):
            skills.hold()  # the arm no longer follows: hold where it is, the net decides
            self.mimic = None
        elif self._cancelled:
            self._cancelled = False
            self.fail(FAIL_CANCELLED)
        elif self.running and self.action == "mimic_person":
            self._mimic()
        elif self.running:
            if self.action in BAR_ACTIONS:
                done, self.mode = self.bar.control()
                if self._in("hand_status") == UNREACHABLE:
                    self.fail(FAIL_UNREACHABLE)
                elif done:
                    self.succeed()
                elif skills.t_step > self.step_timeout:
                    self.fail(FAIL_TIMEOUT)
            elif self.action == "grasp":
                result = skills.grasp()
                if result == HELD:
                    self.succeed()
                elif result is not None:
                    self.fail(float(result))
            elif skills.t_step > self.step_timeout:
                self.fail(FAIL_TIMEOUT)
            elif self.action == "place":
                if skills.place() == PLACED:
                    self.succeed()
            elif self._in("hand_status") == UNREACHABLE:
                self.fail(FAIL_UNREACHABLE)
            elif skills.reached() and (self.action != "release"
                                       or self._in("ft_force") < 0.5 * self.load_threshold):
                self.succeed()  # move_to, release, lift_with_both_arms
        elif skills.step == "back_off":
            skills.reach(skills.pregrasp_point())
        self._write_target()

    # ---- operator commands
    def operator_commands(self) -> dict:
        return {"cancel": self.cancel_action, "restart": self.restart_action}

    def cancel_action(self) -> dict:
        """Give the running action up: it fails at the next control pass (a grasp backs off
        with the gripper open, anything else holds the hand), and the net decides."""
        if not self.running or self._cancelled:
            raise CommandRefused(f"{self.path}: nothing to cancel (no action runs)")
        was = self.skills.step
        if self.action == "grasp":
            self.skills.back_off()
        else:
            self.skills.hold()
        self._cancelled = True
        return {"action": self.action, "cancelled": was, "step": self.skills.step}

    def restart_action(self) -> dict:
        """Start the running grasp or place over from its first step (the gripper opens for a
        grasp)."""
        if not self.running or self.action not in ("grasp", "place"):
            what = f"'{self.action}' runs" if self.running else "no action runs"
            raise CommandRefused(f"{self.path}: nothing to restart ({what}; a grasp or a "
                                 "place can be restarted)")
        self.begin(self.action, self.request_parameters)
        return {"action": self.action, "step": self.skills.step}

    def sense(self) -> None:
        super().sense()
        self.so[3] = float(self.skills.step_number())
        self.so[4] = self.skills.grip

    def _in(self, name: str) -> float:
        return float(self.si[self.SI[name]])

    def _mimic(self) -> None:
        """Mirror the tracked hand while the person is seen (the last target while only the
        hand is out of sight); done when the person is lost."""
        assert self.objects is not None
        head = self.objects.position("person")
        if head is None:
            self.succeed()
            return
        hand = self.objects.position(self.object)
        if hand is not None:
            base = (self._in("base_x"), self._in("base_y"), self._in("base_theta"))
            self.mimic = mimic_target(self.side, head, hand, base)

    def _write_target(self) -> None:
        co, index, skills = self.co, self.CO, self.skills
        if self.mimic is not None:
            co[index["target_x"]], co[index["target_y"]], co[index["target_z"]] = self.mimic
            co[index["target_orient"]] = 0.0
            co[index["target_mode"]] = TRACK_MODE
        elif skills.target is None:
            co[index["target_mode"]] = 0.0
        else:
            x, y, z = skills.target
            co[index["target_x"]] = x
            co[index["target_y"]] = y
            co[index["target_z"]] = z
            co[index["target_orient"]] = 0.0
            co[index["target_mode"]] = self.mode
        co[index["grip"]] = skills.grip
