"""Several hundred modules: dot copes, and the command opens only a readable number of levels."""

from __future__ import annotations

import json
import shutil
import subprocess
import xml.etree.ElementTree as ET

import pytest
from test_render_support import build_large_robot, parse_dot

from mcaframe.cli import main
from mcaframe.render import auto_depth, group_svg, structure_graph
from mcaframe.structure import Structure

SVG = "{http://www.w3.org/2000/svg}"
LARGE = "test_render_support:build_large_robot"


@pytest.fixture(scope="module")
def large_structure() -> Structure:
    return build_large_robot().compile().structure()


def test_the_large_robot_is_several_hundred_modules(large_structure):
    leaves = large_structure.leaves
    assert len(leaves) == 1 + 16 * (1 + 3 * 8) == 401


@pytest.mark.skipif(shutil.which("dot") is None, reason="needs graphviz 'dot'")
def test_dot_lays_out_every_module_of_the_large_robot(large_structure):
    root = ET.fromstring(group_svg(large_structure, depth=None))
    titles = {t.text for t in root.iter(f"{SVG}title")}
    leaves = {m.path for m in large_structure.leaves}
    assert leaves <= titles
    assert sum(1 for t in titles if t.startswith("cluster_")) == 1 + 16 + 16 * 8


@pytest.mark.skipif(shutil.which("dot") is None, reason="needs graphviz 'dot'")
def test_inline_svg_of_a_large_group_is_an_overview(large_structure):
    titles = {t.text for t in ET.fromstring(group_svg(large_structure)).iter(f"{SVG}title")}
    assert "big/s3/j0" in titles and "big/s3/j0/servo" not in titles


@pytest.mark.skipif(shutil.which("dot") is None, reason="needs graphviz 'dot'")
def test_sibling_groups_keep_their_declaration_order(large_structure):
    source = structure_graph(large_structure, depth=2).source
    result = subprocess.run(["dot", "-Tjson"], input=source.encode(), capture_output=True,
                            check=True)
    lefts = {o["name"]: float(o["bb"].split(",")[0]) for o in json.loads(result.stdout)["objects"]
             if o["name"].startswith("cluster_big/s")}
    assert sorted(lefts, key=lefts.get) == [f"cluster_big/s{i}" for i in range(16)]


def test_auto_depth_keeps_the_overview_small(large_structure):
    # depth 3 opens every joint (>400 nodes); depth 2 draws coord, 16 kinematics, 128 joints
    assert auto_depth(large_structure, limit=150) == 2
    assert auto_depth(large_structure, limit=100) == 1
    assert auto_depth(large_structure, group="s3", limit=150) is None  # 25 modules fit
    graph = parse_dot(structure_graph(large_structure, depth=2).source)
    assert len(graph.nodes) <= 150 + 2 * 17  # plus interface nodes of the open groups
    assert "big/s3/j0" in graph.nodes and "big/s3/j0/servo" not in graph.nodes


def test_large_graphs_drop_element_labels_but_keep_markings(large_structure):
    graph = parse_dot(structure_graph(large_structure).source)
    labelled = [e for e in graph.edges if "label" in e.attrs]
    assert labelled and all("delay" in e.kinds or "cross-container" in e.kinds or
                            "gate" in e.kinds for e in labelled)


def test_the_command_says_when_it_opened_fewer_levels(tmp_path, capsys):
    out = tmp_path / "big.dot"
    assert main(["graph", LARGE, "-o", str(out)]) == 0
    captured = capsys.readouterr()
    assert "drawing 2 level(s)" in captured.err and "--depth all" in captured.err
    assert "big/s3/j0/servo" not in parse_dot(out.read_text()).nodes
    assert main(["graph", LARGE, "-o", str(out), "--depth", "all"]) == 0
    assert capsys.readouterr().err == ""
    assert "big/s3/j0/servo" in parse_dot(out.read_text()).nodes
