"""The structure graph as an image topic: what `mcaframe graph --at T` draws, in the log itself.

A `StructureImages` publication (what `CoordinationModule.record_side_topics` returns) draws the
recorded plan's structure with its gated-off groups greyed, as a PNG on `topic`
(foxglove_msgs/CompressedImage, shown by Foxglove's image panel): at the first cycle and
whenever the gating in effect changes, at most once every `min_period_s` of run time (a change
within that time is drawn once it has passed, as it is then). The loop thread compares one
counter of the plan's run state per cycle; `dot` lays the graph out for a worker thread, in a
helper process started before the run (`dot_helper.py`: starting a child process from a
real-time process stalls its loop), and `close()` waits for it, so every image asked for is in
the file. Without `dot` no image is
recorded and one warning says why.

Building a graph's DOT text is Python (tens of milliseconds for a robot): on the worker it would
hold the interpreter lock while the control loop waits, so with up to PRECOMPUTED_GATES gates
the text of every possible gating is built before the run, and the worker only waits for
`dot` (a child process) during it. A module that knows which gatings its net can reach gives
them (`gatings`: the sets of active groups), and only those are built before the run, however
many gates there are.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
from collections.abc import Collection, Iterable
from typing import Any

from mcaframe.log.scene_messages import declare, encode_compressed_image
from mcaframe.render import writer
from mcaframe.render.dot_helper import DotHelper
from mcaframe.render.errors import DotNotFoundError, RenderError
from mcaframe.render.structure_graph import structure_graph

log = logging.getLogger("mcaframe.render")

IMAGE_DPI = "36"  # small enough for a log (a few hundred kB), large enough to read names
PRECOMPUTED_GATES = 4  # 2**4 drawings prepared before the run; more gates: drawn on the worker
_DONE = None


class StructureImages:
    """Side recording of one module: structure images on `topic` when the gates change."""

    def __init__(self, module: Any, recorder: Any, topic: str, *, min_period_s: float = 1.0,
                 gatings: Iterable[Collection[str]] | None = None):
        self.module = module
        self.recorder = recorder
        self.topic = topic
        self.min_period_s = float(min_period_s)
        self.structure = recorder.structure
        plan = recorder.plan
        self._groups = [gate.group for gate in self.structure.gates]
        self._nodes = [plan.layout.index(plan.find(group)) for group in self._groups]
        # open the groups down to the deepest gated one, so each gated group is its own box
        self.depth = max((gate.group.count("/") for gate in self.structure.gates), default=0) \
            or None
        self._drawn: bytes | None = None
        self._run = plan.run
        self._version = -1
        self._waiting = False
        self._dot: dict[bytes, str] = {}
        n = len(self._groups)
        if gatings is not None:
            for groups in gatings:
                active = bytes(group in groups for group in self._groups)
                if active not in self._dot:
                    self._dot[active] = self._dot_source(active)
        elif n <= PRECOMPUTED_GATES:
            for state in range(2 ** n):
                active = bytes((state >> k) & 1 for k in range(n))
                self._dot[active] = self._dot_source(active)
        self._next = -math.inf
        self.images = 0  # images written (by the worker)
        self._jobs: queue.Queue = queue.Queue()
        self._failed = False
        declare(recorder, topic, "foxglove_msgs/CompressedImage")
        dot = writer.find_dot()  # started now, before the loop: no child process is started in it
        self._helper = DotHelper(dot) if dot is not None else None
        self._worker = threading.Thread(target=self._render_loop, daemon=True,
                                        name=f"mcaframe-structure-{module.name}")
        self._worker.start()

    def _active(self) -> bytes:
        """Which gated groups run their control pass now, a byte (0 or 1) each."""
        return bytes(self._run.is_active(node) for node in self._nodes)

    def flush(self) -> None:
        version = self._run.version  # bumped by the kernel whenever the gating changes
        if version == self._version and not self._waiting:
            return
        now = self.module.time.now
        if now + 1e-9 < self._next:
            self._waiting = True  # a change to draw once the period has passed
            return
        self._waiting = False
        self._version = version
        active = self._active()
        if active != self._drawn:
            self._ask(now, active)

    def _ask(self, now: float, active: bytes) -> None:
        self._drawn = active
        self._next = now + self.min_period_s
        self._jobs.put((now, active))

    def _dot_source(self, active: bytes) -> str:
        inactive = [group for group, on in zip(self._groups, active, strict=True) if not on]
        graph = structure_graph(self.structure, depth=self.depth, inactive=inactive)
        graph.graph_attr["dpi"] = IMAGE_DPI
        return graph.source

    def _render_loop(self) -> None:
        while (job := self._jobs.get()) is not _DONE:
            if self._failed:
                continue
            now, active = job
            try:
                if self._helper is None:
                    raise DotNotFoundError()
                source = self._dot.get(active)
                png = self._helper.render(source if source is not None
                                          else self._dot_source(active), "png")
                stamp = self.recorder.log_time_ns(now)
                self.recorder.log_message(self.topic, now,
                                          encode_compressed_image(stamp, "", png, "png"))
                self.images += 1
            except RenderError as error:
                self._failed = True
                log.warning("structure images are not recorded on %s: %s", self.topic, error)

    def close(self) -> None:
        """The gating as the run left it (if not drawn yet), then wait for the drawings."""
        active = self._active()
        if active != self._drawn:
            self._ask(self.module.time.now, active)
        self._jobs.put(_DONE)
        self._worker.join()
        if self._helper is not None:
            self._helper.close()
