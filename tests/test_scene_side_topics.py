"""Side recordings for the viewer: the structure image follows the gating at most once a second
(and tells when `dot` is missing instead of failing the run), world objects publish only when
they change, and `Recorder(side_topics=...)` chooses which modules add topics."""

from __future__ import annotations

import logging

import pytest
from foxglove_readers import read_mcap

import mcaframe.log as mlog
import mcaframe.render.writer as writer
from mcaframe import Group, Module
from mcaframe.log.timebase import SIM_EPOCH_NS
from mcaframe.modules.world import Person, Step, Table, fetch_scene
from mcaframe.render.structure_image import StructureImages

PERIOD = 0.01
# the gate is on (drawn at 0), off at 1.5 s (drawn), on at 1.8 s (within a second of the last
# drawing: drawn a second after it), off and on again within the next second (a blip: a second
# later it is as drawn, nothing new), off at 3.8 s (drawn)
SWITCHES = ((1.5, 0.0), (1.8, 1.0), (2.6, 0.0), (2.7, 1.0), (3.8, 0.0))


class Switch(Module):
    controller_outputs = ("arm_on",)

    def start(self) -> None:
        super().start()
        self.co[0] = 1.0  # on from the first cycle's gate check, as a coordination module is

    def control(self) -> None:
        value = 1.0
        for at, state in SWITCHES:
            if self.time.now >= at - 1e-9:
                value = state
        self.co[0] = value

    def record_side_topics(self, recorder):
        return StructureImages(self, recorder, "/structure")


class Joint(Module):
    controller_inputs, sensor_outputs = ("velocity",), ("angle",)

    def sense(self) -> None:
        self.so[0] += self.ci[0] * self.time.dt


def _gated_plan():
    root = Group("robot")
    arm = root.add(Group("arm"))
    arm.add(Joint("joint"))
    switch = root.add(Switch("switch"))
    root.gate(arm, switch, "arm_on")
    return root.compile()


def _record(plan, path, seconds: float, **options) -> dict:
    partition = next(iter(plan.partitions.values()))
    with mlog.Recorder(str(path), plan, **options) as recorder:
        plan.start()
        for k in range(int(round(seconds / PERIOD))):
            partition.time.now, partition.time.dt = k * PERIOD, PERIOD
            partition.cycle()
            recorder.on_cycle(partition, k * PERIOD)
        plan.stop()
    return read_mcap(path)


def test_structure_images_follow_the_gating_at_most_once_a_second(tmp_path):
    seen = _record(_gated_plan(), tmp_path / "run.mcap", 4.0)
    messages = seen["messages"]["/structure"]
    # drawn after the first cycle run with the new gating (gates act at the next cycle)
    drawn = [round((m["logTime"] - SIM_EPOCH_NS) / 1e9, 2) for m in messages]
    assert drawn == [0.0, 1.51, 2.51, 3.81]
    images = [bytes(m["data"]["data"]) for m in messages]
    assert all(image.startswith(b"\x89PNG\r\n\x1a\n") for image in images)
    # the same gating draws the same picture; the other one differs (the arm greyed)
    assert images[0] == images[2] and images[1] == images[3] and images[0] != images[1]


def test_no_child_process_starts_while_the_run_goes(tmp_path, monkeypatch):
    """`dot` runs in a helper started with the recording, before the loop: a child process
    started from a real-time process's thread would hold the interpreter lock until it exec'd."""
    import subprocess

    plan = _gated_plan()
    partition = next(iter(plan.partitions.values()))
    path = tmp_path / "run.mcap"
    with mlog.Recorder(str(path), plan) as recorder:
        def no_spawn(*args, **kwargs):
            raise AssertionError(f"a child process started in the run: {args}")

        monkeypatch.setattr(subprocess, "Popen", no_spawn)
        plan.start()
        for k in range(int(round(2.0 / PERIOD))):
            partition.time.now, partition.time.dt = k * PERIOD, PERIOD
            partition.cycle()
            recorder.on_cycle(partition, k * PERIOD)
        plan.stop()
    monkeypatch.undo()
    # drawn at 0 and 1.51 s, and at the end the gating as the run left it (on since 1.8 s)
    assert read_mcap(path)["counts"]["/structure"] == 3


