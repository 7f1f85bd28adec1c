"""The dual-arm verdict: the referee of the lift (`LiftMonitor`: stretch and tilt of the bar),
the cycles each arm waited at each synchronisation point, and the limits they are judged by.

Success: the dumbbell held up by both hands (not dropped), hand distance within 5 mm of the
grasp width while both carry it, tilt <= 2 deg from the first grip to the end, the goal height
(the last carry's target) within 1 cm, the task net done, every phase ended by both arms, and
at least one arm waited for the other at a synchronisation point (`sync_waits`: cycles each
arm was held after its share of a phase), so the run exercised the synchronisation rather
than arms that happen to run in step."""

from __future__ import annotations

from mcaframe import Module
from mcaframe.groups.scenarios.common.aborted import aborted_failure
from mcaframe.groups.scenarios.common.run import verdict

SCENARIO = "dual-arm"
ARMS = ("left_arm", "right_arm")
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


def arm_phases(task, arm: str) -> list[str]:
    """The subtasks ``arm`` runs, in order (the task's subtasks named ``<side>_<phase>``)."""
    return [s.name for s in task.regular if s.subsystems == (arm,)]


def phase(subtask: str) -> str:
    """``left_approach`` -> ``approach``: the phase both arms' subtasks share."""
    return subtask.split("_", 1)[1] if "_" in subtask else subtask


def releases(task_net) -> dict[str, list[list[str]]]:
    """Per arm, its subtasks in order, each with the transition that sets the arm moving again
    after it (the start of its next subtask, or the end of the task)."""
    out: dict[str, list[list[str]]] = {}
    for arm in ARMS:
        names = arm_phases(task_net.task, arm)
        out[arm] = [[name, task_net.start_of[names[k + 1]] if k + 1 < len(names)
                     else "task.finish"] for k, name in enumerate(names)]
    return out


def sync_waits(firings, released: dict[str, list[list[str]]],
               period: float) -> dict[str, dict[str, int]]:
    """Cycles each arm was held after each of its subtasks: from the firing that completed it
    to the one that set the arm moving again (`releases`). Only phases both arms ended are
    listed."""
    times: dict[str, float] = {}
    for firing in firings:
        times.setdefault(firing.transition, firing.t)
    waits: dict[str, dict[str, int]] = {}
    for arm, steps in released.items():
        for name, release in steps:
            ended, moved = times.get(f"{name}.completed"), times.get(release)
            if ended is not None and moved is not None:
                waits.setdefault(phase(name), {})[arm.split("_")[0]] = \
                    round((moved - ended) / period)
    return {p: w for p, w in waits.items() if len(w) == len(ARMS)}


def goal_of(task) -> tuple[float, float, float] | None:
    """The last carry's target: where the bar's centre should end."""
    carries = [s for s in task.regular if s.action == "carry_bar"]
    if not carries:
        return None
    target = carries[-1].parameter_dict["target"]
    return (float(target[0]), float(target[1]), float(target[2]))


def facts(parts, runs_here=lambda path: True) -> dict:
    """What the verdict reads from the modules, each fact from one module (JSON-able). A part
    of a deployed run collects the facts of its own modules (`runs_here(path)`); the facts of
    all parts together are what one process collects."""
    dumbbell, monitor, runner = parts["dumbbell"], parts["monitor"], parts["runner"]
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
    if runs_here(runner.path):
        out["runner"] = {"state": {1.0: "done", -1.0: "aborted"}.get(runner.state, "running"),
                         "subtasks_done": sorted(runner.progress().subtasks_in("done")),
                         "failures": [dict(f) for f in runner.failures]}
    return out


def settings(parts, *, period: float) -> dict:
    """What the verdict takes from the set-up: the planned task (the same in every part)."""
    task_net = parts["report"].task_net
    task = task_net.task
    goal = goal_of(task)
    return {"period": period, "name": task.name, "goal_z": goal[2] if goal else None,
            "sync": any(s.sync for s in task.subtasks), "released": releases(task_net)}


def judge(outcome, parts) -> dict:
    """The lift's verdict (see the module docstring): the scenario's keys and metrics."""
    return decide(outcome, facts(parts), **settings(parts, period=parts["runner"].time.period))


def decide(outcome, known: dict, *, period: float, name: str, goal_z: float | None, sync: bool,
           released: dict[str, list[list[str]]]) -> dict:
    """The verdict from the facts (`facts`) and the set-up (`settings`)."""
    bar, monitor, runner = known["dumbbell"], known["monitor"], known["runner"]
    z, lifted = bar["z"], bar["lifted"]
    waits = sync_waits(outcome.firings, released, period)
    state = runner["state"]
    phases = {phase(subtask) for steps in released.values() for subtask, _ in steps}
    metrics = {
        "max_stretch_mm": round(monitor["max_stretch"] * 1000.0, 3),
        "max_tilt_deg": round(monitor["max_tilt"], 3),
        "height_error_m": round(abs(z - goal_z), 4) if goal_z is not None else None,
        "final_height_m": round(z, 4),
        "grasp_width_m": round(bar["grasp_width"], 4),
        "lifted": lifted,
        "dropped": bar["dropped"],
        "sync": sync,
        "sync_points": len(waits),
        "sync_waits": waits,
        "lifted_for_s": round(monitor["lifted_for"], 3),
        "task_state": state,
        "subtasks_done": runner["subtasks_done"],
        "subsystem_failures": runner["failures"],
        "wall_s": round(outcome.wall_s, 3),
    }
    failures = []
    if not lifted or metrics["dropped"]:
        failures.append("the dumbbell is not held up by both hands")
    if monitor["max_stretch"] > STRETCH_LIMIT_M:
        failures.append(f"hand distance strayed {metrics['max_stretch_mm']} mm from the grasp "
                        f"width (> {STRETCH_LIMIT_M * 1000:.0f} mm)")
    if monitor["max_tilt"] > TILT_LIMIT_DEG:
        failures.append(f"dumbbell tilted {metrics['max_tilt_deg']} deg (> {TILT_LIMIT_DEG})")
    if goal_z is None:
        failures.append(f"task '{name}' carries the dumbbell nowhere (no carry_bar)")
    elif abs(z - goal_z) > HEIGHT_TOLERANCE_M:
        failures.append(f"dumbbell at {z:.3f} m, goal {goal_z:.3f} m "
                        f"(> {HEIGHT_TOLERANCE_M * 100:.0f} cm off)")
    if state == "aborted":
        failures.append(aborted_failure(runner["failures"]))
    elif state == "running":
        failures.append("the task did not finish")
    if len(waits) < len(phases):
        failures.append(f"only {len(waits)} of {len(phases)} synchronisation points "
                        "passed by both arms")
    elif not any(cycles > 0 for point in waits.values() for cycles in point.values()):
        failures.append("no arm waited for the other at any synchronisation point: the arms "
                        "ran in step by themselves, so the run does not exercise the "
                        "synchronisation")
    return verdict(name, outcome, metrics, failures)
