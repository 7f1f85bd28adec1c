"""Hearing in the person-tracking room: the head's microphone pair, the GCC-PHAT localiser,
the front/back resolver and the bearing filter fusing sound with the cameras' detections.

Hearing is signal processing, not a copy of the truth: the two microphones record the voice
with the delays the geometry sets, plus noise (`MicrophonePair`); GCC-PHAT turns the frames
into a lateral angle (`PairLocaliser`), the pair's own turning tells front from back
(`FrontBackResolver`), and a Kalman filter fuses that bearing with vision's (`BearingFilter`).
"""

from __future__ import annotations

from mcaframe import Group
from mcaframe.modules.audio import BearingFilter, FrontBackResolver, PairLocaliser
from mcaframe.modules.world import MicrophonePair, Person, StereoCamera

SIDES = ("left", "right")


def add_hearing(root: Group, robot: Group, person: Person, camera: StereoCamera, seed: int):
    """The microphones on the head, the GCC-PHAT localiser, the front/back resolver and the
    bearing filter fusing sound with the cameras' detections of the head."""
    mics = root.add(MicrophonePair("microphones", seed=seed + 1))
    hearing = root.add(PairLocaliser("localiser"))
    resolver = root.add(FrontBackResolver("front_back"))
    fusion = root.add(BearingFilter("bearing"))
    mic_position = {f"head_{m}_mic_{a}": f"{m}_{a}" for m in SIDES for a in "xyz"}
    root.sensor_edge(robot, mics, mic_position)  # the microphones move with the head
    root.sensor_edge(person, mics, {"head_x": "speaker_x", "head_y": "speaker_y",
                                    "head_z": "speaker_z", "speaking": "speaking"})
    root.sensor_edge(mics, hearing)  # the frames, sample by sample
    root.sensor_edge(hearing, resolver, {e: e for e in ("valid", "lateral", "lateral_sigma")})
    root.sensor_edge(robot, resolver, {k: v for k, v in mic_position.items() if v[-1] != "z"})
    root.sensor_edge(resolver, fusion, {"centre_x": "origin_x", "centre_y": "origin_y",
                                        "valid": "acoustic_valid", "bearing": "acoustic_bearing",
                                        "mirror": "acoustic_mirror",
                                        "resolved": "acoustic_resolved",
                                        "sigma": "acoustic_sigma"})
    root.sensor_edge(camera, fusion, {f"person_head_{e}": f"vision_{e}"
                                      for e in ("seen", "x", "y")})
    return mics, hearing, resolver, fusion
