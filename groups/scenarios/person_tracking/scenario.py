"""Visual and acoustic person tracking (seed paper, Section 5).

A person stands in front of the robot gesturing and talking, walks to the robot's left beyond
the head's pan range, behind a room divider (out of the cameras' sight), round to the robot's
back, and calls. While the person is seen, the head follows their head and both arms mimic their
hands; beyond the head's range the platform turns after them; lost, every subsystem is gated
back to ready until the microphones localise the voice, the platform turns to it, and the
cameras find the person again (nets/person_tracking.py).

Hearing is signal processing, not a copy of the truth: the head's two microphones record the
voice with the delays the geometry sets, plus noise (`MicrophonePair`); GCC-PHAT turns the
frames into a lateral angle (`PairLocaliser`), the pair's own turning tells front from back
(`FrontBackResolver`), and a Kalman filter fuses that bearing with vision's
(`BearingFilter`); the head follows the fused bearing.

Verdict: gaze error <= 5 deg at the 95th percentile while the person is visible; visual
reacquisition within 3 s after the person speaks while lost; mimicked hand position error
<= 10 cm at the 95th percentile (arms judged after a settling time once they became active);
over the cycles where both senses have the person, the fused bearing's 95th-percentile error at
most 1.1 x the better sense's; and a fused estimate in every cycle of the run.
"""

from __future__ import annotations

from mcaframe import Group
from mcaframe.coordination import CoordinationModule
from mcaframe.errors import TargetError
from mcaframe.groups.armar import TASK_GROUPS, build_robot
from mcaframe.groups.scenarios.common.open_inputs import (
    leave_disables_open,
    leave_idle,
    leave_orientation_open,
    leave_wrenches_open,
)
from mcaframe.groups.scenarios.common.perception import PointTracker
from mcaframe.groups.scenarios.common.run import compile_group, run_scenario
from mcaframe.groups.scenarios.common.shares import combined_outcome, merge_facts, share
from mcaframe.groups.scenarios.person_tracking.bearing import BearingMonitor
from mcaframe.groups.scenarios.person_tracking.task import (
    EVENTS,
    PHASES,
    SIDES,
    TrackingMonitor,
    TrackingTask,
)
from mcaframe.groups.scenarios.person_tracking.verdict import SCENARIO, decide, facts
from mcaframe.modules.audio import BearingFilter, FrontBackResolver, PairLocaliser
from mcaframe.modules.world import (
    MicrophonePair,
    Person,
    Step,
    StereoCamera,
    open_scene,
    scene_map,
)
from mcaframe.nets import load_net
from mcaframe.parts import Deployment
from mcaframe.parts.runtime import PartSpec
from mcaframe.petri.pnml import write_pnml

DEFAULT_DURATION_S = 60.0


def person_script() -> list[Step]:
    """Gesture in front (talking after a second), walk left past the head's range (talking on
    the first stretch), hide behind the divider, come round to the robot's back, call, gesture
    again."""
    robot = (0.0, 0.0)
    return [
        Step(duration=1.0, face=robot, hands="circle", period=6.0, amplitude=0.1),
        Step(duration=3.0, face=robot, speak=True, hands="circle", period=6.0, amplitude=0.1),
        Step(walk_to=(1.6, 1.2), speed=0.6, face=robot, speak=True, hands="wave", period=6.0,
             amplitude=0.1),
        Step(walk_to=(0.6, 1.7), speed=0.6, face=robot, hands="wave", period=6.0, amplitude=0.1),
        Step(duration=2.5, face=robot, hands="circle", period=6.0, amplitude=0.1),
        Step(walk_to=(2.3, 2.0), speed=1.0),
        Step(walk_to=(2.3, 2.9), speed=1.0),
        Step(walk_to=(-1.9, 2.9), speed=1.2),
        Step(walk_to=(-2.0, 0.4), speed=1.2),
        Step(duration=0.5, face=robot),
        Step(duration=4.0, face=robot, speak=True, hands="wave", period=6.0, amplitude=0.1),
        Step(duration=5.0, face=robot, hands="circle", period=6.0, amplitude=0.1),
    ]


