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


def facts(parts, runs_here=lambda path: True) -> dict:
    """What the verdict reads from the modules, each fact from one module (JSON-able). A part
    of a deployed run collects the facts of its own modules (`runs_here(path)`); the facts of
    all parts together are what one process collects."""
    dumbbell, monitor, coordination = parts["dumbbell"], parts["monitor"], parts["coordination"]
    out: dict = {}
    if runs_here(dumbbell.path):
        so, names = dumbbell.so, dumbbell.SO
        out["dumbbell"] = {"z": float(so[names.z]), "lifted": bool(so[names.lifted] > 0.5),
                           "dropped": bool(so[names.dropped] > 0.5),
                           "grasp_width": float(so[names.grasp_width])}
    if runs_here(monitor.path):
        out["monitor"] = {"max_stretch": float(monitor.max_stretch),
                          "max_tilt": float(monitor.max_tilt),
                          "lifted_for": float(monitor.lifted_for)}
    if runs_here(coordination.path):
        out["net"] = {"missed_events": dict(coordination.missed_events)}
    return out


def settings(parts, *, period: float) -> dict:
    """What the verdict takes from the scenario's set-up (the same in every part)."""
    return {"period": period, "goal_z": float(parts["plan"].goal[2]),
            "sync": parts["net"].name == "dual_arm"}


def judge(outcome, parts, *, period: float) -> dict:
    return decide(outcome, facts(parts), **settings(parts, period=period))


def decide(outcome, known: dict, *, period: float, goal_z: float, sync: bool) -> dict:
    """The verdict from the facts (`facts`) and the set-up (`settings`)."""
    bar, monitor = known["dumbbell"], known["monitor"]
    z, lifted = bar["z"], bar["lifted"]
    waits = sync_waits(outcome.firings, period)
    metrics = {
        "max_stretch_mm": round(monitor["max_stretch"] * 1000.0, 3),
        "max_tilt_deg": round(monitor["max_tilt"], 3),
        "height_error_m": round(abs(z - goal_z), 4),
        "final_height_m": round(z, 4),
        "grasp_width_m": round(bar["grasp_width"], 4),
        "lifted": lifted,
        "dropped": bar["dropped"],
        "sync": sync,
        "sync_points": len(waits),
        "sync_waits": waits,
        "lifted_for_s": round(monitor["lifted_for"], 3),
        "wall_s": round(outcome.wall_s, 3),
        "missed_events": dict(known["net"]["missed_events"]),
    }
    failures = []
    if not lifted or metrics["dropped"]:
        failures.append("the dumbbell is not held up by both hands")
    if monitor["max_stretch"] > STRETCH_LIMIT_M:
        failures.append(f"hand distance strayed {metrics['max_stretch_mm']} mm from the grasp "
                        f"width (> {STRETCH_LIMIT_M * 1000:.0f} mm)")
    if monitor["max_tilt"] > TILT_LIMIT_DEG:
        failures.append(f"dumbbell tilted {metrics['max_tilt_deg']} deg (> {TILT_LIMIT_DEG})")
    if abs(z - goal_z) > HEIGHT_TOLERANCE_M:
        failures.append(f"dumbbell at {z:.3f} m, goal {goal_z:.3f} m "
                        f"(> {HEIGHT_TOLERANCE_M * 100:.0f} cm off)")
    if len(waits) < len(SEGMENTS):
        failures.append(f"only {len(waits)} of {len(SEGMENTS)} synchronisation points "
                        "passed by both arms")
    elif not any(cycles > 0 for point in waits.values() for cycles in point.values()):
        failures.append("no arm waited for the other at any synchronisation point: the arms "
                        "ran in step by themselves, so the run does not exercise the "
                        "synchronisation")
    return verdict(SCENARIO, outcome, metrics, failures)
