"""Where a sound comes from, seen from a microphone pair: GCC-PHAT on the pair's frames.

Each cycle the newest frame of both channels joins a sliding analysis window (default 512
samples, 32 ms at 16 kHz: several pitch periods of a voice), whose time difference of arrival
gives the source's lateral angle: sin(angle) = delay * c / spacing, positive towards the left
(first) microphone. A pair alone cannot tell front from back: a source at angle a in front and
one at 180 deg - a behind give the same delay, so `lateral` lies in [-90, 90] deg and another
stage (`FrontBackResolver`) decides which side it is.

Two refinements over textbook GCC-PHAT keep a voice's estimate steady at ordinary levels,
as in robot audition practice. Whitening gives every bin unit weight, also the many bins
between a voice's harmonics that hold only noise; so each bin is weighted by its Wiener gain
snr / (1 + snr), from a noise spectrum learnt in the windows judged noise-only. And the
weighted, whitened cross-spectrum is averaged over consecutive windows (`averaging`: the weight
of the newest), so one unlucky window cannot throw the peak across the range.

A window is reported `valid` only when there is something to localise: its level stands
`min_snr_db` above the noise floor (tracked as the running minimum of the level, rising slowly
so it follows a changing background) and the correlation has a clear peak (`min_peak`, the
peak over the bins' mean weight: 1 for a clean delayed copy). Noise alone gives a peak at some
random delay; it is reported, never marked valid. Nor is the first window of an utterance,
which holds mostly the silence before it.

`lateral_sigma` is the angle's expected standard deviation: the delay's (`delay_sigma`
samples) mapped through the arcsine, which grows as 1 / cos(angle) towards the pair's axis.
"""

from __future__ import annotations

import math

import numpy as np

from mcaframe import Module, Parameter

from .errors import AudioError
from .frames import frame_rate_problem, pair_elements
from .gcc_phat import GccPhat, lateral_angle

OUTPUTS = ("valid", "delay", "lateral", "lateral_sigma", "peak", "level_db", "floor_db")
MIN_COSINE = 0.1  # beyond ~84 deg from broadside the angle's sigma is held at this bound


class PairLocaliser(Module):
    """Lateral angle of a sound source from a two-microphone frame (GCC-PHAT TDOA)."""

    sensor_outputs = OUTPUTS

    spacing = Parameter(0.2, range=(0.01, 2.0), doc="distance between the microphones (m)")
    speed_of_sound = Parameter(343.0, range=(300.0, 400.0), doc="m/s")
    window = Parameter(512, range=(16, 16384), doc="samples per analysis window")
    band_low = Parameter(200.0, range=(0.0, 20000.0), doc="lowest frequency used (Hz)")
    band_high = Parameter(4000.0, range=(10.0, 48000.0), doc="highest frequency used (Hz)")
    min_snr_db = Parameter(6.0, range=(0.0, 60.0),
                           doc="window level above the noise floor for a valid direction (dB)")
    min_peak = Parameter(0.3, range=(0.0, 1.0),
                         doc="whitened correlation peak needed for a valid direction")
    floor_rise = Parameter(3.0, range=(0.0, 100.0),
                           doc="how fast the noise floor may rise (dB/s)")
    averaging = Parameter(0.4, range=(0.01, 1.0),
                          doc="weight of the newest window in the averaged cross-spectrum")
    noise_learning = Parameter(0.1, range=(0.0, 1.0),
                               doc="weight of a noise-only window in the noise spectrum")
    delay_sigma = Parameter(0.15, range=(0.001, 10.0),
                            doc="standard deviation of the delay (samples), for lateral_sigma")

    def __init__(self, name: str, *, frame: int = 160, sample_rate: float = 16000.0,
                 **parameters):
        """`frame`: samples per channel and cycle; `sample_rate` (Hz) of the frames."""
        if not sample_rate > 0:
            raise AudioError(f"localiser '{name}': sample rate must be > 0 Hz, "
                             f"got {sample_rate!r}")
        try:
            inputs = pair_elements(frame)
        except AudioError as error:
            raise AudioError(f"localiser '{name}': {error}") from None
        self.frame = frame
        self.sample_rate = float(sample_rate)
        super().__init__(name, sensor_inputs=inputs, **parameters)
        self._configure()
        self.reset()

    def _configure(self) -> None:
        try:
            self.gcc = GccPhat(self.window, self.sample_rate,
                               self.spacing / self.speed_of_sound,
                               (self.band_low, min(self.band_high, self.sample_rate / 2.0)))
        except AudioError as error:
            raise AudioError(f"localiser '{self.path}': {error}") from None

    def parameters_changed(self, name: str) -> None:
        if name in ("spacing", "speed_of_sound", "window", "band_low", "band_high"):
            self._configure()
            self.reset()

    def reset(self) -> None:
        self.buffer = np.zeros((2, self.window))
        self.filled = 0
        self.floor_db: float | None = None
        self.noise: np.ndarray | None = None  # noise power per bin
        self.average = np.zeros(len(self.gcc.bins), dtype=complex)
        self.average_weight = 0.0
        self.speech_before = False  # an onset's first window is mostly silence: not trusted

    def start(self) -> None:
        """Refuse a cycle rate the frame does not fill (checked each start: the rate is the
        run's), then reset."""
        problem = frame_rate_problem(self.frame, self.sample_rate, self.time.period)
        if problem:
            raise AudioError(f"localiser '{self.path}': {problem}")
        super().start()

    def sense(self) -> None:
        si, so, frame, buffer = self.si, self.so, self.frame, self.buffer
        size = buffer.shape[1]
        if frame >= size:
            buffer[0] = si[frame - size:frame]
            buffer[1] = si[2 * frame - size:]
        else:
            buffer[:, :-frame] = buffer[:, frame:]
            buffer[0, -frame:] = si[:frame]
            buffer[1, -frame:] = si[frame:]
        self.filled = min(size, self.filled + frame)
        if self.filled < size:
            so[:] = 0.0
            return
        power = float(np.dot(buffer[0], buffer[0]) + np.dot(buffer[1], buffer[1])) / (2 * size)
        level = 10.0 * math.log10(power + 1e-30)
        if self.floor_db is None:
            self.floor_db = level
        else:
            self.floor_db = min(level, self.floor_db + self.floor_rise * self.time.dt)
        cross, bin_power = self.gcc.spectra(buffer)
        speech = level - self.floor_db >= self.min_snr_db
        if self.noise is None:
            self.noise = bin_power
        elif not speech:
            self.noise += self.noise_learning * (bin_power - self.noise)
        # Wiener gain snr / (1 + snr) with snr = power / noise - 1, i.e. 1 - noise / power
        weights = np.divide(self.noise, bin_power + 1e-300)
        np.subtract(1.0, weights, out=weights)
        np.maximum(weights, 0.0, out=weights)
        a = self.averaging
        self.average += a * (self.gcc.whiten(cross, weights) - self.average)
        self.average_weight = (1.0 - a) * self.average_weight + a * float(weights.sum())
        tdoa = self.gcc.locate(self.average, max(self.average_weight, 1e-12))
        lateral = lateral_angle(tdoa.delay, self.spacing, self.speed_of_sound)
        sigma = (self.delay_sigma / self.sample_rate * self.speed_of_sound / self.spacing
                 / max(math.cos(lateral), MIN_COSINE))
        valid = speech and self.speech_before and tdoa.peak >= self.min_peak
        self.speech_before = speech
        so[:] = (1.0 if valid else 0.0, tdoa.delay, lateral, min(sigma, math.pi / 2),
                 tdoa.peak, level, self.floor_db)
