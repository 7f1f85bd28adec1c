"""Deployments: which part runs each module, and clear errors (file and line) when it is wrong."""

from pathlib import Path

import pytest

from mcaframe.groups.armar.deployment import DEPLOYMENT_FILE, deployment
from mcaframe.groups.example import build_example
from mcaframe.parts import Deployment, DeploymentError, Part, load_deployment
from mcaframe.parts.deployment import parse_deployment

EXAMPLE = """
[deployment]
name = "example"

[parts.fast]
modules = ["*/plant", "axis_a/pd"]
rate_hz = 1000

[parts.slow]
rest = true
"""


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "deploy.toml"
    path.write_text(text)
    return path


def test_patterns_match_path_ends_and_rest_takes_the_others(tmp_path):
    assignment = load_deployment(_write(tmp_path, EXAMPLE)).assign(build_example())
    assert assignment.part("example/axis_a/plant") == "fast"
    assert assignment.part("example/axis_b/plant") == "fast"
    assert assignment.part("example/axis_a/pd") == "fast"
    assert assignment.part("example/axis_b/pd") == "slow"
    assert assignment.part("example/setpoints") == "slow"
    assert assignment.part("example/axis_a") is None  # its leaves run in two parts
    assert assignment.part("example/axis_b") is None
    assert assignment.parts == ["fast", "slow"]


def test_a_group_pattern_takes_every_module_below_it():
    assignment = Deployment("d", (Part("a", modules=("axis_a",)), Part("b", rest=True))
                            ).assign(build_example())
    assert {p for p, part in assignment.part_of_path.items() if part == "a"} == {
        "example/axis_a", "example/axis_a/plant", "example/axis_a/filter", "example/axis_a/pd"}


def test_a_module_in_two_parts_names_both_patterns_with_their_lines(tmp_path):
    text = EXAMPLE.replace('rest = true', 'modules = ["axis_*/plant"]\nrest = true')
    path = _write(tmp_path, text)
    with pytest.raises(DeploymentError) as caught:
        load_deployment(path).assign(build_example())
    message = str(caught.value)
    assert "example/axis_a/plant' is in two parts" in message
    assert "'fast' (pattern '*/plant', " + f"{path}:6)" in message
    assert f"{path}:10: " in message and "'axis_*/plant'" in message


def test_an_unknown_path_is_an_error_at_its_line(tmp_path):
    path = _write(tmp_path, EXAMPLE.replace('"axis_a/pd"', '"axis_a/pdd"'))
    with pytest.raises(DeploymentError, match=r"path 'axis_a/pdd' names no module of "
                       r"'example' \(modules named like it: example/axis_a/pd") as caught:
        load_deployment(path).assign(build_example())
    assert caught.value.source == f"{path}:6"


def test_a_class_pattern_matching_nothing_is_no_error():
    group = build_example()
    chosen = Deployment("d", (Part("a", classes=("no.such.Class",)), Part("b", rest=True))
                        ).assign(group)
    assert chosen.parts == ["b"]


def test_modules_no_part_takes_are_listed():
    with pytest.raises(DeploymentError, match=r"no part runs example/setpoints, "
                       r"example/axis_a/filter"):
        Deployment("d", (Part("a", modules=("plant", "pd")),)).assign(build_example())


