"""Hearing: where a sound comes from, from a microphone pair's signals.

`gcc_phat` finds the time difference of arrival of two channels; `PairLocaliser` turns a
pair's frames into a lateral angle (with voice activity and a noise floor); `FrontBackResolver`
decides front or back from the pair's own motion and gives a world bearing; `BearingFilter`
fuses that bearing with vision's into one estimate of where a person is. None of them knows
what robot or scene it runs in.
"""

from .bearing_filter import BearingFilter
from .errors import AudioError
from .frames import channel_elements, pair_elements
from .front_back import FrontBackResolver
from .gcc_phat import GccPhat, Tdoa, gcc_phat, lateral_angle
from .localiser import PairLocaliser

__all__ = [
    "AudioError", "BearingFilter", "FrontBackResolver", "GccPhat", "PairLocaliser", "Tdoa",
    "channel_elements", "gcc_phat", "lateral_angle", "pair_elements",
]
