"""Module: the unit of reuse, with MCA2's four port vectors and two cyclic methods.

`sense()` computes sensor outputs from sensor inputs (data flows up), `control()` computes
controller outputs from controller inputs (commands flow down). Vectors are plain float64 numpy
arrays; after compilation they are views into one plan buffer, so modules must write them in
place (`self.so[:] = ...`, `self.co[i] = ...`) and never rebind them. Inputs driven by edges are
read-only (often they are the producer's output itself), and each output vector is written in
one method, by default as in MCA2: sensor outputs in `sense()`, controller outputs in
`control()` (`output_passes` declares otherwise).

Rebinding a vector (`self.so = np.zeros(3)`) is refused where it happens (VectorRebindError):
the new array would reach no consumer. The guard is an instance `__setattr__` rather than a
class-level descriptor because reads of `self.so` are the hot path: with no descriptor on the
class, CPython keeps specialising them as plain instance-attribute loads, so a read costs what
it cost before. The price is on attribute writes of modules (README, "When a module fails").

Lifecycle (mcaframe.lifecycle has the state diagram): `configure()` once before the first
start, `start()` / `stop()` around every run, `reset()` back to the initial run state. The
default `start()` calls `reset()`, so a module keeps its run state in one place: it assigns it
in `reset()` (and calls `self.reset()` at the end of `__init__` if the state must exist before
the first start), and overrides `start()` / `stop()` only for real resources (a bus, a file, a
thread), calling `super().start()` to reset. `module.lifecycle` is the current `Lifecycle`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from mcaframe.errors import ParameterError, StructureError, VectorRebindError
from mcaframe.lifecycle import Lifecycle
from mcaframe.parameter import Parameter, storage_name
from mcaframe.ports import VECTORS, ElementIndex, check_element_names

_VECTOR_NAMES = frozenset(VECTORS)
_store_attribute = object.__setattr__

if TYPE_CHECKING:
    from mcaframe.batch import Batch
    from mcaframe.group import Group
    from mcaframe.log.recorder import Recorder
    from mcaframe.operator_command import OperatorCommand
    from mcaframe.plan import Plan


class CycleTime:
    """What a module knows of time (`self.time`), identical under the real-time and the
    simulated clock.

    Modules integrate and differentiate with `dt` instead of reading a clock, so the same code
    gives the same numbers on the simulated clock (a test) as on the real-time one (the robot),
    and a cycle that came late is accounted for instead of silently stretching a step. The
    executor updates the one object of a container in place before every cycle; read it, never
    keep a copy of its fields across cycles."""

    __slots__ = ("now", "dt", "missed", "cycle", "period")

    now: float
    """When this cycle woke, seconds since the run started (on the simulated clock exactly its
    slot on the grid)."""
    dt: float
    """Seconds since the previous cycle woke: the period, more after a late wake or missed
    slots (the first cycle gets the period)."""
    missed: int
    """Grid slots skipped before this cycle (overruns under the skip policy)."""
    cycle: int
    """Number of this cycle in the run, from 0."""
    period: float
    """The container's nominal period, seconds."""

    def __init__(self, period: float = 0.0):
        self.now = 0.0
        self.dt = period
        self.missed = 0
        self.cycle = 0
        self.period = period

    def __repr__(self) -> str:
        return f"CycleTime(now={self.now}, dt={self.dt}, missed={self.missed}, cycle={self.cycle})"


class SideRecording(Protocol):
    """What `Module.record_side_topics` returns: flushed after each cycle, closed (a last
    flush, then detached from the module) before the recorder finishes its file."""

    def flush(self) -> None: ...

    def close(self) -> None: ...


