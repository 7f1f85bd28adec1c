"""The fetch-and-place verdict: where the bottle ended up, how close the platform came to
anything, whether the firings follow the scenario's intent, and, with a fault or a crate
injected, whether the net reached its safe state and the navigator coped."""

from __future__ import annotations

import math

import numpy as np

from mcaframe.groups.scenarios.common.run import verdict
from mcaframe.groups.scenarios.fetch_and_place.task import PHASES

SCENARIO = "fetch-and-place"
BOARD_DISABLED = 1.0  # JointStatus.DISABLED as the driver reports it
PLACE_TOLERANCE_M = 0.03
INTENDED = ["person_detected", "grasp_ok", "arrived", "placed"]
INTENDED_WITH_RETRY = ["person_detected", "grasp_retry", "regrasp_ok", "arrived", "placed"]


def judge(outcome, parts, *, fault, silencer, placer, slips) -> dict:
    scene, bottle, task = parts["scene"], parts["bottle"], parts["task"]
    coordination = parts["coordination"]
    robot, field = parts["robot"], parts["clearance"]
    obj = bottle.object
    target = scene.place_target
    placed_xy = obj.position[:2] if obj.holder == "support" else None
    error = math.dist(placed_xy, target) if placed_xy is not None else None
    clearance = field.minimum
    names = outcome.names
    marking = coordination.net_state
    grid = robot.find("platform/map").grid
    _, added, cleared = grid.counts()
    metrics = {
        "placement_error_m": round(error, 4) if error is not None else None,
        "bottle_on_table": obj.holder == "support",
        "bottle_holder": obj.holder,
        "min_clearance_m": round(clearance, 4),
        "min_clearance_to": field.minimum_to,
        "grasp_attempts": obj.attempts,
        "failed_grasps": obj.failed_attempts,
        "replans": robot.find("platform/task/navigator").replans,
        "map_cells_added": added,
        "map_cells_cleared": cleared,
        "final_phase": next((p for p in PHASES if marking.is_marked(p)), ""),
        "wall_s": round(outcome.wall_s, 3),
        "missed_events": dict(coordination.missed_events),
    }
    if marking.is_marked("aborted"):
        metrics["safe_state"] = not any(
            marking.is_marked(f"{g}_active") for g in ("right_arm", "platform", "head"))
        driver = robot.find("right_arm/driver")
        statuses = [driver.so[driver.SO[f"status_{j.name}"]] for j in driver.joints]
        metrics["right_arm_braked_joints"] = sum(1 for s in statuses if s == BOARD_DISABLED)
    failures = []
    if placer is not None:
        failures += _judge_crate(placer, grid, field.footprint_radius, metrics)
    if fault is not None:
        metrics["fault_injected_at_s"] = round(silencer.at, 3) if silencer.at is not None \
            else None
        driver = robot.find("right_arm/driver")
        errors = [e for e in driver.events if e.severity == "error"]
        if errors:
            metrics["driver_error"] = str(errors[0])
        if marking.is_marked("aborted"):
            failures.append(f"net ended in its safe state 'aborted' after "
                            f"'{names[-1]}' ({task.fault_reason or 'fault'}"
                            + (f": {errors[0]}" if errors else "") + ")")
        else:
            failures.append(f"fault injected but the net is in "
                            f"'{metrics['final_phase']}', not in its safe state")
        return verdict(SCENARIO, outcome, metrics, failures)
    if marking.is_marked("aborted"):
        why = task.fault_reason or (
            f"the grasp failed {obj.failed_attempts} of {obj.attempts} times, the bottle "
            f"slipped from the closing gripper: {bottle.slipped} of {slips} injected slips "
            f"happened")
        failures.append(f"net ended in its safe state 'aborted' after "
                        f"'{names[-1] if names else '-'}': {why}")
        if not metrics["safe_state"]:
            failures.append("the net aborted, but a subsystem is still active")
        return verdict(SCENARIO, outcome, metrics, failures)
    if error is None:
        failures.append(f"the bottle is not on the table (holder: {obj.holder})")
    elif error > PLACE_TOLERANCE_M:
        failures.append(f"bottle placed {error * 100:.1f} cm from the target "
                        f"(> {PLACE_TOLERANCE_M * 100:.0f} cm)")
    if clearance <= 0.0:
        failures.append(f"the platform touched {field.minimum_to} (minimum clearance "
                        f"{clearance:.3f} m)")
    if names not in (INTENDED, INTENDED_WITH_RETRY):
        failures.append(f"firing order {names} is not the scenario's intent {INTENDED}")
    return verdict(SCENARIO, outcome, metrics, failures)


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
