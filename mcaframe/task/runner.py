"""TaskRunner: the coordination module that runs a compiled task (the planning level's output).

It holds the verified net of a `TaskNet`, gates each subsystem's group by its ``X.active``
place (ready/active, the paper's Figure 3), and is the paper's controller selection: when a
start transition fires it writes the action, the parameters and a new request counter into
the task interfaces of the subsystems it starts. It reads back each subsystem's ``status`` and
``request_done`` and turns "done" and "failed" of the current request into the net's
``X.done`` / ``X.failed`` events; the catalogue's events are levels on its sensor inputs that
``when`` conditions read, latched: a rising edge that comes while the subtask waits holds its
start's condition until the start fires.

Its ports come from the catalogue, not from the net, so a new net (a replanned task, an
operator's edit) replaces the running one without touching the compiled plan:

- sensor inputs: ``<X>_status``, ``<X>_request_done``, ``<X>_failure`` per subsystem, then
  one per catalogue event;
- controller outputs: per subsystem ``<X>_active`` (the gate flag), ``<X>_action``,
  ``<X>_request`` and its parameter elements (``<X>_<action>_<parameter>[_<element>]``),
  then ``state`` (0 running, 1 done, -1 aborted), ``net_version``, ``last_fired``;
- sensor outputs: ``state``, ``net_version``, ``firings``, ``subtasks_done``,
  ``subtasks_running``, ``replans``, ``edits``, ``missed_events``.

Everything happens in ``sense()`` (as in `mcaframe.coordination`): a swap to a new net is done
at the start of it, before any event of that cycle, so the gates change at the next cycle
boundary like after any firing. Replanning: a failure of a subtask without a declared
``on_failure`` goes to ``replanner(context)`` when one is set; the new task it returns is
compiled from the current progress, verified, and swapped in. Edits (`edit`) are verified
before they are queued. Every net, swap and firing goes into the MCAP log when recording.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass

from mcaframe.errors import ParameterError
from mcaframe.module import Module
from mcaframe.parameter import Parameter
from mcaframe.petri import Firing, NetState, PriorityPolicy
from mcaframe.petri.pnml import write_pnml
from mcaframe.task.catalogue import (
    DONE,
    FAILED,
    SEPARATOR,
    Catalogue,
    runner_ports,
)
from mcaframe.task.compile import (
    TASK_ABORTED,
    TASK_DONE,
    TASK_RUNNING,
    Progress,
    TaskNet,
    done_event,
    failed_event,
)
from mcaframe.task.edits import Edit
from mcaframe.task.errors import TaskEditError, TaskRejected
from mcaframe.task.planner import examine
from mcaframe.task.spec import TaskSpec
from mcaframe.task.subtasks import without_subtask

log = logging.getLogger("mcaframe.task")

RUNNING_STATE, DONE_STATE, ABORTED_STATE = 0.0, 1.0, -1.0


@dataclass(frozen=True)
class ReplanContext:
    """What a replanner is told: the task and how far it got, which subtask failed where."""

    task: TaskSpec
    progress: Progress
    subtask: str
    subsystem: str
    failure: float
    time: float


Replanner = Callable[[ReplanContext], "TaskSpec | None"]
def element(subsystem: str, name: str) -> str:
    """The runner's element for a subsystem's port: ``right_arm_status``."""
    return f"{subsystem}{SEPARATOR}{name}"


class TaskRunner(Module):
    """Runs a verified task net and drives the subsystems' task interfaces by it."""

    output_passes = {"so": "sense", "co": "sense"}

    max_firings_per_cycle = Parameter(
        64, range=(1, 100_000), doc="controllable firings (starts, stops, ends) per cycle")

    def __init__(self, name: str, task_net: TaskNet, *, replanner: Replanner | None = None,
                 replan_in_background: bool = False, replan_swap_cycles: int | None = None,
                 **parameters):
        """``replan_in_background``: run the replanner and the verification of its task on a
        thread of their own instead of inside the cycle (for the real-time clock, where a
        verification of many subtasks would overrun the cycle); the failed subtask waits, the
        rest of the task goes on, and the new net is swapped in at the first cycle after it
        is verified. The default keeps a simulated run deterministic.

        ``replan_swap_cycles=n`` (with ``replan_in_background``): swap in exactly n cycles
        after the failing cycle, waiting for the thread then if it is not ready yet, so a
        background replan on the simulated clock lands at a defined cycle whatever the
        machine's speed."""
        self.catalogue: Catalogue = task_net.catalogue
        self.replanner = replanner
        self.replan_in_background = replan_in_background
        self.replan_swap_cycles = _swap_cycles(replan_swap_cycles)
        cat = self.catalogue
        self.subsystem_names = cat.subsystem_names
        inputs, outputs = runner_ports(cat)
        super().__init__(name, sensor_inputs=tuple(inputs),
                         sensor_outputs=("state", "net_version", "firings", "subtasks_done",
                                         "subtasks_running", "replans", "edits",
                                         "missed_events"),
                         controller_outputs=tuple(outputs), **parameters)
        self._initial = task_net
        n = len(self.subsystem_names)
        self._event_slots = tuple((3 * n + k, event) for k, event in enumerate(cat.event_names))
        self._published: tuple = ()
        self._listeners: list[Callable[[Firing], None]] = []
        self._lock = threading.Lock()
        self._recorders: list = []  # every recording of this run (a log, a live view)
        self.reset()

    # ---------------------------------------------------------------- state
    def reset(self) -> None:
        self._install(self._initial)
        self.requests = dict.fromkeys(self.subsystem_names, 0)  # last request per subsystem
        self._handled = dict.fromkeys(self.subsystem_names, 0.0)
        self._queued: QueuedEdit | None = None
        self._deferred: dict[str, tuple] = {}
        self._replanning: _ReplanJob | None = None
        self._cycle = 0  # cycles this runner has sensed (a background replan's due cycle)
        self.history: list[dict] = []  # every net, swap and refusal, in order
        self.replans = 0
        self.edits = 0
        self.failures: list[dict] = []
        self._latched: set[str] = set()  # `when` conditions latched by an event's rising edge
        self._levels: dict[str, float] = {}  # each event's level in the previous cycle
        self.co[:] = 0.0
        self._publish()

    def _install(self, task_net: TaskNet) -> None:
        self.task_net = task_net
        self.net_state = NetState(task_net.net, policy=PriorityPolicy())
        self.net_state.add_listener(self._on_firing)
        self._index = {p.id: i for i, p in enumerate(task_net.net.places)}
        self._progress_key: tuple[int, int] | None = None
        self._done_bit = self._index.get(TASK_DONE)
        self._aborted_bit = self._index.get(TASK_ABORTED)
        self._active = [(self.CO[element(sub, "active")], self._index.get(f"{sub}.active"))
                        for sub in self.subsystem_names]
        self._latches = tuple((latch.event, latch.condition, self._index[latch.pending])
                              for latch in task_net.latches.values())

    @property
    def net(self):
        return self.task_net.net

    @property
    def version(self) -> int:
        return self.task_net.version

    @property
    def marked(self) -> frozenset[str]:
        return frozenset(self.net_state.marking.marked)

    def progress(self) -> Progress:
        """How far the running task has come."""
        return self.task_net.progress(self.marked)

    @property
    def state(self) -> float:
        """0 running, 1 done, -1 aborted (the ``state`` outputs)."""
        bits = self.net_state.bits
        if self._done_bit is not None and (bits >> self._done_bit) & 1:
            return DONE_STATE
        if self._aborted_bit is not None and (bits >> self._aborted_bit) & 1:
            return ABORTED_STATE
        return RUNNING_STATE

    @property
    def finished(self) -> bool:
        """True once the task is done or aborted (a repeating task is never done)."""
        return self.state != RUNNING_STATE

    def add_listener(self, listener: Callable[[Firing], None]) -> None:
        """Call ``listener(firing)`` after each firing, across net swaps."""
        self._listeners.append(listener)

    def remove_listener(self, listener: Callable[[Firing], None]) -> None:
        self._listeners.remove(listener)

    # ---------------------------------------------------------------- the cycle
    def sense(self) -> None:
        if self._deferred:
            for sub, (number, values) in list(self._deferred.items()):
                self._write_request(sub, number, values)
        if self._queued is not None:
            self._apply_queued()
        self._cycle += 1
        job = self._replanning
        if job is not None and self._replan_due(job):
            self._finish_replan(job)
        values = self.si.tolist()
        for k, sub in enumerate(self.subsystem_names):
            request = self.requests[sub]
            if not request or self._handled[sub] == request:
                continue
            status, done_for = values[3 * k], values[3 * k + 1]
            if done_for != request or status not in (DONE, FAILED):
                continue
            self._handled[sub] = request
            if status == DONE:
                self.net_state.post_event(done_event(sub))
            else:
                self._failed(sub, values[3 * k + 2])
        state = self.net_state  # after a replan inside this cycle: the new net
        conditions = state.conditions
        for k, event in self._event_slots:
            conditions[event] = values[k]
        self._latch_events(conditions)
        limit = self.max_firings_per_cycle
        fired = 0
        while fired < limit and state.step() is not None:
            fired += 1
        key = (self.version, state.firings, state.missed_total)
        if key != self._published:
            self._publish()

    def _latch_events(self, conditions: dict[str, float]) -> None:
        """Each start's ``when`` condition: high while its event is, or from a rising edge of
        the event that came while the subtask waited (pending) until the start fires."""
        bits = self.net_state.bits
        levels, latched = self._levels, self._latched
        for event, condition, pending in self._latches:
            high = conditions[event] > 0.5
            if high and levels.get(event, 0.0) <= 0.5 and (bits >> pending) & 1:
                latched.add(condition)
            conditions[condition] = 1.0 if high or condition in latched else 0.0
        for _, event in self._event_slots:
            levels[event] = conditions[event]

    def _failed(self, sub: str, code: float) -> None:
        progress = self.progress()
        subtask = next((name for name, parts in progress.parts.items()
                        if parts.get(sub) == "running"), None)
        self.failures.append({"t": self.time.now, "subsystem": sub, "subtask": subtask,
                              "failure": code})
        spec = self.task_net.task.subtask(subtask) if subtask else None
        if spec is not None and not spec.on_failure.declared and self.replanner is not None:
            context = ReplanContext(self.task_net.task, progress, spec.name, sub, code,
                                    self.time.now)
            if self.replan_in_background:
                if self._replanning is None:
                    self._replanning = _ReplanJob(self, context)
                    self._replanning.due = self._cycle + (self.replan_swap_cycles or 1)
                    return
                self._note("replan-busy", subtask=spec.name)  # one replan at a time
            else:
                try:
                    if self._replan(context):
                        return
                except Exception as error:  # noqa: BLE001 - a replanner's bug: fail safe
                    self._note("replan-declined", subtask=spec.name,
                               error=f"{type(error).__name__}: {error}")
                    log.error("%s: replanner failed for '%s': %s: %s", self.path, spec.name,
                              type(error).__name__, error)
        self.net_state.post_event(failed_event(sub))

    @property
    def replanning(self) -> bool:
        """True while a background replan is being planned and verified."""
        return self._replanning is not None

    def _replan_due(self, job: _ReplanJob) -> bool:
        """Swap now? When the thread is done; with ``replan_swap_cycles``, exactly at the due
        cycle (waiting for the thread if it is still planning)."""
        n = _swap_cycles(self.replan_swap_cycles)
        if n is None:
            return job.finished
        if self._cycle < job.due:
            return False
        job.join()
        return True

    def wait_for_replan(self, timeout: float | None = None) -> bool:
        """Block until a background replan is ready (it is swapped in at the next cycle);
        True if none is pending any more. For tests and tools on the simulated clock, whose
        cycles would otherwise outrun the planner's thread."""
        job = self._replanning
        if job is None:
            return True
        job.join(timeout)
        return job.finished

    def _finish_replan(self, job: _ReplanJob) -> None:
        """A background replan is ready: swap its net in, or fail the subtask as declared."""
        self._replanning = None
        context = job.context
        if TASK_RUNNING not in self.marked:
            self._note("replan-discarded", subtask=context.subtask)  # aborted meanwhile
            return
        if job.result is not None:
            new_task, start, problems, report = job.result
            progress = self.progress()
            if progress != context.progress or job.base_version != self.version:
                # the task moved on (or an edit came first): verify from where it is now
                start = _without_failed(progress, context.subtask, new_task)
                problems, report, _ = examine(new_task, self.catalogue, progress=start,
                                              version=self.version + 1)
            if self._accept_replan(context, problems, report):
                return
        else:
            self._note("replan-declined", subtask=context.subtask,
                       **({"error": job.error} if job.error else {}))
        self.net_state.post_event(failed_event(context.subsystem))

    def _replan(self, context: ReplanContext) -> bool:
        new_task = self.replanner(context)  # type: ignore[misc]
        if new_task is None:
            self._note("replan-declined", subtask=context.subtask)
            return False
        start = _without_failed(context.progress, context.subtask, new_task)
        problems, report, _ = examine(new_task, self.catalogue, progress=start,
                                      version=self.version + 1)
        return self._accept_replan(context, problems, report)

    def _accept_replan(self, context: ReplanContext, problems, report) -> bool:
        if problems:
            self._note("replan-refused", subtask=context.subtask,
                       problems=[p.message for p in problems])
            log.warning("%s: the replanned task for the failure of '%s' is refused: %s",
                        self.path, context.subtask, "; ".join(p.message for p in problems))
            return False
        self.replans += 1
        self._swap(report.task_net, f"replanned after '{context.subtask}' failed on "
                                    f"{context.subsystem}")
        return True

    # ---------------------------------------------------------------- firings
    def _on_firing(self, firing: Firing) -> None:
        tid = firing.transition
        tn = self.task_net
        latch = tn.latches.get(tid)
        if latch is not None:  # the start consumed its latch; the level alone counts again
            self._latched.discard(latch.condition)
            conditions = self.net_state.conditions
            conditions[latch.condition] = 1.0 if conditions[latch.event] > 0.5 else 0.0
        requests = tn.starts.get(tid, ())
        if len(requests) > 1:
            # one transition starts several subsystems: some were active already, the others
            # become active at the next cycle boundary; handing the requests over in the next
            # cycle lets all of them begin in the same control pass
            for request in requests:
                self._deferred[request.subsystem] = (request.number, request.values)
        for request in requests if len(requests) == 1 else ():
            self._write_request(request.subsystem, request.number, request.values)
        for sub in tn.stops.get(tid, ()):
            self._write_request(sub, 0, ())
        if self._recorders:
            record = {"transition": tid, "event": firing.event, "version": tn.version,
                      "subtask": tn.subtask_of.get(tid), "marked": list(firing.marking.marked)}
            for recorder in tuple(self._recorders):
                recorder.log_json(f"/{self.path}/firings", self.time.now, record)
        for listener in tuple(self._listeners):
            listener(firing)

    def _write_request(self, sub: str, number: int, values) -> None:
        self._deferred.pop(sub, None)
        co, index = self.co, self.CO
        co[index[element(sub, "action")]] = number
        for name, value in values:
            co[index[element(sub, name)]] = value
        self.requests[sub] += 1
        co[index[element(sub, "request")]] = self.requests[sub]

    def _publish(self) -> None:
        state_ = self.net_state
        self._published = (self.version, state_.firings, state_.missed_total)
        bits = state_.bits
        co, so = self.co, self.so
        for slot, place in self._active:
            co[slot] = 1.0 if place is not None and (bits >> place) & 1 else 0.0
        state = self.state
        co[self.CO.state] = state
        co[self.CO.net_version] = self.version
        co[self.CO.last_fired] = self.net_state.last_fired
        key = (self.version, self.net_state.firings)
        if key != self._progress_key:
            self._progress_key = key
            self._progress = self.progress()
        progress = self._progress
        so[:] = (state, self.version, self.net_state.firings,
                 len(progress.subtasks_in("done")), len(progress.subtasks_in("running")),
                 self.replans, self.edits, self.net_state.missed_total)

    # ---------------------------------------------------------------- swaps and edits
    def edit(self, change: Edit | TaskSpec, *, reason: str = "operator edit"):
        """Change the running task (reorder, cancel or insert pending subtasks: see
        `mcaframe.task.edits`, or give the whole new `TaskSpec`). The new net is compiled from
        the current progress and verified here, in the caller's thread; `TaskRejected` (or
        `TaskEditError`) leaves the running task as it is. A sound edit replaces the net at
        the runner's next cycle. Returns the new net's `TaskReport`."""
        return self.queue_edit(change, reason=reason).report

    def cancel_running(self, name: str | None = None, *, reason: str | None = None):
        """Drop the running subtask ``name`` (the only running one when None): its subsystems
        are stopped and what waited for it waits for what it waited for (see
        `edits.cancel`). Verified as an edit; returns the new net's `TaskReport`."""
        return self.queue_running(name, restart=False, reason=reason).report

    def restart_running(self, name: str | None = None, *, reason: str | None = None):
        """Start the running subtask ``name`` (the only running one when None) over: its
        subsystems are stopped and it is started again with a new request, as when it first
        started (its retries left stay). Verified as an edit; returns the `TaskReport`."""
        return self.queue_running(name, restart=True, reason=reason).report

    def running_subtask(self, name: str | None = None) -> str:
        """``name`` if it runs now, the only running subtask when None, else TaskEditError."""
        running = self.progress().subtasks_in("running")
        if name is None:
            if len(running) != 1:
                raise TaskEditError(f"{self.path}: {len(running)} subtasks run now "
                                    f"({', '.join(running) or 'none'}): name one")
            return running[0]
        if name not in running:
            state = self.progress().states.get(name)
            known = "no such subtask" if state is None else f"it is {state}"
            raise TaskEditError(f"{self.path}: '{name}' is not running ({known}; running: "
                                f"{', '.join(running) or 'none'})")
        return name

    def queue_running(self, name: str | None, *, restart: bool,
                      reason: str | None = None) -> QueuedEdit:
        """`cancel_running` or `restart_running`, returning the queued edit (`queue_edit`)."""
        subtask = self.running_subtask(name)
        what = "restart" if restart else "cancel"
        if not restart and self.task_net.task.alternative_of(subtask) is not None:
            raise TaskEditError(f"{self.path}: cannot cancel '{subtask}': it stands in for "
                                f"'{self.task_net.task.alternative_of(subtask)}'")

        def change(task: TaskSpec, progress: Progress) -> TaskSpec:
            return task if restart else without_subtask(task, subtask)

        def start(progress: Progress) -> Progress:
            if progress.states.get(subtask) != "running":
                raise TaskEditError(f"{self.path}: '{subtask}' no longer runs "
                                    f"(it is {progress.states.get(subtask, 'gone')})")
            return _stopped(progress, subtask, restart)

        return self.queue_edit(change, reason=reason or f"{what} running '{subtask}'",
                               start=start)

    def queue_edit(self, change: Edit | TaskSpec, *, reason: str = "operator edit",
                   start: Callable[[Progress], Progress] | None = None) -> QueuedEdit:
        """`edit`, returning the queued edit itself: its `report`, and `wait(timeout)` for the
        runner's next cycle to apply it (or to refuse it, when the task moved on meanwhile
        and the edit no longer fits). ``start``: the progress the new net starts from, made
        from the current one (default: the current one)."""
        with self._lock:
            if TASK_RUNNING not in self.marked:
                raise TaskEditError(f"{self.path}: the task is no longer running (done or "
                                    "aborting); there is nothing to edit")
            progress = self.progress()
            task = change if isinstance(change, TaskSpec) else change(self.task_net.task,
                                                                       progress)
            begin = progress if start is None else start(progress)
            problems, report, _ = examine(task, self.catalogue, progress=begin,
                                          version=self.version + 1)
            if problems:
                self._note("edit-refused", reason=reason, problems=[p.message for p in problems])
                raise TaskRejected(problems, report)
            if self._queued is not None:  # a later edit replaces one not yet applied
                self._queued.settle(False, [f"replaced by the later edit '{reason}'"])
            self._queued = QueuedEdit(report, progress, task, reason, start)
            return self._queued

    def _apply_queued(self) -> None:
        with self._lock:
            queued = self._queued
            self._queued = None
        assert queued is not None
        report = queued.report
        progress = self.progress()
        if progress != queued.progress:  # the task moved on meanwhile: plan again from here
            try:
                begin = progress if queued.start is None else queued.start(progress)
                problems, report, _ = examine(queued.task, self.catalogue, progress=begin,
                                              version=self.version + 1)
            except TaskEditError as error:
                problems = [str(error)]
            if problems:
                messages = [getattr(p, "message", p) for p in problems]
                self._note("edit-refused", reason=queued.reason, problems=messages)
                log.warning("%s: edit '%s' no longer fits the running task; not applied",
                            self.path, queued.reason)
                queued.settle(False, messages)
                return
        self.edits += 1
        self._swap(report.task_net, queued.reason)
        queued.settle(True)

    def operator_commands(self) -> dict:
        """A live view's `/mcaframe/task/...` services for this task (see `task/operator.py`):
        cancel_current, restart_current, cancel, reorder, insert; each verified first."""
        from mcaframe.task.operator import runner_commands

        return runner_commands(self)

    def _swap(self, task_net: TaskNet, reason: str) -> None:
        old = self.task_net
        busy_before = {sub for parts in old.progress(self.marked).parts.values()
                       for sub in parts}
        self._install(task_net)
        busy_now = {sub for parts in task_net.progress(self.marked).parts.values()
                    for sub in parts}
        for sub in sorted(busy_before - busy_now):
            self._write_request(sub, 0, ())  # no longer part of a running subtask: stop it
        entry = {"t": self.time.now, "kind": "swap", "from": old.version,
                 "to": task_net.version, "reason": reason}
        self.history.append(entry)
        self._log_net(reason)
        for recorder in tuple(self._recorders):
            recorder.log_json(f"/{self.path}/swaps", self.time.now, entry)
        log.info("%s: net %d replaced by net %d (%s)", self.path, old.version,
                 task_net.version, reason)
        self._publish()

    def _note(self, kind: str, **fields) -> None:
        entry = {"t": self.time.now, "kind": kind, **fields}
        self.history.append(entry)
        for recorder in tuple(self._recorders):
            recorder.log_json(f"/{self.path}/swaps", self.time.now, entry)

    # ---------------------------------------------------------------- recording
    def _log_net(self, reason: str) -> None:
        self._log_net_to(tuple(self._recorders), reason)

    def _log_net_to(self, recorders: tuple, reason: str) -> None:
        if not recorders:
            return
        tn = self.task_net
        record = {"version": tn.version, "reason": reason, "task": tn.task.name,
                  "subtasks": [s.name for s in tn.task.subtasks],
                  "marked": sorted(self.marked), "pnml": write_pnml(tn.net)}
        for recorder in recorders:
            recorder.log_json(f"/{self.path}/task_net", self.time.now, record)

    def record_side_topics(self, recorder):
        """Nets (``/<path>/task_net``, PNML plus the marking it starts from), swaps and
        refusals (``/<path>/swaps``) and firings (``/<path>/firings``) go into the log, with
        their JSON schemas (`mcaframe.task.log_schemas`), and into every other recording of the
        run (a live view) alike; and the structure graph with the groups this runner gates off
        greyed (``/<path>/structure``, a PNG whenever the gating changes;
        `mcaframe.render.structure_image`)."""
        from mcaframe.render.structure_image import StructureImages
        from mcaframe.task.log_schemas import declare

        declare(recorder, self.path)
        self._recorders.append(recorder)
        self._log_net_to((recorder,), "initial")
        images = StructureImages(self, recorder, f"/{self.path}/structure",
                                 gatings=self._reachable_gatings(recorder.structure))
        return _RunnerRecording(self, recorder, images)

    def _reachable_gatings(self, structure) -> list[set[str]] | None:
        """The sets of groups the initial net can have active together (from its reachability
        graph), so that only their drawings are prepared before the run; None (every gating)
        when the graph is not complete within a small budget."""
        from mcaframe.petri.reachability import reachability_graph

        graph = reachability_graph(self.net, max_states=20_000, timeout=1.0)
        if not graph.complete:
            return None
        groups = {gate.element: gate.group for gate in structure.gates
                  if gate.source == self.path}
        places = [(self._index[f"{sub}.active"], groups[element(sub, "active")])
                  for sub in self.subsystem_names
                  if f"{sub}.active" in self._index and element(sub, "active") in groups]
        seen = {frozenset(group for bit, group in places if graph.marking(k).bits >> bit & 1)
                for k in range(graph.n_states)}
        return [set(active) for active in seen]

    def detach_recorder(self, recorder=None) -> None:
        """``recorder`` (every one when None) is closing: log nothing more to it."""
        self._recorders = [r for r in self._recorders
                           if recorder is not None and r is not recorder]


