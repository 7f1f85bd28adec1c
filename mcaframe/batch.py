"""Batched execution: many instances of one module class run as one vectorised call.

Robots repeat subsystems (two arms, four legs, five fingers), and a plan lays each copy out the
same way, so the k-th instance's vectors sit at `first + k * stride` in the plan buffer. A class
that can compute all of its instances at once overrides `Module.batch_method(phase, batch)`
and returns one callable; the plan then calls it once instead of calling `sense()`/`control()`
per instance. `Batch` hands it the members' vectors as (instances, elements) views of the buffer
(no copies) plus helpers for per-instance state and parameters.

When it is sound (all decided by the plan, see `Partition`):
- at least the class's `batch_min_members` (default 2) are leaves of exactly that class, in
  the same container, at the same level of the pass (longest path from the pass's sources),
  so none depends on another and running the pass level by level is a topological order;
- every vector of every member is equally spaced in the buffer (inputs read in place included);
- no member has its method replaced on the instance (the batched form would not call it);
- no member is an overridden source (replay plays its outputs instead of running it: the
  partition leaves such members out of the pass order it hands to `batch_groups`);
- the class that defines `batch_method` is the one that defines the method, or a subclass of
  it (a subclass changing `control()` but inheriting the batched form runs alone);
- for the control pass, every member's group is active and no member's unit has failed:
  otherwise that cycle runs the members one by one, exactly as without batching.

A batch is rebuilt at the next cycle boundary when a member's parameter changes, on reset and
on every activation change, so `parameter()` and `stack()` always describe the current modules
(a parameter changed by another module during a cycle reaches a batch one cycle later than a
module running alone). A batched form that raises while being built is logged and its
members run one by one.

What batching changes: within a pass, modules run level by level (independent modules may run
in another order than without batching), and failures are as fine-grained as the batched code
makes them. A batched call that raises `MemberError(row, ...)` before changing anything fails
that member alone (the others then run one by one for that cycle); any other exception fails
every member's unit, since the plan cannot tell which instance caused it. A batched form that
cannot take these members raises `BatchDeclined` or returns None.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence

import numpy as np
from numpy.lib.stride_tricks import as_strided

from mcaframe.errors import MCAFrameError
from mcaframe.module import Module
from mcaframe.ports import VECTORS

log = logging.getLogger("mcaframe.plan")
_ITEM = 8  # float64
_NO_BATCH = vars(Module)["batch_method"].__func__  # the classmethod's function


class BatchDeclined(MCAFrameError):
    """Raised by a batched form (or `Batch.stack`) that cannot run these members together;
    the plan then runs them one by one, as when `batch_method` returns None."""


class MemberError(MCAFrameError):
    """Raised by a batched call, before it changes anything, to name the failing instance
    (row `row` of the batch): only that module fails, the others then run one by one this
    cycle. Any other exception from a batched call fails every member, since the plan cannot
    tell which instance caused it."""

    def __init__(self, row: int, message: str):
        self.row = row
        super().__init__(message)


class Batch:
    """Same-class modules of one pass, with their vectors as (instances, elements) views."""

    def __init__(self, phase: str, modules: Sequence[Module], views: dict[str, np.ndarray]):
        self.phase = phase
        self.modules = tuple(modules)
        # (instances, elements) views of the buffer; inputs read-only, like each member's
        self.si: np.ndarray = views["si"]
        self.so: np.ndarray = views["so"]
        self.ci: np.ndarray = views["ci"]
        self.co: np.ndarray = views["co"]

    def __len__(self) -> int:
        return len(self.modules)

    def parameter(self, name: str) -> np.ndarray:
        """The members' current values of one parameter, shape (instances, 1) to broadcast
        against a vector; rebuilt whenever one of them changes."""
        return np.array([[float(getattr(m, name))] for m in self.modules])

    def stack(self, attribute: str) -> np.ndarray:
        """Per-instance state arrays as one (instances, ...) array whose rows *are* each
        member's array: the member keeps working alone, and must update it in place."""
        arrays = [getattr(m, attribute) for m in self.modules]
        base = arrays[0].base
        if base is not None and base.shape[0] == len(arrays) and all(
                a.base is base and np.shares_memory(a, base[k])
                and a.shape == base[k].shape for k, a in enumerate(arrays)):
            return base
        if any(a.base is not None for a in arrays):
            # rows of another batch's stack (or views of the modules' own): re-pointing them
            # would leave that batch computing on a copy, so these members run one by one
            raise BatchDeclined(f"'{attribute}' of {self.modules[0].path} and the others is "
                                "already a view (another batch's stack?)")
        stacked = np.stack(arrays)
        for k, module in enumerate(self.modules):
            setattr(module, attribute, stacked[k])
        return stacked

    def constant(self, attribute: str) -> np.ndarray:
        """Per-instance constants (matrices, targets) stacked into a new array (a snapshot)."""
        return np.stack([np.asarray(getattr(m, attribute)) for m in self.modules])