def test_a_graph_dot_refuses_is_a_dot_failed_error_with_its_message():
    from mcaframe.render.dot_helper import DotHelper
    from mcaframe.render.errors import DotFailedError

    helper = DotHelper(writer.find_dot())
    try:
        with pytest.raises(DotFailedError, match=r"dot -Tpng failed \(exit 1\): .*syntax"):
            helper.render("digraph { a -> }", "png")
        assert helper.render("digraph { a -> b }", "png").startswith(b"\x89PNG")  # still up
    finally:
        helper.close()


def test_without_dot_no_image_and_one_warning(tmp_path, monkeypatch, caplog):
    monkeypatch.setattr(writer, "find_dot", lambda: None)
    with caplog.at_level(logging.WARNING, logger="mcaframe.render"):
        seen = _record(_gated_plan(), tmp_path / "run.mcap", 1.0)
    assert seen["counts"]["/structure"] == 0
    warnings = [r.getMessage() for r in caplog.records if r.name == "mcaframe.render"]
    assert len(warnings) == 1 and "'dot' not found" in warnings[0] and "/structure" in warnings[0]


def _world_plan():
    scene = fetch_scene()
    root = Group("world")
    root.add(Table("table", scene.table, scene.place_target))
    root.add(Person("person", [Step(duration=0.5), Step(walk_to=(1.0, 0.0), speed=1.0),
                               Step(duration=5.0)], start=(0.0, 0.0)))
    return root.compile()


def test_world_objects_publish_when_they_change(tmp_path):
    seen = _record(_world_plan(), tmp_path / "run.mcap", 3.0)
    assert seen["counts"]["/world/table/scene"] == 1  # a table never moves
    times = [(m["logTime"] - SIM_EPOCH_NS) / 1e9 for m in seen["messages"]["/world/person/scene"]]
    # standing until 0.5 s: drawn once; walking 1 m at 1 m/s: ~30 a second; then standing
    assert times[0] == 0.0 and all(0.5 - 1e-9 <= t <= 1.6 for t in times[1:])
    assert 25 <= len(times) - 1 <= 35


def test_side_topics_choose_the_modules(tmp_path):
    seen = _record(_world_plan(), tmp_path / "run.mcap", 0.1,
                   side_topics=lambda module: not isinstance(module, Person))
    assert "/world/table/scene" in seen["channels"]
    assert "/world/person/scene" not in seen["channels"]


@pytest.mark.parametrize("rate", [0.0, -1.0])
def test_a_bad_rate_is_refused(rate):
    from mcaframe.errors import ParameterError
    from mcaframe.groups.armar import load_model
    from mcaframe.modules.kinematics.robot_state import RobotStatePublisher

    with pytest.raises(ParameterError, match="rate_hz"):
        RobotStatePublisher("state", load_model(), rate_hz=rate)


def test_the_dumbbell_bar_spans_its_handles(tmp_path):
    from mcaframe.modules.world import Dumbbell, dumbbell_scene

    stand = dumbbell_scene().table
    root = Group("lift")
    root.add(Dumbbell("dumbbell", stand, width=0.3))
    seen = _record(root.compile(), tmp_path / "run.mcap", 0.1)
    (update,) = seen["messages"]["/lift/dumbbell/scene"]
    entities = {e["id"]: e for e in update["data"]["entities"]}
    bar, *weights = entities["dumbbell"]["cylinders"]
    # lying on the stand along y: the bar 0.3 m between the grasp points plus 6 cm each side
    assert bar["size"]["z"] == pytest.approx(0.42)
    assert bar["pose"]["position"] == pytest.approx(
        {"x": stand.x, "y": stand.y, "z": stand.top + 0.03})
    assert sorted(w["pose"]["position"]["y"] for w in weights) == pytest.approx(
        [stand.y - 0.18, stand.y + 0.18])
    (cube,) = entities["stand"]["cubes"]
    assert cube["size"]["z"] == pytest.approx(2 * stand.half_z)
