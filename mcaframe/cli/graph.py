"""`mcaframe graph TARGET`: draw a group's structure (or its coordination net) with graphviz.

TARGET is a registered name, `package.module:factory`, or an MCAP log recorded by mcaframe; a log
is drawn from the structure stored in it alone, so the code that produced it is not needed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from mcaframe.render import structure_graph, write_graph
from mcaframe.render.graph_sources import GraphSource, load_source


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
        "--depth", type=_depth, default=None, metavar="N",
        help="open N levels of groups as clusters; deeper groups are drawn as one node",
    )
    parser.add_argument("--group", metavar="PATH", help="draw only this subtree")
    parser.add_argument(
        "--ports", action="store_true", help="one port per element; edges attach element to element"
    )
    parser.add_argument(
        "--net", action="store_true", help="draw the coordination net with its marking instead"
    )
    parser.add_argument(
        "--at", type=float, default=None, metavar="T",
        help="log time in seconds from the start: grey inactive groups, show the marking then",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    source = load_source(args.target, at=args.at)
    if args.net:
        graph = source.net_graph()
        default_name = f"{source.name}-net.svg"
    else:
        graph = structure_graph(
            source.structure,
            depth=args.depth,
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
    modules: list[dict[str, Any]] = source.structure["modules"]
    leaves = sum(1 for m in modules if m.get("kind") != "group")
    text = f"{leaves} modules, {len(source.structure['edges'])} edges"
    if args.at is not None:
        text += f", at t={args.at:g} s"
    return text


def _depth(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--depth wants a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"--depth must be >= 0, got {value}")
    return value