@pytest.mark.parametrize(("text", "line", "words"), [
    ("[deployment]\nname = 'x'\n[parts.a]\nrest = true\nrate = 5\n", 5, "unknown key 'rate'"),
    ("[deployment]\nname = 'x'\n[parts.a]\nrest = 1\n", 4, "rest must be a bool"),
    ("[deployment]\nname = 'x'\n[parts.a]\nmodules = 'pd'\n", 4,
     "modules must be a list of strings"),
    ("[parts.a]\nrest = true\n[parts.b]\nrest = true\n", 3, "only one part may take the rest"),
    ("[parts.a]\nrest = true\n[parts.Bad]\nmodules = ['pd']\n", 3, "part name 'Bad'"),
    ("[parts.a]\nrest = true\nrate_hz = -1\n", 1, "rate_hz must be > 0"),
    ("[parts.a]\nrest = true\n[parts.r]\nrecord = true\nmodules = ['pd']\n", 3,
     "records the run: it runs no modules"),
    ("[parts.a]\nrest = true\n[deployment]\nname = 'x'\nsize = 2\n", 5, "unknown key 'size'"),
    ("[parts.a\nrest = true\n", 1, "not valid TOML"),
    ("[parts.a]\nrest = true\ncpus = [-1]\n", 3, "cpus must be a non-empty list"),
    ("[parts.a]\nrest = true\ncpus = 1\n", 3, "cpus must be a non-empty list"),
])
def test_bad_files_are_refused_at_their_line(tmp_path, text, line, words):
    path = _write(tmp_path, text)
    with pytest.raises(DeploymentError) as caught:
        load_deployment(path)
    assert words in str(caught.value)
    assert caught.value.source == f"{path}:{line}"


def test_an_unreadable_file_is_named(tmp_path):
    with pytest.raises(DeploymentError, match="cannot read the deployment"):
        load_deployment(tmp_path / "missing.toml")


def test_parsing_needs_parts():
    with pytest.raises(DeploymentError, match=r"no \[parts.NAME\] tables"):
        parse_deployment("[deployment]\nname = 'x'\n", "d.toml")


def test_armar_deployment_places_drivers_servos_tasks_and_world():
    from mcaframe.groups.scenarios.fetch_and_place.scenario import build
    from mcaframe.parts.runtime import part_priority

    shipped = deployment()
    assert [p.name for p in shipped.parts] == ["execution", "coordination", "world", "recorder"]
    # the servo loops at 500 Hz: ARMAR's drivers and simulated boards take about 0.9 ms a
    # cycle on a 2-core machine; every part that runs modules is real time, ranked by rate
    assert shipped.part("execution").rate_hz == 500
    assert [part_priority(shipped, name) for name in ("execution", "coordination", "world",
                                                      "recorder")] == [80, 79, 79, None]
    assert shipped.recorder is shipped.part("recorder")
    assert shipped.target == "armar" and Path(shipped.source) == DEPLOYMENT_FILE
    root, _ = build()
    assignment = shipped.assign(root)
    where = assignment.part
    for side in ("left_arm", "right_arm", "head", "torso", "platform"):
        assert where(f"fetch_and_place/armar/{side}/driver") == "execution"
    assert where("fetch_and_place/armar/right_arm/servo") == "execution"
    assert where("fetch_and_place/armar/right_arm/task/hand") == "coordination"
    assert where("fetch_and_place/armar/platform/task/navigator") == "coordination"
    assert where("fetch_and_place/coordination") == "coordination"
    assert where("fetch_and_place/armar/platform/front_laser") == "world"
    assert where("fetch_and_place/bottle") == "world"
    assert where("fetch_and_place/person_track") == "world"
    assert assignment.parts == ["execution", "coordination", "world"]


def test_a_part_names_its_cpus_and_real_time_parts_are_ranked_by_rate(tmp_path):
    from mcaframe.parts.runtime import part_priority

    path = _write(tmp_path, "[parts.fast]\nmodules = ['pd']\nrate_hz = 1000\nrealtime = true\n"
                  "cpus = [1]\n[parts.slow]\nrest = true\nrate_hz = 100\nrealtime = true\n"
                  "[parts.view]\nclasses = ['x.*']\nrate_hz = 30\n")
    loaded = load_deployment(path)
    assert loaded.part("fast").cpus == (1,) and loaded.part("slow").cpus is None
    assert part_priority(loaded, "fast", top=80) == 80
    assert part_priority(loaded, "slow", top=80) == 79  # below the faster real-time part
    assert part_priority(loaded, "view", top=80) is None  # not real time
