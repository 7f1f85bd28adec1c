"""Scenario person-tracking: head and arms follow the person, the platform turns after them,
the voice brings the robot back when the cameras lost them; vision and sound fused."""

from __future__ import annotations

import math

import pytest

from mcaframe.groups.scenarios.person_tracking import scenario as tracking
from mcaframe.groups.scenarios.person_tracking.task import TrackingTask
from mcaframe.groups.scenarios.person_tracking.verdict import EXPECTED


@pytest.fixture(scope="module")
def verdict():
    return tracking.run(sim=True, seed=1, quiet=True)


def test_tracking_meets_its_criteria(verdict):
    metrics = verdict["metrics"]
    assert verdict["success"], verdict["reason"]
    assert metrics["gaze_error_p95_deg"] <= 5.0
    assert metrics["mimic_error_p95_m"] <= 0.10
    assert len(metrics["reacquisition_s"]) == 1
    assert 0.0 < metrics["reacquisition_s"][0] <= 3.0
    # enough judged samples for the percentiles to mean something (100 Hz)
    assert metrics["gaze_samples"] > 1500 and metrics["mimic_samples"] > 1500


def test_the_fused_bearing_is_as_good_as_the_better_sense_and_always_there(verdict):
    metrics = verdict["metrics"]
    vision, sound, fused = (metrics[f"bearing_error_{s}_deg"]
                            for s in ("vision", "acoustic", "fused"))
    assert metrics["bearing_samples"] > 300  # cycles where the person was seen and heard
    assert fused <= 1.1 * min(vision, sound)
    assert vision < 0.5  # stereo detections: a fraction of a degree
    assert 0.3 < sound < 5.0  # GCC-PHAT on a 0.2 m pair: a few degrees, not a copy of the truth
    assert metrics["fused_cycles"] == metrics["cycles"] == verdict["metrics"]["timing"]["main"][
        "cycles"]


def test_the_net_runs_through_every_phase_in_order(verdict):
    assert verdict["firings"] == EXPECTED
    phases = verdict["metrics"]["phase_time_s"]
    assert phases["turning"] > 0.5  # the platform turned after the person
    assert phases["orienting"] == pytest.approx(verdict["metrics"]["reacquisition_s"][0],
                                                abs=0.05)  # turned to the voice until seen
    assert phases["lost"] > 1.0
    assert verdict["metrics"]["missed_events"] == {}


def _task(phase: str, **inputs: float) -> TrackingTask:
    task = TrackingTask("task")
    task.si[task.SI[f"m_{phase}"]] = 1.0
    for name, value in inputs.items():
        task.si[task.SI[name]] = value
    return task


def _co(task: TrackingTask, name: str) -> float:
    return float(task.co[task.CO[name]])


def test_the_head_looks_along_the_fused_bearing():
    task = _task("tracking", person_visible=1.0, person_x=2.0, person_y=0.0, person_z=1.6,
                 fused_valid=1.0, fused_x=1.9, fused_y=0.4, fused_bearing=0.2)
    task.control()
    gaze = tuple(_co(task, f"head_gaze_{a}") for a in "xyz")
    assert gaze == pytest.approx((1.9, 0.4, 1.6))  # the fused point, at the seen height
    task.si[task.SI.fused_valid] = 0.0  # before any estimate: the visual track
    task.control()
    assert (_co(task, "head_gaze_x"), _co(task, "head_gaze_y")) == pytest.approx((2.0, 0.0))


def test_turning_to_a_voice_probes_its_side_until_front_and_back_are_told_apart():
    pan, heading = 0.2, 1.0  # the cameras look along heading = platform + pan
    task = _task("orienting", head_q_head_pan=pan, mic_heading=heading, voice_valid=1.0,
                 voice_azimuth=0.5, platform_base_theta=heading - pan)
    task.control()  # undecided: turn to the voice's side (left), 90 deg from the pair
    assert _co(task, "platform_goal_theta") == pytest.approx(heading + math.pi / 2 - pan)
    assert _co(task, "platform_goal_mode") == 1.0
    task.si[task.SI.voice_resolved] = 1.0
    task.si[task.SI.voice_azimuth] = math.pi - 0.5  # behind, decided by the turn
    task.control()
    assert _co(task, "platform_goal_theta") == pytest.approx(
        math.remainder(heading + math.pi - 0.5 - pan, 2 * math.pi))
    for name, value in (("fused_valid", 1.0), ("fused_sigma", math.radians(2.0)),
                        ("fused_bearing", -2.0)):
        task.si[task.SI[name]] = value
    task.control()  # a confident fused bearing wins
    assert _co(task, "platform_goal_theta") == pytest.approx(-2.0 - pan)


def test_a_voice_counts_as_heard_after_a_few_localised_frames():
    task = _task("lost", voice_valid=1.0)
    heard = []
    for _ in range(4):
        task.control()
        heard.append(_co(task, "voice_heard"))
    assert heard == [0.0, 0.0, 1.0, 1.0]
