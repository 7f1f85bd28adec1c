"""Compiling a task into a condition/event net (the paper's Figure 3 pattern, composed).

Every subsystem X has the places ``X.ready`` and ``X.active`` (Figure 3; ``X.active`` gates
X's group). Every subtask s of the normal flow has ``s.pending`` and ``s.done``. The operators
follow Petri Net Plans: an action is start -> running -> end; "after" is a sequence (the start
reads the done places of what it waits for); subtasks without an order between them are
parallel branches, started whenever their subsystems are ready; a synchronisation point starts
several subtasks in one transition (Table 2's transitions 7-10); ``when`` is a sensing
condition on the start (a guard on ``<event>__<subtask>``, which the runner latches: see
`WhenLatch`); a failure is an interrupt of the running action. Names:

==========================  ===============================================================
``X.ready``, ``X.active``   subsystem X free / running a subtask (the group is active)
``s.pending``, ``s.done``   subtask s waiting to start / completed
``s.running``               s running on its one subsystem
``s.X.running``/``s.X.held``  a subtask on several subsystems: X's part running / finished
                            (X stays occupied, gated off, until the whole subtask ends)
``s.ok``, ``s.failing``     several subsystems: no part failed / a part failed
``s.retries_left_K``        K retries are left (one of them is marked)
``task.running``            the task runs (every start reads it)
``task.aborting``           a failure aborts the task: running subtasks are stopped
``task.done``, ``task.aborted``  the end states (all subsystems ready: the safe state)
==========================  ===============================================================

Transitions: ``s.start`` (or ``sync.NAME.start``), ``s.completed`` (event ``X.done``) or per part
``s.X.completed`` and ``s.end``; ``s.failed``/``s.X.failed`` (event ``X.failed``), ``s.X.stop``
(stop the partners of a failed part), ``s.retry_N`` (the N-th retry), ``s.fail`` (the final
failure: abort or alternative), ``s.cancel``/``s.X.cancel``/``s.X.release`` (abort stops
what runs), ``task.abort``, ``task.finish`` or, for a repeating task, ``task.restart``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from mcaframe.petri import Net, Place, Transition
from mcaframe.task.catalogue import Catalogue, parameter_elements, parameter_values
from mcaframe.task.errors import TaskEditError
from mcaframe.task.spec import SubtaskSpec, TaskSpec

TASK_RUNNING, TASK_ABORTING = "task.running", "task.aborting"
TASK_DONE, TASK_ABORTED = "task.done", "task.aborted"
PRIORITY_STOP, PRIORITY_END, PRIORITY_START = 2, 1, 0


def done_event(subsystem: str) -> str:
    return f"{subsystem}.done"


def failed_event(subsystem: str) -> str:
    return f"{subsystem}.failed"


@dataclass(frozen=True)
class Request:
    """What a start transition writes into one subsystem's task interface."""

    subsystem: str
    subtask: str
    action: str
    number: int  # the `action` input
    values: tuple[tuple[str, float], ...]  # task-interface element -> value


@dataclass(frozen=True)
class WhenLatch:
    """A start's ``when``: the guard reads ``condition``, which the runner holds high while
    ``event`` is high or since a rising edge of it that came while ``pending`` was marked,
    until the start fires."""

    event: str
    condition: str  # ``<event>__<subtask>``: one per start, so each latches on its own
    pending: str  # the place of the (first) subtask the start waits in


def when_condition(event: str, subtask: str) -> str:
    """The guard condition of a start waiting for ``event``: ``person_detected__grasp``."""
    return f"{event}__{subtask}"


@dataclass(frozen=True)
class SubtaskPlaces:
    """The places of one subtask (see the module docstring)."""

    pending: str
    done: str | None  # None for an alternative: its completion marks the original's done
    running: Mapping[str, str]  # subsystem -> running place
    held: Mapping[str, str]  # subsystem -> held place (several subsystems only)
    ok: str | None
    failing: str | None
    retries: tuple[str, ...]  # retries_left_0 ... retries_left_N


