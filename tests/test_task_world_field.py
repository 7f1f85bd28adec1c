"""`[task] world`: read from TOML and the builder alike, and an unknown world refused with the
file, the line and the worlds ARMAR has."""

import pytest

from mcaframe.errors import TargetError
from mcaframe.groups.scenarios.tasks.worlds import DEFAULT_WORLD, WORLDS, world_for
from mcaframe.task import TaskBuilder, parse_task
from mcaframe.task.errors import TaskFormatError

SOURCE = """[task]
name = "look"
world = "{world}"

[subtasks.look]
subsystem = "head"
action = "look_at"
parameters = {{ object = "bottle" }}
"""


def test_world_is_read_from_toml_and_equals_the_builders():
    read = parse_task(SOURCE.format(world="fetch-and-place"), file="look.toml")
    built = (TaskBuilder("look", world="fetch-and-place")
             .subtask("look", "head", "look_at", parameters={"object": "bottle"}).build())
    assert read.world == "fetch-and-place"
    assert read == built


def test_without_a_world_field_the_default_world_runs_it():
    spec = parse_task(SOURCE.replace('world = "{world}"\n', "").format(), file="look.toml")
    assert spec.world is None
    assert world_for(spec).name == DEFAULT_WORLD


def test_an_unknown_world_names_file_line_and_the_known_worlds():
    spec = parse_task(SOURCE.format(world="moon"), file="look.toml")
    with pytest.raises(TargetError) as caught:
        world_for(spec)
    message = str(caught.value)
    assert message.startswith("look.toml:3:")
    assert "'moon'" in message
    for name in WORLDS:
        assert name in message


def test_a_world_that_is_not_a_string_is_a_format_error():
    with pytest.raises(TaskFormatError) as caught:
        parse_task(SOURCE.replace('"{world}"', "3").format(), file="look.toml")
    assert "look.toml:3" in str(caught.value)
    assert "world" in str(caught.value)
