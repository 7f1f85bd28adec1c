"""The table as a Module: where its top is, so placing targets and logs can refer to it."""

from __future__ import annotations

from mcaframe import Module

from .scene import Box


class Table(Module):
    """A static table: publishes its top surface (centre, height, half extents) and the
    scenario's place target on it."""

    sensor_outputs = ("top_x", "top_y", "top_z", "half_x", "half_y", "target_x", "target_y")

    def __init__(self, name: str, table: Box, target: tuple[float, float], **parameters):
        super().__init__(name, **parameters)
        self.box = table
        self.target = target

    def sense(self) -> None:
        b = self.box
        self.so[:] = (b.x, b.y, b.top, b.half_x, b.half_y, *self.target)