class QueuedEdit:
    """A verified edit waiting for the runner's next cycle (see `TaskRunner.queue_edit`)."""

    def __init__(self, report, progress: Progress, task: TaskSpec, reason: str,
                 start: Callable[[Progress], Progress] | None):
        self.report = report
        self.progress = progress
        self.task = task
        self.reason = reason
        self.start = start
        self.applied: bool | None = None  # None until the runner's cycle applied or refused it
        self.problems: list[str] = []
        self._done = threading.Event()

    def settle(self, applied: bool, problems: list[str] | None = None) -> None:
        self.applied = applied
        self.problems = list(problems or [])
        self._done.set()

    def wait(self, timeout: float | None = None) -> bool | None:
        """True once applied, False if refused at the cycle, None if still waiting."""
        self._done.wait(timeout)
        return self.applied


def _swap_cycles(n: int | None) -> int | None:
    if n is None:
        return None
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ParameterError(f"TaskRunner: replan_swap_cycles must be a whole number of "
                             f"cycles >= 1 or None, got {n!r}")
    return n


class _ReplanJob:
    """A replanner call and the verification of its task, on a thread of its own."""

    due = 0  # the runner cycle it is swapped in at (with replan_swap_cycles)

    def __init__(self, runner: TaskRunner, context: ReplanContext):
        self.context = context
        self.result: tuple | None = None
        self.error = ""
        self._replanner = runner.replanner
        self._catalogue = runner.catalogue
        self.base_version = runner.version
        self._version = runner.version + 1
        self._thread = threading.Thread(target=self._run, name="mcaframe-replan", daemon=True)
        self._thread.start()

    @property
    def finished(self) -> bool:
        return not self._thread.is_alive()

    def join(self, timeout: float | None = None) -> None:
        self._thread.join(timeout)

    def _run(self) -> None:
        context = self.context
        try:
            new_task = self._replanner(context)  # type: ignore[misc]
            if new_task is None:
                return
            start = _without_failed(context.progress, context.subtask, new_task)
            problems, report, _ = examine(new_task, self._catalogue, progress=start,
                                          version=self._version)
            self.result = (new_task, start, problems, report)
        except Exception as error:  # noqa: BLE001 - a replanner's bug must not stop the robot
            self.error = f"{type(error).__name__}: {error}"
            log.error("replanner failed for '%s': %s", context.subtask, self.error)


