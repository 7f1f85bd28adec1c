"""The phase of person tracking as the referee sees it, from what the task runner runs: the
head follows (tracking, or turning while the platform turns after the person), the platform
alone turns to a voice (orienting), or nothing runs (lost). The names are the seed paper's
(Section 5), so the metrics read as before the task planner ran this scenario."""

from __future__ import annotations

from mcaframe import Module

PHASES = ("lost", "tracking", "turning", "orienting")


class TrackingPhase(Module):
    """One-hot ``m_<phase>`` outputs from the runner's gates and the platform's turning flag;
    counts the turns after the person that ended with the head centred again."""

    sensor_inputs = ("head_active", "platform_active", "platform_turning")
    sensor_outputs = tuple(f"m_{p}" for p in PHASES)

    def __init__(self, name: str, **parameters):
        super().__init__(name, **parameters)
        self.reset()

    def reset(self) -> None:
        self.phase = "lost"
        self.turns_ended = 0  # turning -> tracking: the person is back in the head's range

    def sense(self) -> None:
        head, platform, turning = (v > 0.5 for v in self.si.tolist())
        if head:
            phase = "turning" if platform and turning else "tracking"
        else:
            phase = "orienting" if platform else "lost"
        if self.phase == "turning" and phase == "tracking":
            self.turns_ended += 1
        self.phase = phase
        self.so[:] = [1.0 if p == phase else 0.0 for p in PHASES]
