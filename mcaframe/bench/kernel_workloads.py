"""Workloads for `mcaframe bench kernel`: a chain and a tree of trivial modules.

Each module does one small numpy operation on a 7-element vector (an arm's worth of joints),
so the benchmark measures what the framework adds around module code, not the code itself.
"""

from __future__ import annotations

import numpy as np

from mcaframe import Group, Module

WIDTH = 7
_NAMES = tuple(f"x{k}" for k in range(WIDTH))
_LEFT = tuple(f"a{k}" for k in range(WIDTH))
_RIGHT = tuple(f"b{k}" for k in range(WIDTH))


class Source(Module):
    """Constant 7-vector at the bottom of the graph."""

    sensor_outputs = _NAMES

    def sense(self) -> None:
        self.so.fill(1.0)


class Scale(Module):
    """Halves its 7-vector input: one numpy call."""

    sensor_inputs = _NAMES
    sensor_outputs = _NAMES

    def sense(self) -> None:
        np.multiply(self.si, 0.5, out=self.so)


class Merge(Module):
    """Sums two 7-vectors: one numpy call on two views."""

    sensor_inputs = _LEFT + _RIGHT
    sensor_outputs = _NAMES

    def sense(self) -> None:
        np.add(self.si[:WIDTH], self.si[WIDTH:], out=self.so)


def build_chain(n: int) -> tuple[Group, list[tuple[Module, list[Module]]]]:
    """n modules in a chain; returns the group and (module, its sources) in execution order."""
    root = Group("chain")
    previous: Module = root.add(Source("source"))
    order: list[tuple[Module, list[Module]]] = [(previous, [])]
    for k in range(n - 1):
        module = root.add(Scale(f"scale_{k}"))
        root.sensor_edge(previous, module)
        order.append((module, [previous]))
        previous = module
    return root, order


def build_tree(n: int) -> tuple[Group, list[tuple[Module, list[Module]]]]:
    """A binary reduction tree with about n modules: sources at the bottom, merges above."""
    root = Group("tree")
    leaves = max(2, (n + 1) // 2)
    layer: list[Module] = [root.add(Source(f"source_{k}")) for k in range(leaves)]
    order: list[tuple[Module, list[Module]]] = [(m, []) for m in layer]
    count = 0
    while len(layer) > 1:
        nxt: list[Module] = []
        for k in range(0, len(layer) - 1, 2):
            merge = root.add(Merge(f"merge_{count}"))
            count += 1
            left, right = layer[k], layer[k + 1]
            root.sensor_edge(left, merge, dict(zip(_NAMES, _LEFT, strict=True)))
            root.sensor_edge(right, merge, dict(zip(_NAMES, _RIGHT, strict=True)))
            order.append((merge, [left, right]))
            nxt.append(merge)
        if len(layer) % 2:
            nxt.append(layer[-1])
        layer = nxt
    return root, order


def hand_loop(order: list[tuple[Module, list[Module]]], buffer: np.ndarray):
    """What an experienced user writes without a framework, on the plan's own memory: read a
    source's output directly where the plan lets the module do so, else copy it in, then call
    sense(). `buffer` is the plan buffer (the modules' inputs are read-only views into it)."""
    steps = []
    for module, sources in order:
        copies = []
        for k, source in enumerate(sources):
            dst = module.si[k * WIDTH:(k + 1) * WIDTH]
            if np.shares_memory(dst, source.so):
                continue  # the module reads its source's output in place
            start = _offset_in(buffer, dst)
            copies.append((buffer[start:start + WIDTH], source.so))
        steps.append((copies, module.sense))

    def cycle() -> None:
        for copies, sense in steps:
            for dst, src in copies:
                dst[:] = src
            sense()

    return cycle


def _offset_in(buffer: np.ndarray, view: np.ndarray) -> int:
    return (view.__array_interface__["data"][0] - buffer.__array_interface__["data"][0]) // 8