class _RunnerRecording:
    """The nets, swaps and firings are written with `Recorder.log_json` as they happen; the
    structure images are drawn when the gating changes (`flush`, once per cycle)."""

    def __init__(self, runner: TaskRunner, recorder, images):
        self.runner = runner
        self.recorder = recorder
        self.images = images

    def flush(self) -> None:
        self.images.flush()

    def close(self) -> None:
        self.images.close()
        self.runner.detach_recorder(self.recorder)


def _stopped(progress: Progress, subtask: str, restart: bool) -> Progress:
    """The progress a net starts from after an operator stopped running ``subtask``: pending
    again (restart) or gone (cancel), its parts and pending failure cleared."""
    states = dict(progress.states)
    if restart:
        states[subtask] = "pending"
    else:
        states.pop(subtask, None)
    parts = {k: dict(v) for k, v in progress.parts.items() if k != subtask}
    retries = dict(progress.retries_left)
    if not restart:
        retries.pop(subtask, None)
    return Progress(states, parts, retries, set(progress.failing) - {subtask})


def _without_failed(progress: Progress, subtask: str, new_task: TaskSpec) -> Progress:
    """The progress a replanned net starts from: the failed subtask no longer runs (its
    subsystems are stopped unless the new task keeps them), pending again if the new task
    still has it."""
    states = dict(progress.states)
    parts = {k: dict(v) for k, v in progress.parts.items() if k != subtask}
    if new_task.subtask(subtask) is not None:
        states[subtask] = "pending"
    else:
        states.pop(subtask, None)
    retries = {k: v for k, v in progress.retries_left.items() if k != subtask}
    return Progress(states, parts, retries, set(progress.failing) - {subtask})


__all__ = ["ABORTED_STATE", "DONE_STATE", "RUNNING_STATE", "QueuedEdit", "ReplanContext",
           "TaskRunner", "element"]