def strided_views(buffer: np.ndarray, modules: Sequence[Module]) -> dict[str, np.ndarray] | None:
    """Each vector of the members as one (instances, elements) view of `buffer`, or None when
    some vector is not equally spaced (then the members cannot be batched)."""
    origin = buffer.__array_interface__["data"][0]
    views: dict[str, np.ndarray] = {}
    for vector in VECTORS:
        arrays = [getattr(m, vector) for m in modules]
        width = arrays[0].size
        if any(a.size != width for a in arrays):
            return None
        if width == 0:
            views[vector] = np.zeros((len(modules), 0))
            continue
        starts = [a.__array_interface__["data"][0] - origin for a in arrays]
        stride = starts[1] - starts[0]
        if any(a.strides != (_ITEM,) for a in arrays) or any(
                b - a != stride for a, b in zip(starts, starts[1:], strict=False)):
            return None
        if starts[0] % _ITEM or stride % _ITEM or stride <= 0 or not (
                0 <= starts[0] and starts[-1] + width * _ITEM <= buffer.nbytes):
            return None
        views[vector] = as_strided(buffer[starts[0] // _ITEM:], shape=(len(modules), width),
                                   strides=(stride, _ITEM),
                                   writeable=all(a.flags.writeable for a in arrays))
    return views


class BatchStep:
    """The step a partition runs for a batch: one call, attributed to all members on failure."""

    __slots__ = ("batch", "run", "members", "alone")

    def __init__(self, batch: Batch, run: Callable[[], None],
                 alone: Sequence[Callable[[], None] | None]):
        self.batch = batch
        self.run = run
        self.members = batch.modules
        self.alone = tuple(alone)  # each member's own (checked) method, for a failing cycle

    def __call__(self) -> None:
        self.run()

    def __repr__(self) -> str:
        members = self.batch.modules
        return (f"<batch {self.batch.phase}() of {len(members)} x "
                f"{type(members[0]).__name__}: {', '.join(m.path for m in members)}>")


class BatchGroup:
    """Members found batchable at compile time; `step()` asks their class for the call."""

    def __init__(self, phase: str, indices: list[int], modules: list[Module],
                 views: dict[str, np.ndarray]):
        self.phase = phase
        self.indices = indices
        self.modules = modules
        self.views = views
        self.blocks: list = []  # each member's (phase, index, copies, method), in pass order

    def step(self, checked: bool = False) -> BatchStep | None:
        """A fresh call (parameters and state as they are now), or None if the class declines."""
        batch = Batch(self.phase, self.modules, self.views)
        try:
            run = type(self.modules[0]).batch_method(self.phase, batch)
        except BatchDeclined:
            run = None
        except Exception:  # noqa: BLE001 - a broken batched form must not stop the partition
            log.exception("batched %s() of %s failed to build; its %d members run one by one",
                          self.phase, type(self.modules[0]).__name__, len(self.modules))
            run = None
        if run is None:
            return None
        if checked:
            from mcaframe.pass_check import checked_batch

            run = checked_batch(batch, run)
        return BatchStep(batch, run, [method for _, _, _, method in self.blocks])

    def describe(self) -> dict:
        return {"phase": self.phase, "class": type(self.modules[0]).__name__,
                "modules": [m.path for m in self.modules]}


def batch_groups(nodes: Sequence[Module], buffer: np.ndarray, phase: str, order: list[int],
                 level: Mapping[int, int]) -> list[BatchGroup]:
    """Same-class, same-level leaves of one pass whose vectors are equally spaced (`order`:
    node numbers into `nodes`, in pass order)."""
    candidates: dict[tuple[int, type], list[int]] = {}
    for index in order:
        leaf = nodes[index]
        cls = type(leaf)
        offered = getattr(cls, "batch_method", None)
        if offered is None or getattr(offered, "__self__", None) is not cls \
                or offered.__func__ is _NO_BATCH:
            continue  # the class has no batched form (or uses the name for something else)
        method = getattr(cls, phase)
        if method is getattr(Module, phase) or getattr(
                getattr(leaf, phase), "__func__", None) is not method:
            continue  # nothing to run, or replaced on this instance: the batch would skip it
        if not issubclass(_definer(cls, "batch_method"), _definer(cls, phase)):
            continue  # a subclass changed the method but inherited the batched form
        # (never vars(leaf): materialising an instance dict slows all its attribute reads)
        candidates.setdefault((level[index], cls), []).append(index)
    groups = []
    for indices in candidates.values():
        if len(indices) < max(2, nodes[indices[0]].batch_min_members):
            continue
        modules = [nodes[i] for i in indices]
        views = strided_views(buffer, modules)
        if views is None:
            continue
        group = BatchGroup(phase, indices, modules, views)
        if group.step() is not None:  # the class accepts these members
            groups.append(group)
    return groups


def _definer(cls: type, name: str) -> type:
    return next(klass for klass in cls.__mro__ if name in vars(klass))
