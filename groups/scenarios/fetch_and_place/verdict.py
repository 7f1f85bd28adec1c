"""The fetch-and-place verdict: where the bottle ended up, how close the platform came to
anything, whether the task net completed the subtasks in the task's order, and, with a fault
or a crate injected, whether the net reached its safe state and the navigator coped."""

from __future__ import annotations

import math

import numpy as np

from mcaframe.groups.armar.tasks.failures import failure_name
from mcaframe.groups.scenarios.common.run import verdict
from mcaframe.modules.world import fetch_scene
from mcaframe.task.compile import TASK_ABORTED, TASK_DONE

SCENARIO = "fetch-and-place"
BOARD_DISABLED = 1.0  # JointStatus.DISABLED as the driver reports it
PLACE_TOLERANCE_M = 0.03
SUBSYSTEMS = ("right_arm", "platform", "head")
INTENDED = ["look.completed", "grasp.completed", "drive.completed", "place.completed",
            "task.finish"]
"""The milestones of the task's intent, in this order (other firings may come between)."""


def facts(parts, runs_here=lambda path: True) -> dict:
    """What the verdict reads from the modules, each fact from one module (JSON-able). A part
    of a deployed run collects the facts of its own modules (`runs_here(path)`); the facts of
    all parts together are what one process collects."""
    bottle, field, runner = parts["bottle"], parts["clearance"], parts["runner"]
    robot = parts["robot"]
    grid_module = robot.find("platform/map")
    navigator = robot.find("platform/task/navigator")
    driver = robot.find("right_arm/driver")
    out: dict = {}
    if runs_here(bottle.path):
        obj = bottle.object
        out["bottle"] = {"holder": obj.holder, "xy": [float(v) for v in obj.position[:2]],
                         "attempts": obj.attempts, "failed_attempts": obj.failed_attempts,
                         "slipped": bottle.slipped}
    if runs_here(field.path):
        out["clearance"] = {"minimum": float(field.minimum), "to": field.minimum_to}
    if runs_here(grid_module.path):
        _, added, cleared = grid_module.grid.counts()
        out["map"] = {"added": int(added), "cleared": int(cleared)}
    if runs_here(navigator.path):
        out["navigator"] = {"replans": navigator.replans}
    if runs_here(runner.path):
        progress = runner.progress()
        out["net"] = {"marked": sorted(runner.marked),
                      "missed_events": dict(runner.net_state.missed_events),
                      "version": runner.version, "replans": runner.replans,
                      "done": sorted(progress.subtasks_in("done")),
                      "running": sorted(progress.subtasks_in("running")),
                      "retried": sorted(k for k, v in progress.retries_left.items()
                                        if v < _retries(parts, k)),
                      "failures": [{**f, "failure": float(f["failure"]),
                                    "why": failure_name(f["subsystem"], f["failure"])}
                                   for f in runner.failures]}
    if runs_here(driver.path):
        statuses = [driver.so[driver.SO[f"status_{j.name}"]] for j in driver.joints]
        out["right_arm_driver"] = {
            "braked": sum(1 for s in statuses if s == BOARD_DISABLED),
            "errors": [str(e) for e in driver.events if e.severity == "error"]}
    return out


def _retries(parts, subtask: str) -> int:
    spec = parts["task"].subtask(subtask)
    return spec.on_failure.retries if spec is not None else 0


def judge(outcome, parts, *, fault, silencer, placer, slips) -> dict:
    return decide(outcome, facts(parts), parts=parts, fault=fault, silencer=silencer,
                  placer=placer, slips=slips)


def final_phase(net: dict) -> str:
    """The phase the task ended in, in the scenario's words (finished, aborted, waiting,
    grasping, regrasping, driving, placing)."""
    marked = set(net["marked"])
    if TASK_DONE in marked:
        return "finished"
    if TASK_ABORTED in marked:
        return "aborted"
    running = net["running"]
    if "place" in running:
        return "placing"
    if "grasp" in running:
        return "regrasping" if "grasp" in net["retried"] else "grasping"
    if {"drive", "look_table"} & set(running):
        return "driving"
    return "waiting"


