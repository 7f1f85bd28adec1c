"""The dual-arm verdict: the referee of the lift (`LiftMonitor`: stretch and tilt of the bar),
the cycles each arm waited at each synchronisation point, and the limits they are judged by."""

from __future__ import annotations

from mcaframe import Module
from mcaframe.groups.scenarios.common.run import verdict
from mcaframe.groups.scenarios.dual_arm.task import SIDES
from mcaframe.nets.dual_arm import SEGMENTS

SCENARIO = "dual-arm"
STRETCH_LIMIT_M = 0.005
TILT_LIMIT_DEG = 2.0
HEIGHT_TOLERANCE_M = 0.01


class LiftMonitor(Module):
    """Measures the lift: worst tilt from the first grip on (one hand lifting its end alone
    tilts the bar too), worst stretch while both hands carry it."""

    sensor_inputs = ("held_left", "held_right", "lifted", "dropped", "stretch", "tilt_deg", "z")

    def __init__(self, name: str, **parameters):
        super().__init__(name, sensor_outputs=("max_stretch", "max_tilt_deg", "lifted_for"),
                         **parameters)
        self.reset()

    def reset(self) -> None:
        self.max_stretch = 0.0
        self.max_tilt = 0.0
        self.lifted_for = 0.0

    def sense(self) -> None:
        held_left, held_right, lifted, _, stretch, tilt, _ = self.si
        if held_left > 0.5 or held_right > 0.5:
            self.max_tilt = max(self.max_tilt, float(tilt))
        if lifted > 0.5:
            self.max_stretch = max(self.max_stretch, abs(float(stretch)))
            self.lifted_for += self.time.dt
        self.so[:] = (self.max_stretch, self.max_tilt, self.lifted_for)


def sync_waits(firings, period: float) -> dict[str, dict[str, int]]:
    """Cycles each arm was held at each synchronisation point: from its own `<side>_sync` to
    the firing that set it moving again (the next segment's start, or the finish)."""
    waits: dict[str, dict[str, int]] = {}
    for side in SIDES:
        releases = {"finish"} | {f"start_{s}" for s in SEGMENTS} \
            | {f"{side}_start_{s}" for s in SEGMENTS}
        point, arrived = 0, None
        for firing in firings:
            if firing.transition == f"{side}_sync":
                arrived = firing.t
            elif arrived is not None and firing.transition in releases:
                waits.setdefault(SEGMENTS[point], {})[side] = round((firing.t - arrived) / period)
                point, arrived = point + 1, None
                if point == len(SEGMENTS):
                    break
    return {segment: waits[segment] for segment in SEGMENTS
            if len(waits.get(segment, {})) == len(SIDES)}


def judge(outcome, parts, *, period: float) -> dict:
    dumbbell, monitor, goal = parts["dumbbell"], parts["monitor"], parts["plan"].goal
    z = float(dumbbell.so[dumbbell.SO.z])
    lifted = bool(dumbbell.so[dumbbell.SO.lifted] > 0.5)
    waits = sync_waits(outcome.firings, period)
    metrics = {
        "max_stretch_mm": round(monitor.max_stretch * 1000.0, 3),
        "max_tilt_deg": round(monitor.max_tilt, 3),
        "height_error_m": round(abs(z - goal[2]), 4),
        "final_height_m": round(z, 4),
        "grasp_width_m": round(float(dumbbell.so[dumbbell.SO.grasp_width]), 4),
        "lifted": lifted,
        "dropped": bool(dumbbell.so[dumbbell.SO.dropped] > 0.5),
        "sync": parts["net"].name == "dual_arm",
        "sync_points": len(waits),
        "sync_waits": waits,
        "lifted_for_s": round(monitor.lifted_for, 3),
        "wall_s": round(outcome.wall_s, 3),
        "missed_events": dict(parts["coordination"].missed_events),
    }
    failures = []
    if not lifted or metrics["dropped"]:
        failures.append("the dumbbell is not held up by both hands")
    if monitor.max_stretch > STRETCH_LIMIT_M:
        failures.append(f"hand distance strayed {metrics['max_stretch_mm']} mm from the grasp "
                        f"width (> {STRETCH_LIMIT_M * 1000:.0f} mm)")
    if monitor.max_tilt > TILT_LIMIT_DEG:
        failures.append(f"dumbbell tilted {metrics['max_tilt_deg']} deg (> {TILT_LIMIT_DEG})")
    if abs(z - goal[2]) > HEIGHT_TOLERANCE_M:
        failures.append(f"dumbbell at {z:.3f} m, goal {goal[2]:.3f} m "
                        f"(> {HEIGHT_TOLERANCE_M * 100:.0f} cm off)")
    if len(waits) < len(SEGMENTS):
        failures.append(f"only {len(waits)} of {len(SEGMENTS)} synchronisation points "
                        "passed by both arms")
    elif not any(cycles > 0 for point in waits.values() for cycles in point.values()):
        failures.append("no arm waited for the other at any synchronisation point: the arms "
                        "ran in step by themselves, so the run does not exercise the "
                        "synchronisation")
    return verdict(SCENARIO, outcome, metrics, failures)
