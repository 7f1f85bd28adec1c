"""ARMAR's side of the planning level: the catalogue, the robot with its task interfaces, and
the shipped task files checked as a user would (`mcaframe task check --json`)."""

from __future__ import annotations

import json

import pytest

from mcaframe.cli import main
from mcaframe.groups.armar import build_robot
from mcaframe.groups.armar.tasks import catalogue
from mcaframe.nets.tasks import task_file, task_names
from mcaframe.task import TaskBuilder, TaskRejected, interface_inputs, plan_task, read_task
from mcaframe.task.catalogue_toml import resolve_catalogue
from mcaframe.task.runner import TaskRunner
from mcaframe.task.wiring import wire_runner


def test_the_catalogue_is_registered_for_armar():
    task = TaskBuilder("t").subtask("go", "platform", "drive_to",
                                    parameters={"goal": "table_dock"}).build()
    assert resolve_catalogue(task, target="armar") == catalogue()


def test_every_subsystem_gets_its_interface_and_the_runner_wires_to_all_of_them():
    cat = catalogue()
    robot = build_robot(tasks=cat)
    for spec in cat.subsystems:
        interface = robot.find(spec.interface.removeprefix("armar/"))
        assert tuple(interface.element_names("ci")) == interface_inputs(cat, spec.name)
        assert tuple(interface.element_names("so"))[:3] == ("status", "request_done", "failure")
    # the raw target inputs are the interfaces' now: nothing else may drive the controllers
    assert "right_arm_target_x" not in robot.element_names("ci")
    assert "platform_goal_x" not in robot.element_names("ci")
    assert list(robot.element_names("co")) == ["left_arm_grip", "right_arm_grip"]
    from mcaframe import Group

    root = Group("world")
    root.add(robot)
    task = TaskBuilder("t").subtask("go", "platform", "drive_to",
                                    parameters={"goal": "table_dock"}).build()
    runner = root.add(TaskRunner("tasks", plan_task(task, cat).task_net))
    wire_runner(root, runner)
    plan = root.compile()
    assert plan.find("world/tasks") is runner


def test_the_robot_without_tasks_keeps_its_raw_target_inputs():
    robot = build_robot()
    assert "right_arm_target_x" in robot.element_names("ci")
    assert list(robot.element_names("co")) == []


@pytest.mark.parametrize("name", ["fetch_and_place", "fetch_any_arm", "hand_over",
                                  "person_tracking"])
def test_shipped_tasks_are_live_and_safe(name, capsys):
    assert name in task_names()
    code = main(["task", "check", str(task_file(name)), "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0, report["problems"]
    assert report["live"] is True and report["safe"] is True
    assert report["deadlocks"] == []
    assert report["catalogue"] == "armar"


def test_a_grasp_and_its_retry_in_one_sync_point_is_refused_as_a_deadlock():
    # one member of a synchronisation point that retries alone can never start again
    task = (TaskBuilder("sync_retry")
            .subtask("look", "head", "look_at", parameters={"object": "bottle"}, sync="go")
            .subtask("grasp", "right_arm", "grasp", parameters={"object": "bottle"},
                     sync="go", on_failure="retry 1")
            .build())
    with pytest.raises(TaskRejected) as error:
        plan_task(task, catalogue())
    assert {p.code for p in error.value.problems} == {"deadlock"}


def test_values_outside_armars_ranges_are_refused_with_the_file_and_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[task]\nname = "bad"\n\n[subtasks.bend]\nsubsystem = "torso"\n'
                    'action = "move_joints"\nparameters = { joints = [0.0, 0.9, 0.0] }\n')
    task = read_task(path)
    with pytest.raises(TaskRejected) as error:
        plan_task(task, catalogue())
    (problem,) = error.value.problems
    assert problem.code == "out-of-range"
    assert f"{path}:7" in problem.message  # the parameters line and "joints" in problem.message


def test_an_unknown_shipped_task_names_the_shipped_ones():
    from mcaframe.errors import TargetError

    with pytest.raises(TargetError, match="hand_over"):
        task_file("no_such_task")