class Module:
    """Base class of every block: override `sense()` and/or `control()`.

    Declare element names on the class (`sensor_inputs = ("x",)`) or pass them per instance to
    `__init__` (an arm driver's elements come from its joint names). Parameters are `Parameter`
    class attributes; keyword arguments to `__init__` set their initial values.
    """

    safe_controller_outputs: dict[str, float] = {}
    """Controller outputs written when the module's group is gated off (others hold)."""

    output_passes: dict[str, str] = {"so": "sense", "co": "control"}
    """Which method writes each output vector. The plan lets consumers read an output in place
    only in the pass that writes it; a module writing its controller outputs in `sense()`
    declares `{"so": "sense", "co": "sense"}` (and keeps writing them while its group is gated
    off, as CoordinationModule must). `compile(check_passes=True)` verifies it."""

    sensor_inputs: Iterable[str] = ()
    sensor_outputs: Iterable[str] = ()
    controller_inputs: Iterable[str] = ()
    controller_outputs: Iterable[str] = ()

    # The four vectors and their name -> index maps, bound per instance by `_set_vector`
    # (annotations only: a class attribute would cost every read of `self.so`).
    si: np.ndarray
    so: np.ndarray
    ci: np.ndarray
    co: np.ndarray
    SI: ElementIndex
    SO: ElementIndex
    CI: ElementIndex
    CO: ElementIndex
    _bound_plan: Plan  # set by compiling; read with getattr(..., None) before that

    def __init__(
        self,
        name: str,
        *,
        sensor_inputs: Iterable[str] | None = None,
        sensor_outputs: Iterable[str] | None = None,
        controller_inputs: Iterable[str] | None = None,
        controller_outputs: Iterable[str] | None = None,
        **parameter_values: Any,
    ):
        if not isinstance(name, str) or not name or "/" in name or not name.isidentifier():
            raise StructureError(
                f"module name {name!r} must be a non-empty identifier (no '/'; paths use it)"
            )
        self.name = name
        self.parent: Group | None = None
        self.time = CycleTime()
        self.container: str | None = None
        self.lifecycle = Lifecycle.UNCONFIGURED  # changed only by mcaframe.lifecycle
        self.error: BaseException | None = None
        declared = {
            "si": sensor_inputs if sensor_inputs is not None else type(self).sensor_inputs,
            "so": sensor_outputs if sensor_outputs is not None else type(self).sensor_outputs,
            "ci": controller_inputs if controller_inputs is not None
            else type(self).controller_inputs,
            "co": controller_outputs if controller_outputs is not None
            else type(self).controller_outputs,
        }
        self._names: dict[str, tuple[str, ...]] = {}
        for vector in VECTORS:
            self._set_vector(vector, declared[vector])
        self._changed_snapshots: dict[str, np.ndarray] = {}
        for declaration in self.parameter_declarations().values():
            setattr(self, storage_name(declaration.name), declaration.default)
        for key, value in parameter_values.items():
            self.set_parameter(key, value)

    # -- vectors -----------------------------------------------------------------------------
    def __setattr__(self, name: str, value: Any, _store: Any = _store_attribute,
                    _vectors: Any = _VECTOR_NAMES) -> None:
        # defaults as locals: this runs for every attribute a module assigns (typed Any: mypy
        # takes the last parameter's type as the type of every attribute assigned)
        if name in _vectors:
            if value is getattr(self, name, None):
                return  # `self.so += x`: numpy worked in place, the name keeps its array
            raise VectorRebindError(self._described_path(), name)
        _store(self, name, value)

    def __delattr__(self, name: str) -> None:
        if name in _VECTOR_NAMES:
            raise VectorRebindError(self._described_path(), name, "deleted")
        object.__delattr__(self, name)

    def _described_path(self) -> str:
        """The path for an error raised before or during __init__ as well."""
        try:
            return self.path
        except AttributeError:  # before Module.__init__ named it
            return f"<{type(self).__name__} under construction>"

    def _bind_vector(self, vector: str, array: np.ndarray) -> None:
        """The kernel's own (re)binding of a vector: a fresh array at construction, a view of
        the plan buffer when compiled. Nothing else may rebind one (see __setattr__)."""
        _store_attribute(self, vector, array)

    def _set_vector(self, vector: str, names: Iterable[str]) -> None:
        names = check_element_names(names, f"{self.name}.{vector}")
        self._names[vector] = names
        setattr(self, vector.upper(), ElementIndex(names, self, vector))
        self._bind_vector(vector, np.zeros(len(names)))

    def element_names(self, vector: str) -> tuple[str, ...]:
        """Element names of one of 'si', 'so', 'ci', 'co'."""
        if vector not in VECTORS:
            raise StructureError(f"{self.path}: no vector {vector!r} (use si, so, ci or co)")
        return self._names[vector]

    def named(self, vector: str) -> dict[str, float]:
        """The vector's current values by element name (for inspection, not for hot loops)."""
        return dict(zip(self.element_names(vector), getattr(self, vector).tolist(), strict=True))

    def changed(self, vector: str) -> bool:
        """True if the vector differs from when this module last asked (True the first time).

        Lazy: only modules that ask pay for the comparison, like Finroc's changed flags let a
        module skip work without the framework comparing every vector every cycle.
        """
        current = getattr(self, vector).tolist()  # list equality: numpy's answer, far cheaper
        if self._changed_snapshots.get(vector) == current:
            return False
        self._changed_snapshots[vector] = current
        return True

    # -- identity ----------------------------------------------------------------------------
    @property
    def path(self) -> str:
        """Full path from the root group, e.g. 'robot/right_arm/ik'."""
        if self.parent is None:
            return self.name
        return f"{self.parent.path}/{self.name}"

    @property
    def is_group(self) -> bool:
        return False

    # -- parameters --------------------------------------------------------------------------
    @classmethod
    def parameter_declarations(cls) -> dict[str, Parameter]:
        found: dict[str, Parameter] = {}
        for klass in reversed(cls.__mro__):
            for key, value in vars(klass).items():
                if isinstance(value, Parameter):
                    found[key] = value
        return found

    def set_parameter(self, name: str, value: Any) -> None:
        """Change a parameter (also while running); refused values raise ParameterError."""
        declarations = self.parameter_declarations()
        if name not in declarations:
            raise ParameterError(
                f"{self.path}: no parameter {name!r} "
                f"(known: {', '.join(declarations) or 'none'})"
            )
        previous = getattr(self, storage_name(name), None)
        setattr(self, storage_name(name), declarations[name].coerce(value, self.path))
        self.parameters_changed(name)
        plan = getattr(self, "_bound_plan", None)  # not __dict__: that slows every attribute
        if plan is not None:
            plan.parameter_changed(self, name, previous)

    def parameters(self) -> dict[str, dict]:
        """Every parameter with value, default, type, range and doc (JSON-able)."""
        return {
            name: declaration.describe(getattr(self, storage_name(name)))
            for name, declaration in self.parameter_declarations().items()
        }

    # -- cyclic methods and hooks: override what you need --------------------------------------
    def sense(self) -> None:
        """Compute sensor outputs from sensor inputs. Runs bottom-up every cycle."""

    def control(self) -> None:
        """Compute controller outputs from controller inputs. Runs top-down every cycle."""

    batch_min_members: int = 2
    """Fewest same-class modules worth one batched call (see `batch_method`): scalar Python
    code alone beats a numpy call over a few instances, so such classes set it higher."""

    @classmethod
    def batch_method(cls, phase: str, batch: Batch) -> Callable[[], None] | None:
        """One call that runs `phase` ("sense" or "control") for every module of `batch` at
        once, or None (the default: each module runs alone).

        Override where one numpy call can do the work of many instances (see mcaframe.batch);
        the call must compute exactly what each member's method would, and should raise
        `mcaframe.batch.MemberError(row, ...)` to name a failing instance."""
        return None

    def configure(self) -> None:
        """Called once, before the first start, on the compiled plan: set up what needs the
        bound vectors, the final parameters or the container's period (`self.time.period`),
        and refuse a configuration that cannot run. Default: nothing."""

    def start(self) -> None:
        """Called before each run's first cycle: open devices, spawn helpers. The default
        resets the run state (`reset()`); an override calls `super().start()` to keep that."""
        self.reset()

    def stop(self) -> None:
        """Called after a run's last cycle, or once when the module's group fails: close what
        `start()` opened."""

    def reset(self) -> None:
        """Return to the initial run state: by `start()` and `Plan.reset()` (the plan zeroes the
        vectors). Must be idempotent; assign the run state here, not in `__init__` only."""

    def parameters_changed(self, name: str) -> None:
        """Called after a parameter changed; recompute derived values here."""

    def on_deactivate(self) -> None:
        """Called when the module's group is gated off; write safe controller outputs here."""

    def safe_state(self) -> None:
        """Called when the executor escalates overruns: bring hardware to a safe state."""

    def operator_commands(self) -> dict[str, Callable[[], object] | OperatorCommand]:
        """Commands an operator may give this module, run between two of its cycles (a live
        view offers each as the service `/mcaframe/task/<name>`): e.g. cancel or restart the
        current subtask. A plain callable takes no arguments; an `OperatorCommand`
        (mcaframe.operator_command) declares JSON arguments, checked before it runs. A command
        that cannot act now raises CommandRefused saying why; what it returns is the answer
        (JSON-able). Default: none."""
        return {}

    def record_side_topics(self, recorder: Recorder) -> SideRecording | None:
        """Called by a Recorder of this module's plan: traffic that is not port vectors (a
        driver's raw bus frames) goes into the same log through `recorder.log_json` and the
        like. Return what the recorder flushes after every cycle and closes with its file, or
        None (the default: nothing beside the ports)."""
        return None

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.path}>"


def overrides(module: Module, method: str) -> bool:
    """True if `module` defines its own `sense`/`control` (the plan skips empty ones)."""
    return getattr(type(module), method) is not getattr(Module, method)
