"""Rendering through the real `dot` program (installed here and in CI)."""

from __future__ import annotations

import json
import shutil
import subprocess
import xml.etree.ElementTree as ET

import pytest
from test_render_support import (
    CLUSTERS,
    LEAVES,
    NODE_CLUSTER,
    known_structure,
)

from mcaframe.render import group_svg, repr_svg, structure_graph, write_graph

pytestmark = pytest.mark.skipif(shutil.which("dot") is None, reason="needs graphviz 'dot'")
SVG = "{http://www.w3.org/2000/svg}"


@pytest.fixture
def robot_structure() -> dict:
    return known_structure()


def _svg_texts(root: ET.Element) -> set[str]:
    return {"".join(t.itertext()).strip() for t in root.iter(f"{SVG}text")}


def test_rendered_svg_contains_every_module(robot_structure, tmp_path):
    out = write_graph(structure_graph(robot_structure), tmp_path / "robot.svg")
    assert out == tmp_path / "robot.svg"
    root = ET.parse(out).getroot()
    texts = _svg_texts(root)
    names = {path.rsplit("/", 1)[-1] for path in LEAVES}
    assert names <= texts, names - texts
    titles = {t.text for t in root.iter(f"{SVG}title")}
    assert set(NODE_CLUSTER) | set(CLUSTERS) <= titles  # every node and cluster laid out
    edge_classes = [g.get("class") for g in root.iter(f"{SVG}g") if "edge" in g.get("class", "")]
    assert sorted(c.split()[1] for c in edge_classes).count("gate") == 2


def test_dot_reads_the_same_cluster_nesting(robot_structure):
    """dot's own parse (-Tjson) of our DOT agrees with the intended nesting."""
    source = structure_graph(robot_structure).source
    result = subprocess.run(["dot", "-Tjson"], input=source.encode(), capture_output=True,
                            check=True)
    assert result.stderr == b"", result.stderr.decode()  # no warnings (unknown ports etc.)
    objects = json.loads(result.stdout)["objects"]
    clusters = {o["name"]: o for o in objects if o["name"].startswith("cluster_")}
    assert set(clusters) == set(CLUSTERS)
    for name, parent in CLUSTERS.items():
        if parent is not None:
            index = next(i for i, o in enumerate(objects) if o["name"] == name)
            assert index in clusters[parent].get("subgraphs", []), (name, parent)
    for node, cluster in NODE_CLUSTER.items():
        index = next(i for i, o in enumerate(objects) if o["name"] == node)
        assert index in clusters[cluster]["nodes"], (node, cluster)


@pytest.mark.parametrize(
    "options",
    [{}, {"ports": True}, {"depth": 1}, {"depth": 2, "ports": True}, {"group": "arm"},
     {"inactive": ["robot/head"]}],
)
def test_dot_accepts_every_variant_without_a_warning(robot_structure, options):
    """A port name dot cannot find, or an ltail outside its cluster, is only a warning."""
    source = structure_graph(robot_structure, **options).source
    result = subprocess.run(["dot", "-Tsvg"], input=source.encode(), capture_output=True,
                            check=True)
    assert result.stderr == b"", result.stderr.decode()


@pytest.mark.parametrize(("suffix", "magic"), [(".png", b"\x89PNG"), (".pdf", b"%PDF")])
def test_png_and_pdf(robot_structure, tmp_path, suffix, magic):
    out = write_graph(structure_graph(robot_structure, ports=True), tmp_path / f"r{suffix}")
    assert out.read_bytes().startswith(magic)


def test_inline_svg_for_notebooks(robot_structure):
    svg = group_svg(robot_structure, depth=1)
    root = ET.fromstring(svg)
    assert root.tag == f"{SVG}svg"
    assert {"coord", "arm", "head"} <= _svg_texts(root)
    assert repr_svg(robot_structure) is not None
