"""Delaying a sampled signal by any time, not just whole samples: windowed-sinc interpolation.

A band-limited signal is fully described by its samples, so its value between them follows
from the sinc interpolation formula; truncated to `TAPS` samples around the wanted instant and
tapered by a Blackman window, the error stays near -90 dB for signals below a third of the
sample rate (a voice at 16 kHz). The taps come from a table over the fraction of a sample, so
a delay costs a table look-up and one convolution.
"""

from __future__ import annotations

import math

import numpy as np

TAPS = 32
STEPS = 1024  # fractions tabulated per sample; between two the taps are interpolated
_M = TAPS // 2 - np.arange(TAPS)  # integer offsets of the taps from the interpolated instant


def _exact_taps(fractions: np.ndarray) -> np.ndarray:
    t = _M - np.asarray(fractions, dtype=float)[:, None]  # each tap's distance, in samples
    window = 0.42 + 0.5 * np.cos(2 * np.pi * t / TAPS) + 0.08 * np.cos(4 * np.pi * t / TAPS)
    return np.sinc(t) * window


_TABLE = _exact_taps(np.arange(STEPS + 1) / STEPS)


def fractional_taps(fractions: np.ndarray) -> np.ndarray:
    """Interpolation taps (len(fractions) x TAPS) for delays of whole samples plus `fractions`
    in [0, 1): tap j weighs the sample TAPS/2 - j after the delayed instant's whole part.
    From a table of STEPS fractions per sample, linearly interpolated (error below 1e-6)."""
    position = np.asarray(fractions, dtype=float) * STEPS
    row = np.minimum(position.astype(int), STEPS - 1)
    weight = (position - row)[:, None]
    return _TABLE[row] * (1.0 - weight) + _TABLE[row + 1] * weight


def delayed_frame(history: np.ndarray, end: int, length: int, delay: float,
                  taps: np.ndarray) -> np.ndarray:
    """`length` samples of `history` delayed by `delay` samples, the last one at index `end`
    (`taps` from `fractional_taps` for the delay's fraction): out[i] = x(end - length + 1 + i
    - delay), reading up to TAPS / 2 - 1 samples after the delayed instant."""
    whole = math.floor(delay)
    first = end - length + 1 - whole - TAPS // 2
    if first < 0 or first + length + TAPS - 1 > len(history):
        raise IndexError(f"a delay of {delay:.1f} samples reaches outside the history")
    return np.convolve(history[first:first + length + TAPS - 1], taps[::-1], "valid")