@dataclass
class Progress:
    """How far a task has come: per subtask "pending", "running", "done", "standby" (an
    alternative not needed yet) or "replaced" (failed, its alternative stands in); the running
    subtasks' parts ("running" or "held") and the retries left. Read from a marking by
    `TaskNet.progress`, and the initial state of a replanned or edited net."""

    states: dict[str, str] = field(default_factory=dict)
    parts: dict[str, dict[str, str]] = field(default_factory=dict)
    retries_left: dict[str, int] = field(default_factory=dict)
    failing: set[str] = field(default_factory=set)

    def subtasks_in(self, state: str) -> list[str]:
        return [name for name, s in self.states.items() if s == state]

    def to_dict(self) -> dict:
        return {"states": dict(self.states), "parts": {k: dict(v) for k, v in self.parts.items()},
                "retries_left": dict(self.retries_left), "failing": sorted(self.failing)}


@dataclass(frozen=True, eq=False)
class TaskNet:
    """A compiled task: the net, and what the runner needs to drive the subsystems by it."""

    task: TaskSpec
    catalogue: Catalogue
    net: Net
    subsystems: tuple[str, ...]  # the subsystems this task uses, catalogue order
    places: Mapping[str, SubtaskPlaces]
    starts: Mapping[str, tuple[Request, ...]]  # start transition -> requests
    start_of: Mapping[str, str]  # subtask -> its start transition
    stops: Mapping[str, tuple[str, ...]]  # transition -> subsystems it sets idle
    subtask_of: Mapping[str, str]  # transition -> subtask
    end_places: tuple[str, ...]
    abort_transitions: frozenset[str] = frozenset()
    version: int = 1
    latches: Mapping[str, WhenLatch] = field(default_factory=dict)  # start transition -> latch

    @property
    def ready(self) -> dict[str, str]:
        return {s: f"{s}.ready" for s in self.subsystems}

    @property
    def active(self) -> dict[str, str]:
        return {s: f"{s}.active" for s in self.subsystems}

    def progress(self, marked: set[str] | frozenset[str]) -> Progress:
        """The task's progress in a marking (the set of marked place ids)."""
        out = Progress()
        standby = self.task.standby
        for name, p in self.places.items():
            parts = {sub: "running" for sub, place in p.running.items() if place in marked}
            parts.update({sub: "held" for sub, place in p.held.items() if place in marked})
            if parts:
                out.states[name] = "running"
                out.parts[name] = parts
            elif p.pending in marked:
                out.states[name] = "pending"
            elif p.done is not None and p.done in marked:
                out.states[name] = "done"
            elif name in standby:
                out.states[name] = "standby"
            else:
                out.states[name] = "replaced"
            for k, place in enumerate(p.retries):
                if place in marked:
                    out.retries_left[name] = k
            if p.failing is not None and p.failing in marked:
                out.failing.add(name)
        if TASK_DONE in marked:  # task.finish consumed the done places
            for s in self.task.regular:
                out.states[s.name] = "done"
        return out


def compile_task(task: TaskSpec, catalogue: Catalogue, progress: Progress | None = None,
                 *, version: int = 1) -> TaskNet:
    """The net of ``task`` (already checked against ``catalogue`` by `check.check_task`),
    starting from ``progress`` (default: nothing done yet)."""
    return _Compiler(task, catalogue, progress, version).build()


