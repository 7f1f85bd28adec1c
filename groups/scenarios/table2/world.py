"""The Table 2 world (``[task] world = "table2"``): three subsystem groups A, B and C, each with
its `WorkInterface`, an `ActivityMonitor`, and the task runner that runs the verified net.

The run ends as the paper's experiment does: once every start and completion transition of the
net has fired and all subsystems are ready again. The verdict keeps the scenario's keys and
numbers the firings as the paper's Table 2 does (1-3 a subsystem's task is completed, 4-10 new
tasks for A, B, C, AB, BC, AC, ABC); it passes when every start and completion fired at least
once and no group ran its control pass while it was not active.
"""

from __future__ import annotations

from mcaframe import Group
from mcaframe.errors import TargetError
from mcaframe.groups.scenarios.common.aborted import aborted_failure
from mcaframe.groups.scenarios.common.run import verdict
from mcaframe.groups.scenarios.table2.catalogue import SUBSYSTEMS, catalogue
from mcaframe.groups.scenarios.table2.tasks import ActivityMonitor, WorkInterface
from mcaframe.task import TaskSpec, plan_task, resolve_catalogue
from mcaframe.task.compile import TaskNet, done_event
from mcaframe.task.runner import Replanner, TaskRunner, element
from mcaframe.task.wiring import wire_runner

WORLD = "table2"
DEFAULT_DURATION_S = 120.0
TABLE2_DONE = {"a": "1", "b": "2", "c": "3"}
TABLE2_START = {("a",): "4", ("b",): "5", ("c",): "6", ("a", "b"): "7", ("b", "c"): "8",
                ("a", "c"): "9", ("a", "b", "c"): "10"}
TABLE2_NUMBERS = tuple(str(n) for n in range(1, 11))


def table2_numbers(task_net: TaskNet) -> dict[str, str]:
    """Each start and completion transition of the net -> its Table 2 number: a start by the
    subsystems it activates, a completion by the subsystem whose ``done`` event it waits for."""
    numbers = {}
    for tid, requests in task_net.starts.items():
        subsystems = tuple(sorted(r.subsystem for r in requests))
        if subsystems in TABLE2_START:
            numbers[tid] = TABLE2_START[subsystems]
    for t in task_net.net.transitions:
        for sub, number in TABLE2_DONE.items():
            if t.event == done_event(sub) and t.id in task_net.subtask_of:
                numbers[t.id] = number
    return numbers


def flow_transitions(task_net: TaskNet) -> list[str]:
    """The starts and completions of the net (what a full run must fire), in net order."""
    starts = set(task_net.starts)
    return [t.id for t in task_net.net.transitions
            if t.id in starts or (t.event is not None and t.event.endswith(".done"))]


def build(task: TaskSpec, seed: int = 1, *, slips: int = 0,
          replanner: Replanner | None = None):
    """The world group with the task planned and verified (TaskRejected if unsound)."""
    if slips:
        raise TargetError(f"world '{WORLD}' has no gripper: --slips does not apply")
    if replanner is not None:
        raise TargetError(f"world '{WORLD}' has no replanner: --replan does not apply")
    cat = catalogue()
    named = resolve_catalogue(task, target=None) if (task.catalogue or task.inline_catalogue) \
        else None
    if named != cat:  # its subsystems and their task interfaces are this world's
        raise TargetError(f"{task.where(None, 'catalogue')}: task '{task.name}' runs in world "
                          f"'{WORLD}', so it must name the '{WORLD}' catalogue ([task] catalogue "
                          "= \"mcaframe.groups.scenarios.table2.catalogue:catalogue\")")
    report = plan_task(task, cat)
    root = Group(WORLD, doc=f"task '{task.name}': subsystems A, B, C run by the planner")
    runner = root.add(TaskRunner("coordination", report.task_net))
    monitor = root.add(ActivityMonitor("monitor", SUBSYSTEMS))
    interfaces = {}
    for k, name in enumerate(SUBSYSTEMS):
        group = root.add(Group(name, doc=f"subsystem {name.upper()}: executes tasks"))
        interface = group.add(WorkInterface("task", cat, name, seed=seed * 101 + k))
        group.export("co", interface, ["ticks"], {"ticks": "ticks"})
        interfaces[name] = interface
        root.cross_edge(group, "co", monitor, "si", {"ticks": f"ticks_{name}"})
        root.cross_edge(runner, "co", monitor, "si",
                        {element(name, "active"): f"active_{name}"})
    wire_runner(root, runner)
    flow = set(flow_transitions(report.task_net))
    fired: set[str] = set()
    ready = {f"{sub}.ready" for sub in report.task_net.subsystems}
    complete: list[str] = []

    def on_firing(firing) -> None:
        # a new round starts in the very step that ends one, so "all ready" is seen here
        fired.add(firing.transition)
        if not complete and flow <= fired and ready <= set(firing.marking.marked):
            complete.append("every start and completion fired; all subsystems ready")

    runner.add_listener(on_firing)

    def done() -> bool | str:
        if runner.state == -1.0:
            return "task aborted"
        return complete[0] if complete else False

    return root, {"runner": runner, "report": report, "catalogue": cat, "task": task,
                  "monitor": monitor, "tasks": interfaces, "done": done,
                  "duration_s": DEFAULT_DURATION_S}


def judge(outcome, parts) -> dict:
    runner, monitor, interfaces = parts["runner"], parts["monitor"], parts["tasks"]
    task_net = parts["report"].task_net
    names = outcome.names
    numbers = table2_numbers(task_net)
    counts = {n: sum(1 for t in names if numbers.get(t) == n) for n in TABLE2_NUMBERS}
    flow = flow_transitions(task_net)
    lengths = [length for task in interfaces.values() for length in task.lengths]
    state = {1.0: "done", -1.0: "aborted"}.get(runner.state, "running")
    metrics = {
        "transition_counts": counts,
        "transitions_fired": sum(1 for n in counts.values() if n > 0),
        "firings": len(outcome.firings),
        "subtask_starts": {s.name: names.count(task_net.start_of[s.name])
                           for s in task_net.task.subtasks},
        "rounds": names.count("task.restart"),
        "task_state": state,
        "violations": monitor.violations,
        "late_activations": monitor.late,
        "judged_cycles": monitor.judged,
        "ticks": {name: task.ticks for name, task in interfaces.items()},
        "tasks_completed": {name: task.completed for name, task in interfaces.items()},
        "task_length_min_s": round(min(lengths), 4) if lengths else None,
        "task_length_max_s": round(max(lengths), 4) if lengths else None,
        "missed_events": dict(runner.net_state.missed_events),
        "wall_s": round(outcome.wall_s, 3),
    }
    failures = []
    if state == "aborted":
        failures.append(aborted_failure(runner.failures))
    never = [t for t in flow if t not in set(names)]
    if never:
        failures.append("transitions never fired: " + ", ".join(
            f"{t} ({numbers[t]})" if t in numbers else t for t in never))
    if monitor.violations:
        first = next(e for e in monitor.events if e[2] == "ran while not active")
        failures.append(f"{monitor.violations} cycles with a group running while the net had "
                        f"it not active (first: group {first[1]} at cycle {first[0]})")
    if monitor.judged == 0:
        failures.append("no cycle was judged: the run was too short to count ticks")
    return verdict(task_net.task.name, outcome, metrics, failures)
