"""The pair localiser: frames in, lateral angle out, only when there is something to hear."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mcaframe.modules.audio import AudioError, PairLocaliser
from mcaframe.modules.world import MicrophonePair

RATE, FRAME, C, SPACING = 16000.0, 160, 343.0, 0.2


def _shifted(x: np.ndarray, samples: float) -> np.ndarray:
    spectrum = np.fft.rfft(x)
    omega = 2.0 * np.pi * np.arange(len(spectrum)) / len(x)
    return np.fft.irfft(spectrum * np.exp(-1j * omega * samples), len(x))


def _bursts(angle_deg: float, seconds: float = 3.0, seed: int = 1, noise: float = 0.05):
    """Left/right signals: band-limited noise bursts (on 150 ms, off 100 ms) from a far source
    at `angle_deg` (left positive), plus independent noise, as 10 ms frames."""
    rng = np.random.default_rng(seed)
    n = int(seconds * RATE)
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, 1.0 / RATE)
    spectrum[(f < 200.0) | (f > 4000.0)] = 0.0
    source = np.fft.irfft(spectrum, n)
    t = np.arange(n) / RATE
    source *= ((t % 0.25) < 0.15) & (t > 0.5)  # silence first, then bursts
    lag = SPACING * math.sin(math.radians(angle_deg)) / C * RATE  # right hears it later
    left = source + noise * rng.standard_normal(n)
    right = _shifted(source, lag) + noise * rng.standard_normal(n)
    return left.reshape(-1, FRAME), right.reshape(-1, FRAME)


def _localise(localiser: PairLocaliser, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    localiser.time.dt = FRAME / RATE
    out = []
    for a, b in zip(left, right, strict=True):
        localiser.si[:FRAME], localiser.si[FRAME:] = a, b
        localiser.sense()
        out.append(localiser.so.copy())
    return np.array(out)


@pytest.mark.parametrize("angle", [0.0, 25.0, -40.0, 60.0])
def test_the_lateral_angle_of_a_far_source(angle):
    out = _localise(PairLocaliser("loc"), *_bursts(angle))
    valid = out[:, 0] > 0.5
    assert valid.sum() > 100
    errors = np.degrees(out[valid, 2]) - angle
    assert np.percentile(np.abs(errors), 95) < 1.0 / math.cos(math.radians(angle))


def test_noise_alone_is_never_valid_and_the_floor_follows_it():
    out = _localise(PairLocaliser("loc"), *_bursts(20.0, seconds=3.0))
    silent = out[:50]  # the first 0.5 s: noise only
    assert not silent[:, 0].any()
    level, floor = out[:, 5], out[:, 6]
    noise_db = 10.0 * math.log10(0.05 ** 2)
    assert floor[-1] == pytest.approx(noise_db, abs=1.5)
    assert np.max(level) > floor[-1] + 20.0  # the bursts stand far above it


def test_the_first_window_of_an_utterance_is_not_trusted():
    out = _localise(PairLocaliser("loc"), *_bursts(20.0))
    onsets = [k for k in range(1, len(out)) if out[k, 5] - out[k, 6] >= 6.0
              and out[k - 1, 5] - out[k - 1, 6] < 6.0]
    assert onsets and not any(out[k, 0] for k in onsets)


def test_sigma_grows_towards_the_pair_axis():
    sigmas = {}
    for angle in (0.0, 60.0):
        out = _localise(PairLocaliser("loc", delay_sigma=0.3), *_bursts(angle))
        sigmas[angle] = float(np.median(out[out[:, 0] > 0.5, 3]))
    ahead = 0.3 / RATE * C / SPACING  # rad, at broadside
    assert sigmas[0.0] == pytest.approx(ahead, rel=0.05)
    assert sigmas[60.0] / sigmas[0.0] == pytest.approx(2.0, rel=0.1)  # 1 / cos 60


@pytest.mark.parametrize("azimuth", [10.0, 45.0, -30.0])
def test_the_simulated_pair_is_localised_at_its_geometry(azimuth):
    """The world's microphones and this localiser together: a voice 2 m away."""
    pair = MicrophonePair("mics", seed=3)
    localiser = PairLocaliser("loc")
    pair.time.dt = localiser.time.dt = FRAME / RATE
    a = math.radians(azimuth)
    pair.si[:] = (0.0, 0.1, 1.4, 0.0, -0.1, 1.4, 2.0 * math.cos(a), 2.0 * math.sin(a), 1.4, 1.0)
    errors = []
    for _ in range(300):
        pair.sense()
        localiser.si[:] = pair.so
        localiser.sense()
        if localiser.so[0] > 0.5:
            errors.append(math.degrees(localiser.so[2]) - azimuth)
    assert len(errors) > 100  # about half the frames: syllables, not the gaps between them
    assert np.percentile(np.abs(errors), 95) < 4.0


def test_a_frame_that_does_not_fill_the_cycle_is_refused():
    localiser = PairLocaliser("loc", frame=160, sample_rate=16000.0)
    localiser.time.period = 0.001
    with pytest.raises(AudioError, match="localiser 'loc'.*frame=16"):
        localiser.start()


def test_bad_settings_name_the_localiser():
    with pytest.raises(AudioError, match="localiser 'loc'.*band"):
        PairLocaliser("loc", band_low=5000.0, band_high=4000.0)
    with pytest.raises(AudioError, match="localiser 'small'.*window"):
        PairLocaliser("small", window=16)
