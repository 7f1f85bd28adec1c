"""GCC-PHAT against delays the test sets itself: whole and fractional samples, with noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mcaframe.modules.audio import AudioError, GccPhat, gcc_phat, lateral_angle

RATE = 16000.0
SPACING = 0.2
MAX_DELAY = SPACING / 343.0  # 9.3 samples
WINDOW = 512


def _band_noise(rng, n: int, low: float = 200.0, high: float = 5000.0) -> np.ndarray:
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, 1.0 / RATE)
    spectrum[(f < low) | (f > high)] = 0.0
    return np.fft.irfft(spectrum, n)


def _shifted(x: np.ndarray, samples: float) -> np.ndarray:
    """x delayed by a fractional number of samples (a phase ramp over a long transform)."""
    spectrum = np.fft.rfft(x)
    omega = 2.0 * np.pi * np.arange(len(spectrum)) / len(x)
    return np.fft.irfft(spectrum * np.exp(-1j * omega * samples), len(x))


def _pair(rng, samples: float, snr_db: float | None = None):
    source = _band_noise(rng, 8192)
    first, second = source[3000:3000 + WINDOW], _shifted(source, samples)[3000:3000 + WINDOW]
    if snr_db is not None:
        sigma = np.std(first) * 10.0 ** (-snr_db / 20.0)
        first = first + sigma * rng.standard_normal(WINDOW)
        second = second + sigma * rng.standard_normal(WINDOW)
    return first, second


@pytest.mark.parametrize("samples", [0.0, 3.0, -7.0, 0.25, -0.5, 2.71, -4.38, 8.9, -9.2])
def test_whole_and_fractional_delays_are_found(samples):
    gcc = GccPhat(WINDOW, RATE, MAX_DELAY)
    first, second = _pair(np.random.default_rng(7), samples)
    tdoa = gcc(first, second)
    assert tdoa.delay * RATE == pytest.approx(samples, abs=0.02)
    assert tdoa.peak > 0.9  # a clean delayed copy


def test_the_second_channel_lagging_gives_a_positive_delay():
    click = np.zeros(WINDOW)
    click[200:204] = (0.5, 1.0, 0.5, 0.1)
    late = np.roll(click, 4)  # the second microphone hears it 4 samples later
    assert gcc_phat(click, late, RATE, MAX_DELAY).delay * RATE == pytest.approx(4.0, abs=0.05)
    assert gcc_phat(late, click, RATE, MAX_DELAY).delay * RATE == pytest.approx(-4.0, abs=0.05)


def test_sub_sample_accuracy_survives_noise():
    gcc = GccPhat(WINDOW, RATE, MAX_DELAY)
    rng = np.random.default_rng(11)
    for samples in (1.37, -5.62):
        errors = [gcc(*_pair(rng, samples, snr_db=10.0)).delay * RATE - samples
                  for _ in range(40)]
        assert abs(np.mean(errors)) < 0.05  # no bias towards whole samples
        assert np.std(errors) < 0.15


def test_unrelated_noise_has_a_low_peak():
    gcc = GccPhat(WINDOW, RATE, MAX_DELAY)
    rng = np.random.default_rng(3)
    peaks = [gcc(_band_noise(rng, WINDOW), _band_noise(rng, WINDOW)).peak for _ in range(30)]
    assert max(peaks) < 0.35


def test_weighted_bins_and_the_peak_normalisation():
    gcc = GccPhat(WINDOW, RATE, MAX_DELAY)
    first, second = _pair(np.random.default_rng(5), 2.5)
    cross, power = gcc.spectra(np.vstack((first, second)))
    assert power.shape == cross.shape == gcc.bins.shape
    weights = np.linspace(0.1, 1.0, len(cross))
    tdoa = gcc.locate(gcc.whiten(cross, weights), float(weights.sum()))
    assert tdoa.delay * RATE == pytest.approx(2.5, abs=0.02)
    assert tdoa.peak == pytest.approx(1.0, abs=0.1)  # divided by the weights' sum


def test_lateral_angle_from_the_delay():
    c = 343.0
    assert lateral_angle(0.0, SPACING, c) == 0.0
    delay = SPACING / c * math.sin(math.radians(30.0))
    assert math.degrees(lateral_angle(delay, SPACING, c)) == pytest.approx(30.0)
    assert math.degrees(lateral_angle(-delay, SPACING, c)) == pytest.approx(-30.0)
    assert lateral_angle(2.0 * SPACING / c, SPACING, c) == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("kwargs, words", [
    ({"band": (3000.0, 2000.0)}, "band"),
    ({"band": (100.0, 9000.0)}, "half the sample rate"),
    ({"max_delay": 0.02}, "half the window"),
])
def test_bad_configurations_are_refused(kwargs, words):
    arguments = {"size": WINDOW, "sample_rate": RATE, "max_delay": MAX_DELAY, **kwargs}
    with pytest.raises(AudioError, match=words):
        GccPhat(**arguments)


def test_channels_of_different_lengths_are_refused():
    with pytest.raises(AudioError, match="equally long"):
        gcc_phat(np.zeros(512), np.zeros(500), RATE, MAX_DELAY)
