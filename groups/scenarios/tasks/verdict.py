"""The verdict of a task run: the scenarios' keys (`scenario` is the task's name).

Success: the task net reached ``task.done`` (not its abort), no module failed, the platform
never touched anything, and where the task places the bottle, it stands on the table within
3 cm of the last place target."""

from __future__ import annotations

import math

from mcaframe.groups.scenarios.common.aborted import aborted_failure
from mcaframe.groups.scenarios.common.run import verdict

PLACE_TOLERANCE_M = 0.03


def place_target(task, catalogue) -> tuple[float, float] | None:
    """x, y of the last place subtask's target (named pose or numbers), None without one."""
    places = [s for s in task.subtasks if s.action == "place"]
    if not places:
        return None
    target = places[-1].parameter_dict["target"]
    if isinstance(target, str):
        target = catalogue.pose(target).pose
    return (float(target[0]), float(target[1]))


def judge(outcome, parts) -> dict:
    runner, bottle, field = parts["runner"], parts["bottle"], parts["clearance"]
    task, cat = parts["task"], parts["catalogue"]
    obj = bottle.object
    target = place_target(task, cat)
    error = math.dist(obj.position[:2], target) if target and obj.holder == "support" else None
    state = {1.0: "done", -1.0: "aborted"}.get(runner.state, "running")
    progress = runner.progress()
    metrics = {
        "task_state": state,
        "subtasks_done": sorted(progress.subtasks_in("done")),
        "net_version": runner.version,
        "replans": runner.replans,
        "subsystem_failures": [{k: v for k, v in f.items()} for f in runner.failures],
        "bottle_holder": bottle.hand + "_hand" if bottle.hand else obj.holder,
        "placement_error_m": round(error, 4) if error is not None else None,
        "grasp_attempts": obj.attempts,
        "failed_grasps": obj.failed_attempts,
        "handovers": bottle.handovers,
        "min_clearance_m": round(field.minimum, 4),
        "min_clearance_to": field.minimum_to,
        "wall_s": round(outcome.wall_s, 3),
    }
    failures = []
    if state == "aborted":
        failures.append(aborted_failure(runner.failures))
    elif state == "running":
        failures.append("the task did not finish")
    if target is not None and state == "done":
        if error is None:
            failures.append(f"the bottle is not on the table (holder: {obj.holder})")
        elif error > PLACE_TOLERANCE_M:
            failures.append(f"bottle placed {error * 100:.1f} cm from the target "
                            f"(> {PLACE_TOLERANCE_M * 100:.0f} cm)")
    if field.minimum <= 0.0:
        failures.append(f"the platform touched {field.minimum_to} (minimum clearance "
                        f"{field.minimum:.3f} m)")
    return verdict(task.name, outcome, metrics, failures)
