"""A pair of microphones in the world: what each one records of a person's voice.

Each cycle the person's voice (`VoiceSource`, while they speak) advances by one frame (the
frame must last one cycle, checked at start; the sound's clock is the cycle count, so a cycle
the executor skips loses no sound), and each
microphone's frame is that voice as it arrives there: delayed by its path length over the
speed of sound and attenuated as 1 / distance, directly and once more off the floor (an image
source below the floor, scaled by the floor's reflection coefficient), plus the microphone's
own noise (independent per channel). Delays are exact to a small fraction of a sample
(windowed-sinc interpolation of the voice's recent samples, `fractional_delay`); for the
interpolation's look-ahead the frames run a constant `LATENCY` samples (1 ms at 16 kHz)
behind the voice, as an audio interface's buffer would.

Inputs are the microphones' world positions, which the robot's kinematics gives as the head
turns (the microphones move with the head), the speaker's mouth and whether they speak. Outputs
are the two frames, `left_000` ... then `right_000` ... (see `mcaframe.modules.audio.frames`).
Microphones are omnidirectional and the head casts no acoustic shadow; walls are not modelled.
A speaker farther than `max_range` is not heard at all (their sound would still be in flight
beyond the kept history).
"""

from __future__ import annotations

import math

import numpy as np

from mcaframe import Module, Parameter
from mcaframe.modules.audio.errors import AudioError
from mcaframe.modules.audio.frames import frame_rate_problem, pair_elements

from .errors import WorldError
from .fractional_delay import TAPS, delayed_frame, fractional_taps
from .voice import VoiceSource

INPUTS = ("left_x", "left_y", "left_z", "right_x", "right_y", "right_z",
          "speaker_x", "speaker_y", "speaker_z", "speaking")
LATENCY = TAPS // 2  # samples the frames lag the voice: the interpolation looks this far ahead


class MicrophonePair(Module):
    """Two microphone channels of a person's voice, with propagation delays and noise."""

    speed_of_sound = Parameter(343.0, range=(300.0, 400.0), doc="m/s")
    speech_level = Parameter(0.02, range=(0.0, 10.0),
                             doc="RMS sound pressure of the voice at 1 m (Pa; 0.02 is 60 dB)")
    noise_level = Parameter(0.002, range=(0.0, 10.0),
                            doc="RMS noise of each microphone (Pa; 0.002 is 40 dB)")
    floor_reflection = Parameter(0.3, range=(0.0, 1.0),
                                 doc="pressure reflection coefficient of the floor (z = 0)")
    max_range = Parameter(20.0, range=(0.1, 50.0), doc="speakers farther away are not heard (m)")
    seed = Parameter(2, range=(0, 2**31 - 1), doc="voice and noise seed (reset reseeds)")

    def __init__(self, name: str, *, frame: int = 160, sample_rate: float = 16000.0,
                 **parameters):
        """`frame`: samples per channel and cycle (one cycle's worth); `sample_rate` in Hz."""
        if not sample_rate > 0:
            raise WorldError(f"microphones '{name}': sample rate must be > 0 Hz, "
                             f"got {sample_rate!r}")
        try:
            outputs = pair_elements(frame)
        except AudioError as error:
            raise WorldError(f"microphones '{name}': {error}") from None
        self.frame = frame
        self.sample_rate = float(sample_rate)
        super().__init__(name, sensor_inputs=INPUTS, sensor_outputs=outputs, **parameters)
        self.reset()

    def reset(self) -> None:
        self.voice = VoiceSource(self.sample_rate, self.seed, level=1.0)
        self.noise = np.random.default_rng(self.seed + 1)
        self._size_history()

    def _size_history(self) -> None:
        flight = math.ceil(self.max_range * self.sample_rate / self.speed_of_sound)
        # a floor bounce at most doubles a path (its image is no deeper than the mouth is high)
        self.history = np.zeros(2 * flight + self.frame + 2 * TAPS + LATENCY)

    def parameters_changed(self, name: str) -> None:
        if name == "seed":
            self.reset()
        elif name in ("max_range", "speed_of_sound"):
            self._size_history()

    def start(self) -> None:
        """Refuse a cycle rate the frame does not fill (checked each start: the rate is the
        run's), then reset."""
        problem = frame_rate_problem(self.frame, self.sample_rate, self.time.period)
        if problem:
            raise WorldError(f"microphones '{self.path}': {problem}")
        super().start()

    def sense(self) -> None:
        frame, history = self.frame, self.history
        lx, ly, lz, rx, ry, rz, sx, sy, sz, speaking = self.si.tolist()
        history[:-frame] = history[frame:]
        history[-frame:] = self.voice.block(frame, speaking > 0.5)
        noise = self.noise.standard_normal(2 * frame) * self.noise_level
        self.so[:] = noise
        speaker, image = (sx, sy, sz), (sx, sy, -sz)  # the mouth and its mirror in the floor
        paths = [math.dist(mic, source) for mic in ((lx, ly, lz), (rx, ry, rz))
                 for source in (speaker, image)]
        if min(paths) > self.max_range:
            return
        gains = [self.speech_level / max(p, 0.05) for p in paths]
        gains[1] *= self.floor_reflection
        gains[3] *= self.floor_reflection
        delays = [min(p, 2.0 * self.max_range) * self.sample_rate / self.speed_of_sound
                  for p in paths]
        taps = fractional_taps(np.array(delays) % 1.0)
        end = len(history) - 1 - LATENCY
        for k, (delay, gain) in enumerate(zip(delays, gains, strict=True)):
            if gain > 0.0:
                part = slice(0, frame) if k < 2 else slice(frame, 2 * frame)
                self.so[part] += gain * delayed_frame(history, end, frame, delay, taps[k])
