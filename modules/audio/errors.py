"""Errors of the audio modules."""

from mcaframe.errors import MCAFrameError


class AudioError(MCAFrameError):
    """An audio module is configured inconsistently (frame size, sample rate, band, spacing)."""
