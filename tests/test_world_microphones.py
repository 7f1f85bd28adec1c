"""The simulated microphone pair and the voice it records, against references worked out here."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mcaframe.modules.world import MicrophonePair, WorldError
from mcaframe.modules.world.fractional_delay import fractional_taps
from mcaframe.modules.world.microphones import LATENCY
from mcaframe.modules.world.voice import VoiceSource

RATE, FRAME, C = 16000.0, 160, 343.0
LEFT, RIGHT = (0.0, 0.1, 1.4), (0.0, -0.1, 1.4)
MOUTH = (2.0, 1.0, 1.65)


def _record(pair: MicrophonePair, cycles: int, speaking: bool = True,
            mouth=MOUTH) -> tuple[np.ndarray, np.ndarray]:
    pair.time.dt = FRAME / RATE
    pair.si[:] = (*LEFT, *RIGHT, *mouth, 1.0 if speaking else 0.0)
    frames = []
    for _ in range(cycles):
        pair.sense()
        frames.append(pair.so.copy())
    frames = np.array(frames)
    return frames[:, :FRAME].ravel(), frames[:, FRAME:].ravel()


def _voice(seed: int, cycles: int) -> np.ndarray:
    source = VoiceSource(RATE, seed)
    return np.concatenate([source.block(FRAME, True) for _ in range(cycles)])


def _delayed(x: np.ndarray, samples: float) -> np.ndarray:
    """x delayed by `samples` through a transform twice as long (no wrap-around)."""
    padded = np.concatenate([x, np.zeros(len(x))])
    spectrum = np.fft.rfft(padded)
    omega = 2.0 * np.pi * np.arange(len(spectrum)) / len(padded)
    return np.fft.irfft(spectrum * np.exp(-1j * omega * samples), len(padded))[:len(x)]


def _relative_error(signal: np.ndarray, reference: np.ndarray) -> float:
    part = slice(2000, len(reference) - 200)
    return float(np.std(signal[part] - reference[part]) / np.std(reference[part]))


def test_each_microphone_hears_the_voice_after_its_own_path():
    pair = MicrophonePair("mics", noise_level=0.0, floor_reflection=0.0, speech_level=0.02,
                          seed=4)
    left, right = _record(pair, 200)
    voice = _voice(4, 200)
    for mic, heard in ((LEFT, left), (RIGHT, right)):
        distance = math.dist(mic, MOUTH)
        expected = 0.02 / distance * _delayed(voice, distance * RATE / C + LATENCY)
        assert _relative_error(heard, expected) < 1e-3


def test_the_floor_reflection_is_a_second_later_weaker_arrival():
    pair = MicrophonePair("mics", noise_level=0.0, floor_reflection=0.5, speech_level=1.0,
                          seed=4)
    left, _ = _record(pair, 200)
    voice = _voice(4, 200)
    image = (MOUTH[0], MOUTH[1], -MOUTH[2])
    direct, bounce = math.dist(LEFT, MOUTH), math.dist(LEFT, image)
    expected = (_delayed(voice, direct * RATE / C + LATENCY) / direct
                + 0.5 * _delayed(voice, bounce * RATE / C + LATENCY) / bounce)
    assert _relative_error(left, expected) < 1e-3


def test_silence_leaves_independent_noise_of_the_set_level():
    pair = MicrophonePair("mics", noise_level=0.003, seed=1)
    left, right = _record(pair, 100, speaking=False)
    assert np.std(left) == pytest.approx(0.003, rel=0.05)
    assert np.std(right) == pytest.approx(0.003, rel=0.05)
    assert abs(np.corrcoef(left, right)[0, 1]) < 0.05


def test_a_speaker_beyond_range_is_not_heard():
    pair = MicrophonePair("mics", noise_level=0.0, max_range=3.0)
    left, right = _record(pair, 50, mouth=(5.0, 0.0, 1.65))
    assert not left.any() and not right.any()


def test_the_same_seed_records_the_same_sound():
    first, _ = _record(MicrophonePair("a", seed=9), 30)
    again, _ = _record(MicrophonePair("b", seed=9), 30)
    other, _ = _record(MicrophonePair("c", seed=10), 30)
    assert np.array_equal(first, again)
    assert not np.allclose(first, other)


def test_a_frame_that_does_not_fill_the_cycle_is_refused():
    pair = MicrophonePair("mics", frame=160, sample_rate=16000.0)
    pair.time.period = 0.02  # 50 Hz would need 320 samples per frame
    with pytest.raises(WorldError, match="frame=320"):
        pair.start()
    with pytest.raises(WorldError, match="microphones 'bad'"):
        MicrophonePair("bad", frame=0)


def test_interpolation_taps_sum_to_one_and_delay_by_their_fraction():
    taps = fractional_taps(np.array([0.0, 0.3, 0.999]))
    assert taps.sum(axis=1) == pytest.approx(1.0, abs=1e-3)
    assert taps[0, 16] == pytest.approx(1.0) and abs(taps[0]).sum() == pytest.approx(1.0)
    centre = (taps * (16 - np.arange(32))).sum(axis=1)  # first moment = the delay's fraction
    assert centre == pytest.approx([0.0, 0.3, 0.999], abs=0.01)


def test_speech_has_syllables_pauses_and_its_level():
    voice = _voice(2, 600)  # 6 s
    frames = np.sqrt(np.mean(voice.reshape(-1, FRAME) ** 2, axis=1))
    silent = np.mean(frames < 0.05)
    assert 0.15 < silent < 0.6  # gaps between syllables and phrases
    assert np.sqrt(np.mean(voice[frames.repeat(FRAME) > 0.3] ** 2)) == \
        pytest.approx(1.0, rel=0.5)  # unit level while voiced, give or take the vowel
    spectrum = np.abs(np.fft.rfft(voice)) ** 2
    f = np.fft.rfftfreq(len(voice), 1.0 / RATE)
    assert spectrum[f > 5500].sum() < 1e-4 * spectrum.sum()  # band-limited
    assert spectrum[(f > 90) & (f < 4000)].sum() > 0.98 * spectrum.sum()  # a voice's range
    assert spectrum[f < 80].sum() < 0.01 * spectrum.sum()


def test_the_voice_pauses_with_the_speaker_and_fades_without_a_click():
    source = VoiceSource(RATE, 5)
    talk = np.concatenate([source.block(FRAME, k < 50) for k in range(100)])
    assert not talk[51 * FRAME:].any()  # silent after the fade
    again = np.concatenate([source.block(FRAME, True) for _ in range(50)])
    reference = _voice(5, 100)
    # the speech resumes where it stopped (after the block that faded out), fading in
    stopped = 51 * FRAME
    assert np.allclose(again[200:1000], reference[stopped + 200:stopped + 1000])
    last = np.flatnonzero(talk)[-1]  # the sound dies away instead of being cut off
    assert np.max(np.abs(talk[last - 10:last + 1])) < 0.15 * np.max(np.abs(talk))
