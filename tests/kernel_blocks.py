"""Tiny modules shared by the kernel tests (values easy to check by hand)."""

from __future__ import annotations

from mcaframe import Module, Parameter


class Constant(Module):
    """Emits fixed sensor values given at construction."""

    def __init__(self, name: str, values: dict[str, float]):
        super().__init__(name, sensor_outputs=tuple(values))
        self._values = list(values.values())

    def sense(self) -> None:
        self.so[:] = self._values


class Scale(Module):
    """so = gain * si, element-wise, for any element names."""

    gain = Parameter(2.0, range=(-100.0, 100.0), doc="factor")

    def __init__(self, name: str, inputs=("x",), outputs=None, **params):
        super().__init__(name, sensor_inputs=inputs, sensor_outputs=outputs or inputs, **params)

    def sense(self) -> None:
        self.so[:] = self.gain * self.si


class Relay(Module):
    """Passes controller input to controller output (commands flowing down)."""

    def __init__(self, name: str, inputs=("u",), outputs=None):
        super().__init__(name, controller_inputs=inputs, controller_outputs=outputs or inputs)

    def control(self) -> None:
        self.co[:] = self.ci


class Explodes(Module):
    """Raises in sense() from a given cycle on, to test error handling."""

    sensor_inputs = ("x",)
    sensor_outputs = ("x",)

    def __init__(self, name: str, at_cycle: int):
        super().__init__(name)
        self.at_cycle = at_cycle
        self.calls = 0
        self.stopped = False

    def sense(self) -> None:
        if self.calls == self.at_cycle:
            raise RuntimeError("sensor cable cut")
        self.calls += 1
        self.so[:] = self.si

    def stop(self) -> None:
        self.stopped = True


class LateEstimate(Module):
    """Writes its sensor output in control() and declares so."""

    output_passes = {"so": "control", "co": "control"}
    sensor_outputs = ("x",)

    def __init__(self, name):
        super().__init__(name)
        self.count = 0.0

    def control(self):
        self.count += 1.0
        self.so[0] = self.count
