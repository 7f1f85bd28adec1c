"""The robot inputs a scenario leaves undriven on purpose (`Group.leave_open`), and why.

A scenario drives the subsystems its task uses; what it does not use reads 0 (hold still,
not disabled, no load) by design, not by a forgotten edge. Declaring it keeps the kernel's
warning for inputs nobody meant to leave open, and the reasons show in the structure, its
drawing and the log.
"""

from __future__ import annotations

from collections.abc import Iterable

from mcaframe import Group, Module

WRENCH = ("ext_fx", "ext_fy", "ext_fz", "ext_tx", "ext_ty", "ext_tz")
NO_CONTACT_WRENCH = ("the simulated world models no contact wrench at the hands: the wrist "
                     "sensors measure the arm's own load and the payload (payload_mass) only")
NOT_DISABLED = ("no subsystem is switched off in this scenario (disable stays 0): the "
                "coordination net gates the groups instead")
NO_RESTART = "no operator restarts the net in this scenario: the task runs once"
POSITION_ONLY = ("the task commands hand positions only (target_orient 0): the orientation "
                 "targets are not used")


def subsystem_inputs(robot: Module, subsystem: str) -> list[str]:
    """Every controller input of the robot that belongs to `subsystem` (its task interface)."""
    return [name for name in robot.element_names("ci") if name.startswith(f"{subsystem}_")]


def leave_idle(root: Group, robot: Module, subsystems: Iterable[str], why: str) -> None:
    """Subsystems the task never moves: their whole task interface reads 0 (hold, enabled)."""
    for subsystem in subsystems:
        root.leave_open("ci", robot, subsystem_inputs(robot, subsystem), why=why)


def leave_wrenches_open(root: Group, robot: Module) -> None:
    root.leave_open("si", robot, [f"{arm}_{e}" for arm in ("left_arm", "right_arm")
                                  for e in WRENCH], why=NO_CONTACT_WRENCH)


def leave_disables_open(root: Group, robot: Module, subsystems: Iterable[str]) -> None:
    root.leave_open("ci", robot, [f"{s}_disable" for s in subsystems], why=NOT_DISABLED)


def leave_orientation_open(root: Group, robot: Module, arms: Iterable[str]) -> None:
    root.leave_open("ci", robot, [f"{arm}_target_{a}" for arm in arms
                                  for a in ("roll", "pitch", "yaw")], why=POSITION_ONLY)


def leave_person_following_open(root: Group, robot: Module, runner: Module) -> None:
    """A world without person following: nobody feeds the arms the person's hands (to mimic)
    or the platform the person's bearing and a voice's heading (to turn after them), nor the
    task runner the events of person tracking."""
    from mcaframe.groups.armar.tasks.catalogue import HANDS
    from mcaframe.groups.armar.tasks.platform import PERSON_INPUTS
    from mcaframe.groups.armar.tasks.tracked import tracked_inputs

    hands = [f"{arm}_{e}" for arm in ("left_arm", "right_arm") for e in tracked_inputs(HANDS)]
    root.leave_open("si", robot, hands + [f"platform_{e}" for e in PERSON_INPUTS],
                    why="nobody is followed or mimicked here: the person-following actions "
                        "(mimic_person, turn_after_person, turn_to_voice) get no perception")
    root.leave_open("si", runner, ["person_seen", "voice_heard"],
                    why="no person-tracking perception here: a task waiting for these events "
                        "would wait forever")
