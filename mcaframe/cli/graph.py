"""`mcaframe graph TARGET`: draw a group's structure (or its coordination net) with graphviz.

TARGET is a registered name, `package.module:factory`, or an MCAP log recorded by mcaframe; a log
is drawn from the structure stored in it alone, so the code that produced it is not needed.
"""

from __future__ import annotations

import argparse
import sys
from functools import partial
from pathlib import Path

from mcaframe.render import auto_depth, structure_graph, write_graph
from mcaframe.render.graph_sources import GraphSource, load_source
from mcaframe.render.parts_graph import parts_graph
from mcaframe.render.style import AUTO_DEPTH_NODE_LIMIT

AUTO = object()  # --depth not given (not a string: argparse would convert it)


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "graph",
        help="draw a group's structure (modules, edges, nested groups) or its coordination net",
        description=(
            "Draw TARGET as a graph: groups as nested clusters, modules with their four vectors, "
            "sensor edges flowing up and control edges flowing down. Without the graphviz 'dot' "
            "program the DOT text is written instead."
        ),
    )
    parser.add_argument(
        "target", metavar="TARGET", help="registered name, package.module:factory, or a .mcap log"
    )
    parser.add_argument(
        "-o",
        "--out",
        metavar="OUT",
        help="output file: .svg, .png, .pdf (rendered by dot) or .dot; '-' prints DOT "
        "(default: ROOT.svg, ROOT-net.svg with --net)",
    )
    parser.add_argument(
        "--depth", type=_depth, default=AUTO, metavar="N|all",
        help="open N levels of groups as clusters, deeper groups are drawn as one node "
        f"(default: all levels, or as many as keep the drawing under {AUTO_DEPTH_NODE_LIMIT} "
        "nodes)",
    )
    parser.add_argument("--group", metavar="PATH", help="draw only this subtree")
    parser.add_argument(
        "--ports", action="store_true", help="one port per element; edges attach element to element"
    )
    parser.add_argument(
        "--net", action="store_true",
        help="draw the coordination net with its marking instead (with --group: the net inside)"
    )
    parser.add_argument(
        "--at", type=float, default=None, metavar="T",
        help="log time in seconds from the start: grey inactive groups, show the marking then",
    )
    parser.add_argument(
        "--deployment", nargs="?", const="", default=None, metavar="FILE",
        help="draw each part of the deployment (default: the one TARGET registers) as the "
        "outermost cluster, cross-part edges dashed; a log of a deployed run does so by itself",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    source = load_source(args.target, at=args.at, deployment=args.deployment)
    if args.net:
        graph = source.net_graph(args.group)
        default_name = f"{source.name}-net.svg"
    else:
        depth = args.depth
        if depth is AUTO:
            depth = auto_depth(source.structure, group=args.group)
            if depth is not None:
                print(
                    f"mcaframe: {source.name} is large; drawing {depth} level(s) of groups "
                    "(--depth all opens every group)",
                    file=sys.stderr,
                )
        draw = partial(parts_graph, parts=source.parts) if source.parts is not None \
            else structure_graph
        graph = draw(
            source.structure,
            depth=depth,
            group=args.group,
            ports=args.ports,
            inactive=source.inactive,
        )
        default_name = f"{source.name}.svg"
    if args.out == "-":
        sys.stdout.write(graph.source)
        return 0
    out = Path(args.out or default_name)
    written = write_graph(graph, out)
    if written == out:
        print(f"wrote {written} ({_summary(source, args)})")
    return 0


def _summary(source: GraphSource, args: argparse.Namespace) -> str:
    if args.net:
        return "coordination net" + (f" at t={args.at:g} s" if args.at is not None else "")
    structure = source.structure
    top = structure.resolve(args.group) if args.group else structure.root
    leaves = len(structure.leaves_under(top))
    edges = len(structure.edges_within(top))
    text = f"{leaves} modules, {edges} edges"
    if source.parts is not None:
        used = {source.parts.part_of.get(leaf.path) for leaf in structure.leaves_under(top)}
        text += f", {len(used)} parts"
    if args.at is not None:
        text += f", at t={args.at:g} s"
    return text


def _depth(text: str) -> int | None:
    if text == "all":
        return None
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--depth wants a whole number or 'all', got {text!r}"
        ) from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"--depth must be >= 0, got {value}")
    return value


