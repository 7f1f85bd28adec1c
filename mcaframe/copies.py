"""Vectorised copies: how resolved element links become one or two numpy calls each."""

from __future__ import annotations

from functools import partial

import numpy as np


class Link:
    """A resolved element connection from the producing slot to a leaf or group input slot."""

    __slots__ = ("src", "dst", "phase", "through")

    def __init__(self, src: int, dst: int, phase: str, through: list):
        self.src = src
        self.dst = dst
        self.phase = phase  # "sense", "control", "end", "handover"
        self.through = through  # the declared edges on the way, outermost last


def merge_ranges(spans) -> list[tuple[int, int]]:
    merged: list[list[int]] = []
    for start, stop in sorted(spans):
        if stop == start:
            continue
        if merged and merged[-1][1] == start:
            merged[-1][1] = stop
        else:
            merged.append([start, stop])
    return [(a, b) for a, b in merged]


def _scatter(buffer: np.ndarray, dst: np.ndarray, src: np.ndarray) -> None:
    buffer[dst] = buffer[src]


_MAX_SLICE_RUNS = 4  # above this many runs one numpy scatter is cheaper than slice copies


def copy_ops(buffer: np.ndarray, links: list[Link]) -> list:
    """Copies for a set of links: one memoryview slice assignment per contiguous run, or one
    numpy fancy-index scatter when there are many runs.

    Measured on 7 float64: a memoryview slice assignment 0.14 µs (a plain memcpy behind the
    buffer protocol), a numpy slice assignment 0.47 µs, a scatter 0.7-1.0 µs, np.take with
    out= 2.6 µs; so up to four runs are copied run by run.
    """
    if not links:
        return []
    pairs = sorted((lk.dst, lk.src) for lk in links)
    runs: list[list[int]] = []  # [dst_start, src_start, length]
    for dst, src in pairs:
        if runs and runs[-1][0] + runs[-1][2] == dst and runs[-1][1] + runs[-1][2] == src:
            runs[-1][2] += 1
        else:
            runs.append([dst, src, 1])
    if len(runs) <= _MAX_SLICE_RUNS:
        memory = buffer.data  # the buffer's memoryview
        return [partial(memory[d:d + n].__setitem__, slice(None), memory[s:s + n])
                for d, s, n in runs]
    destinations = np.array([d for d, _ in pairs], dtype=np.intp)
    sources = np.array([s for _, s in pairs], dtype=np.intp)
    return [partial(_scatter, buffer, destinations, sources)]
