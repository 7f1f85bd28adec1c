"""A speaking person's voice as a sampled signal: syllables of voiced sound, and pauses.

Source-filter speech in its plainest form. The excitation is a glottal pulse train at the
syllable's pitch (100-140 Hz, falling a little over the syllable, with period jitter) plus a
little breath noise; a vowel's formant filter (three resonances over the glottal spectral
tilt, band-limited to 5 kHz) shapes it. Syllables of 120-280 ms with smooth onsets and decays
alternate with short gaps, and every few syllables with a longer pause, as in running speech:
a localiser sees loud voiced frames, quiet ones and silence.

The voice is what the person would say if they talked on; `block(size, speaking)` plays it
while they speak and pauses it (with a 5 ms fade, no click) while they do not. It is produced a
syllable at a time (one FFT convolution per syllable, not per block), which keeps the cost per
cycle small. Everything comes from one seeded generator: the same seed gives the same speech.
`level` is the RMS of the voiced parts at the nominal pitch.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import WorldError

# formant frequency and bandwidth (Hz) of five vowels' first three formants (adult voice)
VOWELS = (
    ((730.0, 90.0), (1090.0, 110.0), (2440.0, 170.0)),  # a
    ((530.0, 60.0), (1840.0, 100.0), (2480.0, 120.0)),  # e
    ((270.0, 60.0), (2290.0, 100.0), (3010.0, 120.0)),  # i
    ((570.0, 70.0), (840.0, 80.0), (2410.0, 170.0)),  # o
    ((300.0, 60.0), (870.0, 80.0), (2240.0, 120.0)),  # u
)
FILTER_TAPS = 255
BAND_EDGE = 5000.0  # Hz: the voice's energy above this is negligible
BREATH = 0.05  # breath noise amplitude relative to a glottal pulse
JITTER = 0.01  # relative standard deviation of the pitch period
NOMINAL_F0 = 120.0
ATTACK, RELEASE = 0.025, 0.040  # s, onset and decay of a syllable
SYLLABLE_S = (0.12, 0.28)
GAP_S = (0.04, 0.12)
PAUSE_S = (0.25, 0.5)
FADE_S = 0.005


class VoiceSource:
    """Speech-like sound, played block by block while the person speaks."""

    def __init__(self, sample_rate: float, seed: int, level: float = 1.0):
        if sample_rate < 2.0 * BAND_EDGE:
            raise WorldError(f"voice: sample rate {sample_rate:g} Hz is below twice the "
                             f"voice's band edge ({2 * BAND_EDGE:g} Hz)")
        self.sample_rate = float(sample_rate)
        self.level = float(level)
        self.seed = seed
        self.filters = [self._formant_filter(v) for v in VOWELS]
        self.fade = max(1, int(FADE_S * sample_rate))
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self.stream = np.zeros(FILTER_TAPS - 1)  # produced, not yet played (incl. ringing)
        self.ready = 0  # samples of `stream` that are complete (no later syllable adds to them)
        self.until_pause = int(self.rng.integers(3, 7))  # syllables before a phrase's pause
        self.gain = 0.0  # the fade's current gain: 0 silent, 1 speaking

    def _formant_filter(self, formants) -> np.ndarray:
        """A linear-phase FIR with the vowel's spectral envelope, normalised so that a pulse
        train at the nominal pitch has unit RMS."""
        size = 4096
        f = np.arange(size // 2 + 1) * self.sample_rate / size
        envelope = np.zeros_like(f)
        for centre, bandwidth in formants:
            envelope += 1.0 / (1.0 + ((f - centre) / (bandwidth / 2.0)) ** 2)
        envelope /= np.sqrt(1.0 + (f / 500.0) ** 2)  # glottal tilt, -6 dB/octave
        envelope /= 1.0 + (80.0 / np.maximum(f, 1.0)) ** 4  # no energy below ~80 Hz
        envelope *= np.clip((BAND_EDGE - f) / 1000.0 + 0.5, 0.0, 1.0)  # band-limited
        impulse = np.roll(np.fft.irfft(envelope, n=size), FILTER_TAPS // 2)[:FILTER_TAPS]
        impulse *= np.hanning(FILTER_TAPS)
        rms = math.sqrt(NOMINAL_F0 / self.sample_rate * float(np.dot(impulse, impulse)))
        return impulse / rms

    def block(self, size: int, speaking: bool) -> np.ndarray:
        """The next `size` samples (in units of `level`)."""
        target = 1.0 if speaking else 0.0
        if self.gain == 0.0 and target == 0.0:
            return np.zeros(size)
        while self.ready < size:
            self._produce()
        out = self.stream[:size].copy()
        self.stream = self.stream[size:]
        self.ready -= size
        if self.gain != target or target != 1.0:
            step = (target - self.gain) / self.fade
            ramp = self.gain + step * np.arange(1, size + 1)
            ramp = np.minimum(ramp, 1.0) if step > 0 else np.maximum(ramp, 0.0)
            out *= ramp
            self.gain = float(ramp[-1])
        return self.level * out

    def _produce(self) -> None:
        """Append one syllable and the gap after it to the stream."""
        rng, rate = self.rng, self.sample_rate
        length = max(1, int(rng.uniform(*SYLLABLE_S) * rate))
        if self.until_pause <= 0:
            self.until_pause = int(rng.integers(3, 7))
            gap = int(rng.uniform(*PAUSE_S) * rate)
        else:
            self.until_pause -= 1
            gap = int(rng.uniform(*GAP_S) * rate)
        f0, loudness = rng.uniform(100.0, 140.0), rng.uniform(0.6, 1.0)
        t = np.arange(length) / rate
        duration = length / rate
        envelope = loudness * (np.sin(0.5 * np.pi * np.minimum(1.0, t / ATTACK)) ** 2
                               * np.sin(0.5 * np.pi * np.clip((duration - t) / RELEASE,
                                                              0.0, 1.0)) ** 2)
        excitation = rng.standard_normal(length) * BREATH * envelope
        pulse = 0.0
        while pulse < length:
            excitation[int(pulse)] += envelope[int(pulse)]
            pitch = f0 * (1.0 - 0.1 * pulse / length)  # a slight fall over the syllable
            pulse += rate / pitch * (1.0 + JITTER * rng.standard_normal())
        taps = self.filters[int(rng.integers(len(VOWELS)))]
        nfft = 1 << (length + FILTER_TAPS - 2).bit_length()
        voiced = np.fft.irfft(np.fft.rfft(excitation, nfft) * np.fft.rfft(taps, nfft),
                              nfft)[:length + FILTER_TAPS - 1]
        # the filter's delay (FILTER_TAPS // 2) is part of the speech; ringing overlaps the gap
        grown = np.zeros(self.ready + length + gap + FILTER_TAPS - 1)
        grown[:len(self.stream)] = self.stream
        grown[self.ready:self.ready + len(voiced)] += voiced
        self.stream = grown
        self.ready += length + gap