def build(seed: int = 1, *, driver_options: dict | None = None):
    """The scenario group and its parts by role."""
    scene = open_scene()
    root = Group("person_tracking", doc="follow a person with head, arms and platform")
    world_map = scene_map(scene)
    robot = root.add(build_robot(known_map=world_map, world_map=world_map,
                                 driver_options=driver_options))
    person = root.add(Person("person", person_script(), start=(2.0, -0.2)))
    points = ("person_head", "left_hand", "right_hand")
    camera = root.add(StereoCamera("camera", points, pose="rpy", occluders=scene.obstacles,
                                   seed=seed))
    # the hands' stereo depth noise at 2 m is ~4 cm per frame: smooth them harder than the head
    trackers = {p: root.add(PointTracker(f"{p}_track", smoothing=0.2 if p == "person_head"
                                         else 0.12)) for p in points}
    net = load_net("person_tracking")
    coordination = root.add(CoordinationModule("coordination", net))
    task = root.add(TrackingTask("task"))
    monitor = root.add(TrackingMonitor("monitor"))

    xyz = "xyz"
    pose = ("x", "y", "z", "roll", "pitch", "yaw")
    root.sensor_edge(robot, camera, {f"head_camera_{a}": f"cam_{a}" for a in pose})
    root.sensor_edge(person, camera, {f"{p if p != 'person_head' else 'head'}_{a}": f"{p}_{a}"
                                      for p in points for a in xyz})
    mics, hearing, resolver, fusion = _add_hearing(root, robot, person, camera, seed)
    for p, tracker in trackers.items():
        root.sensor_edge(camera, tracker, {f"{p}_{e}": e for e in ("seen", *xyz)})
    root.sensor_edge(trackers["person_head"], task,
                     {e: f"person_{e}" for e in ("visible", "lost", *xyz)})
    for side in SIDES:
        root.sensor_edge(trackers[f"{side}_hand"], task,
                         {e: f"{side}_hand_{e}" for e in ("visible", *xyz)})
    root.sensor_edge(robot, task, {n: n for n in (
        "head_q_head_pan", "platform_base_x", "platform_base_y", "platform_base_theta",
        "platform_base_omega", "platform_nav_status")})
    root.sensor_edge(resolver, task, {"valid": "voice_valid", "resolved": "voice_resolved",
                                      "azimuth": "voice_azimuth", "heading": "mic_heading"})
    root.sensor_edge(fusion, task, {e: f"fused_{e}" for e in ("valid", "bearing", "sigma", "x",
                                                              "y")})
    root.sensor_edge(coordination, task, {f"m_{p}": f"m_{p}" for p in PHASES})
    root.control_edge(task, robot)
    root.cross_edge(task, "co", coordination, "si", {e: e for e in EVENTS})
    for group in ("head", "left_arm", "right_arm", "platform"):
        coordination.bind(root, group, robot.find(TASK_GROUPS[group]))

    root.sensor_edge(robot, monitor, {f"head_camera_{a}": f"cam_{a}" for a in pose})
    root.sensor_edge(person, monitor, {f"{p}_{a}": f"true_{p}_{a}"
                                       for p in ("head", "left_hand", "right_hand")
                                       for a in xyz} | {"speaking": "speaking", "yaw": "true_yaw"})
    root.sensor_edge(robot, monitor, {f"{s}_arm_hand_{a}": f"{s}_arm_hand_{a}"
                                      for s in SIDES for a in xyz}
                     | {f"platform_base_{a}": f"base_{a}" for a in ("x", "y", "theta")})
    root.sensor_edge(trackers["person_head"], monitor, {"visible": "visible"})
    root.sensor_edge(coordination, monitor, {f"m_{p}": f"m_{p}" for p in PHASES})

    referee = root.add(BearingMonitor("bearing_monitor"))
    root.sensor_edge(resolver, referee, {"centre_x": "origin_x", "centre_y": "origin_y",
                                         "valid": "acoustic_valid",
                                         "bearing": "acoustic_bearing",
                                         "resolved": "acoustic_resolved"})
    root.sensor_edge(person, referee, {"head_x": "true_x", "head_y": "true_y"})
    root.sensor_edge(camera, referee, {f"person_head_{e}": f"vision_{e}"
                                       for e in ("seen", "x", "y")})
    root.sensor_edge(fusion, referee, {"valid": "fused_valid", "bearing": "fused_bearing"})
    _leave_unused_open(root, robot, person)
    _tune(robot)
    return root, {"robot": robot, "person": person, "coordination": coordination,
                  "task": task, "monitor": monitor, "net": net, "camera": camera,
                  "microphones": mics, "localiser": hearing, "front_back": resolver,
                  "bearing": fusion, "bearing_monitor": referee}


