"""`mcaframe net check|show FILE_OR_NAME`: analyse or draw a coordination net.

FILE_OR_NAME is a PNML file, or the name of a shipped net (`mcaframe.nets.available_nets()`).
`check` exits 0 when the net is fully explored and clean, 1 when it has a deadlock, is a C/E net
with an unsafe place (a contact) or is unbounded, and 3 when a budget (`--max-states`,
`--max-memory`, `--timeout`) stopped the exploration before it found either, so it can gate a
build.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from importlib.metadata import entry_points
from pathlib import Path

from mcaframe.petri import Budget, Net, analyse
from mcaframe.petri.budget import DEFAULT_MAX_MEMORY, DEFAULT_MAX_STATES, DEFAULT_TIMEOUT
from mcaframe.petri.errors import PetriError
from mcaframe.petri.pnml import read_pnml
from mcaframe.petri.report import FAILED, OK

EXIT_OK, EXIT_FAILED, EXIT_INCOMPLETE = 0, 1, 3
_UNITS = {"": 1, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}

NET_LIBRARIES = "mcaframe.net_libraries"


def resolve_net(file_or_name: str, *, mode: str | None = None) -> Net:
    """A PNML file path, or the name of a net shipped in mcaframe.nets."""
    path = Path(file_or_name)
    if path.suffix.lower() in (".pnml", ".xml") or path.is_file():
        return read_pnml(path, mode=mode)
    net = _load_named_net(file_or_name)
    if mode and mode != net.mode:
        net = Net(net.name, net.places, net.transitions, mode=mode, doc=net.doc)
    return net


def _load_named_net(name: str) -> Net:
    """Ask each net library registered under `mcaframe.net_libraries` (this distribution's is
    `mcaframe.nets`); the kernel knows the libraries only through their entry points."""
    libraries = [entry.load() for entry in entry_points(group=NET_LIBRARIES)]
    known: list[str] = []
    for library in libraries:
        names = library.available_nets()
        if name in names:
            return library.load_net(name)
        known.extend(names)
    raise PetriError(f"'{name}' is neither a PNML file nor a registered net "
                     f"(registered: {', '.join(sorted(known)) or 'none'})")


def _prepare(args) -> Net:
    net = resolve_net(args.net, mode=getattr(args, "mode", None))
    if getattr(args, "rule", None):
        net = net.with_rule(args.rule)
    return net


def check(args) -> int:
    net = _prepare(args)
    budget = Budget.make(max_states=args.max_states, max_memory=args.max_memory,
                         timeout=args.timeout)
    report = analyse(net, budget=budget)
    if args.json:
        json.dump(report.to_dict(), sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(report.format_text())
    return {OK: EXIT_OK, FAILED: EXIT_FAILED}.get(report.result, EXIT_INCOMPLETE)


def _unlimited(text: str) -> bool:
    return text.strip().lower() in ("none", "unlimited")


def parse_count(text: str) -> int | None:
    """A positive number of markings, or "none" for no limit."""
    if _unlimited(text):
        return None
    try:
        value = int(text.replace("_", ""))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def parse_size(text: str) -> int | str | None:
    """Bytes, with an optional K/M/G/T suffix (powers of 1024: 512M, 2G, 1.5GiB), "auto", or
    "none" for no limit."""
    if _unlimited(text):
        return None
    if text.strip().lower() == "auto":
        return "auto"
    match = re.fullmatch(r"\s*(\d+(?:\.\d*)?|\.\d+)\s*([kmgt]?)(?:i?b)?\s*", text, re.IGNORECASE)
    if not match:
        raise argparse.ArgumentTypeError(f"not a size: {text!r} (use e.g. 512M, 2G or bytes)")
    value = int(float(match.group(1)) * _UNITS[match.group(2).lower()])
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1 byte, got {text!r}")
    return value


def parse_seconds(text: str) -> float | None:
    """A positive, finite number of seconds, or "none" for no limit."""
    if _unlimited(text):
        return None
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number of seconds: {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive, finite number of seconds, got "
                                         f"{text!r}")
    return value


def show(args) -> int:
    from mcaframe.petri.render import draw_net
    from mcaframe.render.writer import write_graph

    net = _prepare(args)
    marking = net.marking(args.marked.split(",")) if args.marked else None
    graph = draw_net(net, marking)
    out = Path(args.out) if args.out else Path(f"{net.name}.svg")
    print(f"wrote {write_graph(graph, out)}")  # without `dot`: the .dot file, and a note why
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("net", help="analyse or draw a coordination Petri net")
    inner = parser.add_subparsers(dest="net_command", metavar="ACTION")
    for name, func, help_text in (
            ("check", check, "reachability, deadlocks, liveness, safeness, invariants"),
            ("show", show, "draw the net (places, tokens, transitions) with graphviz")):
        sub = inner.add_parser(name, help=help_text)
        sub.add_argument("net", metavar="FILE_OR_NAME",
                         help="a .pnml file or a shipped net name (e.g. table2)")
        sub.add_argument("--mode", choices=("ce", "pt"),
                         help="read the net as C/E or P/T (files from other tools default to "
                              "P/T)")
        sub.add_argument("--rule", choices=("side-condition", "literal"),
                         help="C/E enabling rule to use instead of the net's own")
        sub.set_defaults(func=func)
        if name == "check":
            sub.add_argument("--json", action="store_true", help="print the report as JSON")
            sub.add_argument("--max-states", type=parse_count, default=DEFAULT_MAX_STATES,
                             metavar="N", help="stop exploring beyond this many markings "
                             f"(default {DEFAULT_MAX_STATES:,}; 'none': no limit)")
            sub.add_argument("--max-memory", type=parse_size, default="auto", metavar="SIZE",
                             help="stop exploring when the state store would exceed this "
                             f"(e.g. 512M, 2G; default 'auto': {DEFAULT_MAX_MEMORY >> 30} GiB "
                             "or half the available memory if less; 'none': no limit)")
            sub.add_argument("--timeout", type=parse_seconds, default=DEFAULT_TIMEOUT,
                             metavar="SECONDS", help="stop exploring after this much wall time "
                             f"(default {DEFAULT_TIMEOUT:g}; 'none': no limit)")
        else:
            sub.add_argument("-o", "--out", help="output file (.svg, .png, .pdf or .dot)")
            sub.add_argument("--marked", help="comma-separated marked places to draw instead "
                                              "of m0 (C/E nets)")
    parser.set_defaults(func=lambda args: parser.print_help() or 2)
