"""How a block of audio samples travels through ports: one element per sample and channel.

A microphone delivers `frame` samples per channel each cycle (at 16 kHz and 100 Hz, 160). They
travel as ordinary float64 port elements named `<channel>_<index>` (`left_000` ... `left_159`),
so they are recorded, plotted and replayed like every other port, and a consumer module reads
them as one contiguous slice.
"""

from __future__ import annotations

from .errors import AudioError

CHANNELS = ("left", "right")


def channel_elements(channel: str, frame: int) -> tuple[str, ...]:
    """Element names of one channel's frame: `left_000`, `left_001`, ..."""
    if not isinstance(frame, int) or isinstance(frame, bool) or frame < 1:
        raise AudioError(f"audio frame of channel '{channel}': the frame size must be a "
                         f"positive int of samples, got {frame!r}")
    width = max(3, len(str(frame - 1)))
    return tuple(f"{channel}_{k:0{width}d}" for k in range(frame))


def pair_elements(frame: int) -> tuple[str, ...]:
    """Element names of a microphone pair's frame: every left sample, then every right one."""
    return channel_elements("left", frame) + channel_elements("right", frame)


def frame_rate_problem(frame: int, sample_rate: float, period: float) -> str | None:
    """Why `frame` samples at `sample_rate` do not fill one cycle of `period` s, or None."""
    if period > 0 and abs(frame - sample_rate * period) > 1e-6 * frame:
        return (f"a frame of {frame} samples at {sample_rate:g} Hz lasts "
                f"{frame / sample_rate * 1e3:.3f} ms but the cycle is {period * 1e3:.3f} ms; "
                f"use frame={sample_rate * period:g} or a cycle rate of "
                f"{sample_rate / frame:g} Hz")
    return None