def _leave_unused_open(root: Group, robot: Group, person: Person) -> None:
    """What tracking does not use: the torso holds, the arms mimic positions only, the hands
    carry nothing, the world has no contact wrench, and there is no bottle to take."""
    leave_idle(root, robot, ("torso",), why="the torso holds its start pose while the head, "
               "arms and platform follow the person (move 0)")
    leave_orientation_open(root, robot, ("left_arm", "right_arm"))
    leave_disables_open(root, robot, ("head", "left_arm", "right_arm", "platform"))
    root.leave_open("si", robot, ["left_arm_payload_mass", "right_arm_payload_mass"],
                    why="the hands carry nothing while they mimic the person's")
    leave_wrenches_open(root, robot)
    root.leave_open("si", person, ["bottle_taken"],
                    why="there is no bottle in this scenario: nobody takes one from the person")


def _add_hearing(root: Group, robot: Group, person: Person, camera: StereoCamera, seed: int):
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


def _tune(robot: Group) -> None:
    """Scenario settings through the robot's parameters: the platform stops when the net gates
    it off (its commands would otherwise be held), and the arms track a moving target with
    more IK steps per cycle and a higher joint speed cap than the defaults."""
    for side in SIDES:
        hand = robot.find(f"{side}_arm/task/hand")
        hand.set_parameter("track_iterations", 5)
        hand.set_parameter("joint_speed", 3.0)


def build_group() -> Group:
    """The scenario's group alone (a factory for `mcaframe replay FILE TARGET`)."""
    return build()[0]


def run(sim: bool = True, record: str | None = None, duration: float | None = None,
        seed: int = 1, quiet: bool = False, *, deployment: Deployment | None = None,
        part: PartSpec | None = None) -> dict:
    """Run person tracking and return its verdict. With a `deployment` the part boundaries are
    one-cycle delays; with `part` too, this process runs that part only and returns its share
    of the verdict (`combine` makes the verdict of all parts' shares)."""
    if part is not None and deployment is None:
        raise TargetError("a part needs its deployment")
    options = None  # the boards step in lock with the bus on either clock
    root, parts = build(seed, driver_options=options)
    plan = compile_group(root, deployment=deployment)
    person = parts["person"]

    def done() -> bool | str:
        return "the person's script ended" if person.motion.finished else False

    outcome = run_scenario(
        plan, nets=[parts["coordination"]], done=done, sim=sim, record=record, quiet=quiet,
        duration=duration if duration is not None else DEFAULT_DURATION_S,
        config={"scenario": SCENARIO, "seed": seed}, net_pnml=write_pnml(parts["net"]),
        part=part)
    if part is not None:
        local = set(outcome.part["local"]) if outcome.part else set()
        return share(outcome, facts(parts, local.__contains__))
    return decide(outcome, facts(parts))


def combine(shares: list[dict], wall_s: float) -> dict:
    """The verdict of a deployed run from every part's share (`run(..., part=...)`)."""
    return decide(combined_outcome(shares, wall_s), merge_facts(shares))


run.combine = combine
