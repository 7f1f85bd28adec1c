"""Registers `mcaframe bench armar` without importing what it measures until it runs.

The benchmark itself lives in `mcaframe.groups.armar.bench`; the CLI loads this small file
for every command, so the heavy imports wait until the benchmark is chosen.
"""

from __future__ import annotations


def _run(args) -> int:
    from mcaframe.groups.armar.bench import run

    return run(args)


def register(subparsers) -> None:
    parser = subparsers.add_parser("armar", help="µs per full ARMAR robot cycle, busy workload")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--cycles", type=int, default=2000, help="measured cycles")
    parser.set_defaults(func=_run)