class _Compiler:
    def __init__(self, task: TaskSpec, catalogue: Catalogue, progress: Progress | None,
                 version: int):
        self.task, self.catalogue, self.version = task, catalogue, version
        self.progress = progress
        used = {sub for s in task.subtasks for sub in s.subsystems}
        self.subsystems = tuple(s for s in catalogue.subsystem_names if s in used)
        self.place_list: list[Place] = []
        self.marked: set[str] = set()
        self.transitions: list[Transition] = []
        self.places: dict[str, SubtaskPlaces] = {}
        self.starts: dict[str, tuple[Request, ...]] = {}
        self.start_of: dict[str, str] = {}
        self.stops: dict[str, tuple[str, ...]] = {}
        self.subtask_of: dict[str, str] = {}
        self.latches: dict[str, WhenLatch] = {}
        self.standby = task.standby
        self.can_abort = any(s.on_failure.then == "abort" for s in task.subtasks)

    # ---- helpers
    def place(self, pid: str, doc: str, *, marked: bool = False, group: str | None = None) -> str:
        self.place_list.append(Place(pid, initial=0, group=group, doc=doc))
        if marked:
            self.marked.add(pid)
        return pid

    def transition(self, tid: str, pre, post, doc: str, *, event: str | None = None,
                   guard: str | None = None, priority: int = PRIORITY_START,
                   subtask: str | None = None, stops: tuple[str, ...] = ()) -> None:
        self.transitions.append(Transition(tid, tuple(dict.fromkeys(pre)),
                                           tuple(dict.fromkeys(post)), event=event, guard=guard,
                                           priority=priority, doc=doc))
        if subtask is not None:
            self.subtask_of[tid] = subtask
        if stops:
            self.stops[tid] = stops

    # ---- the net
    def build(self) -> TaskNet:
        task = self.task
        state = self._initial_states()
        busy = {sub for name, parts in state["parts"].items() for sub in parts}
        for sub in self.subsystems:
            self.place(f"{sub}.ready", f"subsystem {sub} is ready", marked=sub not in busy)
            self.place(f"{sub}.active", f"subsystem {sub} is active", group=sub,
                       marked=sub in busy and any(
                           parts.get(sub) == "running" for parts in state["parts"].values()))
        self.place(TASK_RUNNING, "the task runs: subtasks may start", marked=True)
        if self.can_abort:
            self.place(TASK_ABORTING, "a failure aborts the task: what runs is stopped")
            self.place(TASK_ABORTED, "the task was aborted; every subsystem is ready (safe "
                                     "state)")
        if not task.repeat:
            self.place(TASK_DONE, "every subtask is done")
        for s in task.subtasks:
            self._subtask_places(s, state)
        for group in self._start_groups():
            self._start(group)
        for s in task.subtasks:
            self._completion(s)
            self._failure(s)
            if self.can_abort:
                self._cancel(s)
        regular_done = [self.places[s.name].done for s in task.regular]
        if task.repeat:
            pending = [self.places[s.name].pending for s in task.regular]
            self.transition("task.restart", [TASK_RUNNING, *regular_done],
                            [TASK_RUNNING, *pending], "every subtask is done: start again",
                            priority=PRIORITY_END)
        else:
            self.transition("task.finish", [TASK_RUNNING, *regular_done], [TASK_DONE],
                            "every subtask is done: the task is complete",
                            priority=PRIORITY_END)
        if self.can_abort:
            ready = [f"{sub}.ready" for sub in self.subsystems]
            self.transition("task.abort", [TASK_ABORTING, *ready], [TASK_ABORTED, *ready],
                            "everything is stopped: the task ends in the safe state",
                            priority=PRIORITY_STOP)
        places = [Place(p.id, initial=1 if p.id in self.marked else 0, group=p.group, doc=p.doc)
                  for p in self.place_list]
        net = Net(f"task_{task.name}", places, self.transitions, mode="ce",
                  doc=task.doc or f"task '{task.name}' compiled by mcaframe.task")
        ends = ((TASK_ABORTED,) if self.can_abort else ()) + (() if task.repeat else
                                                               (TASK_DONE,))
        aborting = frozenset(t.id for t in self.transitions
                             if TASK_ABORTING in dict(t.inputs) or TASK_ABORTING in dict(t.outputs))
        return TaskNet(task, self.catalogue, net, self.subsystems, self.places, self.starts,
                       self.start_of, self.stops, self.subtask_of, ends, aborting, self.version,
                       self.latches)

    def _initial_states(self) -> dict:
        task, progress = self.task, self.progress
        states = {s.name: ("standby" if s.name in self.standby else "pending")
                  for s in task.subtasks}
        parts: dict[str, dict[str, str]] = {}
        retries: dict[str, int] = {}
        failing: set[str] = set()
        if progress is not None:
            for name, old in progress.states.items():
                s = task.subtask(name)
                if s is None:
                    if old == "running":
                        raise TaskEditError(f"task '{task.name}': subtask '{name}' is running; "
                                            "a new plan must keep it")
                    continue
                states[name] = old
                if old == "running":
                    given = progress.parts.get(name, {})
                    if set(given) != set(s.subsystems):
                        raise TaskEditError(
                            f"task '{task.name}': subtask '{name}' runs on "
                            f"{', '.join(sorted(given))}; a new plan cannot move it to "
                            f"{', '.join(s.subsystems)}")
                    parts[name] = dict(given)
            retries = dict(progress.retries_left)
            failing = set(progress.failing)
            owners: dict[str, str] = {}
            for name, parts_of in parts.items():
                for sub in parts_of:
                    if sub in owners:
                        raise TaskEditError(f"task '{task.name}': subsystem '{sub}' runs both "
                                            f"'{owners[sub]}' and '{name}'")
                    owners[sub] = name
        return {"states": states, "parts": parts, "retries": retries, "failing": failing}

    def _subtask_places(self, s: SubtaskSpec, state: dict) -> None:
        name, st = s.name, state["states"][s.name]
        parts = state["parts"].get(name, {})
        pending = self.place(f"{name}.pending", f"subtask {name} waits to start",
                             marked=st == "pending")
        done = None
        if name not in self.standby:
            done = self.place(f"{name}.done", f"subtask {name} is done", marked=st == "done")
        running, held = {}, {}
        ok = failing = None
        if len(s.subsystems) == 1:
            sub = s.subsystems[0]
            running[sub] = self.place(f"{name}.running", f"subtask {name} runs on {sub}",
                                      marked=parts.get(sub) == "running")
        else:
            for sub in s.subsystems:
                running[sub] = self.place(f"{name}.{sub}.running",
                                          f"{sub} runs its part of {name}",
                                          marked=parts.get(sub) == "running")
                held[sub] = self.place(f"{name}.{sub}.held",
                                       f"{sub} finished its part of {name} and waits",
                                       marked=parts.get(sub) == "held")
            is_failing = name in state["failing"]
            ok = self.place(f"{name}.ok", f"no part of {name} failed",
                            marked=bool(parts) and not is_failing)
            failing = self.place(f"{name}.failing", f"a part of {name} failed",
                                 marked=bool(parts) and is_failing)
        retries: tuple[str, ...] = ()
        n = s.on_failure.retries
        if n:
            left = state["retries"].get(name, n)
            left = min(max(left, 0), n)
            retries = tuple(self.place(f"{name}.retries_left_{k}",
                                       f"{k} retries of {name} are left", marked=k == left)
                            for k in range(n + 1))
        self.places[name] = SubtaskPlaces(pending, done, running, held, ok, failing, retries)

    def _start_groups(self) -> list[list[SubtaskSpec]]:
        """Subtasks that start in one transition: a sync point's members, else one each."""
        groups: list[list[SubtaskSpec]] = []
        by_sync: dict[str, list[SubtaskSpec]] = {}
        for s in self.task.subtasks:
            if s.sync is None:
                groups.append([s])
            elif s.sync in by_sync:
                by_sync[s.sync].append(s)
            else:
                by_sync[s.sync] = [s]
                groups.append(by_sync[s.sync])
        return groups

    def _start(self, group: list[SubtaskSpec]) -> None:
        first = group[0]
        tid = f"sync.{first.sync}.start" if first.sync else f"{first.name}.start"
        pre = [TASK_RUNNING]
        post = [TASK_RUNNING]
        requests = []
        for s in group:
            p = self.places[s.name]
            pre.append(p.pending)
            for dep in s.after:
                dep_done = self.places[dep].done
                assert dep_done is not None, "nobody waits for an alternative (spec checks)"
                pre.append(dep_done)
                post.append(dep_done)
            for sub in s.subsystems:
                pre.append(f"{sub}.ready")
                post += [p.running[sub], f"{sub}.active"]
                requests.append(self._request(s, sub))
            if p.ok is not None:
                post.append(p.ok)
            self.start_of[s.name] = tid
        when = first.when
        names = " and ".join(s.name for s in group)
        guard = None
        if when:
            latch = WhenLatch(when, when_condition(when, first.name),
                              self.places[first.name].pending)
            self.latches[tid] = latch
            guard = f"{latch.condition} > 0.5"
        self.transition(tid, pre, post, f"start {names}" + (f" when {when}" if when else ""),
                        guard=guard, priority=PRIORITY_START, subtask=first.name)
        self.starts[tid] = tuple(requests)

    def _request(self, s: SubtaskSpec, sub: str) -> Request:
        catalogue = self.catalogue
        action = catalogue.action(s.action)
        assert action is not None, "checked by check_task"
        given = s.parameter_dict
        values: list[tuple[str, float]] = []
        elements = parameter_elements(action)
        k = 0
        for p in action.parameters:
            value = given.get(p.name, p.default)
            floats = parameter_values(catalogue, p, value)
            for v in floats:
                values.append((elements[k], v))
                k += 1
        return Request(sub, s.name, s.action, catalogue.action_number(sub, s.action),
                       tuple(values))

    def _finish_post(self, s: SubtaskSpec) -> list[str]:
        """Where a completion puts its token: the subtask's done place, or for an
        alternative the done place of the subtask it stands in for."""
        target = s.name
        while target in self.standby:
            owner = self.task.alternative_of(target)
            assert owner is not None, "an alternative stands in for a subtask"
            target = owner
        done = self.places[target].done
        assert done is not None
        return [done]

    def _reset_counter(self, s: SubtaskSpec, k: int | None) -> tuple[list[str], list[str]]:
        """(pre, post) arcs putting the retry counter back to full from ``k`` left."""
        p = self.places[s.name]
        if not p.retries or k is None:
            return [], []
        full = p.retries[-1]
        return [p.retries[k]], [full]

    def _counter_variants(self, s: SubtaskSpec) -> list[int | None]:
        """Retry counts a completion must reset: every one in a repeating task or after an
        alternative; none otherwise (the counter is not read again)."""
        p = self.places[s.name]
        if p.retries and self.task.repeat:
            return list(range(len(p.retries)))
        return [None]

    def _completion(self, s: SubtaskSpec) -> None:
        p = self.places[s.name]
        finish = self._finish_post(s)
        subs = s.subsystems
        for k in self._counter_variants(s):
            suffix = "" if k is None or k == len(p.retries) - 1 else f".{k}"
            reset_pre, reset_post = self._reset_counter(s, k)
            if k == len(p.retries) - 1:
                reset_pre, reset_post = [p.retries[k]], [p.retries[k]]
            if len(subs) == 1:
                sub = subs[0]
                self.transition(f"{s.name}.completed{suffix}",
                                [p.running[sub], f"{sub}.active", *reset_pre],
                                [*finish, f"{sub}.ready", *reset_post],
                                f"{sub} completed {s.name}", event=done_event(sub),
                                subtask=s.name)
            else:
                ready = [f"{sub}.ready" for sub in subs]
                self.transition(f"{s.name}.end{suffix}",
                                [p.ok, *p.held.values(), *reset_pre],
                                [*finish, *ready, *reset_post],
                                f"every part of {s.name} is done", priority=PRIORITY_END,
                                subtask=s.name)
        if len(subs) > 1:
            for sub in subs:
                self.transition(f"{s.name}.{sub}.completed", [p.running[sub], f"{sub}.active"],
                                [p.held[sub]], f"{sub} completed its part of {s.name}",
                                event=done_event(sub), subtask=s.name)

    def _failure(self, s: SubtaskSpec) -> None:
        p = self.places[s.name]
        subs = s.subsystems
        policy = s.on_failure
        ready = [f"{sub}.ready" for sub in subs]
        if len(subs) == 1:
            sub = subs[0]
            occupied = [p.running[sub], f"{sub}.active"]
            event: str | None = failed_event(sub)
            priority = PRIORITY_START
            what = f"{sub} failed {s.name}"
        else:
            for sub in subs:
                self.transition(f"{s.name}.{sub}.failed",
                                [p.ok, p.running[sub], f"{sub}.active"],
                                [p.failing, p.held[sub]],
                                f"{sub} failed its part of {s.name}", event=failed_event(sub),
                                subtask=s.name)
                self.transition(f"{s.name}.{sub}.stop",
                                [p.failing, p.running[sub], f"{sub}.active"],
                                [p.failing, p.held[sub]],
                                f"a part of {s.name} failed: stop {sub}",
                                priority=PRIORITY_STOP, subtask=s.name, stops=(sub,))
            assert p.failing is not None, "a subtask on several subsystems has a failing place"
            occupied = [p.failing, *p.held.values()]
            event, priority = None, PRIORITY_STOP
            what = f"{s.name} failed"
        n = policy.retries
        for attempt in range(1, n + 1):
            left = n - attempt + 1
            self.transition(f"{s.name}.retry_{attempt}",
                            [*occupied, p.retries[left]],
                            [p.pending, *ready, p.retries[left - 1]],
                            f"{what}: retry {attempt} of {n}", subtask=s.name, event=event,
                            priority=priority)
        counter_pre, counter_post = ([p.retries[0]], [p.retries[-1]]) if n else ([], [])
        if policy.then == "alternative":
            assert policy.alternative is not None
            alt = self.places[policy.alternative]
            self.transition(f"{s.name}.fail", [*occupied, *counter_pre],
                            [alt.pending, *ready, *counter_post],
                            f"{what}: {policy.alternative} runs instead", subtask=s.name,
                            event=event, priority=priority)
        else:
            self.transition(f"{s.name}.fail", [*occupied, *counter_pre, TASK_RUNNING],
                            [TASK_ABORTING, *ready, *counter_post],
                            f"{what}: abort the task", subtask=s.name, event=event,
                            priority=priority)

    def _cancel(self, s: SubtaskSpec) -> None:
        p = self.places[s.name]
        if len(s.subsystems) == 1:
            sub = s.subsystems[0]
            self.transition(f"{s.name}.cancel",
                            [TASK_ABORTING, p.running[sub], f"{sub}.active"],
                            [TASK_ABORTING, f"{sub}.ready", p.pending],
                            f"the task aborts: stop {s.name} on {sub}", priority=PRIORITY_STOP,
                            subtask=s.name, stops=(sub,))
            return
        for sub in s.subsystems:
            self.transition(f"{s.name}.{sub}.cancel",
                            [TASK_ABORTING, p.running[sub], f"{sub}.active"],
                            [TASK_ABORTING, f"{sub}.ready"],
                            f"the task aborts: stop {sub}'s part of {s.name}",
                            priority=PRIORITY_STOP, subtask=s.name, stops=(sub,))
            self.transition(f"{s.name}.{sub}.release", [TASK_ABORTING, p.held[sub]],
                            [TASK_ABORTING, f"{sub}.ready"],
                            f"the task aborts: release {sub} from {s.name}",
                            priority=PRIORITY_STOP, subtask=s.name)
