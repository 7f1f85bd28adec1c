"""Scenario person-tracking, run by the task planner from nets/tasks/person_tracking.toml:
head and arms follow the person, the platform turns after them, the voice brings the robot
back when the cameras lost them; vision and sound fused. And ARMAR's person perception and
person-following actions on their own."""

from __future__ import annotations

import math

import pytest

from mcaframe.groups.armar.tasks import catalogue
from mcaframe.groups.armar.tasks.person import PersonBearing, PersonEvents
from mcaframe.groups.armar.tasks.platform import PlatformTaskInterface
from mcaframe.groups.scenarios.person_tracking import scenario as tracking
from mcaframe.groups.scenarios.person_tracking.verdict import ROUND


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


def test_the_task_goes_round_seen_lost_heard_reacquired(verdict):
    firings = verdict["firings"]
    assert firings == [ROUND[0], "follow.completed", "mimic_left.completed",
                       "mimic_right.completed", "turn_after.completed", *ROUND[2:]]
    metrics = verdict["metrics"]
    assert metrics["task_state"] == "running" and metrics["net_version"] == 1  # repeating
    phases = metrics["phase_time_s"]
    assert phases["turning"] > 0.5 and metrics["turns_after_person"] == 1
    assert phases["orienting"] == pytest.approx(metrics["reacquisition_s"][0],
                                                abs=0.05)  # turned to the voice until seen
    assert phases["lost"] > 1.0
    assert metrics["missed_events"] == {}


def _module(cls, **inputs: float):
    module = cls("m")
    for name, value in inputs.items():
        module.si[module.SI[name]] = value
    return module


def _out(module, name: str) -> float:
    return float(module.so[module.SO[name]])


def test_the_gaze_follows_the_fused_bearing_at_the_seen_height():
    bearing = _module(PersonBearing, person_visible=1.0, person_x=2.0, person_y=0.0,
                      person_z=1.6, fused_valid=1.0, fused_x=1.9, fused_y=0.4,
                      fused_bearing=0.2)
    bearing.sense()
    assert [_out(bearing, f"gaze_{a}") for a in "xyz"] == pytest.approx([1.9, 0.4, 1.6])
    assert _out(bearing, "person_bearing") == pytest.approx(0.2)
    assert _out(bearing, "search_valid") == 0.0  # seen: nothing to search for
    bearing.si[bearing.SI.fused_valid] = 0.0  # before any estimate: the visual track
    bearing.sense()
    assert (_out(bearing, "gaze_x"), _out(bearing, "gaze_y")) == pytest.approx((2.0, 0.0))
    assert _out(bearing, "person_bearing") == pytest.approx(0.0)


def test_a_voice_search_probes_its_side_until_front_and_back_are_told_apart():
    pan, heading = 0.2, 1.0  # the cameras look along platform + pan
    bearing = _module(PersonBearing, head_pan=pan, voice_valid=1.0, voice_heading=heading,
                      voice_azimuth=0.5, fused_sigma=1.0)
    bearing.sense()  # undecided: turn to the voice's side (left), 90 deg from the pair
    assert _out(bearing, "search_valid") == 1.0
    assert _out(bearing, "search_heading") == pytest.approx(heading + math.pi / 2 - pan)
    bearing.si[bearing.SI.voice_valid] = 0.0
    bearing.sense()  # no frame: nothing new, the turn keeps its heading
    assert _out(bearing, "search_valid") == 0.0
    bearing.si[bearing.SI.voice_valid] = 1.0
    bearing.si[bearing.SI.voice_resolved] = 1.0
    bearing.si[bearing.SI.voice_azimuth] = math.pi - 0.5  # behind, decided by the turn
    bearing.sense()
    assert _out(bearing, "search_heading") == pytest.approx(
        math.remainder(heading + math.pi - 0.5 - pan, 2 * math.pi))
    for name, value in (("fused_valid", 1.0), ("fused_sigma", math.radians(2.0)),
                        ("fused_bearing", -2.0)):
        bearing.si[bearing.SI[name]] = value
    bearing.sense()  # a confident fused bearing wins
    assert _out(bearing, "search_heading") == pytest.approx(-2.0 - pan)


def test_a_voice_counts_as_heard_after_a_few_localised_frames_while_not_seen():
    events = _module(PersonEvents, voice_valid=1.0)
    heard = []
    for _ in range(4):
        events.sense()
        heard.append(_out(events, "voice_heard"))
    assert heard == [0.0, 0.0, 1.0, 1.0]
    events.si[events.SI.person_visible] = 1.0  # seen: a voice is no reason to search
    events.sense()
    assert _out(events, "voice_heard") == 0.0 and _out(events, "person_seen") == 1.0


class _Clock:
    def __init__(self):
        self.now, self.dt, self.period, self.cycle = 0.0, 0.01, 0.01, 0