def decide(outcome, known: dict, *, parts=None, fault=None, silencer=None, placer=None,
           slips=0) -> dict:
    """The verdict from the facts (`facts`); `parts` only for the crate's referee."""
    scene_target = fetch_scene_target()
    bottle = known["bottle"]
    placed_xy = bottle["xy"] if bottle["holder"] == "support" else None
    error = math.dist(placed_xy, scene_target) if placed_xy is not None else None
    clearance = known["clearance"]["minimum"]
    minimum_to = known["clearance"]["to"]
    names = outcome.names
    net = known["net"]
    marked = set(net["marked"])
    metrics = {
        "placement_error_m": round(error, 4) if error is not None else None,
        "bottle_on_table": bottle["holder"] == "support",
        "bottle_holder": bottle["holder"],
        "min_clearance_m": round(clearance, 4),
        "min_clearance_to": minimum_to,
        "grasp_attempts": bottle["attempts"],
        "failed_grasps": bottle["failed_attempts"],
        "replans": known["navigator"]["replans"],
        "map_cells_added": known["map"]["added"],
        "map_cells_cleared": known["map"]["cleared"],
        "final_phase": final_phase(net),
        "wall_s": round(outcome.wall_s, 3),
        "missed_events": dict(net["missed_events"]),
        "subtasks_done": net["done"],
        "net_version": net["version"],
        "task_replans": net["replans"],
        "subsystem_failures": net["failures"],
    }
    aborted = TASK_ABORTED in marked
    if aborted:
        metrics["safe_state"] = not any(f"{g}.active" in marked for g in SUBSYSTEMS)
        metrics["right_arm_braked_joints"] = known["right_arm_driver"]["braked"]
    last = net["failures"][-1] if net["failures"] else None
    cause = (f"subtask '{last['subtask']}' failed on {last['subsystem']} ({last['why']})"
             if last else "no subtask failed")
    after = names[-1] if names else "-"
    failures = []
    if placer is not None:
        field = parts["clearance"]
        grid = parts["robot"].find("platform/map").grid
        failures += _judge_crate(placer, grid, field.footprint_radius, metrics)
    if fault is not None:
        metrics["fault_injected_at_s"] = round(silencer.at, 3) if silencer.at is not None \
            else None
        errors = known["right_arm_driver"]["errors"]
        if errors:
            metrics["driver_error"] = errors[0]
        if aborted:
            failures.append(f"the task net ended in its safe state '{TASK_ABORTED}' after "
                            f"'{after}': {cause}" + (f": {errors[0]}" if errors else ""))
        else:
            failures.append(f"fault injected but the task net is in "
                            f"'{metrics['final_phase']}', not in its safe state")
        return verdict(SCENARIO, outcome, metrics, failures)
    if aborted:
        why = (f"the grasp failed {bottle['failed_attempts']} of {bottle['attempts']} times, "
               f"the bottle slipped from the closing gripper: {bottle['slipped']} of {slips} "
               f"injected slips happened" if bottle["slipped"] else "")
        failures.append(f"the task net ended in its safe state '{TASK_ABORTED}' after "
                        f"'{after}': {cause}" + (f": {why}" if why else ""))
        if not metrics["safe_state"]:
            failures.append("the net aborted, but a subsystem is still active")
        return verdict(SCENARIO, outcome, metrics, failures)
    if error is None:
        failures.append(f"the bottle is not on the table (holder: {bottle['holder']})")
    elif error > PLACE_TOLERANCE_M:
        failures.append(f"bottle placed {error * 100:.1f} cm from the target "
                        f"(> {PLACE_TOLERANCE_M * 100:.0f} cm)")
    if clearance <= 0.0:
        failures.append(f"the platform touched {minimum_to} (minimum clearance "
                        f"{clearance:.3f} m)")
    if not _in_order(INTENDED, names):
        failures.append(f"firing order {names} does not follow the task's intent "
                        f"{INTENDED}")
    return verdict(SCENARIO, outcome, metrics, failures)


def _in_order(milestones: list[str], names: list[str]) -> bool:
    """Every milestone fired, in this order (others may come between)."""
    rest = iter(names)
    return all(any(name == milestone for name in rest) for milestone in milestones)


def fetch_scene_target() -> tuple[float, float]:
    """Where the bottle is to be placed (the scene is fixed: every part builds the same)."""
    return tuple(fetch_scene().place_target)


def _judge_crate(placer, grid, footprint: float, metrics: dict) -> list[str]:
    """The unmapped obstacle: where it was put, how close the path the platform was following
    then would have brought it (negative: into it), whether the grid took it in, and whether
    the navigator replanned because of it."""
    crate = placer.crate
    if crate is None:
        metrics["crate"] = None
        return ["the crate was never put down (the platform did not get under way)"]
    along_path = [a + t * (b - a) for a, b in zip(placer.route[:-1], placer.route[1:],
                                                  strict=True)
                  for t in np.linspace(0.0, 1.0, max(2, int(np.hypot(*(b - a)) / 0.01)))]
    path_clearance = min(crate.distance(float(p[0]), float(p[1])) for p in along_path) \
        - footprint
    # grid cells whose centre lies on the crate's footprint (or within half a cell of it)
    reach = 0.5 * grid.resolution
    inside = [(x, y) for x in np.arange(crate.x - crate.half_x - reach,
                                        crate.x + crate.half_x + reach + 1e-9, grid.resolution)
              for y in np.arange(crate.y - crate.half_y - reach,
                                 crate.y + crate.half_y + reach + 1e-9, grid.resolution)]
    cells = {grid.cell(p) for p in inside}
    mapped = sum(1 for i, j in cells if grid.occupied[i, j])
    metrics["crate"] = {"x": round(crate.x, 3), "y": round(crate.y, 3),
                        "placed_at_s": round(placer.at, 3),
                        "path_clearance_m": round(path_clearance, 3), "cells_mapped": mapped}
    failures = []
    if mapped == 0:
        failures.append("the crate on the path never entered the occupancy grid")
    if metrics["replans"] < 1:
        failures.append("a crate was put on the planned path, but the navigator never "
                        "replanned")
    return failures
