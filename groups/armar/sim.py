"""Stepping a compiled robot plan in simulated time, with inputs and outputs by name.

The executor's simulated clock runs whole plans; tests, benchmarks and scenario scripts also
need to poke task inputs between cycles and read results, which this small wrapper does. Time
is exact: cycle k runs at t = k * period, every module sees dt = period.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from mcaframe import Group


class SimulatedRun:
    """Compile `group`, start it, and step it by `period` seconds per cycle."""

    def __init__(self, group: Group, period: float = 0.01, *, strict: bool = False):
        self.group = group
        self.period = float(period)
        self.plan = group.compile(strict=strict)
        self.cycles = 0
        for partition in self.plan.partitions.values():
            partition.time.period = self.period
            partition.time.dt = self.period
        self.plan.start()

    @property
    def now(self) -> float:
        return self.cycles * self.period

    def set(self, values: Mapping[str, float], module: str | None = None) -> None:
        """Write controller inputs of the group (or of the module at `module`) by name."""
        target = self.group if module is None else self.plan.find(module)
        for name, value in values.items():
            target.ci[target.CI[name]] = value

    def set_sensor(self, values: Mapping[str, float], module: str | None = None) -> None:
        target = self.group if module is None else self.plan.find(module)
        for name, value in values.items():
            target.si[target.SI[name]] = value

    def get(self, name: str, module: str | None = None, vector: str = "so") -> float:
        target = self.group if module is None else self.plan.find(module)
        index = getattr(target, vector.upper())[name]
        return float(getattr(target, vector)[index])

    def outputs(self, names: Iterable[str], module: str | None = None) -> np.ndarray:
        return np.array([self.get(n, module) for n in names])

    def step(self, cycles: int = 1) -> None:
        for _ in range(cycles):
            for partition in self.plan.partitions.values():
                t = partition.time
                t.now = self.now
                t.dt = self.period
                t.cycle = partition.cycle_count
                partition.cycle()
            self.cycles += 1

    def run_until(self, condition, timeout: float) -> bool:
        """Step until condition() is true or `timeout` s pass.

        Checked from the second cycle on: inputs written by `set()` reach the modules in the
        next control pass, so status outputs answer them one cycle later (until then they
        still describe the previous request).
        """
        end = self.cycles + int(round(timeout / self.period))
        self.step()
        while self.cycles < end:
            self.step()
            if condition():
                return True
        return False

    def stop(self) -> None:
        self.plan.stop()

    def __enter__(self) -> SimulatedRun:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