def _platform(action: str, **inputs: float) -> PlatformTaskInterface:
    cat = catalogue()
    iface = PlatformTaskInterface("interface", cat)
    iface.time = _Clock()
    for name, value in inputs.items():
        iface.si[iface.SI[name]] = value
    number = cat.action_number("platform", action)
    iface.ci[iface.CI.action] = number
    iface.ci[iface.CI.request] = 1
    for element, value in (("turn_after_person_head_range", 55.0),
                           ("turn_after_person_centred", 10.0),
                           ("turn_to_voice_retarget", 15.0)):
        iface.ci[iface.CI[element]] = value
    return iface


def _goal(iface) -> tuple[float, float]:
    return float(iface.co[iface.CO.goal_theta]), float(iface.co[iface.CO.goal_mode])


def test_the_platform_turns_after_the_person_beyond_the_heads_range_until_centred():
    iface = _platform("turn_after_person", person_visible=1.0, person_valid=1.0,
                      person_bearing=1.2, head_pan=math.radians(40.0), base_x=0.5)
    iface.control()
    assert iface.running and _goal(iface)[1] == 0.0  # within range: the platform stands
    iface.si[iface.SI.head_pan] = math.radians(60.0)
    iface.control()
    assert _goal(iface) == pytest.approx((1.2, 1.0))  # beyond it: turn to the person
    assert float(iface.co[iface.CO.goal_x]) == 0.5  # on the spot
    iface.si[iface.SI.head_pan] = math.radians(5.0)
    iface.si[iface.SI.base_omega] = 0.3
    iface.control()
    assert _goal(iface)[1] == 1.0  # centred but still turning
    iface.si[iface.SI.base_omega] = 0.0
    iface.control()
    assert _goal(iface)[1] == 0.0 and iface.running  # centred and still: stand again
    iface.si[iface.SI.person_visible] = 0.0
    iface.control()
    assert not iface.running and iface.status == 2.0  # the person is lost: done


def test_turning_to_a_voice_renews_its_heading_and_ends_when_the_person_is_seen():
    iface = _platform("turn_to_voice", search_valid=1.0, search_heading=2.0)
    iface.control()
    assert _goal(iface) == pytest.approx((2.0, 1.0))
    iface.si[iface.SI.search_heading] = 2.1  # within the retarget angle: the goal stays
    iface.control()
    assert _goal(iface)[0] == pytest.approx(2.0)
    iface.si[iface.SI.search_heading] = -2.5  # far off: a new goal
    iface.control()
    assert _goal(iface)[0] == pytest.approx(-2.5)
    iface.si[iface.SI.person_visible] = 1.0
    iface.control()
    assert iface.status == 2.0


def _request(iface, subsystem: str, action: str, **parameters: float):
    cat = catalogue()
    iface.time = _Clock()
    iface.ci[iface.CI.action] = cat.action_number(subsystem, action)
    iface.ci[iface.CI.request] = 1
    for name, value in parameters.items():
        iface.ci[iface.CI[f"{action}_{name}"]] = value
    return iface


def test_an_arm_mirrors_the_persons_hand_until_the_person_is_lost():
    from mcaframe.groups.armar.tasks.arm import TRACK_MODE, ArmTaskInterface
    from mcaframe.groups.armar.tasks.mimic import mimic_target

    cat = catalogue()
    right_hand = [o.name for o in cat.objects].index("right_hand") + 1
    arm = _request(ArmTaskInterface("interface", cat, "left_arm"), "left_arm",
                   "mimic_person", hand=right_hand)
    head, hand, base = (2.0, 0.1, 1.6), (1.7, -0.2, 1.3), (0.1, 0.0, 0.2)
    for name, value in (("person_visible", 1.0), ("right_hand_visible", 1.0),
                        ("base_x", base[0]), ("base_y", base[1]), ("base_theta", base[2])):
        arm.si[arm.SI[name]] = value
    for k, a in enumerate("xyz"):
        arm.si[arm.SI[f"person_{a}"]] = head[k]
        arm.si[arm.SI[f"right_hand_{a}"]] = hand[k]
    arm.control()
    assert arm.running
    target = [float(arm.co[arm.CO[f"target_{a}"]]) for a in "xyz"]
    assert target == pytest.approx(mimic_target("left", head, hand, base))
    assert float(arm.co[arm.CO.target_mode]) == TRACK_MODE
    arm.si[arm.SI.right_hand_visible] = 0.0  # the hand out of sight: the last target holds
    arm.control()
    assert arm.running and float(arm.co[arm.CO.target_mode]) == TRACK_MODE
    arm.si[arm.SI.person_visible] = 0.0
    arm.control()
    assert arm.status == 2.0  # the person is lost: done


def test_the_head_follows_the_person_until_the_cameras_lost_them():
    from mcaframe.groups.armar.tasks.head import HeadTaskInterface

    head = _request(HeadTaskInterface("interface", catalogue()), "head", "follow_person")
    head.si[head.SI.person_visible] = 1.0
    head.si[head.SI.person_x] = 2.0
    for _ in range(700):  # longer than track_person's default 5 s: it keeps following
        head.control()
    assert head.running and float(head.co[head.CO.gaze_x]) == 2.0
    head.si[head.SI.person_visible] = 0.0
    head.control()
    assert head.status == 2.0
