"""GCC-PHAT: the time difference of arrival of one sound at two microphones.

The generalised cross-correlation with the phase transform whitens the cross-spectrum of the
two channels (every frequency bin gets unit weight, only its phase remains), so the correlation
peak stays sharp for coloured sources such as a voice and under mild reverberation, where a
plain cross-correlation smears. The band is limited to where the source has energy: outside it
the whitened bins would be pure noise.

The peak is found on the integer lags inside the physically possible range (the pair's spacing
over the speed of sound), then refined below one sample on the band-limited correlation itself:
evaluated from the whitened spectrum on a grid of 1/16 sample within one sample of the best
lag, with a parabola through the three best grid points. A parabola through integer lags alone
is biased towards the nearest integer on a peak as sharp as PHAT's; on the fine grid the bias is
below a thousandth of a sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import AudioError

FINE_STEPS = 16  # grid points per sample of the sub-sample search


@dataclass(frozen=True)
class Tdoa:
    """A time difference of arrival: `delay` (s) is the arrival at the second channel minus
    the arrival at the first (positive: the first channel hears the sound first); `peak` is
    the height of the whitened correlation there, 1 for two identical delayed signals and
    near 0 for unrelated noise."""

    delay: float
    peak: float


class GccPhat:
    """GCC-PHAT over windows of `size` samples, with everything fixed precomputed.

    `max_delay` (s) bounds the lags searched (for a pair: spacing / speed of sound); `band`
    (Hz) is the frequency range whose bins take part.
    """

    def __init__(self, size: int, sample_rate: float, max_delay: float,
                 band: tuple[float, float] = (200.0, 4000.0), nfft: int | None = None):
        if not isinstance(size, int) or size < 16:
            raise AudioError(f"GCC-PHAT: window size must be an int >= 16 samples, got {size!r}")
        if not sample_rate > 0:
            raise AudioError(f"GCC-PHAT: sample rate must be > 0 Hz, got {sample_rate!r}")
        nfft = nfft if nfft is not None else 1 << (size - 1).bit_length()
        if nfft < size:
            raise AudioError(f"GCC-PHAT: nfft {nfft} is shorter than the window ({size})")
        low, high = band
        if not 0.0 <= low < high <= sample_rate / 2.0:
            raise AudioError(f"GCC-PHAT: band {band} Hz must satisfy 0 <= low < high <= "
                             f"{sample_rate / 2.0:g} Hz (half the sample rate)")
        max_lag = math.ceil(max_delay * sample_rate) + 1
        if not 0.0 <= max_delay or max_lag >= size // 2:
            raise AudioError(f"GCC-PHAT: max delay {max_delay!r} s ({max_lag} samples) must be "
                             f">= 0 and well inside half the window ({size // 2} samples)")
        self.size, self.nfft, self.sample_rate = size, nfft, float(sample_rate)
        self.max_lag = max_lag
        self.window = np.hanning(size)
        frequencies = np.arange(nfft // 2 + 1) * sample_rate / nfft
        bins = np.flatnonzero((frequencies >= low) & (frequencies <= high))
        bins = bins[(bins > 0) & (bins < nfft // 2)]  # DC and Nyquist carry no phase
        if len(bins) < 4:
            raise AudioError(f"GCC-PHAT: band {band} Hz holds only {len(bins)} frequency bins "
                             f"at nfft {nfft}; widen it or use a longer window")
        self.bins = bins
        self._band = slice(int(bins[0]), int(bins[-1]) + 1)  # the bins are contiguous
        self.omega = 2.0 * math.pi * bins / nfft  # rad per sample
        self.omega2 = self.omega * self.omega
        self.lags = np.arange(-max_lag, max_lag + 1)
        # r(lag) = Re(sum_k G_k exp(j omega_k lag)) / K: the whitened correlation on the lags
        self.steering = np.exp(1j * np.outer(self.lags, self.omega)) / len(bins)
        self.offsets = np.arange(-FINE_STEPS, FINE_STEPS + 1) / FINE_STEPS
        self.fine = np.exp(1j * np.outer(self.offsets, self.omega))

    def __call__(self, first: np.ndarray, second: np.ndarray) -> Tdoa:
        """The delay of `second` relative to `first` (two windows of `size` samples)."""
        cross, _ = self.spectra(np.vstack((first, second)))
        return self.locate(self.whiten(cross))

    def spectra(self, pair: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """In-band cross-spectrum conj(F) S and mean power (|F|^2 + |S|^2) / 2 of a 2 x size
        array of windows: the first channel, then the second."""
        spectra = np.fft.rfft(pair * self.window, n=self.nfft)[:, self._band]
        power = (spectra * spectra.conj()).real.sum(axis=0)
        power *= 0.5
        return spectra[0].conj() * spectra[1], power

    @staticmethod
    def whiten(cross: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
        """The phase transform: each bin scaled to unit magnitude (times its weight)."""
        magnitude = np.abs(cross)
        magnitude += 1e-300  # a bin of exactly zero stays zero instead of dividing by it
        if weights is None:
            return cross / magnitude
        return cross * (weights / magnitude)

    def locate(self, whitened: np.ndarray, total: float | None = None) -> Tdoa:
        """The lag of the whitened cross-spectrum's correlation peak, refined below a sample;
        the peak is divided by `total` (default: the number of bins), the sum of the bins'
        weights, so a perfect match gives 1."""
        scale = len(self.bins) / total if total else 1.0
        correlation = (self.steering @ whitened).real
        best = int(np.argmax(correlation))
        # the same correlation on a fine grid within one sample of the best integer lag
        fine = (self.fine @ (whitened * self.steering[best])).real
        k = int(np.argmax(fine))
        offset, peak = float(self.offsets[k]), float(fine[k])
        if 0 < k < len(fine) - 1:
            left, right = fine[k - 1], fine[k + 1]
            curvature = left - 2.0 * peak + right
            if curvature < 0.0:
                shift = 0.5 * (left - right) / curvature
                offset += shift / FINE_STEPS
                peak -= 0.25 * (left - right) * shift
        return Tdoa((float(self.lags[best]) + offset) / self.sample_rate, peak * scale)


def gcc_phat(first: np.ndarray, second: np.ndarray, sample_rate: float, max_delay: float,
             band: tuple[float, float] = (200.0, 4000.0)) -> Tdoa:
    """One-off GCC-PHAT of two equally long windows (see `GccPhat` for repeated use)."""
    first, second = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    if first.shape != second.shape or first.ndim != 1:
        raise AudioError(f"GCC-PHAT: the channels must be 1-D and equally long, got shapes "
                         f"{first.shape} and {second.shape}")
    return GccPhat(len(first), sample_rate, max_delay, band)(first, second)


def lateral_angle(delay: float, spacing: float, speed_of_sound: float = 343.0) -> float:
    """The angle (rad) of a far source from the pair's broadside, towards the first microphone
    positive: sin(angle) = delay * c / spacing, clipped at the pair's axis (+-90 deg)."""
    ratio = delay * speed_of_sound / spacing
    return math.asin(max(-1.0, min(1.0, ratio)))
