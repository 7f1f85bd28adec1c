"""`mcaframe bench NAME [OPTIONS]`: benchmark commands.

Every benchmark, the kernel's own included, registers through the `mcaframe.benchmarks`
entry-point group from the package it measures (the nets, the CAN driver, the robot), so the
kernel never imports them by name. A benchmark module provides `register(subparsers)`; it is
imported only when its benchmark is run (or listed), so no other command pays for its imports.
"""

from __future__ import annotations

import argparse
from importlib.metadata import entry_points

from mcaframe.errors import TargetError

ENTRY_POINT_GROUP = "mcaframe.benchmarks"


def registered_benchmarks() -> dict:
    """Name -> entry point (not loaded) of every registered benchmark."""
    return {entry.name: entry for entry in entry_points(group=ENTRY_POINT_GROUP)}


def benchmark_parser(name: str) -> argparse.ArgumentParser:
    """The parser for `mcaframe bench NAME ...`, built by the benchmark's own register()."""
    known = registered_benchmarks()
    if name not in known:
        raise TargetError(f"no benchmark '{name}' (registered: {', '.join(sorted(known))})")
    parser = argparse.ArgumentParser(prog="mcaframe bench")
    known[name].load().register(parser.add_subparsers(dest="benchmark", metavar="BENCHMARK"))
    return parser


def run_benchmark(args) -> int:
    if args.benchmark is None:
        args.parser.print_help()
        return 2
    options = benchmark_parser(args.benchmark).parse_args([args.benchmark, *args.options])
    return int(options.func(options) or 0)


def register(subparsers) -> None:
    names = sorted(registered_benchmarks())
    parser = subparsers.add_parser(
        "bench", help=f"run a benchmark ({', '.join(names)}; `mcaframe list benchmarks`)",
        description="Run a benchmark; `mcaframe bench NAME --help` shows its options.")
    parser.add_argument("benchmark", nargs="?", choices=names, metavar="BENCHMARK",
                        help=", ".join(names))
    parser.add_argument("options", nargs=argparse.REMAINDER, help="the benchmark's options")
    parser.set_defaults(func=run_benchmark, parser=parser)
