"""Small, real servo blocks: a simulated axis, a low-pass filter, a PD controller, setpoints.

They make up the example group (`mcaframe run example`) and the kernel's tests: simple enough
to check by hand, real enough to show sensing flowing up and commands flowing down. The filter
and the PD controller also have batched forms (`Module.batch_method`): a robot built from many
per-joint servo groups runs each of them as one numpy call for all joints, with the same
numbers (IEEE arithmetic on the same operands in the same order).
"""

from __future__ import annotations

import math

import numpy as np

from mcaframe import Module, Parameter
from mcaframe.batch import Batch


class SimulatedAxis(Module):
    """A rotary axis with inertia and viscous friction, integrated each control pass.

    Torque arrives on the controller input; the measured position and velocity leave on the
    sensor output, so the axis sits at the bottom of a group like a joint driver would.
    """

    controller_inputs = ("tau",)
    sensor_outputs = ("q", "dq")
    inertia = Parameter(0.05, range=(1e-4, 100.0), doc="kg m^2 about the axis")
    friction = Parameter(0.02, range=(0.0, 100.0), doc="viscous friction, N m s/rad")

    def reset(self) -> None:
        self._q = 0.0
        self._dq = 0.0

    def sense(self) -> None:
        self.so[0] = self._q
        self.so[1] = self._dq

    def control(self) -> None:
        dt = self.time.dt
        accel = (self.ci[0] - self.friction * self._dq) / self.inertia
        self._dq += accel * dt
        self._q += self._dq * dt


class LowPassFilter(Module):
    """First-order low-pass on every sensor element; the cut-off is a run-time parameter."""

    cutoff_hz = Parameter(50.0, range=(0.01, 10000.0), doc="-3 dB frequency")
    batch_min_members = 5  # measured: a servo group's cycle breaks even at 4-5 joints

    def __init__(self, name: str, elements: tuple[str, ...] = ("q", "dq"), **params):
        super().__init__(name, sensor_inputs=elements, sensor_outputs=elements, **params)
        self._primed = False

    def reset(self) -> None:
        self._primed = False

    def sense(self) -> None:
        if not self._primed:
            self.so[:] = self.si
            self._primed = True
            return
        dt = self.time.dt
        alpha = dt / (dt + 1.0 / (2.0 * math.pi * self.cutoff_hz)) if dt > 0 else 1.0
        self.so += alpha * (self.si - self.so)

    @classmethod
    def batch_method(cls, phase: str, batch: Batch):
        if phase != "sense":
            return None
        si, so, modules = batch.si, batch.so, batch.modules
        time = modules[0].time  # one container: one clock for every member
        corner = 1.0 / (2.0 * math.pi * batch.parameter("cutoff_hz"))
        unprimed = [k for k, m in enumerate(modules) if not m._primed]

        def sense() -> None:
            if unprimed:  # first pass after start/reset: the filter starts at its input
                rows = np.array(unprimed)
                so[rows] = si[rows]
                for k in unprimed:
                    modules[k]._primed = True
                primed_now = np.zeros(len(modules), dtype=bool)
                primed_now[rows] = True
                unprimed.clear()
            else:
                primed_now = None
            dt = time.dt
            alpha = dt / (dt + corner) if dt > 0 else np.ones_like(corner)
            if primed_now is None:
                so[:] += alpha * (si - so)
            else:
                keep = ~primed_now
                so[keep] += alpha[keep] * (si[keep] - so[keep])

        return sense


class PDController(Module):
    """Position PD control: measured state comes up the sensor side, the target down."""

    sensor_inputs = ("q", "dq")
    sensor_outputs = ("error",)
    controller_inputs = ("q_target",)
    controller_outputs = ("tau",)
    kp = Parameter(4.0, range=(0.0, 1e4), doc="N m/rad")
    kd = Parameter(0.6, range=(0.0, 1e3), doc="N m s/rad")
    tau_max = Parameter(2.0, range=(0.0, 1e3), doc="torque saturation, N m")
    batch_min_members = 5  # measured: a servo group's cycle breaks even at 4-5 joints

    def sense(self) -> None:
        self.so[0] = self.ci[0] - self.si[0]

    def control(self) -> None:
        tau = self.kp * (self.ci[0] - self.si[0]) - self.kd * self.si[1]
        self.co[0] = min(max(tau, -self.tau_max), self.tau_max)

    @classmethod
    def batch_method(cls, phase: str, batch: Batch):
        si, so, ci, co = batch.si, batch.so, batch.ci, batch.co
        if phase == "sense":
            return lambda: np.subtract(ci[:, :1], si[:, :1], out=so)
        kp, kd = batch.parameter("kp"), batch.parameter("kd")
        tau_max = batch.parameter("tau_max")

        low = -tau_max
        where = np.where

        def control() -> None:  # min(max(...)) as Python picks on ties: -0.0 stays -0.0
            tau = kp * (ci[:, :1] - si[:, :1]) - kd * si[:, 1:2]
            tau = where(low > tau, low, tau)
            np.copyto(co, where(tau_max < tau, tau_max, tau))

        return control


class SetpointGenerator(Module):
    """Steps between two targets every `period_s`: a reproducible task for the axes."""

    controller_outputs = ("q_target",)
    low = Parameter(0.0, range=(-10.0, 10.0), doc="rad")
    high = Parameter(1.0, range=(-10.0, 10.0), doc="rad")
    period_s = Parameter(2.0, range=(0.01, 1e4), doc="time between steps")

    def control(self) -> None:
        phase = int(self.time.now / self.period_s) % 2
        self.co[0] = self.high if phase == 0 else self.low
